// The ABI's compile-time checks (layout pins, strict C11/C++17 header
// builds) are compiled into this test; these cases also run them, and the
// conveniences of version.h and status.h (macros, inline functions) in both
// languages.
#include <catch2/catch.hpp>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <vmfer/status.h>
#include <vmfer/version.h>

extern "C" int vmfer_layout_pinned(void);
extern "C" int vmfer_headers_c11(void);
extern "C" int vmfer_headers_cxx17();

TEST_CASE("ABI headers build as strict C11 and C++17 and keep their layout",
          "[abi]") {
  CHECK(vmfer_layout_pinned() == 1);
  CHECK(vmfer_headers_c11() == 1);
  CHECK(vmfer_headers_cxx17() == 1);
}

extern "C" int vmfer_version_is_compatible_c11(uint32_t host_major,
                                               uint32_t host_minor,
                                               uint32_t lib_major,
                                               uint32_t lib_minor);
extern "C" const char *vmfer_status_name_c11(int32_t status);

TEST_CASE("the ABI version comparisons order major, minor and patch", "[abi]") {
  // The headers describe 1.0.0 (frozen_check.py lets minor and patch grow).
  STATIC_REQUIRE(VMFER_ABI_VERSION_MAJOR == 1);
  CHECK(VMFER_ABI_VERSION_EQ(VMFER_ABI_VERSION_MAJOR, VMFER_ABI_VERSION_MINOR,
                             VMFER_ABI_VERSION_PATCH));
  CHECK_FALSE(VMFER_ABI_VERSION_EQ(1, VMFER_ABI_VERSION_MINOR + 1, 0));
  CHECK(VMFER_ABI_VERSION_GE(1, 0, 0));
  CHECK(VMFER_ABI_VERSION_GE(0, 99, 99));
  CHECK_FALSE(VMFER_ABI_VERSION_GE(2, 0, 0));
  CHECK_FALSE(VMFER_ABI_VERSION_GE(1, VMFER_ABI_VERSION_MINOR + 1, 0));
  CHECK(VMFER_ABI_VERSION_LT(1, VMFER_ABI_VERSION_MINOR,
                             VMFER_ABI_VERSION_PATCH + 1));
  CHECK_FALSE(VMFER_ABI_VERSION_LT(1, VMFER_ABI_VERSION_MINOR,
                                   VMFER_ABI_VERSION_PATCH));
  CHECK_FALSE(VMFER_ABI_VERSION_LT(0, 99, 99));
  // Arguments are expressions, evaluated in the macro's parentheses.
  CHECK(VMFER_ABI_VERSION_LT(1 + 1, 0, 0));
}

TEST_CASE("vmfer_version_is_compatible is the rule of version.h", "[abi]") {
  const vmfer_version_t v10 = {1, 0, 0}, v11 = {1, 1, 0}, v105 = {1, 0, 5},
                        v20 = {2, 0, 0};
  CHECK(vmfer_version_is_compatible(v10, v10) == 1);
  CHECK(vmfer_version_is_compatible(v11, v10) == 1);   // older library
  CHECK(vmfer_version_is_compatible(v10, v11) == 0);   // newer minor
  CHECK(vmfer_version_is_compatible(v10, v105) == 1);  // patch is not read
  CHECK(vmfer_version_is_compatible(v105, v10) == 1);
  CHECK(vmfer_version_is_compatible(v20, v10) == 0);  // another major
  CHECK(vmfer_version_is_compatible(v10, v20) == 0);
  const vmfer_version_t here = VMFER_ABI_VERSION_INIT;
  CHECK(vmfer_version_is_compatible(here, here) == 1);
  // The C11 build gives the same answers.
  CHECK(vmfer_version_is_compatible_c11(1, 1, 1, 0) == 1);
  CHECK(vmfer_version_is_compatible_c11(1, 0, 1, 1) == 0);
  CHECK(vmfer_version_is_compatible_c11(2, 0, 1, 0) == 0);
}

TEST_CASE("vmfer_status_name spells every status code", "[abi]") {
  const std::vector<std::pair<int32_t, std::string>> codes = {
      {VMFER_OK, "VMFER_OK"},
      {VMFER_ERROR_INVALID_ARGUMENT, "VMFER_ERROR_INVALID_ARGUMENT"},
      {VMFER_ERROR_INVALID_STATE, "VMFER_ERROR_INVALID_STATE"},
      {VMFER_ERROR_NOT_FINITE, "VMFER_ERROR_NOT_FINITE"},
      {VMFER_ERROR_UNSUPPORTED, "VMFER_ERROR_UNSUPPORTED"},
      {VMFER_ERROR_IO, "VMFER_ERROR_IO"},
      {VMFER_ERROR_OUT_OF_MEMORY, "VMFER_ERROR_OUT_OF_MEMORY"},
      {VMFER_ERROR_INTERNAL, "VMFER_ERROR_INTERNAL"},
      {-1, "unknown status"},
      {8, "unknown status"},
      {INT32_MAX, "unknown status"}};
  for (const auto &[code, name] : codes) {
    CAPTURE(code);
    CHECK(std::string(vmfer_status_name(code)) == name);
    CHECK(std::string(vmfer_status_name_c11(code)) == name);
  }
}
