#!/bin/sh
# Patroni runs this once, on the first primary, with a superuser connection string as $1: the
# database navmark-server expects (its schema: `navmark db migrate --db ...`).
set -e
psql "$1" -c "CREATE DATABASE navmark"
