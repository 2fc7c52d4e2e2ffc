#!/usr/bin/env bash
# Installs missing Debian packages, then configures and builds vmfer.
#   scripts/build.sh [BUILD_DIR] [extra CMake arguments...]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$root/build}"
shift || true

"$root/scripts/install-deps.sh"
jobs="${VMFER_JOBS:-$(nproc)}"
# The Python package is built for Debian's interpreter, which has the Debian
# packages (another python3 may come first on PATH); -DPython_EXECUTABLE=...
# among the arguments chooses another.
python=()
if [ -x /usr/bin/python3 ]; then python=(-DPython_EXECUTABLE=/usr/bin/python3); fi
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release "${python[@]}" "$@" >/dev/null
cmake --build "$build" -j "$jobs"
