// `vmfer train` as the command line gives it: a new run, or --resume of one.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/catalog.hpp"
#include "core/config.hpp"
#include "core/errors.hpp"
#include "core/loader.hpp"
#include "train/trainer.hpp"

namespace vmfer::host {

int train_command(const std::optional<std::string> &config_path,
                  const std::vector<std::string> &sets, const std::string &out,
                  const std::string &resume_dir) {
  // Before the plugins are loaded, until after they are unloaded.
  const InterruptScope signals;
  if (!resume_dir.empty()) {
    if (!out.empty())
      throw ConfigError(
          "--out and --resume: a resumed run stays in its folder");
    // The run's own config.toml, unless another file is given (it must
    // resolve to the same configuration).
    const std::string path =
        config_path
            ? *config_path
            : (std::filesystem::path(resume_dir) / "config.toml").string();
    const Document doc = load_document(path, sets);
    PluginSet plugins;
    plugins.discover(plugin_paths(doc));
    print_refusals(plugins);
    check_resumable(resume_dir, plugins);
    return resume(resolve(doc, plugins), resume_dir, plugins.refusals(),
                  &plugins);
  }
  const Document doc = load_document(config_path, sets);
  PluginSet plugins;
  plugins.discover(plugin_paths(doc));
  print_refusals(plugins);
  const Config config = resolve(doc, plugins);
  return train(config, run_folder(config, out), plugins.refusals());
}

}  // namespace vmfer::host
