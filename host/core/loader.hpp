// Plugin discovery, loading and validation.
//
// Libraries are loaded with dlopen(RTLD_NOW | RTLD_LOCAL) and validated
// before anything else is called: the entry symbol, the ABI version, every
// required function pointer, every descriptor string (present, bounded,
// well-formed), every parameter schema, and unique ids across libraries.
// A library that fails is refused with a message naming its file and the
// reason; the others still load. Libraries outside the built-in folder are
// first loaded in a child process (probe()): one that crashes or hangs while
// it loads, or whose ids clash with plugins already loaded, is refused
// without running any of its code in the host. Precedence: the built-in
// folder, then plugin_paths, then VMFER_PLUGIN_PATH; the first library to
// offer an id keeps it.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include <vmfer/vmfer.h>

namespace vmfer::host {

enum class Kind { Env, Algorithm, Sampler };

const char *kind_name(Kind kind);  ///< "env", "algorithm", "sampler"

/// One loaded library. Owns the dlopen handle; deinit() + dlclose() on
/// destruction.
struct Library {
  std::string path;
  void *handle = nullptr;
  const vmfer_entry_t *entry = nullptr;
  bool initialized = false;
  ~Library();
};

/// One plugin offered by a loaded library.
struct Plugin {
  Kind kind;
  std::string id;
  const vmfer_plugin_desc_t *desc = nullptr;
  const void *factory = nullptr;  ///< vmfer_{env,algorithm,sampler}_factory_t
  const Library *library = nullptr;
};

class PluginSet {
 public:
  PluginSet() = default;
  PluginSet(const PluginSet &) = delete;
  PluginSet &operator=(const PluginSet &) = delete;
  ~PluginSet();

  /// Loads every *.so in a folder (sorted by name) or one library file.
  /// A path that does not exist is recorded as a refusal.
  void add_path(const std::string &path);
  /// Loads the built-in folder, then extra paths, then VMFER_PLUGIN_PATH.
  void discover(const std::vector<std::string> &extra_paths);

  const Plugin *find(Kind kind, const std::string &id) const;
  std::vector<const Plugin *> of_kind(Kind kind) const;
  std::vector<std::string> ids(Kind kind) const;
  const std::vector<Plugin> &plugins() const { return plugins_; }
  /// "file: reason" for every library or plugin that was refused.
  const std::vector<std::string> &refusals() const { return refusals_; }

  /// Whether libraries outside the built-in folder are probed first (on by
  /// default; a program other than vmfer embedding the loader turns it off,
  /// since the probe re-runs the vmfer executable).
  void set_probing(bool on) { probe_others_ = on; }

  /// The folder of built-in plugins, relative to the running executable
  /// (or the folder given to set_builtin_dir()).
  static std::string builtin_dir();
  /// Makes `dir` the built-in folder ("" goes back to the one relative to
  /// the executable): for a program other than vmfer embedding the loader
  /// (the Python module, whose executable is python3).
  static void set_builtin_dir(const std::string &dir);
  /// The per-user plugin folder, searched after the built-in one when it
  /// exists: $XDG_DATA_HOME/vmfer/plugins (default
  /// ~/.local/share/vmfer/plugins); "" without a usable home.
  static std::string user_dir();

  /// The body of `vmfer __probe-library PATH...`: loads each library in
  /// turn in this (throw-away) process, each as if it were alone, and
  /// prints what a probe reports. Does not return.
  [[noreturn]] static int probe_main(const std::vector<std::string> &paths);

  /// What probing one library found: why it is refused ("" when it may
  /// load) and the "kind id" of each plugin it offers.
  struct Probed {
    std::string why;
    std::vector<std::string> ids;
  };

  /// The library files a path stands for, canonical, in loading order.
  static std::vector<std::string> libraries_of(const std::string &path);

 private:
  void load_file(const std::string &path);
  /// The steps of load_file() once the library may load here, each
  /// returning why it is refused ("" when it goes on): dlopen, the entry
  /// symbol, the ABI version and init(); then every factory's descriptors,
  /// validated, into found. accept_plugins() keeps those whose ids are free
  /// and refuses the others.
  std::string open_library(Library &lib) const;
  std::string collect_plugins(const Library &lib,
                              std::vector<Plugin> &found) const;
  void accept_plugins(const std::vector<Plugin> &found);
  /// Whether a library is probed before it loads here (outside the
  /// built-in folder, and probing on).
  bool needs_probe(const std::string &path) const;
  /// Probes libraries not probed yet, all in one child process; a library
  /// in which the child crashes or hangs is judged again alone when others
  /// ran before it in that child, and the rest go on in a new child.
  void probe_all(const std::vector<std::string> &paths);
  /// Loads a library in a child process first (or takes probe_all's
  /// finding), so that one that crashes or hangs in its constructors, init
  /// or get_factory, or whose ids clash, is refused without ever running in
  /// this process. "" when it may load.
  std::string probe(const std::string &path);
  /// Reports the loading stage (probe processes only).
  void stage(const char *what) const;
  bool probing_ = false;      // this process is a probe
  bool probe_others_ = true;  // probe libraries outside the built-in folder
  std::vector<std::unique_ptr<Library>> libraries_;
  std::vector<Plugin> plugins_;
  std::vector<std::string> refusals_;
  std::vector<std::string> loaded_paths_;
  std::map<std::string, Probed> probed_;  // canonical path -> finding
};

/// Validates one descriptor; returns "" when valid, else the reason.
std::string validate_descriptor(const vmfer_plugin_desc_t *desc);

/// True for an extension or feedback-kind id, "<namespace>.<name>/<n>":
/// lowercase [a-z0-9], '-' and '.' (at least one '.'), then '/' and a
/// version number >= 1 (vmfer/conventions.h).
bool is_feature_id(const std::string &id);

}  // namespace vmfer::host
