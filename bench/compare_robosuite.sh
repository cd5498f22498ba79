#!/usr/bin/env bash
# Times robosuite 1.5.2's controllers against mjcontrol's, in one run: the JointVelocityController
# on arm7, and robosuite's whole default PandaOmron stack on robosuite's own scene (Robot.control
# against the config-built ControlLoop, robosuite's substep loop against `mjcontrol replay`).
# Needs python3 with venv and pip (bench/venv.sh makes the environment once), and the Rust build
# of this repository (scripts/setup.sh). Options: see `compare_robosuite.py --help`.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
source "$here/venv.sh"
cd "$here/.."
cargo build --release --quiet --example controller_timing --bin mjcontrol
exec "$venv/bin/python" "$here/compare_robosuite.py" "$@"
