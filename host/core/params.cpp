#include "core/params.hpp"

#include <cmath>
#include <cstring>
#include <sstream>
#include <unordered_map>

#include "core/errors.hpp"
#include "core/text.hpp"

namespace vmfer::host {

namespace {

const ParamValue *lookup(const vmfer_params_t *r, const char *name,
                         int32_t type) {
  if (!name) return nullptr;
  const auto *self = static_cast<const ResolvedParams *>(r->ctx);
  const ParamValue *v = self->get(name);
  if (!v) return nullptr;
  const bool stringy = type == VMFER_PARAM_STRING;
  if (stringy ? (v->type != VMFER_PARAM_STRING && v->type != VMFER_PARAM_CHOICE)
              : v->type != type)
    return nullptr;
  return v;
}

int32_t get_bool(const vmfer_params_t *r, const char *name, int32_t *out) {
  const ParamValue *v = lookup(r, name, VMFER_PARAM_BOOL);
  if (!v || !out) return VMFER_ERROR_INVALID_ARGUMENT;
  *out = v->i ? 1 : 0;
  return VMFER_OK;
}
int32_t get_int(const vmfer_params_t *r, const char *name, int64_t *out) {
  const ParamValue *v = lookup(r, name, VMFER_PARAM_INT);
  if (!v || !out) return VMFER_ERROR_INVALID_ARGUMENT;
  *out = v->i;
  return VMFER_OK;
}
int32_t get_float(const vmfer_params_t *r, const char *name, double *out) {
  const ParamValue *v = lookup(r, name, VMFER_PARAM_FLOAT);
  if (!v || !out) return VMFER_ERROR_INVALID_ARGUMENT;
  *out = v->f;
  return VMFER_OK;
}
int32_t get_string(const vmfer_params_t *r, const char *name,
                   const char **out) {
  const ParamValue *v = lookup(r, name, VMFER_PARAM_STRING);
  if (!v || !out) return VMFER_ERROR_INVALID_ARGUMENT;
  *out = v->s.c_str();
  return VMFER_OK;
}

int32_t get_int_list(const vmfer_params_t *r, const char *name,
                     const int64_t **out, uint32_t *count) {
  const ParamValue *v = lookup(r, name, VMFER_PARAM_INT_LIST);
  if (!v || !out || !count) return VMFER_ERROR_INVALID_ARGUMENT;
  *out = v->list.empty() ? nullptr : v->list.data();
  *count = static_cast<uint32_t>(v->list.size());
  return VMFER_OK;
}

std::string type_of(const toml::node &n) {
  switch (n.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a float";
    case toml::node_type::boolean:
      return "a bool";
    default:
      return "a date or time";
  }
}

std::string number(double x) {
  std::ostringstream o;
  o.precision(15);
  o << x;
  return o.str();
}

std::string range_text(const vmfer_param_desc_t &p) {
  const bool lo = p.flags & VMFER_PARAM_HAS_MIN,
             hi = p.flags & VMFER_PARAM_HAS_MAX;
  if (lo && hi) return " in [" + number(p.min) + ", " + number(p.max) + "]";
  if (lo) return " >= " + number(p.min);
  if (hi) return " <= " + number(p.max);
  return "";
}

}  // namespace

ResolvedParams::ResolvedParams()
    : reader_{this,       &get_bool,   &get_int,
              &get_float, &get_string, &get_int_list} {}
ResolvedParams::ResolvedParams(const ResolvedParams &o)
    : values(o.values), reader_{this,       &get_bool,   &get_int,
                                &get_float, &get_string, &get_int_list} {}
ResolvedParams &ResolvedParams::operator=(const ResolvedParams &o) {
  values = o.values;
  return *this;
}

const ParamValue *ResolvedParams::get(const std::string &name) const {
  for (const auto &v : values)
    if (v.name == name) return &v;
  return nullptr;
}

namespace {
const ParamValue &must(const ResolvedParams &r, const std::string &name) {
  const ParamValue *v = r.get(name);
  if (!v) throw std::logic_error("host reads undeclared parameter " + name);
  return *v;
}
}  // namespace

int64_t ResolvedParams::integer(const std::string &n) const {
  return must(*this, n).i;
}
double ResolvedParams::real(const std::string &n) const {
  return must(*this, n).f;
}
const std::string &ResolvedParams::string(const std::string &n) const {
  return must(*this, n).s;
}

void ResolvedParams::to_toml(toml::table &out) const {
  for (const auto &v : values) {
    switch (v.type) {
      case VMFER_PARAM_BOOL:
        out.insert_or_assign(v.name, v.i != 0);
        break;
      case VMFER_PARAM_INT:
        out.insert_or_assign(v.name, v.i);
        break;
      case VMFER_PARAM_FLOAT:
        out.insert_or_assign(v.name, v.f);
        break;
      case VMFER_PARAM_INT_LIST: {
        toml::array a;
        for (int64_t x : v.list) a.push_back(x);
        out.insert_or_assign(v.name, std::move(a));
        break;
      }
      default:
        out.insert_or_assign(v.name, v.s);
        break;
    }
  }
}

namespace {
/// Sources of nodes that TOML++ cannot carry (values moved in by --set).
std::unordered_map<const toml::node *, std::string> &override_sources() {
  static std::unordered_map<const toml::node *, std::string> m;
  return m;
}
}  // namespace

void remember_source(const toml::node &node, const std::string &label) {
  override_sources()[&node] = label;
}

std::string where(const toml::node &node) {
  const auto &m = override_sources();
  if (auto it = m.find(&node); it != m.end()) return it->second;
  return where(node.source());
}
std::string where(const toml::key &key) { return where(key.source()); }

std::string where(const toml::source_region &src) {
  const std::string path = src.path ? *src.path : std::string("config");
  if (path.rfind("--set", 0) == 0) return path;
  return path + ":" + std::to_string(src.begin.line) + ":" +
         std::to_string(src.begin.column);
}

namespace {
vmfer_param_desc_t ranged_param(const char *name, int32_t type,
                                ParamRange range, const char *doc) {
  vmfer_param_desc_t p{};
  p.name = name;
  p.doc = doc;
  p.type = type;
  p.flags = VMFER_PARAM_HAS_MIN;
  p.min = range.min;
  if (range.max) {
    p.flags |= VMFER_PARAM_HAS_MAX;
    p.max = *range.max;
  }
  return p;
}
}  // namespace

vmfer_param_desc_t int_param(const char *name, int64_t def, ParamRange range,
                             const char *doc) {
  vmfer_param_desc_t p = ranged_param(name, VMFER_PARAM_INT, range, doc);
  p.default_int = def;
  return p;
}

vmfer_param_desc_t float_param(const char *name, double def, ParamRange range,
                               const char *doc) {
  vmfer_param_desc_t p = ranged_param(name, VMFER_PARAM_FLOAT, range, doc);
  p.default_float = def;
  return p;
}

std::string describe_type(const vmfer_param_desc_t &p) {
  switch (p.type) {
    case VMFER_PARAM_BOOL:
      return "bool";
    case VMFER_PARAM_INT:
      return "int" + range_text(p);
    case VMFER_PARAM_FLOAT:
      return "float" + range_text(p);
    case VMFER_PARAM_STRING:
      return "string";
    case VMFER_PARAM_CHOICE: {
      std::vector<std::string> c(p.choices, p.choices + p.choice_count);
      return "one of " + join(c, ", ");
    }
    case VMFER_PARAM_INT_LIST:
      return "list of int" + range_text(p);
  }
  return "?";
}

std::string describe_default(const vmfer_param_desc_t &p) {
  switch (p.type) {
    case VMFER_PARAM_BOOL:
      return p.default_int ? "true" : "false";
    case VMFER_PARAM_INT:
      return std::to_string(p.default_int);
    case VMFER_PARAM_FLOAT:
      return number(p.default_float);
    case VMFER_PARAM_INT_LIST: {
      std::vector<std::string> e;
      for (uint32_t i = 0; i < p.default_list_count; ++i)
        e.push_back(std::to_string(p.default_list[i]));
      return "[" + join(e, ", ") + "]";
    }
    default:
      return std::string("\"") + p.default_string + "\"";
  }
}

namespace {

/// Throws ConfigError for the first key of table that the schema lacks,
/// with the closest valid key.
void reject_unknown_keys(const std::vector<std::string> &names,
                         const toml::table &table, const std::string &section,
                         const std::string &owner,
                         const std::vector<std::string> &ignore) {
  for (const auto &[key, node] : table) {
    const std::string k(key.str());
    if (std::find(ignore.begin(), ignore.end(), k) != ignore.end()) continue;
    if (std::find(names.begin(), names.end(), k) != names.end()) continue;
    std::string msg =
        where(key) + ": [" + section + "] unknown key '" + k + "' for " + owner;
    const std::string c = closest(k, names);
    if (!c.empty())
      msg += "; did you mean '" + c + "'?";
    else if (names.empty())
      msg += ", which takes no parameters";
    else
      msg += "; valid keys: " + join(names, ", ");
    throw ConfigError(msg);
  }
}

/// The schema's default for p.
ParamValue default_value(const vmfer_param_desc_t &p) {
  ParamValue v;
  v.name = p.name;
  v.type = p.type;
  v.i = p.default_int;
  v.f = p.default_float;
  if (p.default_string) v.s = p.default_string;
  if (p.type == VMFER_PARAM_INT_LIST && p.default_list)
    v.list.assign(p.default_list, p.default_list + p.default_list_count);
  return v;
}

/// Whether x lies outside p's bounds (those its flags declare).
bool out_of_range(const vmfer_param_desc_t &p, double x) {
  return ((p.flags & VMFER_PARAM_HAS_MIN) && x < p.min) ||
         ((p.flags & VMFER_PARAM_HAS_MAX) && x > p.max);
}

/// The integers of "256,256", the string form of INT_LIST values that
/// configurations written before the type existed have. prefix starts the
/// message of a malformed text.
std::vector<int64_t> list_from_text(const std::string &text,
                                    const std::string &prefix) {
  std::vector<int64_t> list;
  std::size_t at = 0;
  while (at <= text.size() && !text.empty()) {
    const std::size_t comma = std::min(text.find(',', at), text.size());
    const std::string item = text.substr(at, comma - at);
    std::size_t used = 0;
    long long x = 0;
    try {
      x = std::stoll(item, &used);
    } catch (const std::exception &) {
      used = 0;
    }
    if (used == 0 || item.find_first_not_of(" ", used) != std::string::npos)
      throw ConfigError(prefix + ", got \"" + text +
                        "\" (write a list, e.g. [256, 256])");
    list.push_back(x);
    at = comma + 1;
  }
  return list;
}

/// An INT_LIST value: an array of integers, or the older string form.
std::vector<int64_t> read_int_list(const vmfer_param_desc_t &p,
                                   const toml::node &node,
                                   const std::string &prefix) {
  std::vector<int64_t> list;
  if (const toml::array *a = node.as_array()) {
    for (const toml::node &e : *a) {
      if (!e.is_integer())
        throw ConfigError(prefix + ", got an element that is " + type_of(e));
      list.push_back(e.as_integer()->get());
    }
  } else if (node.is_string()) {
    list = list_from_text(node.as_string()->get(), prefix);
  } else {
    throw ConfigError(prefix + ", got " + type_of(node));
  }
  if (list.size() > VMFER_PARAM_MAX_LIST)
    throw ConfigError(prefix + ", got " + std::to_string(list.size()) +
                      " elements (at most " +
                      std::to_string(VMFER_PARAM_MAX_LIST) + ")");
  for (int64_t x : list)
    if (out_of_range(p, static_cast<double>(x)))
      throw ConfigError(prefix + ", got an element " + std::to_string(x));
  return list;
}

/// Reads the configuration's node for p into v, checked against p's type,
/// range and choices. Throws ConfigError naming where the node is.
void read_value(const vmfer_param_desc_t &p, const toml::node &node,
                const std::string &section, ParamValue &v) {
  const std::string prefix = where(node) + ": [" + section + "] " + p.name +
                             ": expected " + describe_type(p);
  switch (p.type) {
    case VMFER_PARAM_BOOL:
      if (!node.is_boolean())
        throw ConfigError(prefix + ", got " + type_of(node));
      v.i = node.as_boolean()->get() ? 1 : 0;
      break;
    case VMFER_PARAM_INT:
      if (!node.is_integer())
        throw ConfigError(prefix + ", got " + type_of(node));
      v.i = node.as_integer()->get();
      if (out_of_range(p, static_cast<double>(v.i)))
        throw ConfigError(prefix + ", got " + std::to_string(v.i));
      break;
    case VMFER_PARAM_FLOAT:
      if (node.is_integer())
        v.f = static_cast<double>(node.as_integer()->get());
      else if (node.is_floating_point())
        v.f = node.as_floating_point()->get();
      else
        throw ConfigError(prefix + ", got " + type_of(node));
      if (!std::isfinite(v.f) || out_of_range(p, v.f))
        throw ConfigError(prefix + ", got " + number(v.f));
      break;
    case VMFER_PARAM_INT_LIST:
      v.list = read_int_list(p, node, prefix);
      break;
    case VMFER_PARAM_STRING:
    case VMFER_PARAM_CHOICE: {
      if (!node.is_string())
        throw ConfigError(prefix + ", got " + type_of(node));
      v.s = node.as_string()->get();
      if (p.type != VMFER_PARAM_CHOICE) break;
      std::vector<std::string> c(p.choices, p.choices + p.choice_count);
      if (std::find(c.begin(), c.end(), v.s) == c.end())
        throw ConfigError(prefix + ", got \"" + v.s + "\"" +
                          did_you_mean(v.s, c));
      break;
    }
  }
}

}  // namespace

ResolvedParams resolve_params(const vmfer_param_desc_t *schema, uint32_t count,
                              const toml::table *table,
                              const std::string &section,
                              const std::string &owner,
                              const std::vector<std::string> &ignore) {
  std::vector<std::string> names;
  for (uint32_t i = 0; i < count; ++i) names.push_back(schema[i].name);
  if (table) reject_unknown_keys(names, *table, section, owner, ignore);

  ResolvedParams out;
  for (uint32_t i = 0; i < count; ++i) {
    const vmfer_param_desc_t &p = schema[i];
    ParamValue v = default_value(p);
    if (const toml::node *node = table ? table->get(p.name) : nullptr)
      read_value(p, *node, section, v);
    out.values.push_back(std::move(v));
  }
  return out;
}

}  // namespace vmfer::host
