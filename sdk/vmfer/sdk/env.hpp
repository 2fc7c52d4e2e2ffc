// vmfer/sdk/env.hpp -- the C++ base class of an environment plugin: Env, its
// spec (EnvSpec) and what its constructor gets (EnvContext).
//
// Read by authors of environments. A class derives from Env, has a static
// descriptor() and a constructor from an EnvContext, and overrides spec(),
// reset() and step(); the rest has defaults (save()/load() and the goal and
// render members throw Unsupported, extension() returns nullptr). The C
// tables are made from the class by glue/env_glue.hpp; the library is
// exported with VMFER_PLUGIN_LIBRARY (<vmfer/sdk/plugin.hpp>).
//
// Extensions. The SDK offers vmfer.env.goal/1 itself when spec().goal_dim > 0
// (from goals(), compute_reward() and is_success()) and vmfer.env.render/1
// when has_render() is true; those two ids are answered by the SDK first.
// Every other id goes to extension(), so an environment offers an extension
// of its own without any change to the SDK: return a static table of C
// functions for its id, whose functions turn the C instance back into the
// object with vmfer::sdk::object_of() (glue/env_glue.hpp):
//
//   struct org_example_wind_t {
//     int32_t (*set)(const vmfer_env_t *env, float speed);
//   };
//   class Windy : public vmfer::sdk::Env {
//     static int32_t set(const vmfer_env_t *env, float speed) {
//       static_cast<Windy &>(vmfer::sdk::object_of(env)).wind_ = speed;
//       return VMFER_OK;
//     }
//     const void *extension(const char *id) const override {
//       static const org_example_wind_t table = {&set};
//       return std::strcmp(id, "org.example.wind/1") == 0 ? &table : nullptr;
//     }
//     ...
//   };
//
// and name the id in the descriptor's offers. Such functions are C entry
// points: catch every exception inside them (the SDK's barrier covers only
// its own tables). An exception from extension() itself reads as nullptr.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <vmfer/env.h>
#include <vmfer/ext/env-goal.h>
#include <vmfer/ext/env-render.h>

#include "error.hpp"
#include "host.hpp"
#include "params.hpp"
#include "state.hpp"

namespace vmfer::sdk {

/// The C++ form of vmfer_env_spec_t.
struct EnvSpec {
  uint32_t obs_dim = 0;
  uint32_t action_dim = 0;
  uint32_t goal_dim = 0;
  uint32_t max_episode_steps = 0;
  std::vector<float> action_low;
  std::vector<float> action_high;
};

struct EnvContext {
  Params params;
  Host host;
  std::string library_path;  ///< the plugin library's file
};

class Env {
 public:
  virtual ~Env() = default;
  /// Called once after construction; the result is cached.
  virtual EnvSpec spec() const = 0;
  virtual void reset(uint64_t seed, float *obs_out) = 0;
  virtual vmfer_step_result_t step(const float *action, float *obs_out) = 0;
  virtual void save(StateWriter &) const {
    throw Unsupported("this environment cannot save its state");
  }
  virtual void load(StateReader &) {
    throw Unsupported("this environment cannot load a state");
  }
  /// Goal extension: override all three and set spec().goal_dim > 0.
  virtual void goals(float * /*achieved*/, float * /*desired*/) const {
    throw Unsupported("not a goal-conditioned environment");
  }
  virtual void compute_reward(uint32_t /*n*/, const float * /*achieved*/,
                              const float * /*desired*/,
                              float * /*reward_out*/) const {
    throw Unsupported("not a goal-conditioned environment");
  }
  virtual void is_success(uint32_t /*n*/, const float * /*achieved*/,
                          const float * /*desired*/,
                          float * /*success_out*/) const {
    throw Unsupported("not a goal-conditioned environment");
  }
  /// Render extension (vmfer.env.render/1): return true from has_render()
  /// and override render_info() and render(). The SDK checks the size and
  /// the buffer before render() is called.
  virtual bool has_render() const { return false; }
  virtual vmfer_env_render_info_t render_info() const {
    throw Unsupported("this environment cannot render");
  }
  virtual void render(uint32_t /*width*/, uint32_t /*height*/,
                      uint8_t * /*rgb_out*/) {
    throw Unsupported("this environment cannot render");
  }
  /// Any other extension by id (the goal and render ids are the SDK's, see
  /// the top of this file); nullptr when unsupported. A table's functions
  /// get the C instance; object_of() gives back this object.
  virtual const void *extension(const char * /*id*/) const { return nullptr; }
};

}  // namespace vmfer::sdk
