// libFuzzer target: the sweep file parser of `vmfer sweep` (its keys, axes,
// variants, the runs crossed and their names), without resolving the runs'
// configurations (fuzz_config and fuzz_set do that). Any input must end in
// a SweepFile or a ConfigError, never a crash, hang or other exception.
#include <cstdint>
#include <string>

#include "core/errors.hpp"
#include "sweep/file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  const std::string text(reinterpret_cast<const char *>(data), size);
  try {
    // A folder that does not exist: a base = "..." it names is not found.
    const vmfer::host::sweep::SweepFile f =
        vmfer::host::sweep::parse_sweep_file(
            text, "/nonexistent-vmfer-fuzz/fuzz.sweep.toml");
    for (const auto &run : f.runs)
      if (run.name.empty() || run.name == "." || run.name == ".." ||
          run.name.find('/') != std::string::npos)
        __builtin_trap();  // a run folder outside the sweep folder
  } catch (const vmfer::host::ConfigError &) {
  }
  return 0;
}
