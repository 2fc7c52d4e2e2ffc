#include "core/loader.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <set>
#include <sstream>
#include <system_error>
#include <tuple>

namespace fs = std::filesystem;

namespace vmfer::host {

const char *kind_name(Kind kind) {
  switch (kind) {
    case Kind::Env:
      return "env";
    case Kind::Algorithm:
      return "algorithm";
    case Kind::Sampler:
      return "sampler";
  }
  return "?";
}

Library::~Library() {
  if (initialized && entry && entry->deinit) entry->deinit();
  if (handle) dlclose(handle);
}

PluginSet::~PluginSet() {
  plugins_.clear();
  // Unload in reverse order of loading.
  while (!libraries_.empty()) libraries_.pop_back();
}

namespace {

/// Length of s if it is a NUL-terminated string shorter than cap, else -1.
long bounded_length(const char *s, uint32_t cap) {
  if (!s) return -1;
  const std::size_t n = strnlen(s, cap);
  return n < cap ? static_cast<long>(n) : -1;
}

bool is_identifier(const char *s) {
  if (!s || !(*s >= 'a' && *s <= 'z')) return false;
  for (const char *p = s; *p; ++p)
    if (!((*p >= 'a' && *p <= 'z') || (*p >= '0' && *p <= '9') || *p == '_'))
      return false;
  return true;
}

bool is_plugin_id(const char *s) {
  const long n = bounded_length(s, VMFER_ID_SIZE);
  if (n <= 0) return false;
  for (long i = 0; i < n; ++i) {
    const char c = s[i];
    const bool alnum = (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9');
    const bool inner = c == '-' || c == '_' || c == '.';
    if (!alnum && !(inner && i > 0 && i < n - 1)) return false;
  }
  return true;
}

std::string validate_param(const vmfer_param_desc_t &p) {
  if (bounded_length(p.name, VMFER_PARAM_NAME_SIZE) <= 0 ||
      !is_identifier(p.name))
    return "a parameter name is missing, too long or not an identifier "
           "([a-z][a-z0-9_]*)";
  const std::string where = std::string("parameter '") + p.name + "': ";
  if (std::strcmp(p.name, "plugin") == 0)
    return where + "the name 'plugin' is reserved by the host";
  if (bounded_length(p.doc, VMFER_PARAM_DOC_SIZE) < 0)
    return where + "doc is NULL or longer than VMFER_PARAM_DOC_SIZE";
  if (p.type != VMFER_PARAM_INT_LIST && p.default_list_count != 0)
    return where + "default_list_count is not zero for a type without lists";
  const bool has_min = p.flags & VMFER_PARAM_HAS_MIN;
  const bool has_max = p.flags & VMFER_PARAM_HAS_MAX;
  if (p.flags & ~(VMFER_PARAM_HAS_MIN | VMFER_PARAM_HAS_MAX))
    return where + "unknown flags";
  if ((has_min && !std::isfinite(p.min)) ||
      (has_max && !std::isfinite(p.max)) ||
      (has_min && has_max && p.min > p.max))
    return where + "its range is empty or not finite";
  switch (p.type) {
    case VMFER_PARAM_BOOL:
      if (p.default_int != 0 && p.default_int != 1)
        return where + "bool default is neither 0 nor 1";
      return "";
    case VMFER_PARAM_INT:
      if ((has_min && p.default_int < p.min) ||
          (has_max && p.default_int > p.max))
        return where + "default is outside its range";
      return "";
    case VMFER_PARAM_FLOAT:
      if (!std::isfinite(p.default_float) ||
          (has_min && p.default_float < p.min) ||
          (has_max && p.default_float > p.max))
        return where + "default is not finite or outside its range";
      return "";
    case VMFER_PARAM_INT_LIST:
      if (p.default_list_count > VMFER_PARAM_MAX_LIST)
        return where + "default has more than VMFER_PARAM_MAX_LIST elements";
      if (p.default_list_count > 0 && !p.default_list)
        return where + "default_list is NULL";
      for (uint32_t i = 0; i < p.default_list_count; ++i)
        if ((has_min && p.default_list[i] < p.min) ||
            (has_max && p.default_list[i] > p.max))
          return where + "default element " + std::to_string(i) +
                 " is outside its range";
      return "";
    case VMFER_PARAM_STRING:
      if (bounded_length(p.default_string, VMFER_PARAM_DOC_SIZE) < 0)
        return where + "string default is NULL or too long";
      return "";
    case VMFER_PARAM_CHOICE: {
      if (bounded_length(p.default_string, VMFER_PARAM_DOC_SIZE) < 0)
        return where + "choice default is NULL or too long";
      if (!p.choices || p.choice_count == 0 ||
          p.choice_count > VMFER_PARAM_MAX_CHOICES)
        return where + "choices missing or more than VMFER_PARAM_MAX_CHOICES";
      bool found = false;
      for (uint32_t i = 0; i < p.choice_count; ++i) {
        if (bounded_length(p.choices[i], VMFER_PARAM_DOC_SIZE) <= 0)
          return where + "a choice is NULL, empty or too long";
        if (std::strcmp(p.choices[i], p.default_string) == 0) found = true;
      }
      if (!found) return where + "default is not one of its choices";
      return "";
    }
    default:
      return where + "unknown type " + std::to_string(p.type);
  }
}

// The three factory tables have the same first members (count, descriptor,
// create) but distinct types; these read them by kind.
bool factory_complete(Kind kind, const void *f) {
  switch (kind) {
    case Kind::Env: {
      auto t = static_cast<const vmfer_env_factory_t *>(f);
      return t->count && t->descriptor && t->create;
    }
    case Kind::Algorithm: {
      auto t = static_cast<const vmfer_algorithm_factory_t *>(f);
      return t->count && t->descriptor && t->create;
    }
    case Kind::Sampler: {
      auto t = static_cast<const vmfer_sampler_factory_t *>(f);
      return t->count && t->descriptor && t->create;
    }
  }
  return false;
}

uint32_t factory_count(Kind kind, const void *f) {
  switch (kind) {
    case Kind::Env: {
      auto t = static_cast<const vmfer_env_factory_t *>(f);
      return t->count(t);
    }
    case Kind::Algorithm: {
      auto t = static_cast<const vmfer_algorithm_factory_t *>(f);
      return t->count(t);
    }
    case Kind::Sampler: {
      auto t = static_cast<const vmfer_sampler_factory_t *>(f);
      return t->count(t);
    }
  }
  return 0;
}

const vmfer_plugin_desc_t *factory_descriptor(Kind kind, const void *f,
                                              uint32_t i) {
  switch (kind) {
    case Kind::Env: {
      auto t = static_cast<const vmfer_env_factory_t *>(f);
      return t->descriptor(t, i);
    }
    case Kind::Algorithm: {
      auto t = static_cast<const vmfer_algorithm_factory_t *>(f);
      return t->descriptor(t, i);
    }
    case Kind::Sampler: {
      auto t = static_cast<const vmfer_sampler_factory_t *>(f);
      return t->descriptor(t, i);
    }
  }
  return nullptr;
}

}  // namespace

bool is_feature_id(const std::string &id) {
  const std::size_t slash = id.rfind('/');
  if (slash == std::string::npos || slash == 0 || slash + 1 == id.size())
    return false;
  bool dot = false;
  for (std::size_t i = 0; i < slash; ++i) {
    const char c = id[i];
    if (c == '.') dot = true;
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' ||
          c == '.'))
      return false;
  }
  if (!dot || id[0] == '.' || id[slash - 1] == '.') return false;
  for (std::size_t i = slash + 1; i < id.size(); ++i)
    if (id[i] < '0' || id[i] > '9') return false;
  return id[slash + 1] != '0';
}

