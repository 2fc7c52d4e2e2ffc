// Seed derivation: how one run seed becomes the seeds of every random
// generator of a run. Part of the reproducibility contract: a run is a pure
// function of its configuration (with run.seed) and the plugins' versions,
// so changing anything here changes every published number. Do not.
//
//   mix(x)                  splitmix64's finaliser (Steele et al. 2014): a
//                           bijection of uint64 with good avalanche
//   derive(seed, s, i)    = mix(mix(mix(seed) ^ s) ^ i)
//
// s is the stream (below) and i an index within it: the training
// environment's e-th episode starts from derive(seed, kTrainEpisode, e), the
// e-th evaluation episode (the same set at every evaluation) from
// derive(seed, kEvalEpisode, e). The algorithm and the samplers get one seed
// each at create() and own their generators from then on; the host's own
// generators (warm-up actions, hindsight goals) are HostRng counters started
// from their stream's seed. Streams are numbered once and never reused.
#pragma once

#include <cstdint>

namespace vmfer::host {

enum SeedStream : uint64_t {
  kTrainEpisode = 1,   ///< index: training episode number
  kEvalEpisode = 2,    ///< index: evaluation episode number
  kAlgorithm = 3,      ///< the algorithm's create() seed
  kCriticSampler = 4,  ///< the critic sampler's create() seed
  kActorSampler = 5,   ///< the actor sampler's create() seed
  kWarmup = 6,         ///< HostRng of the warm-up actions
  kHindsight = 7,      ///< HostRng of hindsight relabelling
};

/// splitmix64's output function.
uint64_t mix(uint64_t x);

/// The seed of index `index` of stream `stream` of a run seeded `seed`.
uint64_t derive(uint64_t seed, uint64_t stream, uint64_t index = 0);

/// The host's generator: uniform doubles from mix() of a counter, so its
/// whole state is one integer (saved in checkpoints).
class HostRng {
 public:
  explicit HostRng(uint64_t seed = 0) : state_(seed) {}
  /// Uniform in [0, 1), 53 random bits.
  double uniform() { return double(mix(state_++) >> 11) * 0x1.0p-53; }
  uint64_t state() const { return state_; }
  void set_state(uint64_t s) { state_ = s; }

 private:
  uint64_t state_;
};

}  // namespace vmfer::host
