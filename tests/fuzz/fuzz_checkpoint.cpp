// libFuzzer target: the checkpoint reader. The input is written as a file
// and opened; a file the reader accepts has every section read back and the
// manifest parsed. Anything else must be a ConfigError or RunError.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>

#include <toml++/toml.h>

#include "core/checkpoint.hpp"
#include "core/errors.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  static const std::string path =
      "/tmp/vmfer-fuzz-checkpoint-" + std::to_string(getpid()) + ".vmfer";
  {
    std::FILE *f = std::fopen(path.c_str(), "wb");
    if (!f) return 0;
    std::fwrite(data, 1, size, f);
    std::fclose(f);
  }
  try {
    const vmfer::host::CheckpointReader ck(path);
    for (const char *s : {"manifest", "config", "host", "replay", "env",
                          "algorithm", "critic_sampler", "actor_sampler"})
      if (ck.has(s)) (void)ck.read(s);
    if (ck.has("manifest")) {
      const auto m = ck.read("manifest");
      try {
        (void)toml::parse(std::string_view(
            reinterpret_cast<const char *>(m.data()), m.size()));
      } catch (const toml::parse_error &) {
      }
    }
  } catch (const vmfer::host::ConfigError &) {
  } catch (const vmfer::host::RunError &) {
  }
  return 0;
}
