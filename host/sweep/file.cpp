// The sweep file (see docs/experiments.md):
//
//   base = "td3-uniform.toml"      configuration of every run (relative to
//                                  this file; absent: the built-in default)
//   out = "sweeps/table1"          the sweep folder (relative to the cwd)
//   set = ["run.steps=100000"]     overrides of every run
//   [grid]                         one axis per key, crossed in file order
//   "env.plugin" = ["hopper", "walker2d"]
//   base = ["td3-uniform.toml", "sac-uniform.toml"]   an axis of configs
//   "run.seed" = [0, 1, 2]
//   [variants.method]              one axis of named groups of overrides
//   baseline = {}
//   rank = { "actor_sampler.plugin" = "vmf-rank", base = "x.toml" }
//
// A run is one value of every axis; its name joins the values' labels with
// '_' (outermost axis first), e.g. hopper_td3-uniform_s0.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include "core/config.hpp"
#include "core/errors.hpp"
#include "core/loader.hpp"
#include "core/params.hpp"
#include "core/text.hpp"
#include "sweep/file.hpp"

namespace fs = std::filesystem;

namespace vmfer::host::sweep {

std::string plain_text(const toml::node &n) {
  std::ostringstream os;
  n.visit([&](const auto &x) { os << x; });
  return os.str();
}

namespace {

const std::vector<std::string> kTopKeys = {"base", "out", "set", "grid",
                                           "variants"};
/// Names in the sweep folder that are not runs.
const std::vector<std::string> kReserved = {"logs", "report", "sweep.lock"};
constexpr std::size_t kMaxRuns = 100000;
/// Errors listed before the rest are only counted.
constexpr std::size_t kMaxErrorsShown = 10;

struct AxisValue {
  std::string label;
  std::string shown;  ///< the value as written, for messages
  std::vector<Override> sets;
  std::string base, base_shown;  ///< "" = the axis does not set the base
};

struct Axis {
  std::string name;  ///< "env.plugin", "base", "variants.method"
  toml::source_position pos;
  std::vector<AxisValue> values;
};

bool before(const toml::source_position &a, const toml::source_position &b) {
  return a.line != b.line ? a.line < b.line : a.column < b.column;
}

bool parses_as_toml(const std::string &s) {
  try {
    (void)toml::parse("v = " + s);
    return true;
  } catch (const toml::parse_error &) {
    return false;
  }
}

/// The value as `--set` takes it: a string bare when `vmfer train` reads
/// it back as the same string, else TOML syntax.
std::string value_text(const toml::node &n) {
  if (const auto *s = n.as_string()) {
    const std::string &v = s->get();
    const bool safe = !v.empty() && std::all_of(v.begin(), v.end(), [](char c) {
      return std::isalnum(static_cast<unsigned char>(c)) ||
             std::strchr("._+-/", c);
    });
    if (safe && !parses_as_toml(v)) return v;
  }
  return plain_text(n);
}

bool folder_char(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || std::strchr("._+=-", c);
}

std::string sanitize(std::string s) {
  for (char &c : s)
    if (!folder_char(c)) c = '-';
  if (s.empty()) s = "-";
  if (s[0] == '.') s[0] = '-';
  return s;
}

/// A value's part of the run name: s<seed>, a string as is, else
/// <key>=<value> (e.g. batch_size=256).
std::string label_for(const std::string &key, const toml::node &v) {
  if (key == "run.seed" && v.is_integer())
    return "s" + std::to_string(v.as_integer()->get());
  if (const auto *s = v.as_string()) return sanitize(s->get());
  std::string text;
  if (const auto *a = v.as_array()) {
    for (std::size_t i = 0; i < a->size(); ++i)
      text += (i ? "-" : "") + value_text(*a->get(i));
  } else {
    text = value_text(v);
  }
  const std::size_t dot = key.rfind('.');
  return sanitize(key.substr(dot == std::string::npos ? 0 : dot + 1) + "=" +
                  text);
}

/// A variant's name, which names run folders: letters, digits and
/// . _ + = -, and not starting with '.': "." and ".." are folders already
/// (the sweep folder and the one above it; a sweep of one axis would write
/// its run there), and any other name starting with '.' is a hidden folder.
void check_variant_name(const std::string &name, const std::string &at) {
  std::string shown;  // the name as a message shows it
  for (char c : name.substr(0, 40))
    shown += std::isprint(static_cast<unsigned char>(c)) ? c : '?';
  if (name.size() > 40) shown += "...";
  const std::string is = at + " '" + shown + "': ";
  if (name.empty())
    throw ConfigError(is +
                      "a variant name is part of folder names: it "
                      "cannot be empty");
  if (name == "." || name == "..")
    throw ConfigError(is + "a variant name is part of folder names, and " +
                      (name == "."
                           ? "'.' is the sweep folder itself: the run would "
                             "have no folder of its own"
                           : "'..' is the folder above the sweep folder: the "
                             "run would be written outside the sweep folder"));
  if (name[0] == '.')
    throw ConfigError(is +
                      "a variant name is part of folder names: one starting "
                      "with '.' would be a hidden folder");
  for (char c : name)
    if (!folder_char(c))
      throw ConfigError(is +
                        "a variant name is part of folder names: letters, "
                        "digits and . _ + = - only");
}

/// A key of the grid or of a variant: "table.key", or "plugin_paths".
void check_key(const std::string &key, const std::string &at,
               const std::string &context) {
  const std::size_t dot = key.find('.');
  const bool ok =
      key == "plugin_paths" ||
      (dot != std::string::npos && dot > 0 && dot + 1 < key.size() &&
       key.find('.', dot + 1) == std::string::npos);
  if (!ok)
    throw ConfigError(at + ": " + context + " '" + key +
                      "': expected a configuration key table.key (e.g. "
                      "\"run.seed\" or \"env.plugin\") or base");
  if (key == "run.out")
    throw ConfigError(at + ": " + context +
                      " 'run.out': the sweep chooses every run's folder "
                      "(<sweep folder>/<run name>)");
}

struct Entry {
  std::string key;
  const toml::node *value;
  toml::source_region src;
};

/// Keys of a table of overrides, one level of dotted keys flattened
/// ({ env = { plugin = "x" } } and { "env.plugin" = "x" } are the same), in
/// file order.
std::vector<Entry> flatten(const toml::table &t, const std::string &context) {
  std::vector<Entry> out;
  for (const auto &[k, v] : t) {
    const std::string key(k.str());
    if (const auto *sub = v.as_table()) {
      for (const auto &[k2, v2] : *sub) {
        const std::string full = key + "." + std::string(k2.str());
        if (v2.is_table())
          throw ConfigError(where(k2) + ": " + context + " '" + full +
                            ".*': expected table.key, one level deep");
        out.push_back({full, &v2, k2.source()});
      }
    } else {
      out.push_back({key, &v, k.source()});
    }
  }
  std::sort(out.begin(), out.end(), [](const Entry &a, const Entry &b) {
    return before(a.src.begin, b.src.begin);
  });
  return out;
}

class Reader {
 public:
  explicit Reader(std::string path) : path_(std::move(path)) {
    dir_ = fs::path(path_).parent_path();
  }

