// Record: train.csv, eval.csv, the log's progress lines and the live line.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>

#include "core/text.hpp"
#include "train/stages.hpp"

namespace fs = std::filesystem;

namespace vmfer::host {

namespace {

double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

const std::vector<std::string> kEvalColumns = {
    "step",        "return_mean", "return_std",   "return_min", "return_max",
    "length_mean", "episodes",    "success_rate", "wall_time_s"};

}  // namespace

Recorder::Recorder(Run &run, const std::string &dir)
    : run_(run),
      train_csv_((fs::path(dir) / "train.csv").string()),
      eval_csv_((fs::path(dir) / "eval.csv").string(), kEvalColumns),
      cpu0_(process_cpu_seconds()),
      last_eval_(NAN) {
  const std::string mode = run.cfg.run.string("progress");
  const bool tty = isatty(STDERR_FILENO);
  live_ = mode == "line" || (mode == "auto" && tty);
  plain_ = mode == "plain" || (mode == "auto" && !tty);
  run.log.before_stderr = [this] { clear_line(); };
}

double Recorder::elapsed() const {
  return wall_offset_ +
         std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_)
             .count();
}

double Recorder::cpu_seconds() const {
  return cpu_offset_ + process_cpu_seconds() - cpu0_;
}

void Recorder::set_session_start(uint64_t step) {
  session_start_step_ = step;
  last_log_time_ = elapsed();
}

void Recorder::clear_line() {
  if (line_shown_) {
    std::fprintf(stderr, "\r\033[K");
    line_shown_ = false;
  }
}

void Recorder::episode(const EpisodeEnd &e) {
  if (!e.ended) return;
  return_sum_ += e.episode_return;
  success_sum_ += e.success;
  ++episodes_since_log_;
  ++episodes_;
}

void Recorder::evaluation(const Evaluation &e) {
  if (e.episodes == 0) return;
  const bool goals = run_.goal_dim > 0;
  eval_csv_.add({
      {"step", std::to_string(e.step)},
      {"return_mean", format_number("%.6f", e.mean)},
      {"return_std", format_number("%.6f", e.std)},
      {"return_min", format_number("%.6f", e.min)},
      {"return_max", format_number("%.6f", e.max)},
      {"length_mean", format_number("%.3f", e.length_mean)},
      {"episodes", std::to_string(e.episodes)},
      {"success_rate", goals ? format_number("%.4f", e.success_rate) : ""},
      {"wall_time_s", format_number("%.3f", elapsed())},
  });
  last_eval_ = e.mean;
  last_eval_step_ = e.step;
  if (plain_)
    run_.log.write(
        VMFER_LOG_INFO, "",
        "eval at step " + std::to_string(e.step) + ": return " +
            format_number("%.2f", e.mean) + " +- " +
            format_number("%.2f", e.std) +
            (goals ? ", success " + format_number("%.3f", e.success_rate)
                   : ""));
}

void Recorder::log_row(uint64_t step, const Learner &learner) {
  const double now = elapsed();
  const double rate =
      double(step - last_log_step_) / std::max(now - last_log_time_, 1e-9);
  const auto num = [](double v) { return format_number("%.10g", v); };
  std::vector<std::pair<std::string, std::string>> row = {
      {"step", num(double(step))},
      {"wall_time_s", num(now)},
      {"cpu_time_s", num(cpu_seconds())},
      {"steps_per_s", num(rate)},
      {"updates", num(double(learner.critic_updates()))},
      {"episodes", num(double(episodes_))},
  };
  if (episodes_since_log_) {
    row.emplace_back("episode_return_mean",
                     num(return_sum_ / double(episodes_since_log_)));
    if (run_.goal_dim)
      row.emplace_back("episode_success_mean",
                       num(success_sum_ / double(episodes_since_log_)));
  }
  for (auto &[name, value] : run_.metrics.flush())
    row.emplace_back(name, num(value));
  train_csv_.add(row);
  return_sum_ = 0;
  success_sum_ = 0;
  episodes_since_log_ = 0;
  last_log_time_ = now;
  last_log_step_ = step;
  const uint64_t steps = run_.settings.steps;
  if (plain_)
    run_.log.write(
        VMFER_LOG_INFO, "",
        "step " + std::to_string(step) + "/" + std::to_string(steps) + ", " +
            format_number("%.0f", rate) + " steps/s, ETA " +
            duration_text(double(steps - step) / std::max(rate, 1e-9)));
}

void Recorder::progress(uint64_t step, bool force) {
  if (!live_) return;
  const auto now = std::chrono::steady_clock::now();
  if (!force && now - last_line_ < std::chrono::milliseconds(250)) return;
  last_line_ = now;
  const double t =
      std::chrono::duration<double>(now - t0_).count();  // this session
  const double rate = double(step - session_start_step_) / std::max(t, 1e-9);
  const uint64_t steps = run_.settings.steps;
  std::string line =
      "step " + std::to_string(step) + "/" + std::to_string(steps) +
      format_number(" (%.0f%%)", 100.0 * double(step) / double(steps)) + "  " +
      format_number("%.0f", rate) + " steps/s  ETA " +
      duration_text(double(steps - step) / std::max(rate, 1e-9));
  if (!std::isnan(last_eval_))
    line += "  eval " + format_number("%.1f", last_eval_);
  std::fprintf(stderr, "\r\033[K%s", line.c_str());
  std::fflush(stderr);
  line_shown_ = true;
}

void Recorder::save(StateOut &out) const {
  out.put(elapsed());
  out.put(cpu_seconds());
  out.put(episodes_);
  out.put(episodes_since_log_);
  out.put(return_sum_);
  out.put(success_sum_);
  out.put(last_log_step_);
  out.put(last_eval_);
  out.put(last_eval_step_);
  const auto &acc = run_.metrics.accumulators();
  out.put<uint64_t>(acc.size());
  for (const auto &a : acc) {
    out.put_string(a.name);
    out.put(a.sum);
    out.put(a.count);
  }
  out.put(run_.metrics.dropped_non_finite());
  train_csv_.save(out);
  eval_csv_.save(out);
}

void Recorder::load(StateIn &in) {
  wall_offset_ = in.get<double>();
  cpu_offset_ = in.get<double>();
  t0_ = std::chrono::steady_clock::now();
  cpu0_ = process_cpu_seconds();
  episodes_ = in.get<uint64_t>();
  episodes_since_log_ = in.get<uint64_t>();
  return_sum_ = in.get<double>();
  success_sum_ = in.get<double>();
  last_log_step_ = in.get<uint64_t>();
  last_eval_ = in.get<double>();
  last_eval_step_ = in.get<uint64_t>();
  std::vector<Metrics::Accumulator> acc(in.get<uint64_t>());
  for (auto &a : acc) {
    a.name = in.get_string();
    a.sum = in.get<double>();
    a.count = in.get<uint64_t>();
  }
  const uint64_t dropped = in.get<uint64_t>();
  run_.metrics.restore(acc, dropped);
  train_csv_.load(in);
  eval_csv_.load(in);
}

}  // namespace vmfer::host