namespace {

/// Whether a plugin's version is "MAJOR.MINOR.PATCH" as plugin.h defines it:
/// three dot-separated runs of decimal digits, nothing else.
bool is_plugin_version(const std::string &v) {
  int parts = 0;
  std::size_t i = 0;
  while (i < v.size()) {
    const std::size_t start = i;
    while (i < v.size() && v[i] >= '0' && v[i] <= '9') ++i;
    if (i == start || i - start > 9) return false;
    ++parts;
    if (i == v.size()) break;
    if (v[i] != '.' || parts == 3) return false;
    ++i;
    if (i == v.size()) return false;
  }
  return parts == 3;
}

/// Checks one of a descriptor's id lists (offers or needs).
std::string validate_features(const char *what, const char *const *ids,
                              uint32_t count) {
  if (count > VMFER_MAX_FEATURES)
    return std::string("more than VMFER_MAX_FEATURES ") + what;
  if (count > 0 && !ids) return std::string(what) + " is NULL";
  std::set<std::string> seen;
  for (uint32_t i = 0; i < count; ++i) {
    const int len = ids[i] ? bounded_length(ids[i], VMFER_ID_SIZE) : -1;
    const std::string id = len > 0 ? std::string(ids[i], len) : "";
    if (!is_feature_id(id))
      return std::string(what) + "[" + std::to_string(i) + "] = '" + id +
             "' is not an id of the form <namespace>.<name>/<n>";
    if (!seen.insert(id).second)
      return std::string(what) + " lists '" + id + "' twice";
  }
  return "";
}

}  // namespace

