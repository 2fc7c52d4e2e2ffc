// One sampler instance behind the package's Sampler and ReplayBuffer: the
// host's SamplerHandle (core/instances.hpp), so that every status is
// checked and every failure carries the program's message, with its own
// host services (metrics, log), and the feedback of a Python call turned
// into the ABI's blocks.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <vmfer/vmfer.h>

#include "core/instances.hpp"
#include "core/loader.hpp"
#include "core/params.hpp"

namespace vmfer::py {

/// What a stream can deliver (vmfer_sampler_setup_t.sources): TD errors
/// (host-made) and, for K critics and action size A, the kinds an ensemble
/// algorithm makes: action gradients, actor weights and actor actions.
struct StreamSetup {
  uint64_t capacity = 0;
  uint32_t batch_size = 0;
  uint64_t seed = 0;
  bool td_errors = true;
  uint32_t num_critics = 0;  ///< 0: no algorithm kinds
  uint32_t action_dim = 0;
};

/// Feedback about n samples, each array NULL when not given: td (n),
/// gradients (K x n x A, critic-major), weights (n x K), actions (n x A).
struct Feedback {
  const float *td = nullptr;
  const float *gradients = nullptr;
  const float *weights = nullptr;
  const float *actions = nullptr;
};

class Stream {
 public:
  Stream(const host::Plugin &plugin, const host::ResolvedParams &params,
         const StreamSetup &setup, const std::string &part);

  const std::string &part() const { return part_; }
  const std::string &id() const { return id_; }
  const StreamSetup &setup() const { return setup_; }
  const std::vector<std::string> &wanted() const { return handle_->wanted(); }
  uint32_t batches_per_draw() const { return handle_->batches_per_draw(); }

  void insert(uint32_t n, const uint64_t *slot, const uint64_t *generation);
  void sample(uint32_t n, double progress, uint64_t *slot, float *weight);
  /// Passes the given kinds the sampler consumes on, in one update() per
  /// producer as the host does (TD errors, then the algorithm's kinds).
  /// Actor weights missing beside given gradients are the first critic's
  /// (e_1), which is what the vMF samplers assume without them. Raises
  /// ValueError for feedback the sampler cannot learn from, for negative TD
  /// errors and for actor weights that are not a distribution; the plugin
  /// reports non-finite values itself.
  void update(uint32_t n, const uint64_t *slot, const uint64_t *generation,
              const Feedback &feedback);

  /// The means of the metrics reported since the last flush, named
  /// "<part>/<metric>" (train.csv's columns).
  std::vector<std::pair<std::string, double>> metrics(bool flush);

  std::vector<uint8_t> save() const { return handle_->save(); }
  void load(const std::vector<uint8_t> &state) { handle_->load(state); }

 private:
  void check_feedback(uint32_t n, const Feedback &f) const;
  std::string part_, id_;
  StreamSetup setup_;
  host::Metrics metrics_;
  host::Log log_;
  std::unique_ptr<host::Services> services_;
  std::unique_ptr<host::SamplerHandle> handle_;
  bool wants_td_ = false, wants_grad_ = false, wants_weights_ = false,
       wants_actions_ = false;
  std::vector<float> e1_;  // default actor weights
};

}  // namespace vmfer::py
