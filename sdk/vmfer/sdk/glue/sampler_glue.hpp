// vmfer/sdk/glue/sampler_glue.hpp -- the C table of a sampler instance
// (vmfer_sampler_t, vmfer/sampler.h) made from a Sampler object
// (vmfer/sdk/sampler.hpp): argument checks, the exception barrier, the
// cached feedback kinds, the refresh extension, and object_of() for a
// plugin's own extension tables.
//
// Read by whoever changes the SDK's C glue, and by authors of samplers who
// want to know what the SDK checks before their code runs.
#pragma once

#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <vmfer/ext/sampler-refresh.h>
#include <vmfer/feedback.h>
#include <vmfer/sampler.h>

#include "../error.hpp"
#include "../sampler.hpp"
#include "../state.hpp"
#include "barrier.hpp"

namespace vmfer::sdk {

namespace detail {

struct SamplerInstance {
  vmfer_sampler_t c{};
  std::unique_ptr<Sampler> obj;
  vmfer_sampler_info_t info{};
  std::vector<std::string> kinds;       // what info.feedback points into
  std::vector<const char *> kind_ptrs;  // info.feedback
  uint32_t batches = 1;                 // per actor update
  std::string error;

  static SamplerInstance &of(const vmfer_sampler_t *self) {
    return *static_cast<SamplerInstance *>(self->plugin_data);
  }
  static const vmfer_sampler_info_t *info_fn(const vmfer_sampler_t *self) {
    return &of(self).info;
  }
  static const char *last_error(const vmfer_sampler_t *self) {
    return of(self).error.c_str();
  }
  static int32_t insert(const vmfer_sampler_t *self, uint32_t n,
                        const uint64_t *slot, const uint64_t *generation) {
    auto &in = of(self);
    return barrier(in.error, [&] {
      require(n == 0 || (slot && generation), "insert: NULL argument");
      in.obj->insert(n, slot, generation);
    });
  }
  static int32_t sample(const vmfer_sampler_t *self, uint32_t n,
                        double progress, uint64_t *slot, float *weight) {
    auto &in = of(self);
    return barrier(in.error, [&] {
      require(slot && weight, "sample: NULL argument");
      in.obj->sample(n, progress, slot, weight);
    });
  }
  static int32_t update(const vmfer_sampler_t *self,
                        const vmfer_feedback_t *feedback) {
    auto &in = of(self);
    return barrier(in.error, [&] {
      require(feedback != nullptr, "update: feedback is NULL");
      in.obj->update(*feedback);
    });
  }
  static uint32_t batches_per_draw(const vmfer_sampler_t *self) {
    return of(self).batches;
  }
  static const void *get_extension(const vmfer_sampler_t *self,
                                   const char *id) {
    static const vmfer_sampler_refresh_t refresh_table = {&batches_per_draw};
    if (!id) return nullptr;
    try {
      if (const void *ext = of(self).obj->extension(id)) return ext;
    } catch (...) {
      return nullptr;
    }
    if (std::strcmp(id, VMFER_EXT_SAMPLER_REFRESH) == 0)
      return of(self).batches > 1 ? &refresh_table : nullptr;
    return nullptr;
  }
  static int32_t save(const vmfer_sampler_t *self, const vmfer_ostream_t *out) {
    auto &in = of(self);
    return barrier(in.error, [&] {
      StateWriter w(out);
      in.obj->save(w);
    });
  }
  static int32_t load(const vmfer_sampler_t *self, const vmfer_istream_t *is) {
    auto &in = of(self);
    return barrier(in.error, [&] {
      StateReader r(is);
      in.obj->load(r);
    });
  }
  static void destroy(const vmfer_sampler_t *self) { delete &of(self); }

  explicit SamplerInstance(std::unique_ptr<Sampler> o) : obj(std::move(o)) {
    kinds = obj->feedback();
    for (const std::string &k : kinds) kind_ptrs.push_back(k.c_str());
    info.feedback = kind_ptrs.empty() ? nullptr : kind_ptrs.data();
    info.feedback_count = static_cast<uint32_t>(kind_ptrs.size());
    // vmfer/sampler.h: must be zero; the host refuses an instance whose
    // info() says otherwise.
    info.reserved = 0;
    batches = obj->batches_per_actor_update();
    require(batches >= 1, "sampler: batches_per_actor_update must be >= 1");
    c = {this,    &info_fn,       &last_error, &insert, &sample,
         &update, &get_extension, &save,       &load,   &destroy};
  }
};

}  // namespace detail

/// The C++ object behind a C instance that this library created (for the
/// functions of a plugin's own extension tables).
inline Sampler &object_of(const vmfer_sampler_t *sampler) {
  return *detail::SamplerInstance::of(sampler).obj;
}

}  // namespace vmfer::sdk