std::string validate_descriptor(const vmfer_plugin_desc_t *d) {
  if (!d) return "descriptor is NULL";
  if (!is_plugin_id(d->id))
    return "a plugin id is missing, too long or not of the form "
           "[a-z0-9] with inner '-', '_' or '.'";
  const std::string where = std::string("plugin '") + d->id + "': ";
  if (bounded_length(d->name, VMFER_NAME_SIZE) <= 0)
    return where + "name is missing, empty or too long";
  const int version_length = bounded_length(d->version, VMFER_NAME_SIZE);
  if (version_length <= 0)
    return where + "version is missing, empty or too long";
  const std::string version(d->version, version_length);
  if (!is_plugin_version(version))
    return where + "version '" + version +
           "' is not of the form MAJOR.MINOR.PATCH (three numbers)";
  if (bounded_length(d->description, VMFER_DESCRIPTION_SIZE) < 0)
    return where + "description is missing or too long";
  if (d->reserved != 0) return where + "reserved is not zero";
  if (d->param_count > VMFER_MAX_PARAMS)
    return where + "more than VMFER_MAX_PARAMS parameters";
  if (d->param_count > 0 && !d->params) return where + "params is NULL";
  for (const auto &[what, ids, n] :
       {std::tuple{"offers", d->offers, d->offer_count},
        std::tuple{"needs", d->needs, d->need_count}}) {
    const std::string why = validate_features(what, ids, n);
    if (!why.empty()) return where + why;
  }
  std::set<std::string> names;
  for (uint32_t i = 0; i < d->param_count; ++i) {
    const std::string why = validate_param(d->params[i]);
    if (!why.empty()) return where + why;
    if (!names.insert(d->params[i].name).second)
      return where + "parameter '" + d->params[i].name + "' is declared twice";
  }
  return "";
}

namespace {
std::string &builtin_override() {
  static std::string dir;
  return dir;
}
}  // namespace

void PluginSet::set_builtin_dir(const std::string &dir) {
  builtin_override() = dir;
}

std::string PluginSet::builtin_dir() {
  if (!builtin_override().empty()) return builtin_override();
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  return (exe.parent_path().parent_path() / VMFER_PLUGIN_SUBDIR).string();
}

std::string PluginSet::user_dir() {
  // XDG Base Directory: $XDG_DATA_HOME if set and absolute, else
  // $HOME/.local/share.
  const char *xdg = std::getenv("XDG_DATA_HOME");
  fs::path base;
  if (xdg && xdg[0] == '/') {
    base = xdg;
  } else {
    const char *home = std::getenv("HOME");
    if (!home || home[0] != '/') return {};
    base = fs::path(home) / ".local" / "share";
  }
  return (base / "vmfer" / "plugins").string();
}

