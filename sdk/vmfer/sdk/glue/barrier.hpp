// vmfer/sdk/glue/barrier.hpp -- where C++ exceptions stop: every C function
// of the SDK's tables runs the plugin's code through barrier(), which turns
// an exception into the status code it carries (vmfer/sdk/error.hpp) and
// its message into the instance's last_error() string.
//
// Read by whoever changes the SDK's C glue; plugin authors need not: they
// throw (vmfer::sdk::InvalidArgument, NotFinite, ...) and the glue reports.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <exception>
#include <new>
#include <string>

#include <vmfer/status.h>

#include "../error.hpp"

namespace vmfer::sdk {

namespace detail {

/// Copies msg into a host error buffer, truncating.
inline void copy_error(const std::string &msg, char *error, uint32_t size) {
  if (!error || size == 0) return;
  const std::size_t n = std::min<std::size_t>(msg.size(), size - 1);
  std::memcpy(error, msg.data(), n);
  error[n] = '\0';
}

/// Runs f, turning exceptions into a status and a message.
template <class F>
int32_t barrier(std::string &error, F &&f) noexcept {
  try {
    f();
    return VMFER_OK;
  } catch (const Error &e) {
    error = e.what();
    return e.status();
  } catch (const std::bad_alloc &) {
    error = "out of memory";
    return VMFER_ERROR_OUT_OF_MEMORY;
  } catch (const std::exception &e) {
    error = e.what();
    return VMFER_ERROR_INTERNAL;
  } catch (...) {
    error = "unknown exception";
    return VMFER_ERROR_INTERNAL;
  }
}

}  // namespace detail

}  // namespace vmfer::sdk