  SweepFile read() {
    std::error_code ec;
    if (!fs::is_regular_file(path_, ec))
      throw ConfigError(path_ + ": no such sweep file");
    std::ifstream f(path_, std::ios::binary);
    std::ostringstream text;
    text << f.rdbuf();
    if (!f) throw ConfigError(path_ + ": cannot read the sweep file");
    return read_text(text.str());
  }

  SweepFile read_text(const std::string &text) {
    toml::table t;
    try {
      t = toml::parse(text, path_);
    } catch (const toml::parse_error &e) {
      const auto &src = e.source();
      throw ConfigError(path_ + ":" + std::to_string(src.begin.line) + ":" +
                        std::to_string(src.begin.column) +
                        ": TOML syntax error: " + std::string(e.description()));
    }
    for (const auto &[k, v] : t) {
      const std::string key(k.str());
      if (std::find(kTopKeys.begin(), kTopKeys.end(), key) == kTopKeys.end())
        throw ConfigError(where(k) + ": unknown sweep key '" + key + "'" +
                          did_you_mean(key, kTopKeys) +
                          "; valid: " + join(kTopKeys, ", "));
    }
    SweepFile sweep;
    sweep.path = path_;
    if (const toml::node *n = t.get("base")) {
      if (!n->is_string())
        throw ConfigError(
            where(*n) +
            ": base: expected the path of a configuration file (for an axis "
            "of configurations, write base = [...] in [grid])");
      claim("base", "base", where(*n));
      std::tie(base_, base_shown_) = config_path(*n, "base");
    }
    if (const toml::node *n = t.get("out")) {
      if (!n->is_string() || n->as_string()->get().empty())
        throw ConfigError(where(*n) + ": out: expected a folder name");
      sweep.out = n->as_string()->get();
    }
    if (const toml::node *n = t.get("set")) read_set(*n);
    if (const toml::node *n = t.get("grid")) read_grid(*n);
    if (const toml::node *n = t.get("variants")) read_variants(*n);
    std::sort(axes_.begin(), axes_.end(), [](const Axis &a, const Axis &b) {
      return before(a.pos, b.pos);
    });
    for (const Axis &a : axes_) sweep.axes.push_back(a.name);
    cross(sweep);
    return sweep;
  }

