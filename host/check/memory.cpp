// check/memory.cpp -- the memory check of every kind: repeated create and
// destroy must not grow the resident size.
#include <dlfcn.h>
#include <malloc.h>
#include <unistd.h>

#include <cstdio>
#include <string>

#include "check/suite.hpp"

namespace vmfer::host::check {

namespace {

/// Instances created before the measurement, and between the two readings.
constexpr int kMemoryWarmup = 20;
constexpr int kMemoryRounds = 150;
/// Growth of the resident size over kMemoryRounds instances that fails the
/// check: more than about 27 KiB kept per instance.
constexpr std::size_t kMemoryLimit = std::size_t(4) << 20;

/// The resident size of this process in bytes (/proc/self/statm), after
/// returning free heap pages to the system; 0 when unknown.
std::size_t resident_bytes() {
  malloc_trim(0);
  std::FILE *f = std::fopen("/proc/self/statm", "r");
  if (!f) return 0;
  unsigned long size = 0, resident = 0;
  const int got = std::fscanf(f, "%lu %lu", &size, &resident);
  std::fclose(f);
  return got == 2 ? std::size_t(resident) * std::size_t(sysconf(_SC_PAGESIZE))
                  : 0;
}

}  // namespace

/// Creates and destroys an instance kMemoryWarmup + kMemoryRounds times and
/// fails when the resident size grew by more than kMemoryLimit over the
/// last kMemoryRounds.
void check_memory(Suite &suite, const std::string &who,
                  const std::function<void()> &create_destroy) {
  suite.run(who + "repeated create and destroy does not grow memory", [&] {
    // Freed memory waits in AddressSanitizer's quarantine: every instance
    // would look leaked.
    if (dlsym(RTLD_DEFAULT, "__asan_init"))
      throw Skip("AddressSanitizer keeps freed memory in quarantine");
    suite.call("create and destroy");
    for (int i = 0; i < kMemoryWarmup; ++i) create_destroy();
    const std::size_t before = resident_bytes();
    EXPECT(before > 0, "cannot read /proc/self/statm");
    for (int i = 0; i < kMemoryRounds; ++i) create_destroy();
    const std::size_t after = resident_bytes();
    if (after > before + kMemoryLimit) {
      const std::size_t grown = (after - before) >> 10;
      throw std::runtime_error(
          "the resident size grew by " + std::to_string(grown) + " KiB over " +
          std::to_string(kMemoryRounds) + " instances (about " +
          std::to_string(grown / kMemoryRounds) + " KiB each; at most " +
          std::to_string(kMemoryLimit >> 10) +
          " KiB in all): an instance keeps memory after destroy()");
    }
  });
}

}  // namespace vmfer::host::check
