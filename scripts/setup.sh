#!/usr/bin/env bash
# Installs the Debian packages the build needs: MuJoCo 2.2.2 (library and
# headers), libclang for bindgen, a C compiler for the guard, and for
# headless rendering EGL with Mesa's drivers (software llvmpipe when there
# is no GPU; libEGL is opened at run time, so only `render` needs them),
# and HDF5 (libhdf5-dev 1.10 on Debian 12, found through pkg-config) for
# the default feature `hdf5`: robosuite's demo files.
# Then the Python package (python/, built by maturin) into the virtual
# environment .venv at the repository's root, with what its tests use
# (pytest, h5py, gymnasium): every run reinstalls it from the sources, so
# that the tests test them (cargo rebuilds only what changed).
# Idempotent: the Debian part prints nothing and changes nothing when all
# are present.
#
# `scripts/setup.sh --mp4` installs ffmpeg as well, which `render --out
# X.mp4` runs to encode a video: 94 packages, 57 MB to fetch and 168 MB on
# disk, about a minute (measured on Debian 12), for one output format
# that nothing else needs (GIF and PNG are written by the crate itself),
# so it is not installed unless asked.
#
# `scripts/setup.sh --slurm` installs Debian's slurmctld, slurmd and munge
# (38 packages, 8.5 MB to fetch, 41 MB on disk), which only
# scripts/slurm-test.sh uses: a one-node Slurm cluster of its own. CI
# asks for it.
set -euo pipefail

packages=(libmujoco-dev libclang-dev gcc libegl-dev libegl-mesa0 libgl1-mesa-dri libhdf5-dev pkg-config)
for option in "$@"; do
  case "$option" in
    --mp4) packages+=(ffmpeg) ;;
    --slurm) packages+=(slurmctld slurmd munge) ;;
    *)
      echo "scripts/setup.sh: unknown option $option; the options are --mp4 (also install ffmpeg, for render --out X.mp4) and --slurm (slurmctld, slurmd and munge, for scripts/slurm-test.sh)" >&2
      exit 2
      ;;
  esac
done

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
root="$(cd "$(dirname "$0")/.." && pwd)"

# The Python package in .venv: pip's registry for maturin, numpy,
# gymnasium, pytest and h5py the first time; then only the package itself.
install_python_package() {
  local venv="$root/.venv"
  if [ ! -x "$venv/bin/python" ]; then
    if ! python3 -m venv "$venv" >/tmp/mjcontrol-setup-python.log 2>&1; then
      echo "scripts/setup.sh: python3 -m venv failed (Debian: apt-get install python3-venv); see /tmp/mjcontrol-setup-python.log" >&2
      exit 1
    fi
  fi
  if ! "$venv/bin/python" -c "import maturin, numpy, gymnasium, pytest, h5py" 2>/dev/null; then
    echo "scripts/setup.sh: installing maturin, numpy, gymnasium, pytest and h5py into .venv"
    "$venv/bin/pip" install -q -r "$root/python/requirements-dev.txt" >>/tmp/mjcontrol-setup-python.log 2>&1 || {
      echo "scripts/setup.sh: pip could not install python/requirements-dev.txt; see /tmp/mjcontrol-setup-python.log" >&2
      exit 1
    }
  fi
  # maturin is found on PATH by pip's build of the package.
  if ! PATH="$venv/bin:$PATH" "$venv/bin/pip" install -q --no-build-isolation "$root/python" >/tmp/mjcontrol-setup-python.log 2>&1; then
    echo "scripts/setup.sh: building the Python package failed; see /tmp/mjcontrol-setup-python.log" >&2
    tail -n 20 /tmp/mjcontrol-setup-python.log >&2
    exit 1
  fi
}

if [ ${#missing[@]} -eq 0 ]; then
  install_python_package
  exit 0
fi

sudo=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then
    sudo="sudo"
  else
    echo "scripts/setup.sh: need root (or sudo) to install: ${missing[*]}" >&2
    exit 1
  fi
fi

echo "scripts/setup.sh: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
if ! $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/tmp/mjcontrol-setup.log 2>&1; then
  # The package lists may be stale or absent on a fresh machine.
  if ! { $sudo apt-get update -qq && $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"; } >>/tmp/mjcontrol-setup.log 2>&1; then
    echo "scripts/setup.sh: apt-get could not install ${missing[*]}; see /tmp/mjcontrol-setup.log" >&2
    tail -n 5 /tmp/mjcontrol-setup.log >&2
    exit 1
  fi
fi
install_python_package
echo "scripts/setup.sh: done"
