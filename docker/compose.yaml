# PostGIS plus NavMark's tools against it. From the repository root:
#   docker compose -f docker/compose.yaml up -d postgis
#   docker compose -f docker/compose.yaml run --rm navmark db migrate
#   docker compose -f docker/compose.yaml run --rm -v "$PWD/data:/data:ro" navmark ingest /data/ortho.tif
#   docker compose -f docker/compose.yaml run --rm navmark db summary
# (`--db $NAVMARK_DB` is appended by the image's entrypoint.)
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
  navmark:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    environment:
      NAVMARK_DB: "host=postgis port=5432 dbname=navmark user=navmark password=navmark"
    depends_on:
      postgis:
        condition: service_healthy
volumes:
  pgdata:
