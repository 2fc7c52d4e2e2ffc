#!/usr/bin/env bash
# Installs the Debian 12 packages vmfer builds, tests and runs with.
# libwebp-dev: `vmfer render` encodes animated WebP; libosmesa6: the MuJoCo
# tasks draw their frames with Mesa's software OpenGL (opened at run time,
# so it has no -dev package here). python3-dev, pybind11-dev, python3-numpy,
# python3-pytest: the Python package (python/) and its tests; python3-torch:
# the PyTorch example (examples/python) and its tests.
# Idempotent: packages already present are not reinstalled; uses sudo when not root.
set -euo pipefail

packages=(
  build-essential cmake pkg-config python3
  libeigen3-dev libopenblas-dev
  libmujoco-dev libqhull-dev
  libtomlplusplus-dev catch2 libcli11-dev zlib1g-dev
  libwebp-dev libosmesa6
  libbenchmark-dev
  clang libclang-rt-14-dev
  libopenmpi-dev openmpi-bin
  python3-dev pybind11-dev python3-numpy python3-pytest python3-torch
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

if [ "$(id -u)" -eq 0 ]; then
  as_root=()
elif command -v sudo >/dev/null 2>&1; then
  as_root=(sudo)
else
  echo "install-deps: missing packages (${missing[*]}) and neither root nor sudo" >&2
  exit 1
fi

echo "install-deps: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
"${as_root[@]}" apt-get update -q
"${as_root[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
