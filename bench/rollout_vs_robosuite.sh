#!/usr/bin/env bash
# Times robosuite's controller-plus-physics loop, serially, beside `mjcontrol rollout` on the same
# episodes (arm7_tabletop.xml). Makes (once) the virtual environment of compare_robosuite.sh.
# Needs python3 with venv and pip, and the Rust build of this repository (scripts/setup.sh).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
venv="${MJCONTROL_BENCH_VENV:-$here/.venv}"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet "robosuite==1.5.2" mujoco numpy
fi
cd "$here/.."
cargo build --release --quiet --bin mjcontrol
exec "$venv/bin/python" "$here/rollout_vs_robosuite.py" "$@"
