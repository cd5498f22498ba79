#!/usr/bin/env bash
# Times robosuite's JointVelocityController against mjcontrol's on arm7, in one run.
# Needs python3 with venv and pip (bench/venv.sh makes the environment once), and the Rust
# build of this repository (scripts/setup.sh).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
source "$here/venv.sh"
cd "$here/.."
cargo build --release --quiet --example controller_timing
exec "$venv/bin/python" "$here/compare_robosuite.py" "$@"
