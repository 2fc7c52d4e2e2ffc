#include "plugins.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include <toml++/toml.h>

#include "core/config.hpp"
#include "core/errors.hpp"
#include "core/text.hpp"

namespace fs = std::filesystem;

namespace vmfer::py {

namespace {

/// The one set of the process. Never destroyed: sampler objects may outlive
/// the module's teardown, and their libraries must stay loaded.
host::PluginSet &plugin_set() {
  static host::PluginSet *set = [] {
    auto *s = new host::PluginSet;
    // The probe child re-runs the executable as `vmfer __probe-library`,
    // which python3 is not.
    s->set_probing(false);
    return s;
  }();
  return *set;
}

/// The folders and files searched, in order (host/core/loader.cpp,
/// PluginSet::discover).
std::vector<std::string> search_path(const std::vector<std::string> &paths) {
  std::vector<std::string> out;
  std::error_code ec;
  const std::string builtin = host::PluginSet::builtin_dir();
  if (!builtin.empty() && fs::is_directory(builtin, ec)) out.push_back(builtin);
  const std::string user = host::PluginSet::user_dir();
  if (!user.empty() && fs::is_directory(user, ec)) out.push_back(user);
  for (const auto &p : paths) out.push_back(fs::absolute(p, ec).string());
  if (const char *env = std::getenv("VMFER_PLUGIN_PATH")) {
    const std::string list = env;
    std::size_t start = 0;
    while (start <= list.size()) {
      const std::size_t end = std::min(list.find(':', start), list.size());
      if (end > start) out.push_back(list.substr(start, end - start));
      start = end + 1;
    }
  }
  return out;
}

pyb::list string_list(const char *const *ids, uint32_t count) {
  pyb::list out;
  for (uint32_t i = 0; i < count; ++i) out.append(ids[i]);
  return out;
}

pyb::object default_of(const vmfer_param_desc_t &p) {
  switch (p.type) {
    case VMFER_PARAM_BOOL:
      return pyb::bool_(p.default_int != 0);
    case VMFER_PARAM_INT:
      return pyb::int_(p.default_int);
    case VMFER_PARAM_FLOAT:
      return pyb::float_(p.default_float);
    case VMFER_PARAM_INT_LIST: {
      pyb::list l;
      for (uint32_t i = 0; i < p.default_list_count; ++i)
        l.append(p.default_list[i]);
      return std::move(l);
    }
    default:
      return pyb::str(p.default_string ? p.default_string : "");
  }
}

const char *type_word(int32_t type) {
  switch (type) {
    case VMFER_PARAM_BOOL:
      return "bool";
    case VMFER_PARAM_INT:
      return "int";
    case VMFER_PARAM_FLOAT:
      return "float";
    case VMFER_PARAM_STRING:
      return "string";
    case VMFER_PARAM_CHOICE:
      return "choice";
    case VMFER_PARAM_INT_LIST:
      return "int_list";
  }
  return "?";
}

/// The schema as a list of dicts: name, type, the type as `vmfer describe`
/// prints it, default, doc, and min, max, choices where they apply.
pyb::list schema_list(const vmfer_param_desc_t *params, uint32_t count) {
  pyb::list out;
  for (uint32_t i = 0; i < count; ++i) {
    const vmfer_param_desc_t &p = params[i];
    pyb::dict d;
    d["name"] = p.name;
    d["type"] = type_word(p.type);
    d["type_text"] = host::describe_type(p);
    d["default"] = default_of(p);
    d["default_text"] = host::describe_default(p);
    d["doc"] = p.doc;
    d["min"] = p.flags & VMFER_PARAM_HAS_MIN ? pyb::object(pyb::float_(p.min))
                                             : pyb::none();
    d["max"] = p.flags & VMFER_PARAM_HAS_MAX ? pyb::object(pyb::float_(p.max))
                                             : pyb::none();
    d["choices"] = p.type == VMFER_PARAM_CHOICE
                       ? pyb::object(string_list(p.choices, p.choice_count))
                       : pyb::none();
    out.append(d);
  }
  return out;
}

pyb::dict describe(const std::string &id,
                   const std::vector<std::string> &paths) {
  for (const auto &[name, schema] :
       {std::pair<const char *, const std::vector<vmfer_param_desc_t> *>{
            "run", &host::run_schema()},
        {"replay", &host::replay_schema()}}) {
    if (id != name) continue;
    pyb::dict d;
    d["kind"] = "host";
    d["id"] = name;
    d["params"] = schema_list(schema->data(), uint32_t(schema->size()));
    return d;
  }
  const host::Plugin *found = nullptr;
  std::vector<std::string> all = {"run", "replay"};
  for (const host::Plugin *p : visible_plugins(paths)) {
    all.push_back(p->id);
    if (p->id == id && !found) found = p;
  }
  if (!found)
    throw host::ConfigError("no plugin '" + id + "'" +
                            host::did_you_mean(id, all) +
                            "; available: " + host::join(all, ", "));
  const vmfer_plugin_desc_t *d = found->desc;
  pyb::dict out;
  out["kind"] = host::kind_name(found->kind);
  out["id"] = d->id;
  out["name"] = d->name;
  out["version"] = d->version;
  out["description"] = d->description;
  out["library"] = found->library->path;
  out["offers"] = string_list(d->offers, d->offer_count);
  out["needs"] = string_list(d->needs, d->need_count);
  out["params"] = schema_list(d->params, d->param_count);
  return out;
}

pyb::list plugins(const std::vector<std::string> &paths) {
  pyb::list out;
  const std::vector<const host::Plugin *> visible = visible_plugins(paths);
  for (host::Kind kind :
       {host::Kind::Env, host::Kind::Algorithm, host::Kind::Sampler})
    for (const host::Plugin *p : visible) {
      if (p->kind != kind) continue;
      pyb::dict d;
      d["kind"] = host::kind_name(kind);
      d["id"] = p->id;
      d["version"] = p->desc->version;
      d["library"] = p->library->path;
      d["offers"] = string_list(p->desc->offers, p->desc->offer_count);
      d["needs"] = string_list(p->desc->needs, p->desc->need_count);
      out.append(d);
    }
  return out;
}

/// A Python value as the TOML node a configuration would hold; nullptr for
/// a type TOML has no counterpart for.
std::unique_ptr<toml::node> to_node(pyb::handle v, const std::string &label) {
  PyObject *o = v.ptr();
  if (PyBool_Check(o)) return std::make_unique<toml::value<bool>>(o == Py_True);
  if (PyLong_Check(o) || (PyIndex_Check(o) && !PyFloat_Check(o))) {
    int overflow = 0;
    pyb::object as_int = pyb::reinterpret_steal<pyb::object>(PyNumber_Index(o));
    if (!as_int) throw pyb::error_already_set();
    const long long x = PyLong_AsLongLongAndOverflow(as_int.ptr(), &overflow);
    if (overflow)
      throw host::ConfigError(label + ": " + std::string(pyb::str(as_int)) +
                              " does not fit in a 64-bit integer");
    return std::make_unique<toml::value<int64_t>>(int64_t(x));
  }
  if (PyFloat_Check(o) || PyObject_HasAttrString(o, "__float__")) {
    const double x = PyFloat_AsDouble(o);
    if (x == -1.0 && PyErr_Occurred()) throw pyb::error_already_set();
    return std::make_unique<toml::value<double>>(x);
  }
  if (PyUnicode_Check(o))
    return std::make_unique<toml::value<std::string>>(v.cast<std::string>());
  if (PyList_Check(o) || PyTuple_Check(o)) {
    auto arr = std::make_unique<toml::array>();
    for (pyb::handle e : pyb::reinterpret_borrow<pyb::sequence>(v)) {
      std::unique_ptr<toml::node> n = to_node(e, label);
      if (!n) return nullptr;
      arr->push_back(std::move(*n));
    }
    return arr;
  }
  return nullptr;
}

}  // namespace

void set_builtin_dir_from_module() {
  Dl_info info{};
  if (!dladdr(reinterpret_cast<void *>(&set_builtin_dir_from_module), &info) ||
      !info.dli_fname)
    return;
  std::error_code ec;
  const fs::path here =
      fs::weakly_canonical(fs::absolute(info.dli_fname), ec).parent_path();
  // The build tree and the installed tree place the package differently
  // relative to the plugins (python/CMakeLists.txt); the first that exists.
  for (const char *rel : {VMFER_PY_BUILD_PLUGINS, VMFER_PY_INSTALL_PLUGINS}) {
    const fs::path dir = (here / rel).lexically_normal();
    if (fs::is_directory(dir, ec)) {
      host::PluginSet::set_builtin_dir(dir.string());
      return;
    }
  }
  host::PluginSet::set_builtin_dir(
      (here / VMFER_PY_INSTALL_PLUGINS).lexically_normal().string());
}

std::vector<const host::Plugin *> visible_plugins(
    const std::vector<std::string> &paths) {
  host::PluginSet &set = plugin_set();
  const std::vector<std::string> search = search_path(paths);
  // Loading what is new; a library already loaded is skipped by the set.
  for (const auto &p : search) set.add_path(p);
  // The plugins of the libraries on this search path only, the first
  // offer of an id winning, as the program sees them.
  std::set<std::string> files;
  for (const auto &p : search)
    for (const auto &f : host::PluginSet::libraries_of(p)) files.insert(f);
  std::vector<const host::Plugin *> out;
  std::set<std::string> ids;
  for (const host::Plugin &p : set.plugins())
    if (files.count(p.library->path) && ids.insert(p.id).second)
      out.push_back(&p);
  return out;
}

const host::Plugin &find_sampler(const std::string &id,
                                 const std::vector<std::string> &paths,
                                 const std::string &section, bool same_ok) {
  const std::vector<const host::Plugin *> visible = visible_plugins(paths);
  std::vector<std::string> ids;  // sorted, as PluginSet::ids() lists them
  std::string other;             // the id names a plugin of another kind
  for (const host::Plugin *p : visible) {
    if (p->kind == host::Kind::Sampler) {
      if (p->id == id) return *p;
      ids.push_back(p->id);
    } else if (p->id == id) {
      other = "; '" + id + "' is " +
              (p->kind == host::Kind::Env ? "an env" : "an algorithm") +
              " plugin, not a sampler";
    }
  }
  std::sort(ids.begin(), ids.end());
  if (same_ok) ids.insert(ids.begin(), "same");
  throw host::ConfigError(
      section + "=" + "'" + id + "': [" + section +
      "] unknown sampler plugin '" + id + "'" + other +
      "; available: " + (ids.empty() ? "(none)" : host::join(ids, ", ")) +
      host::did_you_mean(id, ids));
}

host::ResolvedParams resolve_kwargs(const host::Plugin &plugin,
                                    const pyb::dict &kwargs,
                                    const std::string &section) {
  // Each keyword argument becomes a TOML entry parsed from its own text,
  // with the source "--set <keyword>=<value>", so that messages name it as
  // they name a --set override (core/params.cpp, where()).
  toml::table table;
  for (const auto &[k, v] : kwargs) {
    const std::string key = pyb::str(k);
    const std::string label = key + "=" + std::string(pyb::repr(v));
    std::unique_ptr<toml::node> node = to_node(v, label);
    if (!node)
      throw host::ConfigError(
          label + ": [" + section + "] " + key + ": a " +
          std::string(pyb::str(v.get_type().attr("__name__"))) +
          " has no TOML counterpart (give a bool, int, float, str or list)");
    toml::table one;
    one.insert(key, std::move(*node));
    std::ostringstream text;
    text << toml::toml_formatter(one);
    toml::table parsed = toml::parse(text.str(), "--set " + label);
    for (auto &&[pk, pv] : parsed) table.insert_or_assign(pk, std::move(pv));
  }
  const vmfer_plugin_desc_t *d = plugin.desc;
  try {
    return host::resolve_params(d->params, d->param_count, &table, section,
                                std::string("sampler '") + plugin.id + "'", {});
  } catch (const host::ConfigError &e) {
    // From Python the position is the keyword argument alone.
    std::string msg = e.what();
    if (msg.rfind("--set ", 0) == 0) msg.erase(0, 6);
    throw host::ConfigError(msg);
  }
}

void bind_plugins(pyb::module_ &m) {
  m.def("_plugins", &plugins, pyb::arg("paths"));
  m.def("_describe", &describe, pyb::arg("id"), pyb::arg("paths"));
  m.def("_builtin_dir", &host::PluginSet::builtin_dir);
  m.def("_user_dir", &host::PluginSet::user_dir);
  m.def("_search_path", &search_path, pyb::arg("paths"));
  // Each once: a path that does not exist is refused at every search.
  m.def("_refusals", [] {
    std::vector<std::string> out;
    for (const auto &r : plugin_set().refusals())
      if (std::find(out.begin(), out.end(), r) == out.end()) out.push_back(r);
    return out;
  });
}

}  // namespace vmfer::py
