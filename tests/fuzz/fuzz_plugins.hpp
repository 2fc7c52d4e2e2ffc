// The plugins the configuration fuzzers resolve against: the built-in
// folder given by VMFER_FUZZ_PLUGINS (the Release build's), or none (then
// only the host's own tables are exercised past the plugin lookup).
#pragma once

#include <cstdlib>

#include "core/loader.hpp"

namespace vmfer::fuzz {

inline const host::PluginSet &plugins() {
  static const host::PluginSet *set = [] {
    auto *s = new host::PluginSet;
    s->set_probing(false);  // trusted built-in plugins only
    const char *dir = std::getenv("VMFER_FUZZ_PLUGINS");
    if (dir && *dir) s->add_path(dir);
    return s;
  }();
  return *set;
}

}  // namespace vmfer::fuzz
