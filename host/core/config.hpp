// host/core: the core of the host, which every command uses.
//
// Owns what comes from outside and what every command shares: plugin
// discovery, loading and validation (loader, probe), the parameter schemas
// and values (params) and the configuration they make (config, this header),
// the live plugin instances and the host services they receive (instances,
// services, guard, identity), seed derivation (seeds), the run folder's
// files (run_files), the checkpoint file format (checkpoint), `vmfer
// plugins` and `vmfer describe` (catalog).
//
// May include: abi/ (vmfer/*.h), the libraries it links (TOML++, zlib)
// and itself ("core/..."); never the SDK, a plugin or another part of
// host/. The commands (train/, check/, report/, sweep/, render/) include the
// core, never the other way (host/CMakeLists.txt enforces it).
//
// The run configuration: TOML (TOML++) read from a file or the built-in
// default, --set overrides, and resolution against the plugins' schemas.
//
//   plugin_paths = ["my-plugins"]        extra plugin folders or files
//   [run]            host schema (run_schema)
//   [replay]         host schema (replay_schema)
//   [env]            plugin = "<env id>", then that plugin's parameters
//   [algorithm]      plugin = "<algorithm id>", ...
//   [critic_sampler] plugin = "<sampler id>", ...      (default "uniform")
//   [actor_sampler]  plugin = "same" | "<sampler id>"  (default "same")
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

#include "core/loader.hpp"
#include "core/params.hpp"

namespace vmfer::host {

/// The built-in default configuration (configs/default.toml, embedded).
extern const char *const kDefaultConfig;

/// The host's own schemas.
const std::vector<vmfer_param_desc_t> &run_schema();
const std::vector<vmfer_param_desc_t> &replay_schema();

/// One plugin-backed part of the run.
struct Part {
  std::string section;             ///< "env", "critic_sampler", ...
  std::string plugin_id;           ///< "same" for a reused actor batch
  const Plugin *plugin = nullptr;  ///< NULL for "same"
  ResolvedParams params;
};

struct Config {
  std::string source;                     ///< file name or "(built-in default)"
  std::vector<std::string> plugin_paths;  ///< absolute
  ResolvedParams run;
  ResolvedParams replay;
  Part env, algorithm, critic_sampler, actor_sampler;

  bool actor_same() const { return actor_sampler.plugin == nullptr; }
  /// The fully resolved configuration, every default filled in.
  toml::table to_toml() const;
};

/// A parsed configuration document with overrides applied.
struct Document {
  toml::table table;
  std::string source;    ///< for messages and the resolved config
  std::string base_dir;  ///< relative plugin_paths are resolved against it
};

/// Parses the file (or the built-in default when path is empty) and applies
/// --set overrides ("table.key=value", value in TOML syntax, or a bare
/// string). Throws ConfigError with file, line and column.
Document load_document(const std::optional<std::string> &path,
                       const std::vector<std::string> &overrides);

/// The same for a configuration given as text (source names it in
/// messages).
Document parse_document(std::string_view text, const std::string &source,
                        const std::vector<std::string> &overrides);

/// Applies --set overrides to a parsed document. Throws ConfigError.
void apply_overrides(Document &doc, const std::vector<std::string> &overrides);

/// The absolute plugin_paths of a document (needed before plugins load).
std::vector<std::string> plugin_paths(const Document &doc);

/// Validates every table and key against the host's and the plugins'
/// schemas. Throws ConfigError.
Config resolve(const Document &doc, const PluginSet &plugins);

}  // namespace vmfer::host
