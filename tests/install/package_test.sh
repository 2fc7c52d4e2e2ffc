#!/usr/bin/env bash
# `cmake --install` gives a CMake package that projects of their own build
# plugins against, and every project in examples/ is one:
#   - every header of sdk/ is installed;
#   - find_package(vmfer 1.0) gives the targets and variables, refuses 2.0,
#     and still works once the installed tree has been moved;
#   - a plugin of a project that names no build type is compiled with the
#     Release flags, and a build type named is left as it is;
#   - each examples/*/ project, copied out of the source tree, configures and
#     builds against the install prefix alone, without a warning, and its
#     libraries pass `vmfer check`; one of them, two-sources, is a plugin of
#     two source files that both include the networks, which links only
#     while the SDK is header-only (no definition that is not inline);
#     another, td-mix-sampler, is a sampler that consumes feedback (TD
#     errors) on the SDK's prioritised base;
#   - the installed vmfer trains the pendulum with the example's train.toml
#     (which loads the library through plugin_paths) and, when the example
#     has one, its train-env.toml as it is (an example's own environment);
#     a run stopped by SIGTERM after its first checkpoint resumes to the
#     same eval.csv and train.csv; every library is used by one of the
#     runs; and `cmake --install` of the example puts its libraries where
#     the installed vmfer finds them without plugin_paths.
#   package_test.sh BUILD_DIR SOURCE_DIR CXX_COMPILER [C_COMPILER]
set -euo pipefail
build="$1"
source_dir="$2"
cxx="$3"
cc="${4:-cc}"
root="$(mktemp -d)"
trap 'rm -rf "$root"' EXIT
prefix="$root/prefix"
cmake --install "$build" --prefix "$prefix" >/dev/null
unset VMFER_PLUGIN_PATH
vmfer="$prefix/bin/vmfer"
fail() { echo "FAIL: $*" >&2; exit 1; }

# Configures the project in $1 against the prefix $2 only, into $3; a
# warning of CMake's fails as an error does. C and C++ get the same
# warnings; a project of one language leaves the other's variables unused,
# which is no warning of the project's (--no-warn-unused-cli).
configure() {
  cmake -S "$1" -B "$3" -DCMAKE_PREFIX_PATH="$2" -DCMAKE_BUILD_TYPE=Release \
    --no-warn-unused-cli \
    -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_CXX_FLAGS="-Wall -Wextra -Werror" \
    -DCMAKE_C_COMPILER="$cc" -DCMAKE_C_FLAGS="-Wall -Wextra -Werror" \
    -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF >"$3.configure.log" 2>&1 ||
    { cat "$3.configure.log" >&2; fail "configuring $1 failed"; }
  if grep -q "CMake Warning" "$3.configure.log"; then
    cat "$3.configure.log" >&2
    fail "configuring $1 warns"
  fi
}

# --- the package itself --------------------------------------------------------
for f in vmferConfig.cmake vmferConfigVersion.cmake; do
  test -f "$prefix/lib/cmake/vmfer/$f" || fail "no lib/cmake/vmfer/$f in the install tree"
done
[ -z "$(find "$prefix/include" -name '*.cmake')" ] || fail "a .cmake file installed under include/"
# Every header of sdk/ is installed: the umbrella headers include the others.
while IFS= read -r header; do
  test -f "$prefix/include/$header" || fail "$header is not installed"
done < <(cd "$source_dir/sdk" && find vmfer -name '*.hpp')
probe="$root/probe"
mkdir -p "$probe"
cat >"$probe/CMakeLists.txt" <<'EOF'
cmake_minimum_required(VERSION 3.25)
project(probe LANGUAGES CXX)
find_package(vmfer 1.0 REQUIRED)
foreach(t vmfer::abi vmfer::sdk vmfer::nn)
  if(NOT TARGET ${t})
    message(FATAL_ERROR "find_package(vmfer) gave no ${t}")
  endif()
endforeach()
if(NOT COMMAND vmfer_add_plugin)
  message(FATAL_ERROR "find_package(vmfer) gave no vmfer_add_plugin")
endif()
get_target_property(defs vmfer::nn INTERFACE_COMPILE_DEFINITIONS)
get_target_property(opts vmfer::nn INTERFACE_COMPILE_OPTIONS)
if(NOT "EIGEN_USE_BLAS" IN_LIST defs OR NOT "-fno-math-errno" IN_LIST opts)
  message(FATAL_ERROR "vmfer::nn lacks EIGEN_USE_BLAS or -fno-math-errno")
endif()
find_package(vmfer 2.0 QUIET)
if(vmfer_FOUND)
  message(FATAL_ERROR "find_package(vmfer 2.0) accepted version ${vmfer_VERSION}")
endif()
file(WRITE "${CMAKE_BINARY_DIR}/found.txt"
     "${vmfer_VERSION}\n${VMFER_PLUGIN_DIR}\n${VMFER_EXECUTABLE}\n")
