// The host's replay storage: a ring of `capacity` slots, structure of arrays,
// float32, allocated once. Samplers own priorities; this owns transitions.
//
// Every slot has a generation, incremented each time a new transition is
// written there, so feedback about an overwritten transition can be
// recognised (vmfer/sampler.h).
#pragma once

#include <cstdint>
#include <vector>

#include <vmfer/batch.h>

namespace vmfer::host {

class CheckpointWriter;
class CheckpointReader;

/// Preallocated buffers for one minibatch and its vmfer_batch_t view.
struct BatchBuffers {
  BatchBuffers(uint32_t max_size, uint32_t obs_dim, uint32_t action_dim);
  std::vector<float> obs, action, reward, next_obs, terminated, weight;
  std::vector<uint64_t> slot, generation;
  /// The batch of the first n entries.
  vmfer_batch_t view(uint32_t n) const;
  uint32_t obs_dim, action_dim;
};

class Replay {
 public:
  Replay(uint64_t capacity, uint32_t obs_dim, uint32_t action_dim);

  /// Writes one transition to the next slot of the ring; returns the slot.
  uint64_t add(const float *obs, const float *action, float reward,
               const float *next_obs, bool terminated);

  /// Copies the transitions at slots[0..n) into out (weights included).
  /// Throws RunError for a slot that holds no transition.
  void gather(uint32_t n, const uint64_t *slots, const float *weights,
              BatchBuffers &out) const;

  uint64_t capacity() const { return capacity_; }
  uint64_t size() const { return size_; }
  uint64_t generation(uint64_t slot) const { return generation_[slot]; }
  uint32_t obs_dim() const { return obs_dim_; }
  uint32_t action_dim() const { return action_dim_; }

  /// Writes the section "replay": the filled slots only, so a checkpoint
  /// is never larger than the transitions it holds.
  void save(CheckpointWriter &out) const;
  /// Restores it; throws ConfigError for a replay of another shape.
  void load(const CheckpointReader &in);

 private:
  uint64_t capacity_;
  uint32_t obs_dim_, action_dim_;
  uint64_t next_ = 0, size_ = 0;
  std::vector<float> obs_, action_, reward_, next_obs_, terminated_;
  std::vector<uint64_t> generation_;
};

}  // namespace vmfer::host
