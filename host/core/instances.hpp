// Live plugin instances, seen from the host: RAII handles that validate what a
// plugin returns, check every status and turn failures into RunError
// messages naming the part, the plugin id and the plugin's own last_error().
// Also the host services (vmfer_host_t) each instance receives: logging and
// metrics, attributed to the part ("algorithm", "actor_sampler", ...).
#pragma once

#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include <vmfer/vmfer.h>

#include "core/identity.hpp"
#include "core/loader.hpp"
#include "core/params.hpp"

namespace vmfer::host {

/// Means of named metrics over one logging interval, in first-seen order.
/// A metric is registered once (slot) and then accumulated by index, so
/// reporting allocates nothing after a metric's first value.
class Metrics {
 public:
  /// The index of a metric, registering it on first use.
  std::size_t slot(const std::string &name);
  void add(std::size_t slot, double value);
  void add(const std::string &name, double value) { add(slot(name), value); }
  /// The means since the last flush (names that got no value are omitted).
  std::vector<std::pair<std::string, double>> flush();
  uint64_t dropped_non_finite() const { return dropped_; }

  /// One metric's running sum since the last flush (checkpoint state).
  struct Accumulator {
    std::string name;
    double sum = 0;
    uint64_t count = 0;
  };
  const std::vector<Accumulator> &accumulators() const { return slots_; }
  /// Restores accumulators and the dropped count (of a checkpoint).
  void restore(const std::vector<Accumulator> &slots, uint64_t dropped);

 private:
  std::vector<Accumulator> slots_;
  std::unordered_map<std::string, std::size_t> index_;
  uint64_t dropped_ = 0;
};

/// The run's log: stderr and log.txt in the run folder. Lines written before
/// open() are kept and written to the file when it opens, so log.txt holds
/// what plugins said while they were created, before the folder existed.
class Log {
 public:
  ~Log();
  /// Opens (appends to) the log file and writes the lines kept so far.
  void open(const std::string &path);
  void write(int32_t level, const std::string &part, const std::string &msg);
  /// Writes to log.txt only (when open).
  void write_file(int32_t level, const std::string &msg);
  /// Called before each line is written to stderr (clears a live line).
  std::function<void()> before_stderr;
  int32_t min_stderr_level = VMFER_LOG_INFO;

 private:
  void to_file(const std::string &line);
  std::FILE *file_ = nullptr;
  std::vector<std::string> pending_;
};

/// The vmfer_host_t of one part.
class Services {
 public:
  Services(std::string part, Metrics &metrics, Log &log);
  Services(const Services &) = delete;
  Services &operator=(const Services &) = delete;
  const vmfer_host_t *c() const { return &c_; }
  const std::string &part() const { return part_; }
  /// Records one value of the plugin's metric `name` (n bytes, no NUL
  /// needed) as "<part>/<name>"; no allocation once the name is known.
  void report(const char *name, std::size_t n, double value);
  Metrics &metrics;
  Log &log;

 private:
  std::string part_;
  vmfer_host_t c_;
  std::vector<std::pair<std::string, std::size_t>> known_;  // name -> slot
};

class EnvHandle {
 public:
  EnvHandle(const Plugin &plugin, const ResolvedParams &params,
            Services &services);
  ~EnvHandle();
  EnvHandle(const EnvHandle &) = delete;
  EnvHandle &operator=(const EnvHandle &) = delete;

  const vmfer_env_t *raw() const { return e_; }
  const vmfer_env_spec_t &spec() const { return *spec_; }
  const vmfer_env_goal_t *goal() const { return goal_; }
  const Identity &who() const { return who_; }

  void reset(uint64_t seed, float *obs);
  vmfer_step_result_t step(const float *action, float *obs);
  void goals(float *achieved, float *desired);
  void compute_reward(uint32_t n, const float *achieved, const float *desired,
                      float *reward);
  void is_success(uint32_t n, const float *achieved, const float *desired,
                  float *success);
  /// The instance's state blob (save), and restoring one (load).
  std::vector<uint8_t> save() const;
  void load(const std::vector<uint8_t> &state);

 private:
  void check(int32_t status, const char *call) const;
  Identity who_;
  const vmfer_env_t *e_ = nullptr;
  const vmfer_env_spec_t *spec_ = nullptr;
  const vmfer_env_goal_t *goal_ = nullptr;
};

class AlgorithmHandle {
 public:
  AlgorithmHandle(const Plugin &plugin, const ResolvedParams &params,
                  const vmfer_algorithm_setup_t &setup, Services &services);
  ~AlgorithmHandle();
  AlgorithmHandle(const AlgorithmHandle &) = delete;
  AlgorithmHandle &operator=(const AlgorithmHandle &) = delete;