 private:
  /// A config file named in the sweep file: (absolute, as shown).
  std::pair<std::string, std::string> config_path(const toml::node &n,
                                                  const std::string &context) {
    if (!n.is_string())
      throw ConfigError(where(n) + ": " + context +
                        ": expected the path of a configuration file");
    fs::path p = n.as_string()->get();
    const fs::path shown = (p.is_absolute() ? p : dir_ / p).lexically_normal();
    const fs::path abs = fs::absolute(shown).lexically_normal();
    std::error_code ec;
    if (!fs::is_regular_file(abs, ec))
      throw ConfigError(where(n) + ": " + context +
                        ": no configuration file '" + shown.string() +
                        "' (paths are relative to the sweep file)");
    return {abs.string(), shown.string()};
  }

  /// Each key is set by one place only: `set`, or one axis.
  void claim(const std::string &key, const std::string &owner,
             const std::string &at) {
    auto [it, fresh] = owners_.emplace(key, std::make_pair(owner, at));
    if (!fresh && (it->second.first != owner || owner == "set"))
      throw ConfigError(at + ": '" + key + "' is already set at " +
                        it->second.second +
                        "; a key is set by `set` or by one axis only");
  }

  void read_set(const toml::node &n) {
    const toml::array *arr = n.as_array();
    if (!arr)
      throw ConfigError(where(n) +
                        ": set: expected a list of \"table.key=value\"");
    for (const auto &item : *arr) {
      const std::string at = where(item);
      if (!item.is_string())
        throw ConfigError(at + ": set: expected a list of \"table.key=value\"");
      const std::string text = item.as_string()->get();
      const std::size_t eq = text.find('=');
      if (eq == std::string::npos || eq == 0)
        throw ConfigError(at + ": set: '" + text +
                          "': expected \"table.key=value\"");
      const std::string key = text.substr(0, eq);
      check_key(key, at, "set");
      claim(key, "set", at);
      sets_.push_back({text, at});
    }
  }

  void read_grid(const toml::node &n) {
    const toml::table *t = n.as_table();
    if (!t) throw ConfigError(where(n) + ": grid: expected a table ([grid])");
    for (const Entry &e : flatten(*t, "[grid]")) {
      const std::string at = where(e.src);
      if (e.key != "base") check_key(e.key, at, "[grid]");
      claim(e.key, "grid " + at, at);
      const toml::array *arr = e.value->as_array();
      if (!arr)
        throw ConfigError(at + ": [grid] '" + e.key +
                          "': expected a list of values, e.g. \"" + e.key +
                          "\" = [" + plain_text(*e.value) + "]");
      if (arr->empty())
        throw ConfigError(at + ": [grid] '" + e.key +
                          "': an empty list gives no runs");
      Axis axis{e.key, e.src.begin, {}};
      for (const auto &v : *arr) {
        AxisValue av;
        if (v.is_table())
          throw ConfigError(where(v) + ": [grid] '" + e.key +
                            "': a value cannot be a table; values that "
                            "change together go in [variants.<axis>]");
        if (e.key == "base") {
          std::tie(av.base, av.base_shown) = config_path(v, "[grid] base");
          av.label = sanitize(fs::path(av.base_shown).stem().string());
          av.shown = av.base_shown;
        } else {
          av.label = label_for(e.key, v);
          av.shown = v.is_string() ? v.as_string()->get() : value_text(v);
          av.sets.push_back({e.key + "=" + value_text(v), where(v)});
        }
        for (const AxisValue &other : axis.values)
          if (other.label == av.label)
            throw ConfigError(where(v) + ": [grid] '" + e.key + "' lists " +
                              (other.shown == av.shown
                                   ? "'" + av.shown + "' twice"
                                   : "'" + other.shown + "' and '" + av.shown +
                                         "', which name runs alike ('" +
                                         av.label + "')"));
        axis.values.push_back(std::move(av));
      }
      axes_.push_back(std::move(axis));
    }
  }

