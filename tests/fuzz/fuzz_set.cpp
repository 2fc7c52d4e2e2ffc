// libFuzzer target: --set overrides (one per input line) applied to the
// built-in default configuration, then resolved.
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "core/config.hpp"
#include "core/errors.hpp"
#include "fuzz_plugins.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  std::istringstream in(
      std::string(reinterpret_cast<const char *>(data), size));
  std::vector<std::string> sets;
  for (std::string line; std::getline(in, line) && sets.size() < 16;)
    sets.push_back(line);
  try {
    const vmfer::host::Document doc = vmfer::host::load_document({}, sets);
    (void)vmfer::host::resolve(doc, vmfer::fuzz::plugins());
  } catch (const vmfer::host::ConfigError &) {
  }
  return 0;
}