EOF
configure "$probe" "$prefix" "$root/probe-build"
expected="$(printf '1.0.0\n%s\n%s' "$prefix/lib/vmfer/plugins" "$vmfer")"
[ "$(cat "$root/probe-build/found.txt")" = "$expected" ] ||
  fail "the package says $(cat "$root/probe-build/found.txt"), expected $expected"

# --- the build type of a project that names none --------------------------------
# CMake's empty build type compiles at -O0; vmfer_add_plugin gives the
# plugins of such a project the Release flags of its toolchain, C and C++.
defaults="$root/defaults"
mkdir -p "$defaults"
cat >"$defaults/CMakeLists.txt" <<'EOF'
cmake_minimum_required(VERSION 3.25)
project(defaults LANGUAGES C CXX)
find_package(vmfer 1.0 REQUIRED COMPONENTS sdk)
vmfer_add_plugin(defaults-cxx SOURCES plugin.cpp)
vmfer_add_plugin(defaults-c SOURCES plugin.c ABI_ONLY)
file(WRITE "${CMAKE_BINARY_DIR}/release-flags.txt"
     "${CMAKE_CXX_FLAGS_RELEASE}\n${CMAKE_C_FLAGS_RELEASE}\n")
EOF
touch "$defaults/plugin.cpp" "$defaults/plugin.c"
# compile_flags BUILD SOURCE: the compile command of SOURCE, one argument a line.
compile_flags() {
  grep -F '"command"' "$1/compile_commands.json" | grep -F "$2\"" | tr ' ' '\n'
}
for type in "" Debug; do
  out="$root/defaults-build${type:+-$type}"
  cmake -S "$defaults" -B "$out" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE="$type" \
    -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_C_COMPILER="$cc" -DCMAKE_EXPORT_COMPILE_COMMANDS=ON \
    -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF >"$out.configure.log" 2>&1 ||
    { cat "$out.configure.log" >&2; fail "configuring a project with build type '$type' failed"; }
  for lang in 1 2; do
    mapfile -t release < <(sed -n "${lang}p" "$out/release-flags.txt" | tr ' ' '\n' | grep .)
    [ "${#release[@]}" -ge 1 ] || fail "the toolchain has no Release flags to compare with"
    source=plugin.cpp
    [ "$lang" = 2 ] && source=plugin.c
    flags="$(compile_flags "$out" "$defaults/$source")"
    [ -n "$flags" ] || fail "no compile command for $source in $out/compile_commands.json"
    for flag in "${release[@]}"; do
      if [ -z "$type" ]; then
        grep -qxF -- "$flag" <<<"$flags" ||
          fail "$source, in a project without a build type, is compiled without $flag: $(echo $flags)"
      elif [ "$flag" != "${flag#-O}" ] && grep -qxF -- "$flag" <<<"$flags"; then
        fail "$source, in a Debug build, is compiled with $flag"
      fi
    done
  done
done

