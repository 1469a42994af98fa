#!/bin/sh
# The main job: installs what is missing, then runs `orient demo`.
set -eu
cd "$(dirname "$0")/.."
./scripts/setup.sh
exec cargo run --release --quiet -- demo "$@"
