// check/env.hpp -- the checks of an environment plugin (vmfer/env.h):
// env.cpp the basic contract, env_render.cpp the render extension,
// env_bad_calls.cpp the seeded calls with bad arguments.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "check/host_runner.hpp"
#include "check/suite.hpp"

namespace vmfer::host::check {

/// Every check of one environment plugin, in order.
void check_env(Suite &suite, const Plugin &p, Services &svc, HostRunner &host);

/// One environment instance under check, with the buffers of its calls.
struct EnvCase {
  EnvCase(Suite &suite, const Plugin &p, const ResolvedParams &params,
          Services &svc, EnvHandle &env);
  Suite &suite;
  const Plugin &p;
  const ResolvedParams &params;
  Services &svc;
  const std::string who;
  EnvHandle &env;
  const vmfer_env_t *e;
  const vmfer_env_spec_t spec;
  std::vector<float> a, obs;

  /// Sets a to a smooth action inside the box, changing with t.
  void mid_action(uint64_t t);
  /// A trajectory of up to `steps` steps from reset(seed), mid_action(t) at
  /// step t: observations and rewards concatenated.
  std::vector<double> trajectory(uint64_t seed, uint32_t steps);
};

/// The render extension (vmfer.env.render/1), when the instance has it.
void check_env_render(EnvCase &c, const vmfer_env_render_t &render);

/// A fixed-seed sequence of calls with bad arguments, each of which the
/// contract refuses; after each, the instance must still step.
void check_env_bad_calls(EnvCase &c);

}  // namespace vmfer::host::check
