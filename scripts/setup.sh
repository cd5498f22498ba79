#!/usr/bin/env bash
# Installs the Debian packages the build needs: MuJoCo 2.2.2 (library and
# headers), libclang for bindgen, a C compiler for the guard, and for
# headless rendering EGL with Mesa's drivers (software llvmpipe when there
# is no GPU; libEGL is opened at run time, so only `render` needs them).
# Idempotent: prints nothing and changes nothing when all are present.
#
# `scripts/setup.sh --mp4` installs ffmpeg as well, which `render --out
# X.mp4` runs to encode a video: 94 packages, 57 MB to fetch and 168 MB on
# disk, about a minute (measured on Debian 12), for one output format
# that nothing else needs (GIF and PNG are written by the crate itself),
# so it is not installed unless asked.
set -euo pipefail

packages=(libmujoco-dev libclang-dev gcc libegl-dev libegl-mesa0 libgl1-mesa-dri)
case "${1:-}" in
  "") ;;
  --mp4) packages+=(ffmpeg) ;;
  *)
    echo "scripts/setup.sh: unknown option $1; the one option is --mp4 (also install ffmpeg, for render --out X.mp4)" >&2
    exit 2
    ;;
esac

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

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
echo "scripts/setup.sh: done"
