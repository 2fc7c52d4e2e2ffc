// A test that cannot run on this machine, because something it needs is
// missing (a system library, a package): VMFER_SKIP(why) ends it as failed,
// with a mark that ctest recognises (SKIP_REGULAR_EXPRESSION, set for every
// test by vmfer_add_test in tests/CMakeLists.txt), so that ctest reports it
// as skipped, and the test executable run by itself as failed: never as
// passed.
#pragma once

#include <catch2/catch.hpp>

/// The mark ctest looks for; tests/CMakeLists.txt spells it the same.
#define VMFER_TEST_SKIP_MARK "vmfer-test-skipped:"

/// Ends the current test as skipped under ctest, with the reason.
#define VMFER_SKIP(why) FAIL(VMFER_TEST_SKIP_MARK " " << why)
