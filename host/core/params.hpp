// Parameter values checked against a schema (vmfer/params.h), and the
// vmfer_params_t reader handed to a plugin's create().
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <toml++/toml.h>
#include <vmfer/params.h>
#include <vmfer/status.h>

namespace vmfer::host {

struct ParamValue {
  std::string name;
  int32_t type = VMFER_PARAM_FLOAT;
  int64_t i = 0;              ///< BOOL (0/1) and INT
  double f = 0;               ///< FLOAT
  std::string s;              ///< STRING and CHOICE
  std::vector<int64_t> list;  ///< INT_LIST
};

/// A complete set of values for one schema, defaults filled in.
class ResolvedParams {
 public:
  ResolvedParams();
  ResolvedParams(const ResolvedParams &other);
  ResolvedParams &operator=(const ResolvedParams &other);

  std::vector<ParamValue> values;

  const ParamValue *get(const std::string &name) const;
  /// The value of a parameter the host reads itself; throws logic_error for
  /// a name its schema does not have.
  int64_t integer(const std::string &name) const;
  double real(const std::string &name) const;
  const std::string &string(const std::string &name) const;

  /// The C reader over these values; valid while this object lives.
  const vmfer_params_t *reader() const { return &reader_; }
  /// Adds every value to a TOML table (for the resolved config).
  void to_toml(toml::table &out) const;

 private:
  vmfer_params_t reader_;
};

/// Formats the source position of a node: "file:line:col" or the --set text.
std::string where(const toml::node &node);
std::string where(const toml::key &key);
std::string where(const toml::source_region &region);
/// Records where a node came from when TOML++ cannot (a --set value).
void remember_source(const toml::node &node, const std::string &label);

/// Checks table (may be NULL: all defaults) against the schema and returns
/// the resolved values. Keys in `ignore` (e.g. "plugin") are skipped.
/// Throws ConfigError naming file, line, key and, for an unknown key, the
/// closest valid one. `section` is the table name used in messages.
ResolvedParams resolve_params(const vmfer_param_desc_t *schema, uint32_t count,
                              const toml::table *table,
                              const std::string &section,
                              const std::string &owner,
                              const std::vector<std::string> &ignore);

/// The range of a numeric entry of the host's own schemas (config.cpp): an
/// inclusive minimum and an inclusive maximum, or none (unbounded above).
struct ParamRange {
  double min = 0;
  std::optional<double> max;
};
/// [min, +inf): "int >= min".
inline ParamRange at_least(double min) { return {min, std::nullopt}; }
/// [min, max]: "int in [min, max]"; a range of one value when min == max.
inline ParamRange in_range(double min, double max) { return {min, max}; }

/// Entries of the host's own schemas. The range sets VMFER_PARAM_HAS_MIN
/// and, when it has a maximum, VMFER_PARAM_HAS_MAX; without one, max stays 0
/// and carries no meaning (vmfer/params.h).
vmfer_param_desc_t int_param(const char *name, int64_t def, ParamRange range,
                             const char *doc);
vmfer_param_desc_t float_param(const char *name, double def, ParamRange range,
                               const char *doc);

/// "float in [0, 1]", "int >= 1" (no maximum), "one of a, b", ...
std::string describe_type(const vmfer_param_desc_t &p);
/// The default as the user would write it in TOML.
std::string describe_default(const vmfer_param_desc_t &p);

}  // namespace vmfer::host
