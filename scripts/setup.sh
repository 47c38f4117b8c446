#!/usr/bin/env bash
# One-command set-up on a fresh Debian machine, then the main job on the built-in default.
#
#   bash scripts/setup.sh            # system libraries + .venv + packages, then the demo pipeline
#   bash scripts/setup.sh --no-run   # set-up only (what CI uses)
#
# Idempotent: system packages are installed only when missing, the venv is created only once, and pip
# runs again only when pyproject.toml changed since the last successful install.
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
ROOT=$(pwd)
RUN_MAIN=1
for arg in "$@"; do
  case "$arg" in
    --no-run) RUN_MAIN=0 ;;
    *) echo "setup.sh: unknown argument '$arg' (allowed: --no-run)" >&2; exit 2 ;;
  esac
done

# --- system libraries ---------------------------------------------------------------------------
# libosmesa6: MuJoCo's headless software renderer (MUJOCO_GL=osmesa).
# FFmpeg 5 libraries: torchcodec, which lerobot uses to decode dataset videos.
APT_PACKAGES=(libosmesa6 libavcodec59 libavformat59 libavutil57 libswscale6 libswresample4 libavfilter8 libavdevice59)
missing=()
for pkg in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing system packages: ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
else
  echo "setup: system packages present"
fi

# --- Python >= 3.12 (lerobot 0.6 needs it) --------------------------------------------------------
find_python() {
  for cand in python3.12 python3.13; do
    if command -v "$cand" >/dev/null 2>&1 && "$cand" -c 'import sys' >/dev/null 2>&1; then
      command -v "$cand"; return 0
    fi
  done
  # pyenv installs that are not on PATH (the pyenv shim answers "command not found" for them).
  for dir in "${PYENV_ROOT:-$HOME/.pyenv}"/versions/3.12* "${PYENV_ROOT:-$HOME/.pyenv}"/versions/3.13*; do
    if [ -x "$dir/bin/python3" ]; then echo "$dir/bin/python3"; return 0; fi
  done
  return 1
}

if [ ! -x .venv/bin/python ]; then
  PY=$(find_python) || { echo "setup: no Python >= 3.12 found (tried python3.12, python3.13, pyenv); install one" >&2; exit 1; }
  echo "setup: creating .venv with $PY"
  "$PY" -m venv .venv
  .venv/bin/python -m pip install -q --upgrade pip
fi

# --- packages -------------------------------------------------------------------------------------
STAMP=.venv/.setup-stamp
WANT=$(sha256sum pyproject.toml | cut -d' ' -f1)
if [ "$(cat "$STAMP" 2>/dev/null)" != "$WANT" ] || ! .venv/bin/python -c 'import train, data, mujoco, lerobot' 2>/dev/null; then
  echo "setup: installing the project and its dependencies into .venv (first time: several minutes)"
  .venv/bin/python -m pip install -q -e ".[dev]"
  echo "$WANT" > "$STAMP"
else
  echo "setup: .venv up to date"
fi

echo "setup: done ($ROOT/.venv)"

if [ "$RUN_MAIN" -eq 1 ]; then
  echo "setup: running the main job: python -m train stage=all workdir=runs/demo"
  exec .venv/bin/python -m train stage=all workdir=runs/demo
fi
