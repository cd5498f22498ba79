#!/usr/bin/env bash
# Issue 32's measurements on robosuite's PandaOmron Lift (bench/scale.py): memory and policy steps
# per second of 1 to 64 environments with the model's own and the fitted arena, 32 episodes on 1
# and 2 threads, start-up with and without the compiled-model cache, 1,000 episodes. Needs a python
# with robosuite 1.5.2 and mujoco 3.x: $PYTHON, else bench/venv.sh's environment.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
cd "$here/.."
if [ -z "${PYTHON:-}" ]; then
  source "$here/venv.sh"
  PYTHON="$venv/bin/python"
fi
cargo build --release --quiet --bin mjcontrol --example scale_envs
exec "$PYTHON" "$here/scale.py" "$@"
