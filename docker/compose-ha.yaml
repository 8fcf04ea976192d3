# A highly available store for navmark-server: etcd, and three PostGIS nodes managed by Patroni
# (a primary and two standbys, one synchronous), as `navmark db start --ha 3` makes on one
# machine (docs/operator.md, "When the primary dies"). From the repository root, with
# docker/tokens as for compose.yaml and NAVMARK_DB_PASSWORD set:
#   docker compose -f docker/compose-ha.yaml up -d
#   docker compose -f docker/compose-ha.yaml run --rm --entrypoint navmark navmark-server \
#       db migrate --db "$NAVMARK_DB"    (once: the schema; the database is made at bootstrap)
# navmark-server reaches whichever node is primary through libpq's multi-host string.
x-node: &node
  build:
    context: ..
    dockerfile: docker/ha/Dockerfile
  environment: &node-env
    PATRONI_SUPERUSER_PASSWORD: ${NAVMARK_DB_PASSWORD:?set NAVMARK_DB_PASSWORD}
    PATRONI_REWIND_PASSWORD: ${NAVMARK_DB_PASSWORD:?set NAVMARK_DB_PASSWORD}
    PATRONI_REPLICATION_PASSWORD: ${NAVMARK_DB_PASSWORD:?set NAVMARK_DB_PASSWORD}
  depends_on: [etcd]
services:
  etcd:
    build:
      context: ..
      dockerfile: docker/ha/Dockerfile
    user: root
    command: ["etcd", "--name", "etcd1", "--data-dir", "/var/lib/etcd",
              "--enable-v2=true",
              "--listen-client-urls", "http://0.0.0.0:2379",
              "--advertise-client-urls", "http://etcd:2379"]
    volumes: [etcd:/var/lib/etcd]
  node1:
    <<: *node
    environment:
      <<: *node-env
      PATRONI_NAME: node1
      PATRONI_RESTAPI_CONNECT_ADDRESS: node1:8008
      PATRONI_POSTGRESQL_CONNECT_ADDRESS: node1:5432
    volumes: [node1:/var/lib/postgresql/data]
  node2:
    <<: *node
    environment:
      <<: *node-env
      PATRONI_NAME: node2
      PATRONI_RESTAPI_CONNECT_ADDRESS: node2:8008
      PATRONI_POSTGRESQL_CONNECT_ADDRESS: node2:5432
    volumes: [node2:/var/lib/postgresql/data]
  node3:
    <<: *node
    environment:
      <<: *node-env
      PATRONI_NAME: node3
      PATRONI_RESTAPI_CONNECT_ADDRESS: node3:8008
      PATRONI_POSTGRESQL_CONNECT_ADDRESS: node3:5432
    volumes: [node3:/var/lib/postgresql/data]
  navmark-server:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    environment:
      # The database (navmark) is made, and migrated, by `navmark db migrate --db ...` once the
      # primary is up (docs/operator.md).
      NAVMARK_DB: "host=node1,node2,node3 port=5432,5432,5432 dbname=navmark user=navmark password=${NAVMARK_DB_PASSWORD} target_session_attrs=read-write connect_timeout=2"
    volumes:
      - ./tokens:/etc/navmark/tokens:ro
    ports:
      - "127.0.0.1:50051:50051"
    depends_on: [node1, node2, node3]
volumes:
  etcd:
  node1:
  node2:
  node3:
