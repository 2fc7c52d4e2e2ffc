#include "core/config.hpp"

#include <filesystem>
#include <sstream>

#include "core/errors.hpp"
#include "core/text.hpp"

namespace fs = std::filesystem;

namespace vmfer::host {

namespace {

vmfer_param_desc_t string_param(const char *name, const char *def,
                                const char *doc) {
  vmfer_param_desc_t p{};
  p.name = name;
  p.doc = doc;
  p.type = VMFER_PARAM_STRING;
  p.default_string = def;
  return p;
}

vmfer_param_desc_t choice_param(const char *name, const char *def,
                                const char *const *choices, uint32_t n,
                                const char *doc) {
  vmfer_param_desc_t p{};
  p.name = name;
  p.doc = doc;
  p.type = VMFER_PARAM_CHOICE;
  p.default_string = def;
  p.choices = choices;
  p.choice_count = n;
  return p;
}

const char *const kProgressChoices[] = {"auto", "line", "plain", "off"};
const char *const kHerChoices[] = {"off", "future"};

const std::vector<std::string> kSections = {
    "run", "replay", "env", "algorithm", "critic_sampler", "actor_sampler"};
const std::vector<std::string> kTopLevel = {
    "plugin_paths",   "run",          "replay", "env", "algorithm",
    "critic_sampler", "actor_sampler"};

std::string type_name(const toml::node &n) {
  if (n.is_table()) return "a table";
  if (n.is_array()) return "an array";
  if (n.is_string()) return "a string";
  if (n.is_integer()) return "an integer";
  if (n.is_floating_point()) return "a float";
  if (n.is_boolean()) return "a bool";
  return "a date or time";
}

}  // namespace

const std::vector<vmfer_param_desc_t> &run_schema() {
  static const std::vector<vmfer_param_desc_t> s = {
      int_param("seed", 0, at_least(0),
                "seed of every random generator of the run"),
      int_param("steps", 10000, at_least(1), "environment steps of training"),
      int_param("warmup_steps", 1000, at_least(0),
                "initial steps with uniformly random actions and no updates"),
      int_param("updates_per_step", 0, in_range(0, 10000),
                "critic updates per environment step; 0 = the algorithm's own "
                "(1 for TD3/SAC, G for REDQ)"),
      int_param("batch_size", 256, in_range(1, 65536),
                "transitions per minibatch"),
      int_param("eval_every", 1000, at_least(0),
                "environment steps between evaluations; 0 = only at the end"),
      int_param("eval_episodes", 10, in_range(0, 100000),
                "episodes per evaluation (deterministic policy); 0 = none"),
      int_param("log_every", 1000, at_least(1),
                "environment steps between rows of train.csv"),
      int_param("checkpoint_every", 25000, at_least(0),
                "environment steps between checkpoints; 0 = only at the end "
                "and when interrupted"),
      int_param("threads", 1, in_range(1, 256),
                "compute threads an algorithm may use (td3, sac and redq: "
                "the critics side by side; results do not depend on it)"),
      string_param("out", "",
                   "run folder; \"\" = runs/<time>-<env>-<algorithm>-s<seed>"),
      choice_param("progress", "auto", kProgressChoices, 4,
                   "stderr progress: auto (a live line on a terminal, plain "
                   "lines otherwise), line, plain or off"),
  };
  return s;
}

const std::vector<vmfer_param_desc_t> &replay_schema() {
  static const std::vector<vmfer_param_desc_t> s = {
      int_param("capacity", 1000000, in_range(1, 1e10),
                "transitions the replay ring holds before it overwrites"),
      choice_param("her", "off", kHerChoices, 2,
                   "hindsight relabelling of goal tasks: off, or future "
                   "(a goal achieved later in the same episode)"),
      float_param("her_k", 4.0, at_least(0.0),
                  "relabelled goals per real goal; relabel probability "
                  "1 - 1/(1 + her_k)"),
  };
  return s;
}

Document load_document(const std::optional<std::string> &path,
                       const std::vector<std::string> &overrides) {
  Document doc;
  try {
    if (path) {
      std::error_code ec;
      if (fs::is_directory(*path, ec))
        throw ConfigError(*path +
                          ": is a folder, not a configuration file (to "
                          "continue a run in it: vmfer train --resume " +
                          *path + ")");
      if (!fs::exists(*path, ec))
        throw ConfigError(*path + ": no such configuration file");
      if (!fs::is_regular_file(*path, ec))
        throw ConfigError(*path +
                          ": is not a regular file (a configuration "
                          "is a TOML file)");
      doc.source = *path;
      doc.base_dir = fs::absolute(*path).parent_path().string();
      doc.table = toml::parse_file(*path);
    } else {
      doc.source = "(built-in default)";
      doc.base_dir = fs::current_path().string();
      doc.table =
          toml::parse(kDefaultConfig, std::string("(built-in default)"));
    }
  } catch (const toml::parse_error &e) {
    const auto &src = e.source();
    throw ConfigError((src.path ? *src.path : doc.source) + ":" +
                      std::to_string(src.begin.line) + ":" +
                      std::to_string(src.begin.column) +
                      ": TOML syntax error: " + std::string(e.description()));
  }
  apply_overrides(doc, overrides);
  return doc;
}

Document parse_document(std::string_view text, const std::string &source,
                        const std::vector<std::string> &overrides) {
  Document doc;
  doc.source = source;
  doc.base_dir = fs::current_path().string();
  try {
    doc.table = toml::parse(text, source);
  } catch (const toml::parse_error &e) {
    const auto &src = e.source();
    throw ConfigError(source + ":" + std::to_string(src.begin.line) + ":" +
                      std::to_string(src.begin.column) +
                      ": TOML syntax error: " + std::string(e.description()));
  }
  apply_overrides(doc, overrides);
  return doc;
}

void apply_overrides(Document &doc, const std::vector<std::string> &overrides) {
  for (const std::string &text : overrides) {
    const std::string label = "--set " + text;
    const std::size_t eq = text.find('=');
    if (eq == std::string::npos || eq == 0)
      throw ConfigError(label + ": expected table.key=value");
    const auto trim = [](std::string t) {
      const auto b = t.find_first_not_of(" \t");
      const auto e = t.find_last_not_of(" \t");
      return b == std::string::npos ? std::string() : t.substr(b, e - b + 1);
    };
    const std::string path_text = trim(text.substr(0, eq));
    const std::string value_text = trim(text.substr(eq + 1));
    std::string table_name, key = path_text;
    if (const std::size_t dot = path_text.find('.'); dot != std::string::npos) {
      table_name = path_text.substr(0, dot);
      key = path_text.substr(dot + 1);
    }
    if (key.empty() || key.find('.') != std::string::npos)
      throw ConfigError(label + ": expected table.key=value");
    if (table_name.empty() &&
        std::find(kSections.begin(), kSections.end(), key) != kSections.end())
      throw ConfigError(label + ": '" + key +
                        "' is a table; set one of its keys, e.g. --set " + key +
                        "." +
                        (key == "run"      ? "steps=100000"
                         : key == "replay" ? "capacity=100000"
                                           : "plugin=<id>"));
    if (table_name.empty() ? key != "plugin_paths"
                           : std::find(kSections.begin(), kSections.end(),
                                       table_name) == kSections.end())
      throw ConfigError(
          label + ": unknown table '" +
          (table_name.empty() ? key : table_name) + "'" +
          did_you_mean(table_name.empty() ? key : table_name, kTopLevel) +
          "; tables: " + join(kSections, ", "));
    // The value in TOML syntax; anything that does not parse is a string.
    toml::table parsed;
    try {
      parsed = toml::parse("v = " + value_text, label);
    } catch (const toml::parse_error &) {
      // Digits that TOML refuses are an integer out of range, not a string.
      const std::string digits =
          value_text.substr(!value_text.empty() &&
                            (value_text[0] == '-' || value_text[0] == '+'));
      if (!digits.empty() &&
          digits.find_first_not_of("0123456789_") == std::string::npos)
        throw ConfigError(label + ": " + value_text +
                          " does not fit in a 64-bit integer");
      parsed = toml::parse("v = \"\"", label);
      parsed.insert_or_assign("v", value_text);
    }
    toml::node &value = *parsed.get("v");
    toml::table *target = &doc.table;
    if (!table_name.empty()) {
      toml::node *t = doc.table.get(table_name);
      if (t && !t->is_table())
        throw ConfigError(label + ": '" + table_name + "' is not a table");
      if (!t) {
        doc.table.insert(table_name, toml::table{});
        t = doc.table.get(table_name);
      }
      target = t->as_table();
    }
    // Keep the --set text as the key's source, for messages.
    toml::source_region region = parsed.begin()->first.source();
    auto inserted = target->insert_or_assign(toml::key(key, std::move(region)),
                                             std::move(value));
    remember_source(inserted.first->second, label);
  }
}

std::vector<std::string> plugin_paths(const Document &doc) {
  std::vector<std::string> out;
  const toml::node *node = doc.table.get("plugin_paths");
  if (!node) return out;
  const toml::array *arr = node->as_array();
  if (!arr)
    throw ConfigError(where(*node) +
                      ": plugin_paths: expected an array of strings");
  for (const auto &item : *arr) {
    if (!item.is_string())
      throw ConfigError(where(item) +
                        ": plugin_paths: expected an array of strings");
    fs::path p = item.as_string()->get();
    if (p.is_relative()) p = fs::path(doc.base_dir) / p;
    out.push_back(p.lexically_normal().string());
  }
  return out;
}

namespace {

Part resolve_part(const Document &doc, const PluginSet &plugins,
                  const std::string &section, Kind kind, const char *fallback) {
  Part part;
  part.section = section;
  const toml::node *node = doc.table.get(section);
  const toml::table *table = node ? node->as_table() : nullptr;
  if (node && !table)
    throw ConfigError(where(*node) + ": '" + section + "' must be a table ([" +
                      section + "])");
  const toml::node *id_node = table ? table->get("plugin") : nullptr;
  if (!id_node) {
    if (!fallback)
      throw ConfigError(doc.source + ": [" + section +
                        "] needs a plugin = \"<id>\" key; available " +
                        kind_name(kind) +
                        " plugins: " + join(plugins.ids(kind), ", "));
    part.plugin_id = fallback;
  } else {
    if (!id_node->is_string())
      throw ConfigError(where(*id_node) + ": [" + section +
                        "] plugin: expected a string, got " +
                        type_name(*id_node));
    part.plugin_id = id_node->as_string()->get();
  }
  const bool same_ok = section == "actor_sampler";
  if (same_ok && part.plugin_id == "same") {
    if (table)
      for (const auto &[k, v] : *table)
        if (k.str() != "plugin")
          throw ConfigError(where(k) + ": [actor_sampler] '" +
                            std::string(k.str()) +
                            "' has no meaning with plugin = \"same\" (the "
                            "actor reuses the critic batch)");
    return part;
  }
  part.plugin = plugins.find(kind, part.plugin_id);
  if (!part.plugin) {
    std::vector<std::string> ids = plugins.ids(kind);
    if (same_ok) ids.insert(ids.begin(), "same");
    const std::string at = id_node ? where(*id_node) : doc.source;
    std::string other;  // the id names a plugin of another kind
    for (Kind k : {Kind::Env, Kind::Algorithm, Kind::Sampler})
      if (k != kind && plugins.find(k, part.plugin_id))
        other = std::string("; '") + part.plugin_id + "' is " +
                (k == Kind::Sampler ? "a " : "an ") + kind_name(k) +
                " plugin, not " + (kind == Kind::Sampler ? "a " : "an ") +
                kind_name(kind);
    throw ConfigError(
        at + ": [" + section + "] unknown " + kind_name(kind) + " plugin '" +
        part.plugin_id + "'" + other +
        "; available: " + (ids.empty() ? "(none)" : join(ids, ", ")) +
        did_you_mean(part.plugin_id, ids));
  }
  const vmfer_plugin_desc_t *d = part.plugin->desc;
  part.params = resolve_params(
      d->params, d->param_count, table, section,
      std::string(kind_name(kind)) + " '" + part.plugin_id + "'", {"plugin"});
  return part;
}

}  // namespace

Config resolve(const Document &doc, const PluginSet &plugins) {
  for (const auto &[key, node] : doc.table) {
    const std::string k(key.str());
    if (std::find(kTopLevel.begin(), kTopLevel.end(), k) == kTopLevel.end())
      throw ConfigError(where(key) + ": unknown table or key '" + k + "'" +
                        (closest(k, kTopLevel).empty()
                             ? "; valid: " + join(kTopLevel, ", ")
                             : did_you_mean(k, kTopLevel)));
  }
  Config c;
  c.source = doc.source;
  c.plugin_paths = plugin_paths(doc);
  auto host_table = [&](const std::string &name,
                        const std::vector<vmfer_param_desc_t> &schema) {
    const toml::node *n = doc.table.get(name);
    if (n && !n->is_table())
      throw ConfigError(where(*n) + ": '" + name + "' must be a table");
    return resolve_params(schema.data(), static_cast<uint32_t>(schema.size()),
                          n ? n->as_table() : nullptr, name, "the host", {});
  };
  c.run = host_table("run", run_schema());
  c.replay = host_table("replay", replay_schema());
  c.env = resolve_part(doc, plugins, "env", Kind::Env, nullptr);
  c.algorithm =
      resolve_part(doc, plugins, "algorithm", Kind::Algorithm, nullptr);
  c.critic_sampler =
      resolve_part(doc, plugins, "critic_sampler", Kind::Sampler, "uniform");
  c.actor_sampler =
      resolve_part(doc, plugins, "actor_sampler", Kind::Sampler, "same");
  return c;
}

toml::table Config::to_toml() const {
  toml::table t;
  toml::array paths;
  for (const auto &p : plugin_paths) paths.push_back(p);
  t.insert("plugin_paths", std::move(paths));
  toml::table run_t, replay_t;
  run.to_toml(run_t);
  replay.to_toml(replay_t);
  t.insert("run", std::move(run_t));
  t.insert("replay", std::move(replay_t));
  for (const Part *p : {&env, &algorithm, &critic_sampler, &actor_sampler}) {
    toml::table pt;
    pt.insert("plugin", p->plugin_id);
    p->params.to_toml(pt);
    t.insert(p->section, std::move(pt));
  }
  return t;
}

}  // namespace vmfer::host
