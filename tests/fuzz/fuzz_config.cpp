// libFuzzer target: the TOML configuration loader and its validation
// against the host's and the built-in plugins' schemas. Any input must end in
// a Document/Config or a ConfigError, never a crash, hang or other exception.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "core/config.hpp"
#include "core/errors.hpp"
#include "fuzz_plugins.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  const std::string text(reinterpret_cast<const char *>(data), size);
  try {
    const vmfer::host::Document doc =
        vmfer::host::parse_document(text, "fuzz.toml", {});
    (void)vmfer::host::resolve(doc, vmfer::fuzz::plugins());
  } catch (const vmfer::host::ConfigError &) {
  }
  return 0;
}