  void read_variants(const toml::node &n) {
    const toml::table *t = n.as_table();
    if (!t)
      throw ConfigError(where(n) +
                        ": variants: expected tables [variants.<axis>]");
    for (const auto &[key, value] : *t) {
      const toml::key *k = &key;
      const toml::node *v = &value;
      const std::string name(k->str());
      const std::string context = "[variants." + name + "]";
      const toml::table *vt = v->as_table();
      if (!vt)
        throw ConfigError(where(*k) + ": variants." + name +
                          ": expected a table of named variants, e.g. "
                          "[variants." +
                          name + "] then name = { \"run.seed\" = 1 }");
      if (vt->empty())
        throw ConfigError(where(*k) + ": " + context +
                          " has no variants: it would give no runs");
      Axis axis{"variants." + name, k->source().begin, {}};
      std::vector<std::pair<const toml::key *, const toml::node *>> entries;
      for (const auto &[vk, vv] : *vt) entries.push_back({&vk, &vv});
      std::sort(entries.begin(), entries.end(), [](auto &a, auto &b) {
        return before(a.first->source().begin, b.first->source().begin);
      });
      for (const auto &[vk, vv] : entries) {
        const std::string vname(vk->str());
        const std::string at = where(*vk);
        check_variant_name(vname, at + ": " + context);
        const toml::table *overrides = vv->as_table();
        if (!overrides)
          throw ConfigError(at + ": " + context + " '" + vname +
                            "': expected a table of overrides, e.g. " + vname +
                            " = { \"actor_sampler.plugin\" = \"vmf-rank\" }");
        AxisValue av;
        av.label = vname;
        av.shown = vname;
        for (const Entry &e : flatten(*overrides, context + " " + vname)) {
          const std::string eat = where(e.src);
          claim(e.key, axis.name, eat);
          if (e.key == "base") {
            std::tie(av.base, av.base_shown) =
                config_path(*e.value, context + " " + vname + " base");
            continue;
          }
          check_key(e.key, eat, context + " " + vname);
          if (e.value->is_table())
            throw ConfigError(eat + ": " + context + " " + vname + " '" +
                              e.key + "': expected a value");
          av.sets.push_back(
              {e.key + "=" + value_text(*e.value), where(*e.value)});
        }
        axis.values.push_back(std::move(av));
      }
      axes_.push_back(std::move(axis));
    }
  }

  void cross(SweepFile &sweep) {
    std::size_t total = 1;
    for (const Axis &a : axes_) {
      total *= a.values.size();
      if (total > kMaxRuns)
        throw ConfigError(path_ + ": the grid crosses to more than " +
                          std::to_string(kMaxRuns) + " runs");
    }
    std::vector<std::size_t> pick(axes_.size(), 0);
    std::map<std::string, std::size_t> names;
    for (std::size_t r = 0; r < total; ++r) {
      RunSpec run;
      run.base = base_;
      run.base_shown = base_shown_;
      run.sets = sets_;
      run.common = sets_.size();
      std::vector<std::string> labels;
      for (std::size_t a = 0; a < axes_.size(); ++a) {
        const AxisValue &v = axes_[a].values[pick[a]];
        labels.push_back(v.label);
        run.sets.insert(run.sets.end(), v.sets.begin(), v.sets.end());
        if (!v.base.empty()) {
          run.base = v.base;
          run.base_shown = v.base_shown;
        }
      }
      run.name = labels.empty() ? "run" : join(labels, "_");
      if (std::find(kReserved.begin(), kReserved.end(), run.name) !=
          kReserved.end())
        throw ConfigError(path_ + ": a run would be named '" + run.name +
                          "', which the sweep folder uses for itself");
      if (auto [it, fresh] = names.emplace(run.name, r); !fresh)
        throw ConfigError(path_ + ": runs " + std::to_string(it->second + 1) +
                          " and " + std::to_string(r + 1) +
                          " would share the folder name '" + run.name +
                          "'; name such values with [variants.<axis>]");
      sweep.runs.push_back(std::move(run));
      // The last axis changes fastest.
      for (std::size_t a = axes_.size(); a-- > 0;) {
        if (++pick[a] < axes_[a].values.size()) break;
        pick[a] = 0;
      }
    }
  }

