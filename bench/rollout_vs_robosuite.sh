#!/usr/bin/env bash
# Times robosuite's controller-plus-physics loop, serially, beside `mjcontrol rollout` on the same
# episodes (arm7_tabletop.xml). Needs python3 with venv and pip (bench/venv.sh makes the
# environment once), and the Rust build of this repository (scripts/setup.sh).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
source "$here/venv.sh"
cd "$here/.."
cargo build --release --quiet --bin mjcontrol
exec "$venv/bin/python" "$here/rollout_vs_robosuite.py" "$@"