  const vmfer_algorithm_t *raw() const { return a_; }
  const vmfer_algorithm_info_t &info() const { return *info_; }
  /// A feedback kind the algorithm makes (vmfer/ext/algorithm-feedback.h):
  /// the kind and its shape (plugin-owned, valid until destroy).
  struct Source {
    std::string kind;
    const void *shape;
  };
  /// The kinds of the feedback extension, empty without it.
  const std::vector<Source> &feedback_sources() const { return sources_; }
  const Identity &who() const { return who_; }

  /// Chooses actions and checks them: a non-finite action, or one outside
  /// the action box by more than rounding (kActionSlack of the bound's
  /// size), is a RunError naming the algorithm; actions within the slack
  /// are clipped into the box.
  void act(uint32_t n, const float *obs, bool deterministic, float *action);
  void update_critic(const vmfer_batch_t &batch, float *td_error);
  bool actor_update_due();
  void update_actor(const vmfer_batch_t &batch);
  /// The feedback extension's compute (train = false) or update_actor
  /// (train = true) for count kinds (each among feedback_sources()), writing
  /// blocks. Blocks of the kinds this host knows are checked (shape, finite
  /// values, weights summing to 1, actions inside the box), or RunError
  /// names the algorithm.
  void feedback(const vmfer_batch_t &batch, uint32_t count,
                const char *const *kinds, vmfer_feedback_block_t *blocks,
                bool train);
  std::vector<uint8_t> save() const;
  void load(const std::vector<uint8_t> &state);

 private:
  void check(int32_t status, const char *call) const;
  std::string find_feedback();
  void check_blocks(uint32_t n, uint32_t count, const char *const *kinds,
                    const vmfer_feedback_block_t *blocks,
                    const char *call) const;
  Identity who_;
  uint32_t action_dim_ = 0;
  std::vector<float> low_, high_;
  const vmfer_algorithm_t *a_ = nullptr;
  const vmfer_algorithm_info_t *info_ = nullptr;
  const vmfer_algorithm_feedback_t *fb_ = nullptr;
  std::vector<Source> sources_;
};

class SamplerHandle {
 public:
  SamplerHandle(const Plugin &plugin, const ResolvedParams &params,
                const vmfer_sampler_setup_t &setup, Services &services,
                const std::string &part);
  ~SamplerHandle();
  SamplerHandle(const SamplerHandle &) = delete;
  SamplerHandle &operator=(const SamplerHandle &) = delete;

  const vmfer_sampler_t *raw() const { return s_; }
  const vmfer_sampler_info_t &info() const { return *info_; }
  /// The feedback kinds the sampler consumes (checked against the setup's
  /// sources at create).
  const std::vector<std::string> &wanted() const { return wanted_; }
  bool wants(const char *kind) const {
    for (const auto &k : wanted_)
      if (k == kind) return true;
    return false;
  }
  /// Batches per actor update (vmfer/ext/sampler-refresh.h), 1 without the
  /// extension.
  uint32_t batches_per_draw() const { return batches_; }
  const Identity &who() const { return who_; }

  void insert(uint32_t n, const uint64_t *slot, const uint64_t *generation);
  void sample(uint32_t n, double progress, uint64_t *slot, float *weight);
  void update(const vmfer_feedback_t &feedback);
  std::vector<uint8_t> save() const;
  void load(const std::vector<uint8_t> &state);

 private:
  void check(int32_t status, const char *call) const;
  std::string check_info(const vmfer_sampler_setup_t &setup);
  Identity who_;
  uint64_t capacity_ = 0;
  uint32_t batches_ = 1;
  std::vector<std::string> wanted_;
  const vmfer_sampler_t *s_ = nullptr;
  const vmfer_sampler_info_t *info_ = nullptr;
};

/// Relative tolerance of the action-box check (float rounding of a squashed
/// policy): an action may exceed a bound by kActionSlack * max(1, |bound|).
inline constexpr float kActionSlack = 1e-5f;

/// "VMFER_ERROR_NOT_FINITE" etc.
const char *status_name(int32_t status);

}  // namespace vmfer::host
