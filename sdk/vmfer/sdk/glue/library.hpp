// vmfer/sdk/glue/library.hpp -- the export of a plugin library: one
// registry of classes per kind, the three factories (vmfer/env.h,
// vmfer/algorithm.h, vmfer/sampler.h), the entry (vmfer/entry.h) and the
// macro VMFER_PLUGIN_LIBRARY(Classes...) that defines the library's
// vmfer_entry symbol.
//
// Read by whoever changes the SDK's C glue; plugin authors use only the
// macro, through <vmfer/sdk/plugin.hpp>.
#pragma once

#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <vmfer/algorithm.h>
#include <vmfer/entry.h>
#include <vmfer/env.h>
#include <vmfer/sampler.h>
#include <vmfer/version.h>

#include "../algorithm.hpp"
#include "../env.hpp"
#include "../error.hpp"
#include "../host.hpp"
#include "../params.hpp"
#include "../sampler.hpp"
#include "algorithm_glue.hpp"
#include "barrier.hpp"
#include "descriptor.hpp"
#include "env_glue.hpp"
#include "sampler_glue.hpp"

namespace vmfer::sdk {

namespace detail {

/// Per kind: the registered classes' descriptors and constructors.
template <class Base>
struct Registry {
  using Maker = void *(*)(const void *setup, const vmfer_params_t *,
                          const vmfer_host_t *);
  struct Item {
    std::unique_ptr<DescStorage> desc;
    Maker make;
  };
  static std::vector<Item> &items() {
    static std::vector<Item> v;
    return v;
  }
  static std::string &library_path() {
    static std::string p;
    return p;
  }
  static uint32_t count() { return static_cast<uint32_t>(items().size()); }
  static const vmfer_plugin_desc_t *descriptor(uint32_t i) {
    return i < items().size() ? &items()[i].desc->c : nullptr;
  }
  static const Item *find(const char *id) {
    if (!id) return nullptr;
    for (const auto &it : items())
      if (it.desc->cpp.id == id) return &it;
    return nullptr;
  }
};

/// Creates via the registry of Base, reporting failure into the host buffer.
template <class Base, class CInstance, class Setup>
int32_t create_instance(const char *plugin_id, const Setup *setup,
                        const vmfer_params_t *params, const vmfer_host_t *host,
                        const CInstance **out, char *error,
                        uint32_t error_size) {
  if (out) *out = nullptr;
  std::string message;
  int32_t status = barrier(message, [&] {
    require(out && params && host, "create: NULL argument");
    const auto *item = Registry<Base>::find(plugin_id);
    if (!item)
      throw InvalidArgument(std::string("no plugin '") +
                            (plugin_id ? plugin_id : "(null)") +
                            "' in this library");
    *out = static_cast<const CInstance *>(item->make(setup, params, host));
  });
  if (status != VMFER_OK) copy_error(message, error, error_size);
  return status;
}

inline const vmfer_env_factory_t env_factory = {
    [](const vmfer_env_factory_t *) { return Registry<Env>::count(); },
    [](const vmfer_env_factory_t *, uint32_t i) {
      return Registry<Env>::descriptor(i);
    },
    [](const vmfer_env_factory_t *, const char *id, const vmfer_params_t *p,
       const vmfer_host_t *h, const vmfer_env_t **out, char *err,
       uint32_t size) {
      return create_instance<Env, vmfer_env_t, void>(id, nullptr, p, h, out,
                                                     err, size);
    }};

inline const vmfer_algorithm_factory_t algorithm_factory = {
    [](const vmfer_algorithm_factory_t *) {
      return Registry<Algorithm>::count();
    },
    [](const vmfer_algorithm_factory_t *, uint32_t i) {
      return Registry<Algorithm>::descriptor(i);
    },
    [](const vmfer_algorithm_factory_t *, const char *id,
       const vmfer_algorithm_setup_t *s, const vmfer_params_t *p,
       const vmfer_host_t *h, const vmfer_algorithm_t **out, char *err,
       uint32_t size) {
      return create_instance<Algorithm, vmfer_algorithm_t>(id, s, p, h, out,
                                                           err, size);
    }};

inline const vmfer_sampler_factory_t sampler_factory = {
    [](const vmfer_sampler_factory_t *) { return Registry<Sampler>::count(); },
    [](const vmfer_sampler_factory_t *, uint32_t i) {
      return Registry<Sampler>::descriptor(i);
    },
    [](const vmfer_sampler_factory_t *, const char *id,
       const vmfer_sampler_setup_t *s, const vmfer_params_t *p,
       const vmfer_host_t *h, const vmfer_sampler_t **out, char *err,
       uint32_t size) {
      return create_instance<Sampler, vmfer_sampler_t>(id, s, p, h, out, err,
                                                       size);
    }};

/// Registers class T with its kind's registry.
template <class T>
void register_class() {
  auto desc = std::make_unique<DescStorage>(T::descriptor());
  if constexpr (std::is_base_of_v<Env, T>) {
    Registry<Env>::items().push_back(
        {std::move(desc),
         [](const void *, const vmfer_params_t *p,
            const vmfer_host_t *h) -> void * {
           EnvContext ctx{Params(p), Host(h), Registry<Env>::library_path()};
           auto *in = new EnvInstance(std::make_unique<T>(ctx));
           return &in->c;
         }});
  } else if constexpr (std::is_base_of_v<Algorithm, T>) {
    Registry<Algorithm>::items().push_back(
        {std::move(desc),
         [](const void *s, const vmfer_params_t *p,
            const vmfer_host_t *h) -> void * {
           require(s != nullptr, "create: setup is NULL");
           AlgorithmContext ctx{
               *static_cast<const vmfer_algorithm_setup_t *>(s), Params(p),
               Host(h)};
           auto *in =
               new AlgorithmInstance(std::make_unique<T>(ctx), ctx.setup);
           return &in->c;
         }});
  } else {
    static_assert(std::is_base_of_v<Sampler, T>,
                  "a plugin class derives from Env, Algorithm or Sampler");
    Registry<Sampler>::items().push_back(
        {std::move(desc),
         [](const void *s, const vmfer_params_t *p,
            const vmfer_host_t *h) -> void * {
           require(s != nullptr, "create: setup is NULL");
           SamplerContext ctx{*static_cast<const vmfer_sampler_setup_t *>(s),
                              Params(p), Host(h)};
           auto *in = new SamplerInstance(std::make_unique<T>(ctx));
           return &in->c;
         }});
  }
}

template <class... Ts>
struct Library {
  static int32_t init(const char *path, char *error, uint32_t size) {
    std::string message;
    const int32_t status = barrier(message, [&] {
      deinit();
      const std::string p = path ? path : "";
      Registry<Env>::library_path() = p;
      Registry<Algorithm>::library_path() = p;
      Registry<Sampler>::library_path() = p;
      (register_class<Ts>(), ...);
    });
    if (status != VMFER_OK) copy_error(message, error, size);
    return status;
  }
  static void deinit() {
    Registry<Env>::items().clear();
    Registry<Algorithm>::items().clear();
    Registry<Sampler>::items().clear();
  }
  static const void *get_factory(const char *id) {
    if (!id) return nullptr;
    if (std::strcmp(id, VMFER_ENV_FACTORY_ID) == 0)
      return Registry<Env>::count() ? &env_factory : nullptr;
    if (std::strcmp(id, VMFER_ALGORITHM_FACTORY_ID) == 0)
      return Registry<Algorithm>::count() ? &algorithm_factory : nullptr;
    if (std::strcmp(id, VMFER_SAMPLER_FACTORY_ID) == 0)
      return Registry<Sampler>::count() ? &sampler_factory : nullptr;
    return nullptr;
  }
  static constexpr vmfer_entry_t entry = {VMFER_ABI_VERSION_INIT, &init,
                                          &deinit, &get_factory};
};

}  // namespace detail

}  // namespace vmfer::sdk

/// Defines the library's entry symbol for the listed plugin classes.
#define VMFER_PLUGIN_LIBRARY(...)                           \
  extern "C" VMFER_EXPORT const vmfer_entry_t vmfer_entry = \
      ::vmfer::sdk::detail::Library<__VA_ARGS__>::entry;