void PluginSet::discover(const std::vector<std::string> &extra_paths) {
  std::vector<std::string> paths;
  const std::string builtin = builtin_dir();
  if (!builtin.empty() && fs::is_directory(builtin)) paths.push_back(builtin);
  std::error_code ec;
  const std::string user = user_dir();
  if (!user.empty() && fs::is_directory(user, ec)) paths.push_back(user);
  for (const auto &p : extra_paths) paths.push_back(p);
  if (const char *env = std::getenv("VMFER_PLUGIN_PATH")) {
    std::string list = env;
    std::size_t start = 0;
    while (start <= list.size()) {
      const std::size_t end = std::min(list.find(':', start), list.size());
      if (end > start) paths.push_back(list.substr(start, end - start));
      start = end + 1;
    }
  }
  // Every library outside the built-in folder is probed before any loads,
  // all in one child process (libraries_of() keeps the order of loading).
  std::vector<std::string> files;
  for (const auto &p : paths)
    for (const auto &f : libraries_of(p))
      if (needs_probe(f)) files.push_back(f);
  probe_all(files);
  for (const auto &p : paths) add_path(p);
}

std::vector<std::string> PluginSet::libraries_of(const std::string &path) {
  std::error_code ec;
  std::vector<std::string> files;
  if (fs::is_directory(path, ec)) {
    for (const auto &e : fs::directory_iterator(path, ec))
      if (e.path().extension() == ".so" && !fs::is_directory(e.path()))
        files.push_back(e.path().string());
    std::sort(files.begin(), files.end());
  } else if (fs::exists(path, ec)) {
    files.push_back(path);
  }
  for (auto &f : files) f = fs::weakly_canonical(fs::absolute(f), ec).string();
  return files;
}

void PluginSet::add_path(const std::string &path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    refusals_.push_back(path + ": no such file or folder");
    return;
  }
  for (const auto &f : libraries_of(path)) load_file(f);
}

void PluginSet::stage(const char *what) const {
  if (!probing_) return;
  std::printf("stage %s\n", what);
  std::fflush(stdout);
}

void PluginSet::load_file(const std::string &path_in) {
  std::error_code ec;
  const std::string path =
      fs::weakly_canonical(fs::absolute(path_in), ec).string();
  if (std::find(loaded_paths_.begin(), loaded_paths_.end(), path) !=
      loaded_paths_.end())
    return;  // the same file named twice
  loaded_paths_.push_back(path);
  auto refuse = [&](const std::string &why) {
    refusals_.push_back(path + ": " + why);
  };
  if (needs_probe(path)) {
    const std::string why = probe(path);
    if (!why.empty()) return refuse(why);
  }
  auto lib = std::make_unique<Library>();
  lib->path = path;
  std::string why = open_library(*lib);
  if (!why.empty()) return refuse(why);
  // Collect and validate every descriptor before accepting any.
  std::vector<Plugin> found;
  why = collect_plugins(*lib, found);
  if (!why.empty()) return refuse(why);
  if (found.empty()) return refuse("offers no plugin of any known kind");
  accept_plugins(found);
  libraries_.push_back(std::move(lib));
}

