// check/sampler.hpp -- the checks of a sampler plugin (vmfer/sampler.h):
// sampler.cpp the basic contract, sampler_feedback.cpp the feedback after
// varied rounds, sampler_bad_calls.cpp the seeded calls with bad arguments.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "check/host_runner.hpp"
#include "check/suite.hpp"

namespace vmfer::host::check {

/// Every check of one sampler plugin, in order.
void check_sampler(Suite &suite, const Plugin &p, Services &svc,
                   HostRunner &host);

/// The feedback a sampler consumes, of the kinds the checker's stream
/// delivers (every kind this host knows), from arrays the caller owns. The
/// blocks point into this object: a check may change one (e.g. its shape)
/// after make() and before the update.
struct CheckFeedback {
  vmfer_feedback_td_error_t td{};
  vmfer_feedback_action_gradients_t grad{};
  vmfer_feedback_actor_weights_t weight{};
  vmfer_feedback_actor_actions_t action{};
  std::vector<vmfer_feedback_block_t> blocks;

  vmfer_feedback_t make(const std::vector<std::string> &wanted, uint32_t size,
                        const uint64_t *slot, const uint64_t *gen, uint32_t K,
                        uint32_t d, const float *tdp, const float *gp,
                        const float *wp, const float *ap) {
    td = {tdp};
    grad = {K, d, gp};
    weight = {K, 0, wp};
    action = {d, 0, ap};
    blocks.clear();
    for (const std::string &kind : wanted) {
      const void *data = kind == VMFER_FEEDBACK_TD_ERROR
                             ? static_cast<const void *>(&td)
                         : kind == VMFER_FEEDBACK_ACTION_GRADIENTS
                             ? static_cast<const void *>(&grad)
                         : kind == VMFER_FEEDBACK_ACTOR_WEIGHTS
                             ? static_cast<const void *>(&weight)
                             : static_cast<const void *>(&action);
      blocks.push_back({kind.c_str(), data});
    }
    return {size, uint32_t(blocks.size()), slot, gen, blocks.data()};
  }
};

/// The checker's stream: 64 slots, batches of 16, and every feedback kind
/// this host knows, from K = 2 critics and 2-dimensional actions.
struct SamplerCase {
  static constexpr uint32_t K = 2, d = 2, n = 16;
  static constexpr uint64_t cap = 64;
  SamplerCase(Suite &suite, const Plugin &p, const ResolvedParams &params,
              Services &svc);
  SamplerCase(const SamplerCase &) = delete;
  SamplerCase &operator=(const SamplerCase &) = delete;
  Suite &suite;
  const Plugin &p;
  const ResolvedParams &params;
  Services &svc;
  const std::string who;
  const vmfer_feedback_action_gradients_shape_t grad_shape{K, d};
  const vmfer_feedback_actor_weights_shape_t weight_shape{K, 0};
  const vmfer_feedback_actor_actions_shape_t action_shape{d};
  const vmfer_feedback_source_t sources[4];
  const vmfer_sampler_setup_t setup;
};

/// The feedback the sampler consumes (wanted) against the descriptor's
/// needs, then seeded rounds of varied feedback with current and stale
/// slots: stale entries ignored, importance weights in (0, 1].
void check_sampler_feedback(SamplerCase &c,
                            const std::vector<std::string> &wanted);

/// A fixed-seed sequence of calls with bad arguments, each of which the
/// contract refuses; the state must stay unchanged.
void check_sampler_bad_calls(SamplerCase &c);

}  // namespace vmfer::host::check
