# One image for etcd and the Patroni-managed PostGIS nodes of compose-ha.yaml, from Debian's
# archive (the same packages scripts/setup.sh installs for `navmark db start --ha`).
FROM debian:bookworm-slim
RUN apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      postgresql-15 postgresql-15-postgis-3 patroni python3-etcd etcd-server \
    && rm -rf /var/lib/apt/lists/*
COPY docker/ha/patroni.yml docker/ha/post_bootstrap.sh /etc/patroni/
RUN mkdir -p /var/lib/postgresql/data && chown -R postgres:postgres /var/lib/postgresql
USER postgres
CMD ["patroni", "/etc/patroni/patroni.yml"]
