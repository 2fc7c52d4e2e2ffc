// Hindsight experience replay (Andrychowicz et al. 2017), strategy "future",
// applied when a batch is gathered, so it works with every sampler.
//
// For each stored transition the host also keeps the goal achieved after the
// step and where its episode's later transitions are. When a batch is
// gathered, each transition is relabelled with probability 1 - 1/(1 + k):
// its desired goal (the last goal_dim entries of obs and next_obs) is
// replaced by the goal achieved at a uniformly chosen step of the same
// episode at or after it, and its reward is recomputed by the environment's
// pure compute_reward(achieved after the step, new goal).
#pragma once

#include <cstdint>
#include <unordered_map>
#include <vector>

#include "core/instances.hpp"
#include "train/replay.hpp"

namespace vmfer::host {

class CheckpointWriter;
class CheckpointReader;

class Hindsight {
 public:
  /// k relabelled goals per real one (relabel probability 1 - 1/(1 + k)).
  Hindsight(uint64_t capacity, uint32_t obs_dim, uint32_t goal_dim, double k,
            uint64_t seed);

  /// Records the transition just written to slot: its episode and the goal
  /// achieved after the step.
  void on_add(uint64_t slot, uint64_t episode, const float *achieved_next);

  /// Relabels the first n transitions of a gathered batch in place.
  /// Returns how many were relabelled.
  uint32_t relabel(BatchBuffers &batch, uint32_t n, EnvHandle &env);

  /// The episode index and the generator (section "hindsight").
  void save(CheckpointWriter &out) const;
  void load(const CheckpointReader &in);

 private:
  double uniform();
  uint64_t capacity_;
  uint32_t obs_dim_, goal_dim_;
  double p_relabel_;
  uint64_t rng_;
  std::vector<float> achieved_next_;                  // capacity x goal_dim
  std::vector<uint64_t> episode_;                     // capacity
  std::unordered_map<uint64_t, uint64_t> last_slot_;  // episode -> newest slot
  std::vector<uint32_t> picked_;
  std::vector<float> ach_, goal_, reward_;
};

}  // namespace vmfer::host
