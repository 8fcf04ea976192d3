# The shape of `navmark db start --ha 3` (server/embedded/ha_cluster.cc) for containers: the
# node's name and addresses come from PATRONI_NAME, PATRONI_RESTAPI_CONNECT_ADDRESS and
# PATRONI_POSTGRESQL_CONNECT_ADDRESS, the passwords from PATRONI_SUPERUSER_PASSWORD and
# PATRONI_REPLICATION_PASSWORD (compose-ha.yaml sets them).
scope: navmark
restapi:
  listen: 0.0.0.0:8008
etcd:  # the v2 protocol: its leader update is a compare-and-swap (docs/operator.md, "Timing")
  hosts: etcd:2379
bootstrap:
  dcs:
    ttl: 15
    loop_wait: 1
    retry_timeout: 5
    maximum_lag_on_failover: 1048576
    primary_start_timeout: 0
    synchronous_mode: true
    postgresql:
      use_pg_rewind: true
      use_slots: true
      parameters:
        wal_log_hints: 'on'
        hot_standby: 'on'
  post_bootstrap: /etc/patroni/post_bootstrap.sh
  initdb:
  - encoding: UTF8
  - locale: C.UTF-8
postgresql:
  listen: 0.0.0.0:5432
  data_dir: /var/lib/postgresql/data/pg
  bin_dir: /usr/lib/postgresql/15/bin
  pgpass: /var/lib/postgresql/pgpass
  basebackup:
  - checkpoint: fast
  authentication:
    superuser:
      username: navmark
    replication:
      username: replicator
    rewind:
      username: navmark
  pg_hba:
  - local all all trust
  - host replication replicator all scram-sha-256
  - host all all all scram-sha-256
