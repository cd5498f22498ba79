#!/usr/bin/env bash
# The Python package's budgets, side by side in one run: mjcontrol.VectorEnv
# against the Rust Batch doing the same work on the same threads, and
# against robosuite's own env.step loop, on robosuite's Lift scene with the
# Panda and its default controller config. Makes (once) the virtual
# environment bench/.venv-mujoco3 with robosuite 1.5.2 on MuJoCo 3.3 (the
# MuJoCo robosuite 1.5 is made for) and installs the package built from
# this checkout into it; not run by CI.
#
#     bench/python_vs_robosuite.sh [CHUNKS]
set -euo pipefail
cd "$(dirname "$0")/.."
venv=bench/.venv-mujoco3
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet "robosuite==1.5.2" "mujoco>=3.3,<3.4" gymnasium pytest
fi
scripts/setup.sh
rm -rf target/wheels
PATH="$PWD/.venv/bin:$PATH" .venv/bin/maturin build --release --quiet -m python/Cargo.toml \
  -o target/wheels --auditwheel skip
"$venv/bin/pip" install --quiet --force-reinstall --no-deps target/wheels/mjcontrol-*.whl
"$venv/bin/python" bench/python_vs_robosuite.py "$@"