std::string PluginSet::open_library(Library &lib) const {
  stage("dlopen");
  dlerror();
  lib.handle = dlopen(lib.path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!lib.handle) {
    const char *e = dlerror();
    return std::string("cannot be loaded: ") + (e ? e : "unknown error");
  }
  lib.entry =
      static_cast<const vmfer_entry_t *>(dlsym(lib.handle, VMFER_ENTRY_SYMBOL));
  if (!lib.entry)
    return "no '" VMFER_ENTRY_SYMBOL "' symbol: not a vmfer plugin library";
  const vmfer_version_t v = lib.entry->abi_version;
  const std::string versions = "library ABI " + std::to_string(v.major) + "." +
                               std::to_string(v.minor) + "." +
                               std::to_string(v.patch) + ", host ABI " +
                               std::to_string(VMFER_ABI_VERSION_MAJOR) + "." +
                               std::to_string(VMFER_ABI_VERSION_MINOR) + "." +
                               std::to_string(VMFER_ABI_VERSION_PATCH);
  if (v.major != VMFER_ABI_VERSION_MAJOR)
    return "incompatible ABI major version (" + versions + ")";
  if (v.minor > VMFER_ABI_VERSION_MINOR)
    return "built for a newer ABI minor version than this host (" + versions +
           ")";
  if (!lib.entry->init || !lib.entry->deinit || !lib.entry->get_factory)
    return "entry has a NULL init, deinit or get_factory";

  char error[VMFER_ERROR_BUFFER_SIZE] = {0};
  stage("init");
  const int32_t st = lib.entry->init(lib.path.c_str(), error, sizeof error);
  if (st != VMFER_OK) {
    error[sizeof error - 1] = '\0';
    return "init failed (status " + std::to_string(st) +
           "): " + (error[0] ? error : "no message");
  }
  lib.initialized = true;
  return "";
}

std::string PluginSet::collect_plugins(const Library &lib,
                                       std::vector<Plugin> &found) const {
  struct KindInfo {
    Kind kind;
    const char *factory_id;
  };
  for (const KindInfo k :
       {KindInfo{Kind::Env, VMFER_ENV_FACTORY_ID},
        KindInfo{Kind::Algorithm, VMFER_ALGORITHM_FACTORY_ID},
        KindInfo{Kind::Sampler, VMFER_SAMPLER_FACTORY_ID}}) {
    stage(("get_factory(\"" + std::string(k.factory_id) + "\")").c_str());
    const void *factory = lib.entry->get_factory(k.factory_id);
    if (!factory) continue;
    if (!factory_complete(k.kind, factory))
      return std::string(k.factory_id) +
             " factory has a NULL count, descriptor or create";
    stage((std::string(k.factory_id) + " count and descriptors").c_str());
    const uint32_t count = factory_count(k.kind, factory);
    if (count > 4096)
      return std::string(k.factory_id) + " factory reports " +
             std::to_string(count) + " plugins";
    for (uint32_t i = 0; i < count; ++i) {
      const vmfer_plugin_desc_t *d = factory_descriptor(k.kind, factory, i);
      const std::string why = validate_descriptor(d);
      if (!why.empty())
        return std::string(kind_name(k.kind)) + " descriptor " +
               std::to_string(i) + ": " + why;
      found.push_back(Plugin{k.kind, d->id, d, factory, &lib});
    }
  }
  return "";
}

void PluginSet::accept_plugins(const std::vector<Plugin> &found) {
  for (const auto &p : found) {
    const Plugin *clash = nullptr;
    for (const auto &q : plugins_)
      if (q.id == p.id) clash = &q;
    for (const auto &q : found)
      if (&q != &p && q.id == p.id && &q < &p) clash = &q;
    if (clash) {
      refusals_.push_back(p.library->path + ": " + kind_name(p.kind) + " '" +
                          p.id + "' is also offered by " +
                          clash->library->path +
                          "; ids must be unique, the first one is kept");
      continue;
    }
    plugins_.push_back(p);
  }
}

const Plugin *PluginSet::find(Kind kind, const std::string &id) const {
  for (const auto &p : plugins_)
    if (p.kind == kind && p.id == id) return &p;
  return nullptr;
}

std::vector<const Plugin *> PluginSet::of_kind(Kind kind) const {
  std::vector<const Plugin *> out;
  for (const auto &p : plugins_)
    if (p.kind == kind) out.push_back(&p);
  return out;
}

std::vector<std::string> PluginSet::ids(Kind kind) const {
  std::vector<std::string> out;
  for (const auto *p : of_kind(kind)) out.push_back(p->id);
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace vmfer::host
