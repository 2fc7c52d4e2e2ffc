#!/usr/bin/env bash
# Sets everything up and runs the whole test suite; every test runs once:
#   1. a Release build (everything, benchmarks included) and the tests the
#      sanitizer pass leaves out: the learning tests (label "learning"), the
#      mpirun ones (label "mpi": LeakSanitizer reports Open MPI's own
#      allocations), the build of examples/ against the installed package
#      (label "package", which checks the package, not the host's memory),
#      the kill -9 test of the checkpoint files (a file-system property), and
#      the two checks that a sanitizer runtime disables (allocation counting,
#      memory growth of repeated create and destroy), and the Python
#      package's tests (label "python": python3 cannot load a module built
#      with the sanitizer runtimes, so the sanitizer build leaves it out);
#   2. an AddressSanitizer + UndefinedBehaviorSanitizer build at -Og and
#      every other test. With both sanitizers GCC compiles -Og in about half
#      the time of -O1 (189 against 355 s for this build on 2 cores), and the
#      tests take about 8% longer (269 against 250 s of test time): the heavy
#      numerics run in OpenBLAS and MuJoCo, which are not instrumented;
#   3. a libFuzzer build (clang) of the fuzz targets, each fuzzed for a few
#      seconds from its seed corpus (tests/fuzz).
# VMFER_SKIP_SANITIZE=1 skips the second pass and runs every test in the
# Release build instead; VMFER_SKIP_FUZZ=1 skips the third.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
jobs="${VMFER_JOBS:-$(nproc)}"

# The tests only the Release build runs (besides those labelled).
release_only="kill -9 at random moments|allocate nothing|vmfer check finds a leak"

"$root/scripts/build.sh" "$root/build"
if [ "${VMFER_SKIP_SANITIZE:-0}" = "1" ]; then
  (cd "$root/build" && ctest --output-on-failure -j "$jobs")
else
  (cd "$root/build" && ctest --output-on-failure -j "$jobs" -L "learning|mpi|package|python")
  (cd "$root/build" && ctest --output-on-failure -j "$jobs" -R "$release_only")
fi

if [ "${VMFER_SKIP_SANITIZE:-0}" != "1" ]; then
  "$root/scripts/build.sh" "$root/build-sanitize" -DVMFER_SANITIZE=ON -DVMFER_BUILD_BENCH=OFF \
    -DCMAKE_CXX_FLAGS_RELEASE="-Og -DNDEBUG" -DCMAKE_C_FLAGS_RELEASE="-Og -DNDEBUG"
  # A distinct exit code, so a sanitizer report is never mistaken for an
  # expected failure exit (1 or 2) of the program under test.
  export ASAN_OPTIONS="detect_leaks=1:exitcode=86:strict_string_checks=1"
  # Leaks inside third-party libraries (tests/sanitize/lsan.supp says which).
  export LSAN_OPTIONS="suppressions=$root/tests/sanitize/lsan.supp:print_suppressions=0"
  export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:exitcode=86"
  (cd "$root/build-sanitize" && ctest --output-on-failure -j "$jobs" -LE "learning|mpi|package|python" \
    -E "$release_only")
fi

if [ "${VMFER_SKIP_FUZZ:-0}" != "1" ]; then
  # -O1 with line tables: enough for a readable crash report.
  cmake -S "$root" -B "$root/build-fuzz" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" \
    -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" \
    -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DVMFER_FUZZ=ON \
    -DVMFER_BUILD_BENCH=OFF -DVMFER_FUZZ_PLUGIN_DIR="$root/build/lib/vmfer/plugins" >/dev/null
  cmake --build "$root/build-fuzz" -j "$jobs" --target vmfer_fuzzers
  (cd "$root/build-fuzz" && ctest --output-on-failure -j "$jobs" -L fuzz)
fi
