#!/usr/bin/env bash
# Issue 30's replay budget: `mjcontrol replay --demo` against robosuite's
# own replay of the same (real, robosuite-written) demo file, one core
# each, side by side. Makes (once) bench/.venv-mujoco3 with robosuite 1.5.2
# on MuJoCo 3.3 and h5py; not run by CI.
#
#     bench/demo_replay_vs_robosuite.sh [DEMOS] [STEPS] [ROUNDS]
set -euo pipefail
cd "$(dirname "$0")/.."
venv=bench/.venv-mujoco3
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet "robosuite==1.5.2" "mujoco>=3.3,<3.4" gymnasium pytest
fi
"$venv/bin/pip" install --quiet h5py
cargo build --release --quiet --bin mjcontrol
exec "$venv/bin/python" bench/demo_replay_vs_robosuite.py "$@"
