#!/usr/bin/env bash
# Times robosuite's JointVelocityController against mjcontrol's on arm7, in one run.
# Makes (once) a virtual environment with robosuite 1.5.2, mujoco and numpy from PyPI.
# Needs python3 with venv and pip, and the Rust build of this repository (scripts/setup.sh).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
venv="${MJCONTROL_BENCH_VENV:-$here/.venv}"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet "robosuite==1.5.2" mujoco numpy
fi
cd "$here/.."
cargo build --release --quiet --example controller_timing
exec "$venv/bin/python" "$here/compare_robosuite.py" "$@"
