// vmfer/sdk/glue/env_glue.hpp -- the C table of an environment instance
// (vmfer_env_t, vmfer/env.h) made from an Env object (vmfer/sdk/env.hpp):
// argument checks, the exception barrier, the cached spec, the goal and
// render extensions, and object_of() for a plugin's own extension tables.
//
// Read by whoever changes the SDK's C glue, and by authors of environments
// who want to know what the SDK checks before their code runs.
#pragma once

#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <utility>

#include <vmfer/env.h>
#include <vmfer/ext/env-goal.h>
#include <vmfer/ext/env-render.h>

#include "../env.hpp"
#include "../error.hpp"
#include "../state.hpp"
#include "barrier.hpp"

namespace vmfer::sdk {

namespace detail {

struct EnvInstance {
  vmfer_env_t c{};
  std::unique_ptr<Env> obj;
  EnvSpec spec_cpp;
  vmfer_env_spec_t spec{};
  bool renders = false;
  vmfer_env_render_info_t rinfo{};
  std::string error;

  static EnvInstance &of(const vmfer_env_t *self) {
    return *static_cast<EnvInstance *>(self->plugin_data);
  }
  static const vmfer_env_spec_t *spec_fn(const vmfer_env_t *self) {
    return &of(self).spec;
  }
  static const char *last_error(const vmfer_env_t *self) {
    return of(self).error.c_str();
  }
  static int32_t reset(const vmfer_env_t *self, uint64_t seed, float *obs) {
    auto &in = of(self);
    return barrier(in.error, [&] {
      require(obs != nullptr, "reset: obs_out is NULL");
      in.obj->reset(seed, obs);
    });
  }
  static int32_t step(const vmfer_env_t *self, const float *action, float *obs,
                      vmfer_step_result_t *result) {
    auto &in = of(self);
    return barrier(in.error, [&] {
      require(action && obs && result, "step: NULL argument");
      require_finite(action, in.spec.action_dim, "step: action");
      *result = in.obj->step(action, obs);
    });
  }
  static int32_t goals(const vmfer_env_t *self, float *achieved,
                       float *desired) {
    auto &in = of(self);
    return barrier(in.error, [&] {
      require(achieved && desired, "goals: NULL argument");
      in.obj->goals(achieved, desired);
    });
  }
  static int32_t compute_reward(const vmfer_env_t *self, uint32_t n,
                                const float *achieved, const float *desired,
                                float *reward, char *error,
                                uint32_t error_size) {
    // Thread-safe by contract: errors go to the caller's buffer, never to
    // the instance's last_error().
    std::string local;
    const int32_t st = barrier(local, [&] {
      require(n == 0 || (achieved && desired && reward),
              "compute_reward: NULL argument");
      of(self).obj->compute_reward(n, achieved, desired, reward);
    });
    if (st != VMFER_OK) copy_error(local, error, error_size);
    return st;
  }
  static int32_t is_success(const vmfer_env_t *self, uint32_t n,
                            const float *achieved, const float *desired,
                            float *success, char *error, uint32_t error_size) {
    std::string local;
    const int32_t st = barrier(local, [&] {
      require(n == 0 || (achieved && desired && success),
              "is_success: NULL argument");
      of(self).obj->is_success(n, achieved, desired, success);
    });
    if (st != VMFER_OK) copy_error(local, error, error_size);
    return st;
  }
  static const vmfer_env_render_info_t *render_info(const vmfer_env_t *self) {
    return &of(self).rinfo;
  }
  static int32_t render(const vmfer_env_t *self, uint32_t width,
                        uint32_t height, uint8_t *rgb) {
    auto &in = of(self);
    return barrier(in.error, [&] {
      require(rgb != nullptr, "render: rgb_out is NULL");
      const vmfer_env_render_info_t &ri = in.rinfo;
      if (width < 1 || height < 1 || width > ri.max_width ||
          height > ri.max_height)
        throw InvalidArgument(
            "render: a frame of " + std::to_string(width) + "x" +
            std::to_string(height) + " pixels; this environment draws 1x1 to " +
            std::to_string(ri.max_width) + "x" + std::to_string(ri.max_height));
      in.obj->render(width, height, rgb);
    });
  }
  static const void *get_extension(const vmfer_env_t *self, const char *id) {
    static const vmfer_env_goal_t goal_table = {&goals, &compute_reward,
                                                &is_success};
    static const vmfer_env_render_t render_table = {&render_info, &render};
    auto &in = of(self);
    if (!id) return nullptr;
    if (std::strcmp(id, VMFER_EXT_ENV_GOAL) == 0)
      return in.spec.goal_dim > 0 ? &goal_table : nullptr;
    if (std::strcmp(id, VMFER_EXT_ENV_RENDER) == 0)
      return in.renders ? &render_table : nullptr;
    try {
      return in.obj->extension(id);
    } catch (...) {
      return nullptr;
    }
  }
  static int32_t save(const vmfer_env_t *self, const vmfer_ostream_t *out) {
    auto &in = of(self);
    return barrier(in.error, [&] {
      StateWriter w(out);
      in.obj->save(w);
    });
  }
  static int32_t load(const vmfer_env_t *self, const vmfer_istream_t *is) {
    auto &in = of(self);
    return barrier(in.error, [&] {
      StateReader r(is);
      in.obj->load(r);
    });
  }
  static void destroy(const vmfer_env_t *self) { delete &of(self); }

  explicit EnvInstance(std::unique_ptr<Env> o) : obj(std::move(o)) {
    spec_cpp = obj->spec();
    require(spec_cpp.obs_dim > 0 && spec_cpp.action_dim > 0,
            "environment spec has an empty observation or action");
    require(spec_cpp.action_low.size() == spec_cpp.action_dim &&
                spec_cpp.action_high.size() == spec_cpp.action_dim,
            "environment spec: action bounds do not match action_dim");
    spec = {spec_cpp.obs_dim,           spec_cpp.action_dim,
            spec_cpp.goal_dim,          spec_cpp.max_episode_steps,
            spec_cpp.action_low.data(), spec_cpp.action_high.data()};
    renders = obj->has_render();
    if (renders) {
      rinfo = obj->render_info();
      const vmfer_env_render_info_t &ri = rinfo;
      require(ri.step_seconds > 0 && ri.step_seconds < 1e300 &&
                  ri.default_width >= 1 && ri.default_height >= 1 &&
                  ri.default_width <= ri.max_width &&
                  ri.default_height <= ri.max_height,
              "environment render info: step_seconds must be finite and > 0, "
              "the default size between 1 and the maximum");
    }
    c = {this,           &spec_fn, &last_error, &reset,  &step,
         &get_extension, &save,    &load,       &destroy};
  }
};

}  // namespace detail

/// The C++ object behind a C instance that this library created (for the
/// functions of a plugin's own extension tables).
inline Env &object_of(const vmfer_env_t *env) {
  return *detail::EnvInstance::of(env).obj;
}

}  // namespace vmfer::sdk
