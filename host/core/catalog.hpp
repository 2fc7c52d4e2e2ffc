// `vmfer plugins` and `vmfer describe`: the plugins the loader finds (kind,
// id, version, library, offered and needed features, then the folders
// searched) and the parameters of one plugin or of a host table (run,
// replay). Part of the core: every command that loads plugins prints the
// loader's refusals the same way.
#pragma once

#include <string>
#include <vector>

#include "core/loader.hpp"

namespace vmfer::host {

/// Prints each library the loader refused ("vmfer: refused ...") to stderr.
void print_refusals(const PluginSet &plugins);

/// `vmfer plugins [--path P ...]`: prints every plugin found. Returns 0.
int plugins_command(const std::vector<std::string> &paths);

/// `vmfer describe ID [--path P ...]`: prints the parameters of the plugin
/// `id`, or of the host table run or replay. Returns 0; throws ConfigError
/// naming the closest id when there is none.
int describe_command(const std::string &id,
                     const std::vector<std::string> &paths);

}  // namespace vmfer::host
