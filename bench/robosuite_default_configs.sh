#!/usr/bin/env bash
# robosuite's default controller configs on robosuite's own robots, through mjcontrol.
# Needs python3 with venv and pip (bench/venv.sh makes the environment once), and the Rust
# build of this repository (scripts/setup.sh).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
source "$here/venv.sh"
cd "$here/.."
cargo build --release --quiet --bin mjcontrol
exec "$venv/bin/python" "$here/robosuite_default_configs.py" "$@"
