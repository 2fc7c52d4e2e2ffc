#!/usr/bin/env bash
# The SDK's promise (docs/abi.md, "The SDK's C++ API"): plugins written
# against the 1.0 SDK keep compiling against every 1.x. Each project of
# FROZEN_DIR/examples (the examples as the 1.0 SDK was published, never
# edited) is copied out, configured against the installed package alone by
# its own build line (no build type), built with -Wall -Wextra -Werror,
# where only deprecations stay warnings (a name marked [[deprecated]] is
# kept for at least one minor version), and each of its libraries passes
# `vmfer check`.
#   sdk_frozen_test.sh BUILD_DIR FROZEN_DIR CXX_COMPILER [C_COMPILER]
set -euo pipefail
build="$1"
frozen="$2"
cxx="$3"
cc="${4:-cc}"
root="$(mktemp -d)"
trap 'rm -rf "$root"' EXIT
prefix="$root/prefix"
cmake --install "$build" --prefix "$prefix" >/dev/null
unset VMFER_PLUGIN_PATH
vmfer="$prefix/bin/vmfer"
fail() { echo "FAIL: $*" >&2; exit 1; }

flags="-Wall -Wextra -Werror -Wno-error=deprecated-declarations"
built=()
for dir in "$frozen"/examples/*/; do
  [ -f "$dir/CMakeLists.txt" ] || continue
  name="$(basename "$dir")"
  work="$root/$name"
  cp -r "$dir" "$work"
  cmake -S "$work" -B "$work/build" -DCMAKE_PREFIX_PATH="$prefix" --no-warn-unused-cli \
    -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_CXX_FLAGS="$flags" \
    -DCMAKE_C_COMPILER="$cc" -DCMAKE_C_FLAGS="$flags" \
    -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF >"$work.configure.log" 2>&1 ||
    { cat "$work.configure.log" >&2; fail "frozen $name: configuring against the package failed"; }
  if grep -q "CMake Warning" "$work.configure.log"; then
    cat "$work.configure.log" >&2
    fail "frozen $name: configuring warns"
  fi
  cmake --build "$work/build" -j 1 >"$work.make.log" 2>&1 ||
    { cat "$work.make.log" >&2; fail "frozen $name: no longer compiles against the SDK of today"; }
  mapfile -t libs < <(find "$work/build" -maxdepth 1 -name 'vmfer-*.so' | sort)
  [ "${#libs[@]}" -ge 1 ] || fail "frozen $name: the build made no vmfer-*.so"
  for lib in "${libs[@]}"; do
    "$vmfer" check "$lib" >"$work.check.log" 2>&1 ||
      { cat "$work.check.log" >&2; fail "frozen $name: vmfer check $(basename "$lib") failed"; }
  done
  if grep -qi "warning" "$work.make.log"; then
    echo "frozen $name builds with warnings (deprecations):" >&2
    grep -i "warning" "$work.make.log" >&2
  fi
  built+=("$name")
done
[ "${#built[@]}" -ge 3 ] || fail "only ${#built[@]} frozen project(s) in $frozen/examples"
echo "the 1.0 SDK's plugins build against the package: ${built[*]}"