# --- every example, built against the installed package only ------------------
examples=()
for dir in "$source_dir"/examples/*/; do
  if [ -f "$dir/CMakeLists.txt" ]; then examples+=("$(basename "$dir")"); fi
done
[ "${#examples[@]}" -ge 1 ] || fail "no projects in $source_dir/examples"
[[ " ${examples[*]} " == *" two-sources "* ]] ||
  fail "no examples/two-sources: nothing links a plugin of two source files"
[[ " ${examples[*]} " == *" td-mix-sampler "* ]] ||
  fail "no examples/td-mix-sampler: no example sampler consumes feedback"
rows() {  # a CSV file without the columns that measure time
  awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) drop[i] = ($i ~ /^(wall_time_s|cpu_time_s|steps_per_s)$/) }
           { row = ""; for (i = 1; i <= NF; ++i) if (!drop[i]) row = row "," $i; print row }' "$1"
}
short=(--set run.steps=400 --set run.warmup_steps=100 --set run.eval_every=200
  --set run.eval_episodes=2 --set run.log_every=100 --set run.batch_size=64
  --set run.checkpoint_every=200 --set run.progress=off)
# train_and_resume NAME TAG CONFIG [OPTION...]: trains CONFIG of example NAME
# for 400 steps with the options into runs/NAME-TAG-straight, then the same
# run stopped by SIGTERM after its checkpoint at step 200 and resumed into
# runs/NAME-TAG-resumed, which must give the same eval.csv and train.csv.
# Plugins that take no time (a run of trivial C plugins does its 400 steps
# in milliseconds) can finish the run before the signal arrives; then both
# runs are made again with an evaluation every 5 steps and a checkpoint at
# every step, which makes status.toml follow the run step by step and the
# run slow enough to be stopped.
train_and_resume() {
  local name="$1" tag="$2" config="$3"
  shift 3
  local straight="$root/runs/$name-$tag-straight" run="$root/runs/$name-$tag-resumed"
  local logs="$root/examples/$name/$tag"
  local code pid mode
  local -a slow=()
  for mode in fast slow; do
    [ "$mode" = slow ] && slow=(--set run.eval_every=5 --set run.eval_episodes=10 \
      --set run.checkpoint_every=1)
    rm -rf "$straight" "$run"
    "$vmfer" train "$config" "$@" "${short[@]}" "${slow[@]}" --out "$straight" \
      2>"$logs.train.log" ||
      { cat "$logs.train.log" >&2; fail "$name: vmfer train $name/$(basename "$config") failed"; }
    test -s "$straight/eval.csv" || fail "$name: the run of $(basename "$config") wrote no eval.csv"
    "$vmfer" train "$config" "$@" "${short[@]}" "${slow[@]}" --out "$run" \
      2>"$logs.stopped.log" &
    pid=$!
    for _ in $(seq 1 3000); do
      awk '$1 == "step" && $3 >= 200 { past = 1 } END { exit !past }' \
        "$run/status.toml" 2>/dev/null && break
      kill -0 "$pid" 2>/dev/null || break
      sleep 0.01
    done
    kill -TERM "$pid" 2>/dev/null || true
    code=0
    wait "$pid" || code=$?
    # 0: finished before the signal came (or as the host was leaving).
    [ "$code" = 0 ] || break
  done
  [ "$code" = 130 ] || { cat "$logs.stopped.log" >&2; fail "$name: the stopped run of $(basename "$config") exited with $code, not 130"; }
  "$vmfer" train --resume "$run" 2>"$logs.resume.log" ||
    { cat "$logs.resume.log" >&2; fail "$name: resuming the run of $(basename "$config") failed"; }
  grep -q "resumed" "$logs.resume.log" ||
    fail "$name: the run of $(basename "$config") did not resume from its checkpoint"
  for csv in eval.csv train.csv; do
    [ "$(rows "$straight/$csv")" = "$(rows "$run/$csv")" ] ||
      fail "$name: the resumed run of $(basename "$config") gives another $csv than the uninterrupted run"
  done
}
for name in "${examples[@]}"; do
  # A copy: building an example writes nothing into the source tree.
  work="$root/examples/$name"
  mkdir -p "$root/examples"
  cp -r "$source_dir/examples/$name" "$work"
  rm -rf "$work/build"
  configure "$work" "$prefix" "$work/build"
  grep -qx "vmfer_DIR:PATH=$prefix/lib/cmake/vmfer" "$work/build/CMakeCache.txt" ||
    fail "$name: vmfer was not found in the install prefix"
  cmake --build "$work/build" -j 1 >"$work/make.log" 2>&1 ||
    { cat "$work/make.log" >&2; fail "$name: the build failed"; }
  if grep -qi "warning" "$work/make.log"; then
    cat "$work/make.log" >&2
    fail "$name: the build warns"
  fi
  mapfile -t libs < <(find "$work/build" -maxdepth 1 -name 'vmfer-*.so' | sort)
  [ "${#libs[@]}" -ge 1 ] || fail "$name: the build made no vmfer-*.so in build/"
  for lib in "${libs[@]}"; do
    "$vmfer" check "$lib" >"$work/check.log" 2>&1 ||
      { cat "$work/check.log" >&2; fail "$name: vmfer check $(basename "$lib") failed"; }
  done

  [ -f "$work/train.toml" ] || fail "$name: no train.toml"
  train_and_resume "$name" train "$work/train.toml" --set env.plugin=pendulum
  used=("$root/runs/$name-train-straight/config.toml")
  # An example with an environment trains on it with train-env.toml.
  if [ -f "$work/train-env.toml" ]; then
    train_and_resume "$name" train-env "$work/train-env.toml"
    used+=("$root/runs/$name-train-env-straight/config.toml")
  fi
  for lib in "${libs[@]}"; do
    grep -qF "$lib" "${used[@]}" ||
      fail "$name: no run used $lib (config.toml)"
  done

  # Installed beside the host, the plugins need no plugin_paths.
  cmake --install "$work/build" --prefix "$prefix" >/dev/null
  listed="$("$vmfer" plugins 2>&1)"
  for lib in "${libs[@]}"; do
    grep -qF "$prefix/lib/vmfer/plugins/$(basename "$lib")" <<<"$listed" ||
      fail "$name: $(basename "$lib") is not in the installed plugin folder"
  done
done

# --- the installed tree may move --------------------------------------------------
mv "$prefix" "$root/moved"
rm -rf "$root/probe-build"
configure "$probe" "$root/moved" "$root/probe-build"
expected="$(printf '1.0.0\n%s\n%s' "$root/moved/lib/vmfer/plugins" "$root/moved/bin/vmfer")"
[ "$(cat "$root/probe-build/found.txt")" = "$expected" ] ||
  fail "the moved package says $(cat "$root/probe-build/found.txt"), expected $expected"
echo "the package builds ${#examples[@]} example(s): ${examples[*]}"
