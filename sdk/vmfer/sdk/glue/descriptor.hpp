// vmfer/sdk/glue/descriptor.hpp -- the C view (vmfer_plugin_desc_t,
// vmfer/plugin.h) of a plugin class's Descriptor (vmfer/sdk/params.hpp),
// kept alive beside it for as long as the library is initialised.
//
// Read by whoever changes the SDK's C glue; plugin authors write a
// Descriptor and never see this.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include <vmfer/params.h>
#include <vmfer/plugin.h>

#include "../params.hpp"

namespace vmfer::sdk {

namespace detail {

/// A descriptor with the C views of its strings kept alive beside it.
struct DescStorage {
  Descriptor cpp;
  std::vector<vmfer_param_desc_t> params;
  std::vector<std::vector<const char *>> choices;
  std::vector<const char *> offers, needs;
  vmfer_plugin_desc_t c{};

  explicit DescStorage(Descriptor d) : cpp(std::move(d)) {
    choices.resize(cpp.params.size());
    for (std::size_t i = 0; i < cpp.params.size(); ++i) {
      const Param &p = cpp.params[i];
      for (const auto &s : p.choices) choices[i].push_back(s.c_str());
      vmfer_param_desc_t c_param{};
      c_param.name = p.name.c_str();
      c_param.doc = p.doc.c_str();
      c_param.type = p.type;
      c_param.flags = p.flags;
      c_param.default_int = p.default_int;
      c_param.default_float = p.default_float;
      const bool has_string =
          p.type == VMFER_PARAM_STRING || p.type == VMFER_PARAM_CHOICE;
      c_param.default_string = has_string ? p.default_string.c_str() : nullptr;
      c_param.min = p.min;
      c_param.max = p.max;
      c_param.choices = choices[i].empty() ? nullptr : choices[i].data();
      c_param.choice_count = static_cast<uint32_t>(choices[i].size());
      c_param.default_list =
          p.default_list.empty() ? nullptr : p.default_list.data();
      c_param.default_list_count = static_cast<uint32_t>(p.default_list.size());
      params.push_back(c_param);
    }
    c.id = cpp.id.c_str();
    c.name = cpp.name.c_str();
    c.version = cpp.version.c_str();
    c.description = cpp.description.c_str();
    c.params = params.empty() ? nullptr : params.data();
    c.param_count = static_cast<uint32_t>(params.size());
    for (const auto &s : cpp.offers) offers.push_back(s.c_str());
    for (const auto &s : cpp.needs) needs.push_back(s.c_str());
    c.offers = offers.empty() ? nullptr : offers.data();
    c.offer_count = static_cast<uint32_t>(offers.size());
    c.needs = needs.empty() ? nullptr : needs.data();
    c.need_count = static_cast<uint32_t>(needs.size());
  }
};

}  // namespace detail

}  // namespace vmfer::sdk
