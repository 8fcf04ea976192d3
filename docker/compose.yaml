# PostGIS and navmark-server. From the repository root, with docker/tokens holding one
# `TOKEN ROLE NAME` line per client (see docs/operator.md):
#   docker compose -f docker/compose.yaml up -d
#   docker compose -f docker/compose.yaml run --rm -v "$PWD/data:/data:ro" --entrypoint navmark \
#       navmark-server ingest /data/ortho.tif --db "host=postgis dbname=navmark user=navmark password=navmark"
services:
  postgis:
    image: postgis/postgis:15-3.3
    environment:
      POSTGRES_USER: navmark
      POSTGRES_PASSWORD: navmark
      POSTGRES_DB: navmark
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "navmark", "-d", "navmark"]
      interval: 5s
      retries: 20
  navmark-server:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    environment:
      NAVMARK_DB: "host=postgis port=5432 dbname=navmark user=navmark password=navmark"
    volumes:
      - ./tokens:/etc/navmark/tokens:ro
    ports:
      - "127.0.0.1:50051:50051"
    stop_signal: SIGTERM
    stop_grace_period: 15s
    depends_on:
      postgis:
        condition: service_healthy
volumes:
  pgdata:
