// The plugins the Python package sees: one process-wide set of loaded
// libraries (a library's init() runs once per process, and its instances
// may live as long as Python objects do), searched as the program searches
// (host/core/loader.hpp): the built-in folder, the per-user folder, the
// explicit paths of a call, then VMFER_PLUGIN_PATH.
#pragma once

#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>
#include <vector>

#include "core/loader.hpp"
#include "core/params.hpp"

namespace vmfer::py {

namespace pyb = pybind11;

/// The built-in folder relative to this module's own file (found with
/// dladdr), given to the loader at import.
void set_builtin_dir_from_module();

/// The plugins of the search path with `paths` as explicit paths, in the
/// program's order of precedence. Libraries load once per process.
std::vector<const host::Plugin *> visible_plugins(
    const std::vector<std::string> &paths);

/// The sampler plugin `id` among visible_plugins(paths), or ConfigError
/// with the program's message for an unknown id ("[section] unknown
/// sampler plugin ...").
const host::Plugin &find_sampler(const std::string &id,
                                 const std::vector<std::string> &paths,
                                 const std::string &section, bool same_ok);

/// Keyword arguments checked against a plugin's schema exactly as a TOML
/// table [section] is (core/params.hpp), with the same messages; each value
/// is named in them by its keyword ("alpha=2: [sampler] alpha: ...").
host::ResolvedParams resolve_kwargs(const host::Plugin &plugin,
                                    const pyb::dict &kwargs,
                                    const std::string &section);

/// Adds plugins() and describe() (and the folders and refusals) to the
/// module.
void bind_plugins(pyb::module_ &m);

}  // namespace vmfer::py
