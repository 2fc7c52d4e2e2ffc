#!/usr/bin/env bash
# Sets everything up and runs the whole test suite:
#   1. a Release build and every test (ctest), learning tests included;
#   2. an AddressSanitizer + UndefinedBehaviorSanitizer build and every test
#      except the slow learning ones (label "learning"), the mpirun ones
#      (label "mpi": LeakSanitizer reports Open MPI's own allocations) and
#      the build of examples/ against the installed package (label
#      "package", which checks the package, not the host's memory) and the
#      kill -9 test of the checkpoint files;
#   3. a libFuzzer build (clang) of the fuzz targets, each fuzzed for a few
#      seconds from its seed corpus (tests/fuzz).
# VMFER_SKIP_SANITIZE=1 skips the second pass, VMFER_SKIP_FUZZ=1 the third.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
jobs="${VMFER_JOBS:-$(nproc)}"

"$root/scripts/build.sh" "$root/build"
(cd "$root/build" && ctest --output-on-failure -j "$jobs")

if [ "${VMFER_SKIP_SANITIZE:-0}" != "1" ]; then
  "$root/scripts/build.sh" "$root/build-sanitize" -DVMFER_SANITIZE=ON -DVMFER_BUILD_BENCH=OFF
  # A distinct exit code, so a sanitizer report is never mistaken for an
  # expected failure exit (1 or 2) of the program under test.
  export ASAN_OPTIONS="detect_leaks=1:exitcode=86:strict_string_checks=1"
  # Leaks inside third-party libraries (tests/sanitize/lsan.supp says which).
  export LSAN_OPTIONS="suppressions=$root/tests/sanitize/lsan.supp:print_suppressions=0"
  export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:exitcode=86"
  # The kill -9 test checks that checkpoint files survive being killed at
  # any moment (a file-system property, the same in both builds); under the
  # sanitizers it only repeats the resume tests' code many times over.
  (cd "$root/build-sanitize" && ctest --output-on-failure -j "$jobs" -LE "learning|mpi|package" \
    -E "kill -9 at random moments")
fi

if [ "${VMFER_SKIP_FUZZ:-0}" != "1" ]; then
  cmake -S "$root" -B "$root/build-fuzz" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DVMFER_FUZZ=ON \
    -DVMFER_BUILD_BENCH=OFF -DVMFER_FUZZ_PLUGIN_DIR="$root/build/lib/vmfer/plugins" >/dev/null
  cmake --build "$root/build-fuzz" -j "$jobs" --target vmfer_fuzzers
  (cd "$root/build-fuzz" && ctest --output-on-failure -j "$jobs" -L fuzz)
fi
