// The sweep file: its axes crossed into runs, each with a name and its
// `--set` overrides, and every run's configuration resolved up front
// (file.cpp describes the format).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <toml++/toml.h>

namespace vmfer::host::sweep {

/// One `--set table.key=value` of a run, with where the sweep file set it.
struct Override {
  std::string text;   ///< "table.key=value" as passed to `vmfer train --set`
  std::string where;  ///< "sweep.toml:12:3" (for messages)
};

/// One run of the grid: one value of every axis.
struct RunSpec {
  std::string name;            ///< folder name, unique in the sweep
  std::string base;            ///< absolute config path; "" = built-in default
  std::string base_shown;      ///< the config path as shown to the user
  std::vector<Override> sets;  ///< the sweep's `set`, then each axis's
  std::size_t common = 0;      ///< sets[0, common) are the sweep's `set`
};

struct SweepFile {
  std::string path;               ///< as given
  std::string out;                ///< `out` of the file ("" = not given)
  std::vector<std::string> axes;  ///< axis names, outermost first
  std::vector<RunSpec> runs;      ///< the cross product, in order
};

/// Reads and checks the sweep file. Throws ConfigError naming file, line,
/// column and key.
SweepFile read_sweep_file(const std::string &path);

/// The same for the text of a sweep file named `path` (configuration files
/// it names are still looked for on disk, relative to path's folder).
SweepFile parse_sweep_file(const std::string &text, const std::string &path);

/// The overrides the sweep gives every run, before (threads) and after
/// (progress) the sweep file's own.
std::vector<std::string> host_sets_before();
std::vector<std::string> host_sets_after();

/// Every `--set` of a run, host overrides included, in order.
std::vector<std::string> all_sets(const RunSpec &run);

/// Resolves every run's configuration in-process (load_document + resolve),
/// as `vmfer train` would. Returns the resolved configurations (to_toml())
/// or throws ConfigError listing the distinct errors with the sweep file's
/// positions.
std::vector<toml::table> validate_runs(const SweepFile &sweep);

/// A TOML value as TOML writes it (strings quoted).
std::string plain_text(const toml::node &n);

}  // namespace vmfer::host::sweep
