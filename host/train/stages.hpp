// The stages of `vmfer train` and the state each one owns.
//
//   set-up      Run         the settings, the plugin instances (training and
//                           evaluation environments, algorithm, critic and
//                           actor samplers), the replay and hindsight index
//   collect     Collector   acts, steps the training environment, stores the
//                           transition; owns the current episode
//   learn       Learner     gradient steps: samples, gathers, updates, feeds
//                           back; owns the update counters
//   evaluate    Evaluator   the deterministic policy on fixed seeded episodes
//   record      Recorder    train.csv, eval.csv, metrics, the progress line;
//                           owns the per-interval statistics and the clocks
//   checkpoint  (trainer.cpp) writes all of the above, restores it on resume
//
// Each owner saves and loads exactly its own state (StateOut / StateIn), so a
// checkpoint is the union of the owners' states plus the plugins' blobs.
// Stages run on the control thread, one after the other, per environment
// step: collect, learn, then evaluate and record when due.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/checkpoint.hpp"
#include "core/config.hpp"
#include "core/instances.hpp"
#include "core/run_files.hpp"
#include "core/seeds.hpp"
#include "train/her.hpp"
#include "train/replay.hpp"

namespace vmfer::host {

/// The [run] and [replay] values the loop reads; fixed for a run.
struct Settings {
  explicit Settings(const Config &c);
  uint64_t seed, steps, warmup, batch, eval_every, eval_episodes, log_every,
      checkpoint_every;
  /// Replay slots: replay.capacity, but never more than the run's steps.
  uint64_t capacity;
};

/// Set-up: everything the stages share. Creating it creates and checks every
/// plugin instance, and touches no file.
struct Run {
  explicit Run(const Config &config);
  Run(const Run &) = delete;
  Run &operator=(const Run &) = delete;

  /// Copies obs into alg_obs and, for a goal task, appends the desired goal
  /// (and fills achieved / desired).
  void observe(const float *obs, EnvHandle &e, float *alg_obs, float *achieved,
               float *desired) const;
  /// Refuses a non-finite observation or reward (step is 1-based).
  void check_step(const EnvHandle &e, const float *obs, double reward,
                  uint64_t step) const;
  /// Fraction of the run done after `done` steps, in [0, 1].
  double progress(uint64_t done) const {
    return std::min(1.0, double(done) / double(settings.steps));
  }

  const Config &cfg;
  Settings settings;
  Log log;
  Metrics metrics;
  Services env_svc{"env", metrics, log}, eval_svc{"eval_env", metrics, log},
      alg_svc{"algorithm", metrics, log},
      critic_svc{"critic_sampler", metrics, log},
      actor_svc{"actor_sampler", metrics, log};
  std::unique_ptr<EnvHandle> env, eval_env;
  std::unique_ptr<AlgorithmHandle> alg;
  std::unique_ptr<SamplerHandle> critic, actor;  // actor: NULL for "same"
  std::unique_ptr<Replay> replay;
  std::unique_ptr<Hindsight> her;  // NULL unless replay.her is on
  uint32_t obs_dim = 0, alg_obs_dim = 0, act_dim = 0, goal_dim = 0;
  uint32_t num_critics = 0, updates_per_step = 1;
};

/// What one collected step reported, for the recorder.
struct EpisodeEnd {
  bool ended = false;
  double episode_return = 0;
  double success = 0;  ///< goal tasks: 1 when the episode succeeded
};

/// Collect: one environment step per call.
class Collector {
 public:
  explicit Collector(Run &run);
  /// Starts the first episode (a new run).
  void start();
  /// Runs environment step `step` (0-based) and stores the transition.
  EpisodeEnd step(uint64_t step);
  void save(StateOut &out) const;
  void load(StateIn &in);

 private:
  Run &run_;
  HostRng warm_;
  uint64_t episode_ = 0;
  double episode_return_ = 0;
  std::vector<float> obs_, alg_obs_;  // the current observation
  std::vector<float> next_obs_, next_alg_obs_, action_, achieved_, desired_;
};

/// Learn: gradient steps on the critic and, when due, the actor.
class Learner {
 public:
  explicit Learner(Run &run);
  /// One critic update and, when the algorithm says so, an actor update.
  /// progress is the fraction of the run done.
  void gradient_step(double progress);
  uint64_t critic_updates() const { return updates_; }
  uint64_t actor_updates() const { return actor_updates_; }
  void save(StateOut &out) const;
  void load(StateIn &in);

 private:
  void actor_update(const vmfer_batch_t &critic_batch, double progress);
  /// The algorithm's feedback of kinds on batch (an actor update when
  /// train), passed to s with the slots of b.
  void train_actor(SamplerHandle &s, const BatchBuffers &b,
                   const std::vector<const char *> &kinds,
                   const vmfer_batch_t &batch, bool train);
  Run &run_;
  uint64_t updates_ = 0, actor_updates_ = 0;
  BatchBuffers critic_b_, actor_b_;
  std::vector<float> td_;
  // The algorithm-made kinds each stream's sampler consumes, and the blocks.
  std::vector<const char *> critic_kinds_, actor_kinds_;
  std::vector<vmfer_feedback_block_t> blocks_;
  std::size_t relabelled_slot_ = 0;
};

/// One evaluation's statistics.
struct Evaluation {
  uint64_t step = 0, episodes = 0;
  double mean = 0, std = 0, min = 0, max = 0, length_mean = 0;
  double success_rate = 0;
};

/// Evaluate: the deterministic policy on the fixed evaluation episodes.
class Evaluator {
 public:
  explicit Evaluator(Run &run);
  Evaluation evaluate(uint64_t step);

 private:
  Run &run_;
  std::vector<float> obs_, alg_obs_, action_, achieved_, desired_;
};

/// Record: the CSV files, metrics, log lines and the progress line.
class Recorder {
 public:
  Recorder(Run &run, const std::string &run_dir);
  void episode(const EpisodeEnd &e);
  void evaluation(const Evaluation &e);
  /// A train.csv row for the interval ending after `step` steps.
  void log_row(uint64_t step, const Learner &learner);
  /// The live progress line (at most 4 times a second unless forced).
  void progress(uint64_t step, bool force);
  void clear_line();
  /// Seconds of training, across resumed sessions.
  double elapsed() const;
  uint64_t last_log_step() const { return last_log_step_; }
  uint64_t last_eval_step() const { return last_eval_step_; }
  double last_eval() const { return last_eval_; }
  /// The step this session started at (0, or the checkpoint's).
  void set_session_start(uint64_t step);
  void save(StateOut &out) const;
  void load(StateIn &in);

 private:
  double cpu_seconds() const;
  Run &run_;
  bool live_ = false, plain_ = false, line_shown_ = false;
  CsvTable train_csv_, eval_csv_;
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_line_ = t0_;
  double wall_offset_ = 0, cpu_offset_ = 0, cpu0_ = 0;
  uint64_t session_start_step_ = 0;
  uint64_t episodes_ = 0, episodes_since_log_ = 0;
  double return_sum_ = 0, success_sum_ = 0;
  double last_log_time_ = 0;
  uint64_t last_log_step_ = 0;
  double last_eval_;
  uint64_t last_eval_step_ = 0;
};

}  // namespace vmfer::host