  std::string path_;
  fs::path dir_;
  std::string base_, base_shown_;
  std::vector<Override> sets_;
  std::vector<Axis> axes_;
  std::map<std::string, std::pair<std::string, std::string>> owners_;
};

/// The sweep file's position of an error about one of the run's overrides.
std::string locate(const std::string &message, const RunSpec &run) {
  for (const Override &o : run.sets) {
    const std::string prefix = "--set " + o.text + ":";
    if (message.rfind(prefix, 0) == 0) return o.where + ": " + message;
  }
  return message;
}

}  // namespace

SweepFile read_sweep_file(const std::string &path) {
  return Reader(path).read();
}

SweepFile parse_sweep_file(const std::string &text, const std::string &path) {
  return Reader(path).read_text(text);
}

std::vector<std::string> host_sets_before() { return {"run.threads=1"}; }
std::vector<std::string> host_sets_after() { return {"run.progress=plain"}; }

std::vector<std::string> all_sets(const RunSpec &run) {
  std::vector<std::string> out = host_sets_before();
  for (const Override &o : run.sets) out.push_back(o.text);
  for (const std::string &s : host_sets_after()) out.push_back(s);
  return out;
}

std::vector<toml::table> validate_runs(const SweepFile &sweep) {
  // Every document stays alive until the end: the host remembers the
  // source of --set values by node address, so a freed node's address must
  // not come back in a later document.
  std::vector<Document> docs;
  docs.reserve(sweep.runs.size());
  std::map<std::vector<std::string>, std::unique_ptr<PluginSet>> plugin_sets;
  std::vector<toml::table> configs(sweep.runs.size());
  struct Error {
    std::string message, first_run;
    std::size_t runs = 0;
  };
  std::vector<Error> errors;
  std::size_t failed_runs = 0;
  for (std::size_t i = 0; i < sweep.runs.size(); ++i) {
    const RunSpec &run = sweep.runs[i];
    try {
      docs.push_back(load_document(
          run.base.empty() ? std::nullopt
                           : std::optional<std::string>(run.base_shown),
          all_sets(run)));
      const Document &doc = docs.back();
      const std::vector<std::string> paths = plugin_paths(doc);
      std::unique_ptr<PluginSet> &plugins = plugin_sets[paths];
      if (!plugins) {
        plugins = std::make_unique<PluginSet>();
        plugins->discover(paths);
        for (const auto &r : plugins->refusals())
          std::fprintf(stderr, "vmfer: refused %s\n", r.c_str());
      }
      configs[i] = resolve(doc, *plugins).to_toml();
    } catch (const ConfigError &e) {
      ++failed_runs;
      const std::string message = locate(e.what(), run);
      auto it = std::find_if(errors.begin(), errors.end(), [&](const Error &x) {
        return x.message == message;
      });
      if (it == errors.end()) {
        errors.push_back({message, run.name, 0});
        it = errors.end() - 1;
      }
      ++it->runs;
    }
  }
  if (errors.empty()) return configs;
  for (std::size_t i = 0; i < errors.size() && i < kMaxErrorsShown; ++i) {
    const Error &e = errors[i];
    const std::string runs = e.runs > 1 ? "in " + std::to_string(e.runs) +
                                              " runs, e.g. " + e.first_run
                                        : "run " + e.first_run;
    std::fprintf(stderr, "vmfer: error: %s (%s)\n", e.message.c_str(),
                 runs.c_str());
  }
  if (errors.size() > kMaxErrorsShown)
    std::fprintf(stderr, "vmfer: error: ... and %zu more distinct errors\n",
                 errors.size() - kMaxErrorsShown);
  throw ConfigError(sweep.path + ": " + std::to_string(failed_runs) + " of " +
                    std::to_string(sweep.runs.size()) +
                    " runs have configuration errors; nothing was run");
}

}  // namespace vmfer::host::sweep
