// check/algorithm.hpp -- the checks of an algorithm plugin
// (vmfer/algorithm.h): algorithm.cpp the basic contract,
// algorithm_gradients.cpp the critic values and action gradients,
// algorithm_feedback.cpp the feedback extension, algorithm_bad_calls.cpp
// the seeded calls with bad arguments.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "check/host_runner.hpp"
#include "check/suite.hpp"

namespace vmfer::host::check {

/// Every check of one algorithm plugin, in order.
void check_algorithm(Suite &suite, const Plugin &p, Services &svc,
                     HostRunner &host);

/// One algorithm instance under check and the checker's batch: 16 samples
/// of a 4-dimensional observation and a 2-dimensional action.
struct AlgorithmCase {
  static constexpr uint32_t kObsDim = 4, kActionDim = 2, kBatch = 16;
  static constexpr float kLow[kActionDim] = {-1.0f, -2.0f},
                         kHigh[kActionDim] = {1.0f, 0.5f};
  AlgorithmCase(Suite &suite, const Plugin &p, const ResolvedParams &params,
                Services &svc);
  Suite &suite;
  const Plugin &p;
  const ResolvedParams &params;
  Services &svc;
  const std::string who;
  const vmfer_algorithm_setup_t setup;
  std::vector<float> obs, act, rew, next, term, w;
  std::vector<uint64_t> slots;
  vmfer_batch_t batch;
};

/// The critic values (vmfer/ext/critic-values.h): read-only and repeatable,
/// and the action gradients against their central differences.
void check_algorithm_gradients(AlgorithmCase &c, AlgorithmHandle &alg);

/// The feedback extension: compute() against update_actor(), and
/// update_actor with feedback against update_actor.
void check_algorithm_feedback(AlgorithmCase &c, AlgorithmHandle &alg);

/// A fixed-seed sequence of calls with bad arguments, each of which the
/// contract refuses; after each, the instance must still act.
void check_algorithm_bad_calls(AlgorithmCase &c);

/// Whether the algorithm makes feedback of the kind.
bool makes(const AlgorithmHandle &alg, const char *kind);

/// A copy of the arrays of the blocks of the kinds (of this host's known
/// kinds), for batch size n.
std::vector<std::vector<float>> copy_blocks(
    const AlgorithmHandle &alg, const std::vector<const char *> &kinds,
    const std::vector<vmfer_feedback_block_t> &blocks, uint32_t n);

/// The state blob of the algorithm; Skip when it cannot save.
std::vector<uint8_t> saved_or_skip(const vmfer_algorithm_t *x, const char *why);

void load_state(const vmfer_algorithm_t *x, const std::vector<uint8_t> &state);

}  // namespace vmfer::host::check
