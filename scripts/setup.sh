#!/usr/bin/env bash
# Installs everything cffdi needs on a Debian machine and builds it: Debian's C++ libraries,
# a virtual environment in .venv with the Python packages, and an editable install of cffdi
# whose CMake build lives in build/py (reused, so a second run only rebuilds what changed).
# Sourced by scripts/main.sh and scripts/test.sh; safe to run again.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"
PY_BUILD_DIR="build/py"

APT_PACKAGES=(build-essential pkg-config libeigen3-dev libopencv-dev libceres-dev libgtest-dev libembree-dev)

log() { printf '[cffdi setup] %s\n' "$*" >&2; }

as_root() {
  if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi
}

install_debian_packages() {
  local missing=()
  for pkg in "$@"; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
  done
  if [ "${#missing[@]}" -gt 0 ]; then
    log "apt-get install ${missing[*]}"
    as_root apt-get update -qq
    DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  fi
}

install_debian_packages "${APT_PACKAGES[@]}"

PYTHON="${PYTHON:-python3}"
if ! command -v "$PYTHON" >/dev/null 2>&1 || ! "$PYTHON" -c "import venv, ensurepip" >/dev/null 2>&1; then
  install_debian_packages python3 python3-venv python3-dev
  PYTHON=python3
fi

if [ ! -x "$VENV/bin/python" ]; then
  log "creating $VENV"
  "$PYTHON" -m venv "$VENV"
fi

# Python packages: reinstalled only when the pinned set changes.
STAMP="$VENV/.cffdi-deps"
DEPS_HASH="$(cat "$ROOT/pyproject.toml" "$ROOT/requirements/constraints.txt" | sha256sum | cut -d' ' -f1)"
if [ "$(cat "$STAMP" 2>/dev/null)" != "$DEPS_HASH" ]; then
  log "installing Python packages into $VENV"
  "$VENV/bin/python" -m pip install -q --upgrade pip
  "$VENV/bin/python" -m pip install -q -c "$ROOT/requirements/constraints.txt" \
    scikit-build-core pybind11 cmake ninja numpy scipy trimesh embreex matplotlib tqdm \
    pytest hypothesis ruff pybind11-stubgen opencv-python-headless scikit-learn dask distributed
  echo "$DEPS_HASH" > "$STAMP"
fi

# The editable install builds the C++ library, the module and (with CFFDI_BUILD_TESTS) the
# GoogleTest executables in one CMake tree; ninja rebuilds only what changed.
log "building cffdi (editable, $PY_BUILD_DIR)"
(cd "$ROOT" && "$VENV/bin/python" -m pip install -q --no-build-isolation --no-deps -e . \
  -Cbuild-dir="$PY_BUILD_DIR" -Ccmake.define.CFFDI_BUILD_TESTS=ON)

export PATH="$VENV/bin:$PATH"
export CFFDI_REPO="$ROOT"
export CFFDI_PY_BUILD_DIR="$ROOT/$PY_BUILD_DIR"
