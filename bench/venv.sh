# Sourced by the robosuite comparisons: makes (once) the virtual environment with robosuite
# 1.5.2, mujoco and numpy from PyPI, and sets $venv to it. Needs python3 with venv and pip.
venv="${MJCONTROL_BENCH_VENV:-$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/.venv}"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet "robosuite==1.5.2" mujoco numpy
fi
