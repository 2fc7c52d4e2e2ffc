#!/usr/bin/env bash
# The tree builds as a subproject of another project (outer/, which does
# add_subdirectory of the tree with its tests and benchmarks off):
#   - the outer project configures without a CMake warning, and the tree
#     leaves the outer project's build type as it was (none);
#   - the host, the built-in uniform sampler and the outer project's own
#     plugin (vmfer_add_plugin of the frozen 1.0 recent sampler) build;
#   - the host lands in the tree's own binary folder, finds the built-in
#     plugin there and, on VMFER_PLUGIN_PATH, the outer project's plugin
#     (`vmfer plugins`).
# Only those three targets are built; ccache is used when there is one.
#   embed_test.sh OUTER_SOURCE OUTER_BUILD VMFER_SOURCE CXX_COMPILER [C_COMPILER]
set -euo pipefail
outer="$1"
build="$2"
source_dir="$3"
cxx="$4"
cc="${5:-cc}"
fail() { echo "FAIL: $*" >&2; exit 1; }

launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
rm -rf "$build"
cmake -S "$outer" -B "$build" -DVMFER_SOURCE="$source_dir" \
  -DVMFER_PLUGIN_SOURCE="$source_dir/tests/sdk/frozen-1.0/examples/recent-sampler/recent.cpp" \
  -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_C_COMPILER="$cc" "${launcher[@]}" \
  -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF >"$build.configure.log" 2>&1 ||
  { cat "$build.configure.log" >&2; fail "configuring the outer project failed"; }
if grep -q "CMake Warning" "$build.configure.log"; then
  cat "$build.configure.log" >&2
  fail "configuring the outer project warns"
fi
grep -qx "CMAKE_BUILD_TYPE:STRING=" "$build/CMakeCache.txt" ||
  fail "the subproject changed the outer project's build type: $(grep '^CMAKE_BUILD_TYPE:' "$build/CMakeCache.txt")"

cmake --build "$build" -j 2 --target vmfer uniform embedded >"$build.make.log" 2>&1 ||
  { cat "$build.make.log" >&2; fail "building the host and the plugins failed"; }

vmfer="$build/vmfer/bin/vmfer"
[ -x "$vmfer" ] || fail "no host at $vmfer (the tree's own binary folder)"
listed="$(VMFER_PLUGIN_PATH="$build" "$vmfer" plugins 2>&1)" ||
  { echo "$listed" >&2; fail "vmfer plugins failed"; }
grep -qE "^sampler +uniform +[^ ]+ +$build/vmfer/lib/vmfer/plugins/vmfer-uniform.so$" <<<"$listed" ||
  { echo "$listed" >&2; fail "the built-in uniform sampler is not listed from the tree's plugin folder"; }
grep -qE "^sampler +recent +[^ ]+ +$build/vmfer-embedded.so$" <<<"$listed" ||
  { echo "$listed" >&2; fail "the outer project's plugin is not listed"; }
echo "the tree builds as a subproject: host, uniform and the outer project's plugin"
