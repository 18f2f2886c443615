#!/bin/sh
# The akg container's start (Dockerfile's ENTRYPOINT; also runs outside Docker, see
# tests/test_deployment.py): wait for the database, migrate, load the bundled data (it
# creates only what is missing, so a restart loads nothing twice), then serve.
set -eu
akg wait-for-db --timeout "${AKG_DB_WAIT_SECONDS:-60}"
akg migrate
akg load-data
exec akg serve
