#include "check/check.hpp"

#include <dlfcn.h>
#include <fcntl.h>
#include <malloc.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/errors.hpp"
#include "core/instances.hpp"
#include "core/loader.hpp"
#include "core/params.hpp"
#include "core/streams.hpp"

namespace vmfer::host {

namespace {

namespace fs = std::filesystem;

struct Skip : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Fails the running check with the message unless ok. A macro, so that
/// the message, often with the plugin's last_error(), is made only after
/// the call in the condition (a function's arguments have no order: the
/// message could report the call before).
#define EXPECT(ok, ...)                               \
  do {                                                \
    if (!(ok)) throw std::runtime_error(__VA_ARGS__); \
  } while (0)

/// Runs named checks in the child; reports through a pipe, one line each:
/// "B name" before, then "P", "S reason" or "F reason". Inside a check,
/// "C call" names a plugin call about to be made, so that the parent names
/// it when the plugin crashes.
class Suite {
 public:
  explicit Suite(int fd) : fd_(fd) {}
  void run(const std::string &name, const std::function<void()> &body) {
    emit("B " + name);
    try {
      body();
      emit("P");
    } catch (const Skip &e) {
      emit(std::string("S ") + e.what());
    } catch (const std::exception &e) {
      emit(std::string("F ") + e.what());
      ++failures_;
    }
  }
  int failures() const { return failures_; }
  /// A line for the parent outside any check.
  void note(const std::string &line) { emit(line); }
  /// Names the plugin call the running check makes next.
  void call(const std::string &what) { emit("C " + what); }

 private:
  void emit(std::string line) {
    for (char &c : line)
      if (c == '\n') c = ' ';
    line += '\n';
    ssize_t unused = ::write(fd_, line.data(), line.size());
    (void)unused;
  }
  int fd_;
  int failures_ = 0;
};

ResolvedParams defaults(const Plugin &p) {
  return resolve_params(p.desc->params, p.desc->param_count, nullptr,
                        kind_name(p.kind), p.id, {});
}

std::string err(const char *e) { return e ? std::string(e) : "(NULL)"; }

bool finite(const std::vector<float> &v) {
  for (float x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

/// Tolerance of an action gradient against the central difference of the
/// critic values: relative, and absolute for small gradients.
constexpr double kGradientTolerance = 2e-2;
constexpr double kGradientMargin = 2e-3;

std::string str(float v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", double(v));
  return buf;
}

/// The fixed-seed draws of the calls with bad arguments. The standard fixes
/// mt19937_64's output, so every machine makes the same calls.
class Draw {
 public:
  explicit Draw(uint64_t seed) : g_(seed) {}
  /// Uniform in 0 .. n - 1, n >= 1.
  uint32_t below(uint32_t n) { return uint32_t(g_() % n); }
  /// NaN, inf or -inf.
  float non_finite() {
    const float v[3] = {std::numeric_limits<float>::quiet_NaN(),
                        std::numeric_limits<float>::infinity(),
                        -std::numeric_limits<float>::infinity()};
    return v[below(3)];
  }

 private:
  std::mt19937_64 g_;
};

/// Any status but VMFER_OK, for refused calls whose contract names none.
constexpr int32_t kAnyError = -1;

/// Expects call (already made, with status st) to have been refused: not
/// VMFER_OK, the status the contract names (unless want is kAnyError), and
/// a message in last_error.
void expect_refused(int32_t st, int32_t want, const char *last_error,
                    const std::string &call) {
  EXPECT(st != VMFER_OK, call + " was accepted");
  EXPECT(want == kAnyError || st == want,
         call + " returned " + status_name(st) + ", not " + status_name(want));
  EXPECT(last_error && last_error[0],
         call + " was refused without a last_error message");
}

// --- memory -----------------------------------------------------------------

/// Instances created before the measurement, and between the two readings.
constexpr int kMemoryWarmup = 20;
constexpr int kMemoryRounds = 150;
/// Growth of the resident size over kMemoryRounds instances that fails the
/// check: more than about 27 KiB kept per instance.
constexpr std::size_t kMemoryLimit = std::size_t(4) << 20;

/// The resident size of this process in bytes (/proc/self/statm), after
/// returning free heap pages to the system; 0 when unknown.
std::size_t resident_bytes() {
  malloc_trim(0);
  std::FILE *f = std::fopen("/proc/self/statm", "r");
  if (!f) return 0;
  unsigned long size = 0, resident = 0;
  const int got = std::fscanf(f, "%lu %lu", &size, &resident);
  std::fclose(f);
  return got == 2 ? std::size_t(resident) * std::size_t(sysconf(_SC_PAGESIZE))
                  : 0;
}

/// Creates and destroys an instance kMemoryWarmup + kMemoryRounds times and
/// fails when the resident size grew by more than kMemoryLimit over the
/// last kMemoryRounds.
void check_memory(Suite &suite, const std::string &who,
                  const std::function<void()> &create_destroy) {
  suite.run(who + "repeated create and destroy does not grow memory", [&] {
    // Freed memory waits in AddressSanitizer's quarantine: every instance
    // would look leaked.
    if (dlsym(RTLD_DEFAULT, "__asan_init"))
      throw Skip("AddressSanitizer keeps freed memory in quarantine");
    suite.call("create and destroy");
    for (int i = 0; i < kMemoryWarmup; ++i) create_destroy();
    const std::size_t before = resident_bytes();
    EXPECT(before > 0, "cannot read /proc/self/statm");
    for (int i = 0; i < kMemoryRounds; ++i) create_destroy();
    const std::size_t after = resident_bytes();
    if (after > before + kMemoryLimit) {
      const std::size_t grown = (after - before) >> 10;
      throw std::runtime_error(
          "the resident size grew by " + std::to_string(grown) + " KiB over " +
          std::to_string(kMemoryRounds) + " instances (about " +
          std::to_string(grown / kMemoryRounds) + " KiB each; at most " +
          std::to_string(kMemoryLimit >> 10) +
          " KiB in all): an instance keeps memory after destroy()");
    }
  });
}

// --- short training runs ----------------------------------------------------

/// A temporary folder, removed with everything in it.
class TempFolder {
 public:
  TempFolder() {
    const char *tmp = std::getenv("TMPDIR");
    std::string pattern =
        std::string(tmp && tmp[0] ? tmp : "/tmp") + "/vmfer-check-XXXXXX";
    if (!mkdtemp(pattern.data()))
      throw std::runtime_error("cannot create a folder in " + pattern);
    path_ = pattern;
  }
  ~TempFolder() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempFolder(const TempFolder &) = delete;
  TempFolder &operator=(const TempFolder &) = delete;
  const std::string &path() const { return path_; }

 private:
  std::string path_;
};

std::string slurp(const std::string &path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The last lines of a program's output, for a message.
std::string tail(const std::string &text, std::size_t lines = 3) {
  std::vector<std::string> kept;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);)
    if (!l.empty()) kept.push_back(l);
  std::string out;
  for (std::size_t i = kept.size() > lines ? kept.size() - lines : 0;
       i < kept.size(); ++i)
    out += (out.empty() ? "" : " | ") + kept[i];
  if (out.size() > 600) out = "..." + out.substr(out.size() - 600);
  return out.empty() ? "(no output)" : out;
}

/// Runs this executable (the host) as a child with the library under check
/// alone on VMFER_PLUGIN_PATH, beside the built-in plugins.
class HostRunner {
 public:
  explicit HostRunner(const std::string &library) {
    std::error_code ec;
    library_ = fs::weakly_canonical(fs::absolute(library), ec).string();
  }
  const std::string &library() const { return library_; }

  struct Result {
    int code = -1;   ///< exit code, when it exited
    int signal = 0;  ///< the signal that killed it, or 0
    bool timed_out = false;
    std::string out, err;
  };
  /// Runs `vmfer args...` in dir (its stdout and stderr are kept there),
  /// killing it after seconds.
  Result run(const std::vector<std::string> &args, const std::string &dir,
             double seconds) const {
    std::error_code ec;
    const std::string exe = fs::read_symlink("/proc/self/exe", ec).string();
    if (ec) throw std::runtime_error("cannot find the vmfer executable");
    std::vector<std::string> env;
    for (char **e = environ; e && *e; ++e)
      if (std::strncmp(*e, "VMFER_PLUGIN_PATH=", 18) != 0) env.emplace_back(*e);
    env.push_back("VMFER_PLUGIN_PATH=" + library_);
    std::vector<char *> argv{const_cast<char *>(exe.c_str())}, envp;
    for (const std::string &a : args)
      argv.push_back(const_cast<char *>(a.c_str()));
    argv.push_back(nullptr);
    for (std::string &e : env) envp.push_back(e.data());
    envp.push_back(nullptr);
    const std::string out_path = dir + "/stdout", err_path = dir + "/stderr";
    const int out =
        open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
    const int errs =
        open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
    if (out < 0 || errs < 0) {
      if (out >= 0) close(out);
      if (errs >= 0) close(errs);
      throw std::runtime_error("cannot create files in " + dir);
    }
    const pid_t parent = getpid();
    const pid_t pid = fork();
    if (pid < 0) {
      close(out);
      close(errs);
      throw std::runtime_error("fork failed");
    }
    if (pid == 0) {
      // Dies with the check process; only the standard streams go along.
      prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (getppid() != parent) _exit(127);
      const int in = open("/dev/null", O_RDONLY);
      if (in >= 0) dup2(in, STDIN_FILENO);
      dup2(out, STDOUT_FILENO);
      dup2(errs, STDERR_FILENO);
#ifdef SYS_close_range
      if (syscall(SYS_close_range, 3u, ~0u, 0u) != 0)
#endif
        for (int fd = 3; fd < 4096; ++fd) close(fd);
      execve(exe.c_str(), argv.data(), envp.data());
      _exit(127);
    }
    close(out);
    close(errs);
    Result r;
    const auto deadline = std::chrono::steady_clock::now() +
                          std::chrono::duration<double>(seconds);
    int status = 0;
    for (;;) {
      const pid_t done = waitpid(pid, &status, WNOHANG);
      if (done == pid) break;
      if (done < 0 && errno != EINTR) break;
      if (std::chrono::steady_clock::now() > deadline) {
        kill(pid, SIGKILL);
        waitpid(pid, &status, 0);
        r.timed_out = true;
        break;
      }
      usleep(5000);
    }
    if (WIFEXITED(status)) r.code = WEXITSTATUS(status);
    if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
    r.out = slurp(out_path);
    r.err = slurp(err_path);
    return r;
  }

  /// The library that offers each plugin ("kind id") in such a run, from
  /// `vmfer plugins`; listed once.
  const std::map<std::string, std::string> &plugins() {
    if (listed_) return plugins_;
    TempFolder tmp;
    const Result r = run({"plugins"}, tmp.path(), 60);
    if (r.timed_out || r.code != 0)
      throw std::runtime_error("vmfer plugins failed: " + tail(r.err));
    std::istringstream lines(r.out);
    for (std::string line; std::getline(lines, line);) {
      std::istringstream fields(line);
      std::string kind, id, version, path;
      if (!(fields >> kind >> id >> version)) continue;
      std::getline(fields >> std::ws, path);
      plugins_[kind + " " + id] = path;
    }
    const std::string mine = "vmfer: refused " + library_ + ": ";
    std::istringstream errs(r.err);
    for (std::string line; std::getline(errs, line);)
      if (line.rfind(mine, 0) == 0) refusal_ = line.substr(mine.size());
    listed_ = true;
    return plugins_;
  }
  /// Why such a run refuses the library ("" when it does not).
  const std::string &refusal() {
    plugins();
    return refusal_;
  }

 private:
  std::string library_;
  bool listed_ = false;
  std::map<std::string, std::string> plugins_;
  std::string refusal_;
};

/// A short training run: the configuration (TOML) and the other plugins it
/// needs ("kind id"), which must be installed.
struct TrainingPlan {
  std::string config;
  std::vector<std::string> needs;
};

/// The [run] table of every short training run: pendulum-sized and quick.
const char *const kTrainingRun = R"([run]
seed = 1
steps = 600
warmup_steps = 200
eval_every = 300
eval_episodes = 1
log_every = 300
checkpoint_every = 0
batch_size = 32
updates_per_step = 1
progress = "off"
)";

/// Time limit of a short training run, in seconds.
constexpr double kTrainingSeconds = 60;

/// Whether every return_mean of an eval.csv is finite, with at least one row;
/// "" when so, else what is wrong.
std::string eval_problem(const std::string &path) {
  std::ifstream in(path);
  std::string line;
  if (!in || !std::getline(in, line)) return "the run wrote no eval.csv";
  auto split = [](const std::string &l) {
    std::vector<std::string> f;
    std::size_t start = 0;
    for (;;) {
      const std::size_t comma = l.find(',', start);
      f.push_back(l.substr(start, comma - start));
      if (comma == std::string::npos) return f;
      start = comma + 1;
    }
  };
  const auto header = split(line);
  std::size_t col = 0;
  while (col < header.size() && header[col] != "return_mean") ++col;
  if (col == header.size()) return "eval.csv has no return_mean column";
  int rows = 0;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const auto f = split(line);
    const std::string cell = col < f.size() ? f[col] : "";
    char *end = nullptr;
    const double v = std::strtod(cell.c_str(), &end);
    if (cell.empty() || *end != '\0' || !std::isfinite(v))
      return "eval.csv row " + std::to_string(rows + 1) + " has return_mean '" +
             cell + "'";
    ++rows;
  }
  return rows ? "" : "eval.csv has no evaluation";
}

/// Trains with `vmfer train` in a child process (the plan comes from the
/// plugins such a run sees) and expects exit 0 and a finite evaluation.
void check_training(Suite &suite, const std::string &who, HostRunner &host,
                    const Plugin &p,
                    const std::function<TrainingPlan(
                        const std::map<std::string, std::string> &)> &plan) {
  suite.run(who + "a short training run ends with a finite evaluation", [&] {
    const auto &plugins = host.plugins();
    const std::string key = std::string(kind_name(p.kind)) + " " + p.id;
    const auto mine = plugins.find(key);
    if (mine == plugins.end() || mine->second != host.library()) {
      const std::string &why = host.refusal();
      if (why.find("which comes first") != std::string::npos ||
          (why.empty() && mine != plugins.end()))
        throw Skip(
            "another library offers the same id first, so vmfer "
            "train would not use this one");
      throw std::runtime_error(
          "vmfer train does not load the library: " +
          (why.empty() ? std::string("(no reason)") : why));
    }
    const TrainingPlan tp = plan(plugins);
    for (const std::string &need : tp.needs)
      if (!plugins.count(need))
        throw Skip("needs the built-in " + need.substr(0, need.find(' ')) +
                   " '" + need.substr(need.find(' ') + 1) +
                   "', which is not installed");
    TempFolder tmp;
    const std::string config = tmp.path() + "/config.toml",
                      run = tmp.path() + "/run";
    std::ofstream(config) << kTrainingRun << tp.config;
    const HostRunner::Result r =
        host.run({"train", config, "--out", run}, tmp.path(), kTrainingSeconds);
    if (r.timed_out)
      throw std::runtime_error("vmfer train did not finish within " +
                               std::to_string(int(kTrainingSeconds)) + " s");
    if (r.signal)
      throw std::runtime_error("vmfer train died of signal " +
                               std::to_string(r.signal) + " (" +
                               strsignal(r.signal) + "): " + tail(r.err));
    EXPECT(r.code == 0, "vmfer train exited with code " +
                            std::to_string(r.code) + ": " + tail(r.err));
    const std::string bad = eval_problem(run + "/eval.csv");
    EXPECT(bad.empty(), bad);
  });
}

/// "[section]\nplugin = \"id\"\n".
std::string part(const std::string &section, const std::string &id) {
  return "[" + section + "]\nplugin = \"" + id + "\"\n";
}

// --- environments -----------------------------------------------------------

/// The render extension (vmfer.env.render/1). A machine that cannot render
/// (VMFER_ERROR_UNSUPPORTED) skips the frame checks, with the plugin's
/// reason.
void check_env_render(
    Suite &suite, const std::string &who, const EnvHandle &env,
    const vmfer_env_render_t &render,
    const std::function<std::vector<double>(uint64_t, uint32_t)> &trajectory) {
  const vmfer_env_t *e = env.raw();
  const uint32_t w = 64, h = 48;
  std::vector<float> obs(env.spec().obs_dim);
  std::vector<uint8_t> frame(w * h * 3), again(w * h * 3);
  bool complete = false;
  suite.run(who + "the render extension is complete with valid info", [&] {
    EXPECT(render.info && render.render, "a NULL member");
    const vmfer_env_render_info_t *i = render.info(e);
    EXPECT(i != nullptr, "info() returned NULL");
    EXPECT(i->step_seconds > 0 && std::isfinite(i->step_seconds),
           "step_seconds is not finite and > 0");
    EXPECT(i->default_width >= 1 && i->default_height >= 1 &&
               i->default_width <= i->max_width &&
               i->default_height <= i->max_height,
           "the default size is not between 1 and the maximum");
    EXPECT(i->max_width >= w && i->max_height >= h,
           "the maximum size is below 64x48");
    complete = true;
  });
  if (!complete) return;
  suite.run(who + "render refuses a size of 0 and a NULL buffer", [&] {
    EXPECT(e->reset(e, 13, obs.data()) == VMFER_OK, "reset failed");
    EXPECT(render.render(e, 0, h, frame.data()) == VMFER_ERROR_INVALID_ARGUMENT,
           "a width of 0 was not refused with VMFER_ERROR_INVALID_ARGUMENT");
    EXPECT(e->last_error(e) && e->last_error(e)[0], "no last_error message");
    EXPECT(render.render(e, w, h, nullptr) == VMFER_ERROR_INVALID_ARGUMENT,
           "a NULL rgb_out was not refused with VMFER_ERROR_INVALID_ARGUMENT");
  });
  suite.run(who + "render draws the same frame for the same state", [&] {
    EXPECT(e->reset(e, 13, obs.data()) == VMFER_OK, "reset failed");
    const int32_t st = render.render(e, w, h, frame.data());
    if (st == VMFER_ERROR_UNSUPPORTED)
      throw Skip("this machine cannot render: " + err(e->last_error(e)));
    EXPECT(st == VMFER_OK, std::string("render failed (") + status_name(st) +
                               "): " + err(e->last_error(e)));
    EXPECT(render.render(e, w, h, again.data()) == VMFER_OK,
           "the second render failed: " + err(e->last_error(e)));
    EXPECT(frame == again, "two frames of the same state differ");
  });
  suite.run(who + "rendering does not change the trajectory", [&] {
    const uint32_t n = std::min<uint32_t>(env.spec().max_episode_steps, 20);
    const std::vector<double> plain = trajectory(21, n);
    // The same trajectory with a frame drawn after reset and every step.
    EXPECT(e->reset(e, 21, obs.data()) == VMFER_OK, "reset failed");
    const int32_t st = render.render(e, w, h, frame.data());
    if (st == VMFER_ERROR_UNSUPPORTED)
      throw Skip("this machine cannot render: " + err(e->last_error(e)));
    EXPECT(st == VMFER_OK, "render failed: " + err(e->last_error(e)));
    std::vector<double> drawn(obs.begin(), obs.end());
    std::vector<float> a(env.spec().action_dim);
    const vmfer_env_spec_t &spec = env.spec();
    for (uint32_t t = 0; t < n; ++t) {
      for (uint32_t j = 0; j < spec.action_dim; ++j) {
        const double u = 0.5 + 0.4 * std::sin(double(t) * 0.7 + j);
        a[j] = float(spec.action_low[j] +
                     u * (spec.action_high[j] - spec.action_low[j]));
      }
      vmfer_step_result_t r{};
      EXPECT(e->step(e, a.data(), obs.data(), &r) == VMFER_OK,
             "step failed: " + err(e->last_error(e)));
      EXPECT(render.render(e, w, h, frame.data()) == VMFER_OK,
             "render failed: " + err(e->last_error(e)));
      drawn.insert(drawn.end(), obs.begin(), obs.end());
      drawn.push_back(r.reward);
      if (r.terminated || r.truncated) break;
    }
    EXPECT(drawn == plain, "the trajectory differs when frames are drawn");
  });
}

/// A fixed-seed sequence of calls with bad arguments, each of which the
/// contract refuses; after each, the instance must still step.
void check_env_bad_calls(Suite &suite, const std::string &who, const Plugin &p,
                         const ResolvedParams &params, Services &svc) {
  suite.run(
      who + "bad arguments are refused with a message (seeded calls)", [&] {
        EnvHandle env(p, params, svc);
        const vmfer_env_t *e = env.raw();
        const vmfer_env_spec_t &spec = env.spec();
        std::vector<float> a(spec.action_dim), obs(spec.obs_dim);
        for (uint32_t j = 0; j < spec.action_dim; ++j)
          a[j] = 0.5f * (spec.action_low[j] + spec.action_high[j]);
        vmfer_step_result_t r{};
        auto refuse = [&](const std::string &call, int32_t want,
                          const std::function<int32_t()> &make) {
          suite.call(call);
          // The call, then its last_error() (arguments have no order).
          const int32_t st = make();
          expect_refused(st, want, e->last_error(e), call);
        };
        const auto *render = static_cast<const vmfer_env_render_t *>(
            e->get_extension(e, VMFER_EXT_ENV_RENDER));
        const vmfer_env_render_info_t *ri =
            render && render->info && render->render ? render->info(e)
                                                     : nullptr;
        std::vector<uint8_t> frame(std::size_t(8) * 8 * 3);
        refuse("step before the first reset", VMFER_ERROR_INVALID_STATE,
               [&] { return e->step(e, a.data(), obs.data(), &r); });
        if (const vmfer_env_goal_t *goal = env.goal()) {
          std::vector<float> g(2 * std::size_t(spec.goal_dim));
          refuse("goals before the first reset", VMFER_ERROR_INVALID_STATE,
                 [&] {
                   return goal->goals(e, g.data(), g.data() + spec.goal_dim);
                 });
        }
        if (ri)
          refuse("render before the first reset", kAnyError,
                 [&] { return render->render(e, 8, 8, frame.data()); });
        suite.call("reset");
        EXPECT(e->reset(e, 1, obs.data()) == VMFER_OK,
               "reset failed: " + err(e->last_error(e)));
        Draw draw(0x656e76);
        for (int round = 0; round < 64; ++round) {
          switch (ri ? draw.below(4) : 0) {
            case 0: {  // a non-finite action
              const uint32_t j = draw.below(spec.action_dim);
              const float keep = a[j], bad = draw.non_finite();
              a[j] = bad;
              refuse(
                  "step with action[" + std::to_string(j) + "] = " + str(bad),
                  VMFER_ERROR_NOT_FINITE,
                  [&] { return e->step(e, a.data(), obs.data(), &r); });
              a[j] = keep;
              break;
            }
            case 1:
              refuse("render into a NULL buffer", VMFER_ERROR_INVALID_ARGUMENT,
                     [&] { return render->render(e, 8, 8, nullptr); });
              break;
            case 2: {
              const bool width = draw.below(2) == 0;
              refuse(std::string("render with a ") +
                         (width ? "width" : "height") + " of 0",
                     VMFER_ERROR_INVALID_ARGUMENT, [&] {
                       return render->render(e, width ? 0 : 8, width ? 8 : 0,
                                             frame.data());
                     });
              break;
            }
            default: {  // one pixel wider or higher than the maximum
              const bool width = draw.below(2) == 0;
              const uint64_t w = width ? uint64_t(ri->max_width) + 1 : 1;
              const uint64_t h = width ? 1 : uint64_t(ri->max_height) + 1;
              if (w * h * 3 > (uint64_t(64) << 20) || w > UINT32_MAX ||
                  h > UINT32_MAX)
                break;
              std::vector<uint8_t> big(w * h * 3);
              refuse(std::string("render ") + (width ? "wider" : "higher") +
                         " than the info's maximum",
                     VMFER_ERROR_INVALID_ARGUMENT, [&] {
                       return render->render(e, uint32_t(w), uint32_t(h),
                                             big.data());
                     });
            }
          }
          // Still usable: a good step, and a new episode when one ends.
          suite.call("step after a refused call");
          EXPECT(e->step(e, a.data(), obs.data(), &r) == VMFER_OK,
                 "step fails after a refused call: " + err(e->last_error(e)));
          if (r.terminated || r.truncated) {
            suite.call("reset after a refused call");
            EXPECT(
                e->reset(e, uint64_t(round) + 2, obs.data()) == VMFER_OK,
                "reset fails after a refused call: " + err(e->last_error(e)));
          }
        }
      });
}

void check_env(Suite &suite, const Plugin &p, Services &svc, HostRunner &host) {
  const ResolvedParams params = defaults(p);
  std::unique_ptr<EnvHandle> env;
  const std::string who = "env " + p.id + ": ";
  suite.run(who + "creates with default parameters and a valid spec",
            [&] { env = std::make_unique<EnvHandle>(p, params, svc); });
  if (!env) return;
  const vmfer_env_t *e = env->raw();
  const vmfer_env_spec_t spec = env->spec();
  std::vector<float> a(spec.action_dim), obs(spec.obs_dim), obs2(spec.obs_dim);
  auto mid_action = [&](uint64_t t) {
    for (uint32_t j = 0; j < spec.action_dim; ++j) {
      const double u = 0.5 + 0.4 * std::sin(double(t) * 0.7 + j);
      a[j] = float(spec.action_low[j] +
                   u * (spec.action_high[j] - spec.action_low[j]));
    }
  };
  // A trajectory of up to `steps` steps from reset(seed): observations and
  // rewards concatenated.
  auto trajectory = [&](uint64_t seed, uint32_t steps) {
    std::vector<double> out;
    EXPECT(e->reset(e, seed, obs.data()) == VMFER_OK,
           "reset failed: " + err(e->last_error(e)));
    out.insert(out.end(), obs.begin(), obs.end());
    for (uint32_t t = 0; t < steps; ++t) {
      mid_action(t);
      vmfer_step_result_t r{};
      EXPECT(e->step(e, a.data(), obs.data(), &r) == VMFER_OK,
             "step failed: " + err(e->last_error(e)));
      out.insert(out.end(), obs.begin(), obs.end());
      out.push_back(r.reward);
      if (r.terminated || r.truncated) break;
    }
    return out;
  };

  suite.run(who + "reset writes a finite observation", [&] {
    std::fill(obs.begin(), obs.end(), std::numeric_limits<float>::quiet_NaN());
    EXPECT(e->reset(e, 7, obs.data()) == VMFER_OK,
           "reset failed: " + err(e->last_error(e)));
    EXPECT(finite(obs),
           "observation has entries that were not written or not finite");
  });
  suite.run(who + "an episode ends by max_episode_steps with finite outcomes",
            [&] {
              EXPECT(e->reset(e, 11, obs.data()) == VMFER_OK, "reset failed");
              for (uint32_t t = 0;; ++t) {
                EXPECT(t < spec.max_episode_steps,
                       "no episode end after max_episode_steps steps");
                mid_action(t);
                vmfer_step_result_t r{};
                r.terminated = r.truncated = -1;
                EXPECT(e->step(e, a.data(), obs.data(), &r) == VMFER_OK,
                       "step " + std::to_string(t) +
                           " failed: " + err(e->last_error(e)));
                EXPECT(finite(obs) && std::isfinite(r.reward),
                       "non-finite observation or reward");
                EXPECT((r.terminated == 0 || r.terminated == 1) &&
                           (r.truncated == 0 || r.truncated == 1),
                       "terminated/truncated are not 0 or 1");
                if (r.terminated || r.truncated) break;
              }
            });
  suite.run(who + "step after the end of an episode is refused", [&] {
    vmfer_step_result_t r{};
    const int32_t st = e->step(e, a.data(), obs.data(), &r);
    EXPECT(st != VMFER_OK, "step succeeded after the episode ended");
    EXPECT(e->last_error(e) && e->last_error(e)[0], "no last_error message");
  });
  suite.run(who + "a non-finite action is refused with a message", [&] {
    EXPECT(e->reset(e, 3, obs.data()) == VMFER_OK, "reset failed");
    std::vector<float> bad(spec.action_dim, 0.0f);
    bad[0] = std::numeric_limits<float>::quiet_NaN();
    vmfer_step_result_t r{};
    EXPECT(e->step(e, bad.data(), obs.data(), &r) != VMFER_OK,
           "NaN action accepted");
    EXPECT(e->last_error(e) && e->last_error(e)[0], "no last_error message");
  });
  suite.run(who + "the same seed gives the same trajectory", [&] {
    const uint32_t n = std::min<uint32_t>(spec.max_episode_steps, 50);
    EXPECT(trajectory(42, n) == trajectory(42, n),
           "two runs from reset(42) differ");
  });
  suite.run(who + "two live instances stepped in turn do not interfere", [&] {
    // The host keeps several instances of one plugin alive at once (the
    // training and the evaluation environment): each must own its state.
    const uint32_t n = std::min<uint32_t>(spec.max_episode_steps, 50);
    const auto alone = trajectory(42, n);
    EnvHandle other_handle(p, params, svc);
    const vmfer_env_t *o = other_handle.raw();
    std::vector<float> obs_o(spec.obs_dim);
    EXPECT(e->reset(e, 42, obs.data()) == VMFER_OK, "reset failed");
    EXPECT(o->reset(o, 43, obs_o.data()) == VMFER_OK,
           "reset of the second instance failed");
    std::vector<double> mine(obs.begin(), obs.end());
    bool done = false, other_done = false;
    for (uint32_t t = 0; t < n && !done; ++t) {
      mid_action(t);
      vmfer_step_result_t r{};
      EXPECT(e->step(e, a.data(), obs.data(), &r) == VMFER_OK, "step failed");
      mine.insert(mine.end(), obs.begin(), obs.end());
      mine.push_back(r.reward);
      done = r.terminated || r.truncated;
      if (other_done) {
        EXPECT(o->reset(o, 44 + t, obs_o.data()) == VMFER_OK,
               "reset of the second instance failed");
        other_done = false;
        continue;
      }
      // The other instance takes a different action in a different episode.
      mid_action(t + 17);
      vmfer_step_result_t q{};
      EXPECT(o->step(o, a.data(), obs_o.data(), &q) == VMFER_OK,
             "step of the second instance failed");
      other_done = q.terminated || q.truncated;
    }
    EXPECT(mine == alone,
           "the trajectory from reset(42) changes when a second instance is "
           "stepped in between: instances share state");
  });
  suite.run(who + "save then load resumes identically", [&] {
    EXPECT(e->reset(e, 5, obs.data()) == VMFER_OK, "reset failed");
    mid_action(0);
    vmfer_step_result_t r{};
    EXPECT(e->step(e, a.data(), obs.data(), &r) == VMFER_OK, "step failed");
    MemoryOStream out;
    const int32_t st = e->save(e, out.c());
    if (st == VMFER_ERROR_UNSUPPORTED) throw Skip("save is unsupported");
    EXPECT(st == VMFER_OK, "save failed: " + err(e->last_error(e)));
    auto rest = [&] {
      std::vector<double> v;
      for (uint32_t t = 1; t < 6; ++t) {
        mid_action(t);
        vmfer_step_result_t q{};
        if (e->step(e, a.data(), obs.data(), &q) != VMFER_OK) break;
        v.insert(v.end(), obs.begin(), obs.end());
        v.push_back(q.reward);
        if (q.terminated || q.truncated) break;
      }
      return v;
    };
    const auto first = rest();
    MemoryIStream in(out.bytes());
    EXPECT(e->load(e, in.c()) == VMFER_OK,
           "load failed: " + err(e->last_error(e)));
    EXPECT(rest() == first, "the trajectory after load differs");
    const std::vector<uint8_t> junk = {1, 2, 3};
    MemoryIStream bad(junk);
    EXPECT(e->load(e, bad.c()) != VMFER_OK, "load accepted a foreign blob");
  });
  if (env->goal()) {
    suite.run(who + "compute_reward agrees with the step reward", [&] {
      const uint32_t g = spec.goal_dim;
      std::vector<float> ach(g), des(g);
      EXPECT(e->reset(e, 9, obs.data()) == VMFER_OK, "reset failed");
      for (uint32_t t = 0; t < 10; ++t) {
        mid_action(t);
        vmfer_step_result_t r{};
        EXPECT(e->step(e, a.data(), obs.data(), &r) == VMFER_OK, "step failed");
        env->goals(ach.data(), des.data());
        float rew = 0;
        env->compute_reward(1, ach.data(), des.data(), &rew);
        EXPECT(std::fabs(rew - r.reward) <= 1e-5 * (1 + std::fabs(r.reward)),
               "compute_reward " + std::to_string(rew) + " != step reward " +
                   std::to_string(r.reward));
        if (r.terminated || r.truncated) break;
      }
    });
  }
  const auto *render = static_cast<const vmfer_env_render_t *>(
      e->get_extension(e, VMFER_EXT_ENV_RENDER));
  if (render) check_env_render(suite, who, *env, *render, trajectory);
  check_env_bad_calls(suite, who, p, params, svc);
  check_memory(suite, who, [&] { EnvHandle again(p, params, svc); });
  check_training(suite, who, host, p, [&](const auto &) {
    return TrainingPlan{part("env", p.id) + part("algorithm", "random"),
                        {"algorithm random", "sampler uniform"}};
  });
}

// --- algorithms -------------------------------------------------------------

/// Whether the algorithm makes feedback of the kind.
bool makes(const AlgorithmHandle &alg, const char *kind) {
  for (const auto &src : alg.feedback_sources())
    if (src.kind == kind) return true;
  return false;
}

/// The kinds this checker can read that the algorithm makes, in the
/// algorithm's order.
std::vector<const char *> known_kinds(const AlgorithmHandle &alg) {
  std::vector<const char *> kinds;
  for (const auto &src : alg.feedback_sources())
    for (const char *k :
         {VMFER_FEEDBACK_ACTION_GRADIENTS, VMFER_FEEDBACK_ACTOR_WEIGHTS,
          VMFER_FEEDBACK_ACTOR_ACTIONS})
      if (src.kind == k) kinds.push_back(k);
  return kinds;
}

/// A copy of the arrays of blocks of known kinds (as known_kinds lists
/// them), for batch size n.
std::vector<std::vector<float>> copy_blocks(
    const AlgorithmHandle &alg, const std::vector<const char *> &kinds,
    const std::vector<vmfer_feedback_block_t> &blocks, uint32_t n) {
  const std::size_t K = alg.info().num_critics;
  std::vector<std::vector<float>> out;
  for (std::size_t j = 0; j < kinds.size(); ++j) {
    const void *data = blocks[j].data;
    if (kinds[j] == std::string(VMFER_FEEDBACK_ACTION_GRADIENTS)) {
      const auto &g =
          *static_cast<const vmfer_feedback_action_gradients_t *>(data);
      out.emplace_back(g.gradients, g.gradients + K * n * g.action_dim);
    } else if (kinds[j] == std::string(VMFER_FEEDBACK_ACTOR_WEIGHTS)) {
      const auto &w =
          *static_cast<const vmfer_feedback_actor_weights_t *>(data);
      out.emplace_back(w.weights, w.weights + K * n);
    } else {
      const auto &a =
          *static_cast<const vmfer_feedback_actor_actions_t *>(data);
      out.emplace_back(a.actions, a.actions + std::size_t(n) * a.action_dim);
    }
  }
  return out;
}

/// The state blob of the algorithm; Skip when it cannot save.
std::vector<uint8_t> saved_or_skip(const vmfer_algorithm_t *x,
                                   const char *why) {
  MemoryOStream out;
  const int32_t st = x->save(x, out.c());
  if (st == VMFER_ERROR_UNSUPPORTED)
    throw Skip(std::string("save is unsupported: ") + why);
  EXPECT(st == VMFER_OK, "save failed: " + err(x->last_error(x)));
  return out.bytes();
}

void load_state(const vmfer_algorithm_t *x, const std::vector<uint8_t> &state) {
  MemoryIStream in(state);
  EXPECT(x->load(x, in.c()) == VMFER_OK,
         "load failed: " + err(x->last_error(x)));
}

/// Checks of the action gradients against the critic values
/// (vmfer/ext/critic-values.h), and of compute() against update_actor().
void check_algorithm_feedback(Suite &suite, const std::string &who,
                              AlgorithmHandle &alg, const vmfer_batch_t &batch,
                              const float *low, const float *high) {
  const vmfer_algorithm_t *x = alg.raw();
  const uint32_t n = batch.size, d = batch.action_dim;
  const uint32_t K = alg.info().num_critics;
  const auto *cv = static_cast<const vmfer_algorithm_critic_values_t *>(
      x->get_extension(x, VMFER_EXT_ALGORITHM_CRITIC_VALUES));
  // Q_k(s_i, a_i) for the batch's observations and the given actions.
  auto q_values = [&](const std::vector<float> &a) {
    std::vector<float> q(std::size_t(K) * n,
                         std::numeric_limits<float>::quiet_NaN());
    suite.call("q_values");
    const int32_t st = cv->q_values(x, n, batch.obs, a.data(), q.data());
    EXPECT(st == VMFER_OK, std::string("q_values failed (") + status_name(st) +
                               "): " + err(x->last_error(x)));
    EXPECT(finite(q),
           "q_values left values unwritten or wrote non-finite ones");
    return q;
  };
  suite.run(who + "critic values are read-only and repeat exactly", [&] {
    if (!cv) throw Skip("no critic-values extension");
    EXPECT(cv->q_values != nullptr,
           "the critic-values extension has a NULL q_values");
    const std::vector<float> a(batch.action, batch.action + std::size_t(n) * d);
    EXPECT(q_values(a) == q_values(a), "two calls on the same input differ");
    // The same TD errors and exploring actions follow with or without it.
    const auto state = saved_or_skip(x, "only repeatability checked");
    auto after = [&](bool with_values) {
      load_state(x, state);
      if (with_values) q_values(a);
      std::vector<float> td(n), acts(std::size_t(n) * d);
      EXPECT(x->update_critic(x, &batch, td.data()) == VMFER_OK,
             "update_critic failed: " + err(x->last_error(x)));
      EXPECT(x->act(x, n, batch.obs, 0, acts.data()) == VMFER_OK, "act failed");
      td.insert(td.end(), acts.begin(), acts.end());
      return td;
    };
    const auto plain = after(false);
    EXPECT(after(true) == plain,
           "the TD errors and actions after q_values differ from those "
           "without: q_values changed the state");
    load_state(x, state);
  });
  suite.run(
      who + "action gradients match differences of the critic values", [&] {
        if (!makes(alg, VMFER_FEEDBACK_ACTION_GRADIENTS))
          throw Skip("makes no action gradients");
        if (!cv) throw Skip("no critic-values extension");
        if (!makes(alg, VMFER_FEEDBACK_ACTOR_ACTIONS))
          throw Skip("does not report the actions of its gradients");
        std::vector<const char *> kinds = {VMFER_FEEDBACK_ACTION_GRADIENTS,
                                           VMFER_FEEDBACK_ACTOR_ACTIONS};
        if (makes(alg, VMFER_FEEDBACK_ACTOR_WEIGHTS))
          kinds.push_back(VMFER_FEEDBACK_ACTOR_WEIGHTS);
        std::vector<vmfer_feedback_block_t> blocks(kinds.size());
        suite.call("feedback compute");
        alg.feedback(batch, uint32_t(kinds.size()), kinds.data(), blocks.data(),
                     false);
        const auto copies = copy_blocks(alg, kinds, blocks, n);
        const std::vector<float> &g = copies[0], &a = copies[1];
        for (uint32_t i = 0; i < n && kinds.size() == 3; ++i) {
          double sum = 0;
          for (uint32_t k = 0; k < K; ++k)
            sum += copies[2][std::size_t(i) * K + k];
          EXPECT(std::fabs(sum - 1.0) <= 1e-4,
                 "the actor weights of sample " + std::to_string(i) +
                     " sum to " + std::to_string(sum));
        }
        for (uint32_t i = 0; i < n * d; ++i) {
          const float lo = low[i % d], hi = high[i % d];
          const float slack =
              kActionSlack * std::max({1.0f, std::fabs(lo), std::fabs(hi)});
          EXPECT(a[i] >= lo - slack && a[i] <= hi + slack,
                 "actor action " + str(a[i]) + " is outside the action box");
        }
        // Central differences of Q_k in each action coordinate, at step h
        // for the whole batch. A ReLU kink within [a - h, a + h] makes the
        // quotient meaningless: such entries show as forward and backward
        // quotients that disagree, and are skipped (at most a tenth of them).
        // Two kinks, one on each side, can make the quotients agree on a
        // value that is not the gradient: an entry that differs from its
        // gradient is compared again at the smaller steps, with only its own
        // coordinate moved (Q of sample i depends only on its action), and
        // fails if it differs at every step. At most a tenth of the entries
        // are rechecked, which bounds the q_values calls.
        const float steps[] = {1e-3f, 1e-3f / 4, 1e-3f / 16};
        constexpr std::size_t kSteps = sizeof steps / sizeof steps[0];
        // One entry's quotients at one step, from Q at a + hu, a and a - hd
        // (the steps as the floats hold them). A float q is rounded by up to
        // |q| 2^-24 (6e-8), and a network's arithmetic adds some more: the
        // tolerances allow 4 such roundings of each value, divided by the
        // step, which matters at the smaller steps.
        struct Quotients {
          float step;
          double fwd, bwd, central, rounding;
          bool agree;
        };
        auto quotients = [](float step, double qu, double q, double qd,
                            double hu, double hd) {
          constexpr double kRounding = 4 * 0x1p-24;
          const double ru = kRounding * std::fabs(qu),
                       r = kRounding * std::fabs(q),
                       rd = kRounding * std::fabs(qd);
          Quotients f{step,
                      (qu - q) / hu,
                      (q - qd) / hd,
                      (qu - qd) / (hu + hd),
                      (ru + rd) / (hu + hd),
                      false};
          f.agree = std::fabs(f.fwd - f.bwd) <= 0.02 * std::fabs(f.fwd) + 1e-3 +
                                                    (ru + r) / hu +
                                                    (r + rd) / hd;
          return f;
        };
        auto matches = [](double got, const Quotients &f) {
          return f.agree &&
                 std::fabs(got - f.central) <=
                     std::max(kGradientMargin,
                              kGradientTolerance * std::fabs(f.central)) +
                         f.rounding;
        };
        auto entry = [](uint32_t k, uint32_t i, uint32_t j, double got) {
          return "critic " + std::to_string(k) + ", sample " +
                 std::to_string(i) + ", action " + std::to_string(j) +
                 ": the gradient is " + str(float(got)) +
                 ", the central difference of q_values ";
        };
        const std::vector<float> mid = q_values(a);
        const uint32_t entries = K * n * d;
        uint32_t skipped = 0, compared = 0, rechecked = 0;
        for (uint32_t j = 0; j < d; ++j) {
          std::vector<float> up = a, down = a;
          for (uint32_t i = 0; i < n; ++i) {
            up[std::size_t(i) * d + j] += steps[0];
            down[std::size_t(i) * d + j] -= steps[0];
          }
          const std::vector<float> qu = q_values(up), qd = q_values(down);
          for (uint32_t i = 0; i < n; ++i) {
            const std::size_t ai = std::size_t(i) * d + j;
            // Q at the smaller steps with only a_ij moved, for every critic:
            // made when the first entry of sample i needs them.
            std::vector<std::vector<float>> near_up, near_down;
            std::vector<double> near_hu, near_hd;
            for (uint32_t k = 0; k < K; ++k) {
              const std::size_t at = std::size_t(k) * n + i;
              const double got = g[at * d + j];
              const Quotients f =
                  quotients(steps[0], qu[at], mid[at], qd[at],
                            double(up[ai]) - a[ai], double(a[ai]) - down[ai]);
              if (!f.agree) {
                ++skipped;
                continue;
              }
              ++compared;
              if (matches(got, f)) continue;
              if (++rechecked * 10 > entries)
                throw std::runtime_error(
                    "more than a tenth of the entries (" +
                    std::to_string(rechecked) + " of " +
                    std::to_string(entries) +
                    ") differ from the central difference of q_values at "
                    "step " +
                    str(steps[0]) + ", too many to recheck at smaller steps; " +
                    "the last: " + entry(k, i, j, got) + str(float(f.central)));
              std::vector<Quotients> tried = {f};
              for (std::size_t s = 1; s < kSteps && !matches(got, tried.back());
                   ++s) {
                if (near_up.size() < s) {
                  std::vector<float> u = a, dn = a;
                  u[ai] += steps[s];
                  dn[ai] -= steps[s];
                  near_up.push_back(q_values(u));
                  near_down.push_back(q_values(dn));
                  near_hu.push_back(double(u[ai]) - a[ai]);
                  near_hd.push_back(double(a[ai]) - dn[ai]);
                }
                tried.push_back(quotients(steps[s], near_up[s - 1][at], mid[at],
                                          near_down[s - 1][at], near_hu[s - 1],
                                          near_hd[s - 1]));
              }
              if (matches(got, tried.back())) continue;
              std::string at_steps;
              for (std::size_t s = 0; s < tried.size(); ++s) {
                const Quotients &t = tried[s];
                at_steps += (s == 0                  ? ""
                             : s + 1 == tried.size() ? " and "
                                                     : ", ") +
                            str(float(t.central)) + " at step " + str(t.step);
                if (!t.agree)
                  at_steps += " (forward " + str(float(t.fwd)) +
                              " and backward " + str(float(t.bwd)) +
                              " disagree)";
              }
              throw std::runtime_error(entry(k, i, j, got) + at_steps);
            }
          }
        }
        EXPECT(
            skipped * 10 <= skipped + compared,
            std::to_string(skipped) + " of " +
                std::to_string(skipped + compared) +
                " entries have one-sided differences that disagree: the critic "
                "values are not smooth around the actions");
      });
  suite.run(
      who + "compute gives the blocks update_actor gives from the same state",
      [&] {
        const std::vector<const char *> kinds = known_kinds(alg);
        if (alg.feedback_sources().empty()) throw Skip("no feedback extension");
        if (kinds.empty())
          throw Skip("makes no feedback kind this checker reads");
        const auto state =
            saved_or_skip(x, "the state cannot be restored between the calls");
        std::vector<vmfer_feedback_block_t> blocks(kinds.size());
        suite.call("feedback compute");
        alg.feedback(batch, uint32_t(kinds.size()), kinds.data(), blocks.data(),
                     false);
        const auto computed = copy_blocks(alg, kinds, blocks, n);
        load_state(x, state);
        suite.call("feedback update_actor");
        alg.feedback(batch, uint32_t(kinds.size()), kinds.data(), blocks.data(),
                     true);
        const auto trained = copy_blocks(alg, kinds, blocks, n);
        load_state(x, state);
        for (std::size_t j = 0; j < kinds.size(); ++j)
          for (std::size_t i = 0; i < computed[j].size(); ++i)
            if (std::memcmp(&computed[j][i], &trained[j][i], sizeof(float)) !=
                0)
              throw std::runtime_error(
                  std::string(kinds[j]) + " entry " + std::to_string(i) + ": " +
                  str(trained[j][i]) + " from update_actor, " +
                  str(computed[j][i]) + " from compute");
      });
  suite.run(
      who + "update_actor with feedback trains exactly as update_actor", [&] {
        if (alg.feedback_sources().empty()) throw Skip("no feedback extension");
        const auto state =
            saved_or_skip(x, "the state cannot be restored between the calls");
        std::vector<const char *> kinds;
        for (const auto &src : alg.feedback_sources())
          kinds.push_back(src.kind.c_str());
        std::vector<vmfer_feedback_block_t> blocks(kinds.size());
        // The evaluation policy after each kind of step. Making the blocks
        // may draw random numbers that update_actor does not (as compute
        // may), so only outputs that do not depend on the random generator
        // are compared.
        auto actions = [&] {
          std::vector<float> out(std::size_t(2) * n * d);
          for (int half = 0; half < 2; ++half)
            EXPECT(x->act(x, n, half ? batch.next_obs : batch.obs, 1,
                          out.data() + std::size_t(half) * n * d) == VMFER_OK,
                   "act failed: " + err(x->last_error(x)));
          return out;
        };
        const auto now = actions();
        load_state(x, state);
        std::vector<float> scratch(std::size_t(n) * d);
        EXPECT(x->act(x, n, batch.obs, 0, scratch.data()) == VMFER_OK,
               "act failed: " + err(x->last_error(x)));
        if (actions() != now)
          throw Skip("the evaluation policy draws random numbers");
        load_state(x, state);
        suite.call("update_actor");
        EXPECT(x->update_actor(x, &batch) == VMFER_OK,
               "update_actor failed: " + err(x->last_error(x)));
        const auto plain = actions();
        load_state(x, state);
        suite.call("feedback update_actor");
        alg.feedback(batch, uint32_t(kinds.size()), kinds.data(), blocks.data(),
                     true);
        const auto with = actions();
        load_state(x, state);
        EXPECT(with == plain,
               "the evaluation actions after update_actor with feedback "
               "differ from those after update_actor");
      });
}

/// A fixed-seed sequence of calls with bad arguments, each of which the
/// contract refuses; after each, the instance must still act.
void check_algorithm_bad_calls(Suite &suite, const std::string &who,
                               const Plugin &p, const ResolvedParams &params,
                               const vmfer_algorithm_setup_t &setup,
                               Services &svc) {
  suite.run(
      who + "bad arguments are refused with a message (seeded calls)", [&] {
        AlgorithmHandle alg(p, params, setup, svc);
        const vmfer_algorithm_t *x = alg.raw();
        const uint32_t od = setup.obs_dim, ad = setup.action_dim;
        const uint32_t m = setup.max_batch_size, cap = m + 1;
        // Big enough for every bad shape below.
        std::vector<float> obs(std::size_t(cap) * (od + 1)),
            act(std::size_t(cap) * (ad + 1)), rew(cap), next(obs.size()),
            term(cap, 0.0f), w(cap, 1.0f), out(act.size()),
            q(std::size_t(alg.info().num_critics) * cap);
        std::vector<uint64_t> slots(cap);
        for (std::size_t i = 0; i < obs.size(); ++i) {
          obs[i] = float(std::sin(0.3 * double(i)));
          next[i] = float(std::cos(0.2 * double(i)));
        }
        for (std::size_t i = 0; i < act.size(); ++i) {
          const uint32_t j = uint32_t(i % ad);
          act[i] = setup.action_low[j] +
                   0.5f * (setup.action_high[j] - setup.action_low[j]);
        }
        for (uint32_t i = 0; i < cap; ++i) {
          rew[i] = float(i % 3) - 1.0f;
          slots[i] = i;
        }
        auto batch = [&](uint32_t size, uint32_t o, uint32_t a) {
          return vmfer_batch_t{size,       o,           a,
                               0,          obs.data(),  act.data(),
                               rew.data(), next.data(), term.data(),
                               w.data(),   slots.data()};
        };
        const auto *fb = static_cast<const vmfer_algorithm_feedback_t *>(
            alg.feedback_sources().empty()
                ? nullptr
                : x->get_extension(x, VMFER_EXT_ALGORITHM_FEEDBACK));
        const char *kind =
            fb ? alg.feedback_sources()[0].kind.c_str() : nullptr;
        vmfer_feedback_block_t block{};
        const auto *cv = static_cast<const vmfer_algorithm_critic_values_t *>(
            x->get_extension(x, VMFER_EXT_ALGORITHM_CRITIC_VALUES));
        Draw draw(0x766d666572);
        // The calls that take a batch (batch.h).
        const char *const names[4] = {"update_critic", "update_actor",
                                      "feedback compute",
                                      "feedback update_actor"};
        auto batch_call = [&](uint32_t which, const vmfer_batch_t *b) {
          switch (which) {
            case 0:
              return x->update_critic(x, b, nullptr);
            case 1:
              return x->update_actor(x, b);
            case 2:
              return fb->compute(x, b, 1, &kind, &block);
            default:
              return fb->update_actor(x, b, 1, &kind, &block);
          }
        };
        const uint32_t batch_calls = fb ? 4 : 2;
        auto refuse = [&](const std::string &call, int32_t want,
                          const std::function<int32_t()> &make) {
          suite.call(call);
          // The call, then its last_error() (arguments have no order).
          const int32_t st = make();
          expect_refused(st, want, x->last_error(x), call);
        };
        for (int round = 0; round < 96; ++round) {
          const uint32_t which = draw.below(batch_calls);
          const std::string name = names[which];
          switch (draw.below(cv ? 7 : 5)) {
            case 0: {  // a batch of the wrong size or shape, or none
              const uint32_t how = draw.below(5);
              const vmfer_batch_t b = batch(how == 0   ? 0
                                            : how == 1 ? m + 1
                                                       : m,
                                            od + (how == 2), ad + (how == 3));
              const char *what[5] = {
                  "a batch of size 0", "a batch of max_batch_size + 1",
                  "a batch of obs_dim + 1", "a batch of action_dim + 1",
                  "a NULL batch"};
              refuse(
                  name + " with " + what[how], VMFER_ERROR_INVALID_ARGUMENT,
                  [&] { return batch_call(which, how == 4 ? nullptr : &b); });
              break;
            }
            case 1: {  // a non-finite observation
              const uint32_t n = 1 + draw.below(m), i = draw.below(n * od);
              const float keep = obs[i], bad = draw.non_finite();
              obs[i] = bad;
              const vmfer_batch_t b = batch(n, od, ad);
              refuse(
                  name + " with obs[" + std::to_string(i) + "] = " + str(bad),
                  VMFER_ERROR_NOT_FINITE,
                  [&] { return batch_call(which, &b); });
              obs[i] = keep;
              break;
            }
            case 2: {  // a non-finite value in a field only the critic step
                       // reads
              const uint32_t n = 1 + draw.below(m), field = draw.below(5);
              std::vector<float> *const fields[5] = {&act, &rew, &next, &term,
                                                     &w};
              const char *field_names[5] = {"action", "reward", "next_obs",
                                            "terminated", "weight"};
              const uint32_t per = field == 0 ? ad : field == 2 ? od : 1;
              const uint32_t i = draw.below(n * per);
              float &v = (*fields[field])[i];
              const float keep = v, bad = draw.non_finite();
              v = bad;
              const vmfer_batch_t b = batch(n, od, ad);
              refuse(std::string("update_critic with ") + field_names[field] +
                         "[" + std::to_string(i) + "] = " + str(bad),
                     VMFER_ERROR_NOT_FINITE,
                     [&] { return x->update_critic(x, &b, nullptr); });
              v = keep;
              break;
            }
            case 3:
            case 4: {  // act on a non-finite observation
              const uint32_t n = 1 + draw.below(m), i = draw.below(n * od);
              const float keep = obs[i], bad = draw.non_finite();
              obs[i] = bad;
              const int32_t det = int32_t(draw.below(2));
              refuse("act (deterministic = " + std::to_string(det) +
                         ") with obs[" + std::to_string(i) + "] = " + str(bad),
                     VMFER_ERROR_NOT_FINITE,
                     [&] { return x->act(x, n, obs.data(), det, out.data()); });
              obs[i] = keep;
              break;
            }
            case 5: {  // q_values of a bad size or with a NULL pointer
              const uint32_t how = draw.below(5);
              const char *what[5] = {"n = 0", "n = max_batch_size + 1",
                                     "a NULL obs", "a NULL action",
                                     "a NULL q_out"};
              refuse(std::string("q_values with ") + what[how],
                     VMFER_ERROR_INVALID_ARGUMENT, [&] {
                       return cv->q_values(x,
                                           how == 0   ? 0
                                           : how == 1 ? m + 1
                                                      : m,
                                           how == 2 ? nullptr : obs.data(),
                                           how == 3 ? nullptr : act.data(),
                                           how == 4 ? nullptr : q.data());
                     });
              break;
            }
            default: {  // q_values of non-finite input
              const uint32_t n = 1 + draw.below(m);
              const bool in_obs = draw.below(2) == 0;
              std::vector<float> &v = in_obs ? obs : act;
              const uint32_t i = draw.below(n * (in_obs ? od : ad));
              const float keep = v[i], bad = draw.non_finite();
              v[i] = bad;
              refuse(std::string("q_values with ") +
                         (in_obs ? "obs[" : "action[") + std::to_string(i) +
                         "] = " + str(bad),
                     VMFER_ERROR_NOT_FINITE, [&] {
                       return cv->q_values(x, n, obs.data(), act.data(),
                                           q.data());
                     });
              v[i] = keep;
            }
          }
          // Still usable: act (and now and then a critic step) on good input.
          suite.call("act after a refused call");
          EXPECT(x->act(x, m, obs.data(), 1, out.data()) == VMFER_OK &&
                     finite(std::vector<float>(
                         out.begin(), out.begin() + std::size_t(m) * ad)),
                 "act fails after a refused call: " + err(x->last_error(x)));
          if (round % 16 == 15) {
            const vmfer_batch_t b = batch(m, od, ad);
            suite.call("update_critic after refused calls");
            EXPECT(x->update_critic(x, &b, nullptr) == VMFER_OK,
                   "update_critic fails after refused calls: " +
                       err(x->last_error(x)));
          }
        }
      });
}

void check_algorithm(Suite &suite, const Plugin &p, Services &svc,
                     HostRunner &host) {
  const ResolvedParams params = defaults(p);
  const uint32_t od = 4, ad = 2, n = 16;
  const float low[ad] = {-1.0f, -2.0f}, high[ad] = {1.0f, 0.5f};
  vmfer_algorithm_setup_t setup{od, ad, low, high, n, 1, 12345};
  std::unique_ptr<AlgorithmHandle> alg;
  const std::string who = "algorithm " + p.id + ": ";
  suite.run(who + "creates with default parameters and valid info", [&] {
    alg = std::make_unique<AlgorithmHandle>(p, params, setup, svc);
  });
  if (!alg) return;
  const vmfer_algorithm_t *x = alg->raw();
  std::vector<float> obs(n * od), act(n * ad), rew(n), next(n * od),
      term(n, 0.0f), w(n, 1.0f);
  std::vector<uint64_t> slots(n);
  for (uint32_t i = 0; i < n * od; ++i) {
    obs[i] = float(std::sin(0.3 * i));
    next[i] = float(std::cos(0.2 * i));
  }
  for (uint32_t i = 0; i < n; ++i) {
    act[i * ad] = float(std::sin(1.0 * i));
    act[i * ad + 1] = -0.5f;
    rew[i] = float(i % 3) - 1.0f;
    slots[i] = i;
  }
  term[3] = 1.0f;
  vmfer_batch_t batch{n,           od,         ad,          0,
                      obs.data(),  act.data(), rew.data(),  next.data(),
                      term.data(), w.data(),   slots.data()};

  suite.run(who + "act returns finite actions inside the box", [&] {
    for (int det = 0; det < 2; ++det) {
      std::vector<float> out(n * ad, std::numeric_limits<float>::quiet_NaN());
      EXPECT(x->act(x, n, obs.data(), det, out.data()) == VMFER_OK,
             "act failed: " + err(x->last_error(x)));
      for (uint32_t i = 0; i < n * ad; ++i)
        EXPECT(std::isfinite(out[i]) && out[i] >= low[i % ad] &&
                   out[i] <= high[i % ad],
               "action " + std::to_string(out[i]) + " outside the box");
    }
  });
  suite.run(who + "update_critic reports finite non-negative TD errors", [&] {
    std::vector<float> td(n, -1.0f);
    EXPECT(x->update_critic(x, &batch, td.data()) == VMFER_OK,
           "update_critic failed: " + err(x->last_error(x)));
    for (float v : td)
      EXPECT(std::isfinite(v) && v >= 0, "TD error " + std::to_string(v));
    EXPECT(x->update_critic(x, &batch, nullptr) == VMFER_OK,
           "update_critic without TD failed");
  });
  suite.run(who + "update_actor succeeds", [&] {
    int32_t due = -1;
    EXPECT(x->actor_update_due(x, &due) == VMFER_OK,
           "actor_update_due failed: " + err(x->last_error(x)));
    EXPECT(due == 0 || due == 1,
           "actor_update_due wrote " + std::to_string(due));
    EXPECT(x->update_actor(x, &batch) == VMFER_OK,
           "update_actor failed: " + err(x->last_error(x)));
  });
  suite.run(
      who + "a non-finite batch is refused and the instance stays usable", [&] {
        std::vector<float> bad = rew;
        bad[5] = std::numeric_limits<float>::infinity();
        vmfer_batch_t b = batch;
        b.reward = bad.data();
        EXPECT(x->update_critic(x, &b, nullptr) != VMFER_OK,
               "a batch with an infinite reward was accepted");
        EXPECT(x->last_error(x) && x->last_error(x)[0],
               "no last_error message");
        std::vector<float> out(n * ad);
        EXPECT(
            x->act(x, n, obs.data(), 1, out.data()) == VMFER_OK && finite(out),
            "act fails after the refused batch");
      });
  if (!alg->feedback_sources().empty()) {
    suite.run(who + "feedback blocks are complete and finite", [&] {
      // AlgorithmHandle::feedback checks the blocks of the kinds this host
      // knows (shape, finite values, weights summing to 1); here every kind
      // is asked for, alone and from an actor update.
      std::vector<const char *> kinds;
      for (const auto &src : alg->feedback_sources())
        kinds.push_back(src.kind.c_str());
      std::vector<vmfer_feedback_block_t> blocks(kinds.size());
      alg->feedback(batch, uint32_t(kinds.size()), kinds.data(), blocks.data(),
                    false);
      alg->feedback(batch, uint32_t(kinds.size()), kinds.data(), blocks.data(),
                    true);
      const auto *fb = static_cast<const vmfer_algorithm_feedback_t *>(
          x->get_extension(x, VMFER_EXT_ALGORITHM_FEEDBACK));
      const char *unknown[1] = {"org.example.no-such-kind/1"};
      vmfer_feedback_block_t one{};
      EXPECT(fb->compute(x, &batch, 1, unknown, &one) != VMFER_OK,
             "compute accepted a kind it does not make");
      EXPECT(x->last_error(x) && x->last_error(x)[0], "no last_error message");
    });
  }
  suite.run(who + "two live instances used in turn do not interfere", [&] {
    // A fixed script of exploring act, critic and actor updates on a fresh
    // instance must end in the same deterministic actions whether or not a
    // second instance (another seed, another batch) works in between.
    std::vector<float> other_rew(n);
    for (uint32_t i = 0; i < n; ++i) other_rew[i] = 2.0f - 0.2f * float(i);
    vmfer_batch_t other_batch = batch;
    other_batch.reward = other_rew.data();
    auto script = [&](const vmfer_algorithm_t *a, const vmfer_algorithm_t *b) {
      std::vector<float> out(n * ad), scratch(n * ad), acts;
      for (int t = 0; t < 6; ++t) {
        EXPECT(a->act(a, n, obs.data(), 0, out.data()) == VMFER_OK,
               "act failed");
        acts.insert(acts.end(), out.begin(), out.end());
        if (b)
          EXPECT(b->act(b, n, next.data(), 0, scratch.data()) == VMFER_OK,
                 "act of the second instance failed");
        EXPECT(a->update_critic(a, &batch, nullptr) == VMFER_OK,
               "update_critic failed");
        if (b)
          EXPECT(b->update_critic(b, &other_batch, nullptr) == VMFER_OK,
                 "update_critic of the second instance failed");
        int32_t due = 0;
        if (a->actor_update_due(a, &due) == VMFER_OK && due == 1)
          EXPECT(a->update_actor(a, &batch) == VMFER_OK, "update_actor failed");
        if (b && b->actor_update_due(b, &due) == VMFER_OK && due == 1)
          EXPECT(b->update_actor(b, &other_batch) == VMFER_OK,
                 "update_actor of the second instance failed");
      }
      EXPECT(a->act(a, n, obs.data(), 1, out.data()) == VMFER_OK, "act failed");
      acts.insert(acts.end(), out.begin(), out.end());
      return acts;
    };
    AlgorithmHandle alone(p, params, setup, svc);
    const auto first = script(alone.raw(), nullptr);
    vmfer_algorithm_setup_t other_setup = setup;
    other_setup.seed = 777;
    AlgorithmHandle a(p, params, setup, svc);
    AlgorithmHandle b(p, params, other_setup, svc);
    EXPECT(script(a.raw(), b.raw()) == first,
           "the actions change when a second instance is used in between: "
           "instances share state");
  });
  suite.run(who + "save then load gives the same actions", [&] {
    MemoryOStream out;
    const int32_t st = x->save(x, out.c());
    if (st == VMFER_ERROR_UNSUPPORTED) throw Skip("save is unsupported");
    EXPECT(st == VMFER_OK, "save failed: " + err(x->last_error(x)));
    std::vector<float> before(n * ad), after(n * ad);
    EXPECT(x->act(x, n, obs.data(), 1, before.data()) == VMFER_OK,
           "act failed");
    EXPECT(x->update_critic(x, &batch, nullptr) == VMFER_OK,
           "update_critic failed");
    EXPECT(x->update_actor(x, &batch) == VMFER_OK, "update_actor failed");
    MemoryIStream in(out.bytes());
    EXPECT(x->load(x, in.c()) == VMFER_OK,
           "load failed: " + err(x->last_error(x)));
    EXPECT(x->act(x, n, obs.data(), 1, after.data()) == VMFER_OK, "act failed");
    EXPECT(before == after, "deterministic actions differ after load");
  });
  check_algorithm_feedback(suite, who, *alg, batch, low, high);
  check_algorithm_bad_calls(suite, who, p, params, setup, svc);
  check_memory(suite, who,
               [&] { AlgorithmHandle again(p, params, setup, svc); });
  check_training(suite, who, host, p, [&](const auto &) {
    return TrainingPlan{part("env", "pendulum") + part("algorithm", p.id),
                        {"env pendulum", "sampler uniform"}};
  });
}

// --- samplers ---------------------------------------------------------------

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

/// A fixed-seed sequence of calls with bad arguments, each of which the
/// contract refuses. A twin instance gets the same calls except the refused
/// updates: both must keep drawing the same slots, since a refused update
/// leaves the state unchanged.
void check_sampler_bad_calls(Suite &suite, const std::string &who,
                             const Plugin &p, const ResolvedParams &params,
                             const vmfer_sampler_setup_t &setup, Services &svc,
                             uint32_t K, uint32_t d) {
  suite.run(
      who +
          "bad arguments are refused with a message, the state unchanged "
          "(seeded calls)",
      [&] {
        SamplerHandle sam(p, params, setup, svc, "sampler"),
            twin_handle(p, params, setup, svc, "sampler");
        const vmfer_sampler_t *s = sam.raw(), *twin = twin_handle.raw();
        const uint32_t m = setup.max_batch_size, cap = m + 1;
        const uint64_t capacity = setup.capacity;
        const std::vector<std::string> &wanted = sam.wanted();
        auto refuse = [&](const std::string &call, int32_t want,
                          const std::function<int32_t()> &make) {
          suite.call(call);
          // The call, then its last_error() (arguments have no order).
          const int32_t st = make();
          expect_refused(st, want, s->last_error(s), call);
        };
        std::vector<uint64_t> ins(32), gen1(std::max<uint32_t>(cap, 32), 1);
        for (uint64_t i = 0; i < 32; ++i) ins[i] = i;
        suite.call("insert");
        EXPECT(s->insert(s, 32, ins.data(), gen1.data()) == VMFER_OK &&
                   twin->insert(twin, 32, ins.data(), gen1.data()) == VMFER_OK,
               "insert failed");
        // The feedback arrays, big enough for every bad shape below.
        std::vector<uint64_t> slot(cap), gen(cap, 1);
        std::vector<float> td(cap), grads(std::size_t(K + 1) * cap * (d + 1)),
            weights(std::size_t(cap) * (K + 1), 0.0f),
            actions(std::size_t(cap) * (d + 1));
        CheckFeedback cf;
        auto feedback = [&](uint32_t size) {
          return cf.make(wanted, size, slot.data(), gen.data(), K, d, td.data(),
                         grads.data(), weights.data(), actions.data());
        };
        // Good values, changing with the round so that priorities move.
        auto good_values = [&](int round) {
          std::fill(weights.begin(), weights.end(), 0.0f);
          for (uint32_t i = 0; i < cap; ++i) {
            td[i] = 0.1f + 0.05f * float((i + uint32_t(round)) % 7);
            weights[std::size_t(i) * K] = 1.0f;  // the first critic drives
          }
          for (std::size_t i = 0; i < grads.size(); ++i)
            grads[i] = float(std::sin(0.37 * double(i) + 0.1 * round));
          for (std::size_t i = 0; i < actions.size(); ++i)
            actions[i] = float(std::cos(0.3 * double(i) + 0.1 * round));
        };
        std::vector<uint64_t> drawn, twin_drawn, xs(m), ys(m);
        std::vector<float> xw(m), yw(m), drawn_w, twin_w;
        Draw draw(0x73616d70);
        for (int round = 0; round < 64; ++round) {
          good_values(round);
          std::copy(xs.begin(), xs.end(), slot.begin());
          slot[m] = 0;
          std::fill(gen.begin(), gen.end(), 1);
          switch (wanted.empty() ? 0 : draw.below(6)) {
            case 0: {  // insert a slot beyond the capacity (both instances)
              const uint32_t n = 1 + draw.below(8), at = draw.below(n);
              std::vector<uint64_t> bad(n);
              for (uint32_t i = 0; i < n; ++i) bad[i] = draw.below(32);
              bad[at] =
                  draw.below(2) ? capacity + draw.below(1000) : ~uint64_t(0);
              refuse("insert of slot " + std::to_string(bad[at]) +
                         " (capacity " + std::to_string(capacity) + ")",
                     kAnyError,
                     [&] { return s->insert(s, n, bad.data(), gen1.data()); });
              suite.call("insert into the twin");
              EXPECT(twin->insert(twin, n, bad.data(), gen1.data()) != VMFER_OK,
                     "the twin accepted the insert of slot " +
                         std::to_string(bad[at]));
              break;
            }
            case 1: {  // no sample, or more than max_batch_size
              const bool none = draw.below(2) == 0;
              const vmfer_feedback_t fb = feedback(none ? 0 : m + 1);
              refuse(std::string("update with feedback of size ") +
                         (none ? "0" : "max_batch_size + 1"),
                     kAnyError, [&] { return s->update(s, &fb); });
              break;
            }
            case 2: {  // a slot beyond the capacity
              const uint32_t at = draw.below(m);
              slot[at] = capacity + draw.below(1000);
              const vmfer_feedback_t fb = feedback(m);
              refuse("update about slot " + std::to_string(slot[at]) +
                         " (capacity " + std::to_string(capacity) + ")",
                     kAnyError, [&] { return s->update(s, &fb); });
              break;
            }
            case 3:
            case 4: {  // a non-finite value in a block of a kind it consumes
              const std::string &kind =
                  wanted[draw.below(uint32_t(wanted.size()))];
              const uint32_t n = 1 + draw.below(m);
              std::vector<float> &v =
                  kind == VMFER_FEEDBACK_TD_ERROR           ? td
                  : kind == VMFER_FEEDBACK_ACTION_GRADIENTS ? grads
                  : kind == VMFER_FEEDBACK_ACTOR_WEIGHTS    ? weights
                                                            : actions;
              const uint32_t per = kind == VMFER_FEEDBACK_TD_ERROR ? 1
                                   : kind == VMFER_FEEDBACK_ACTION_GRADIENTS
                                       ? K * d
                                   : kind == VMFER_FEEDBACK_ACTOR_WEIGHTS ? K
                                                                          : d;
              const uint32_t i = draw.below(n * per);
              const float bad = draw.non_finite();
              v[i] = bad;
              const vmfer_feedback_t fb = feedback(n);
              refuse("update with " + kind + " entry " + std::to_string(i) +
                         " = " + str(bad),
                     VMFER_ERROR_NOT_FINITE, [&] { return s->update(s, &fb); });
              break;
            }
            default: {  // a block of another shape than the setup's source
              std::vector<std::string> shaped;
              for (const std::string &k : wanted)
                if (k != VMFER_FEEDBACK_TD_ERROR) shaped.push_back(k);
              if (shaped.empty()) break;
              const std::string &kind =
                  shaped[draw.below(uint32_t(shaped.size()))];
              const vmfer_feedback_t fb = feedback(m);
              std::string what;
              if (kind == VMFER_FEEDBACK_ACTION_GRADIENTS) {
                const bool more_critics = draw.below(2) == 0;
                cf.grad = {K + more_critics, d + !more_critics, grads.data()};
                what = more_critics ? "K + 1 critics" : "action_dim + 1";
              } else if (kind == VMFER_FEEDBACK_ACTOR_WEIGHTS) {
                cf.weight = {K + 1, 0, weights.data()};
                what = "K + 1 critics";
              } else {
                cf.action = {d + 1, 0, actions.data()};
                what = "action_dim + 1";
              }
              refuse("update with " + kind + " of " + what,
                     VMFER_ERROR_INVALID_ARGUMENT,
                     [&] { return s->update(s, &fb); });
            }
          }
          // Both instances draw, and now and then learn from good feedback.
          suite.call("sample after a refused call");
          EXPECT(s->sample(s, m, 0.5, xs.data(), xw.data()) == VMFER_OK,
                 "sample fails after a refused call: " + err(s->last_error(s)));
          EXPECT(twin->sample(twin, m, 0.5, ys.data(), yw.data()) == VMFER_OK,
                 "sample of the twin failed: " + err(twin->last_error(twin)));
          for (uint64_t v : xs)
            EXPECT(v < 32,
                   "sampled slot " + std::to_string(v) + " was never inserted");
          drawn.insert(drawn.end(), xs.begin(), xs.end());
          twin_drawn.insert(twin_drawn.end(), ys.begin(), ys.end());
          drawn_w.insert(drawn_w.end(), xw.begin(), xw.end());
          twin_w.insert(twin_w.end(), yw.begin(), yw.end());
          if (!wanted.empty() && round % 4 == 3) {
            good_values(round);
            std::fill(gen.begin(), gen.end(), 1);
            std::copy(xs.begin(), xs.end(), slot.begin());
            vmfer_feedback_t fb = feedback(m);
            suite.call("update after refused calls");
            EXPECT(
                s->update(s, &fb) == VMFER_OK,
                "update fails after refused calls: " + err(s->last_error(s)));
            std::copy(ys.begin(), ys.end(), slot.begin());
            fb = feedback(m);
            EXPECT(twin->update(twin, &fb) == VMFER_OK,
                   "update of the twin failed: " + err(twin->last_error(twin)));
          }
        }
        EXPECT(drawn == twin_drawn && drawn_w == twin_w,
               "the draws differ from those of a twin that got no refused "
               "update: a refused update changed the state");
      });
}

void check_sampler(Suite &suite, const Plugin &p, Services &svc,
                   HostRunner &host) {
  const ResolvedParams params = defaults(p);
  const uint32_t K = 2, d = 2, n = 16;
  const uint64_t cap = 64;
  // The checker's stream delivers every kind this host knows.
  const vmfer_feedback_action_gradients_shape_t grad_shape{K, d};
  const vmfer_feedback_actor_weights_shape_t weight_shape{K, 0};
  const vmfer_feedback_actor_actions_shape_t action_shape{d};
  const vmfer_feedback_source_t sources[] = {
      {VMFER_FEEDBACK_TD_ERROR, nullptr},
      {VMFER_FEEDBACK_ACTION_GRADIENTS, &grad_shape},
      {VMFER_FEEDBACK_ACTOR_WEIGHTS, &weight_shape},
      {VMFER_FEEDBACK_ACTOR_ACTIONS, &action_shape}};
  vmfer_sampler_setup_t setup{cap, n, 4, sources, 99};
  std::unique_ptr<SamplerHandle> sam;
  const std::string who = "sampler " + p.id + ": ";
  suite.run(who + "creates with default parameters and valid info", [&] {
    sam = std::make_unique<SamplerHandle>(p, params, setup, svc, "sampler");
  });
  if (!sam) return;
  const vmfer_sampler_t *s = sam->raw();
  std::vector<uint64_t> slot(n), gen(n);
  std::vector<float> weight(n);
  suite.run(who + "sampling an empty buffer is refused", [&] {
    EXPECT(s->sample(s, n, 0.0, slot.data(), weight.data()) != VMFER_OK,
           "sampled nothing");
  });
  std::vector<uint64_t> ins(32), ins_gen(32, 1);
  for (uint64_t i = 0; i < 32; ++i) ins[i] = i;
  suite.run(who + "samples inserted slots with weights in (0, 1]", [&] {
    EXPECT(s->insert(s, 32, ins.data(), ins_gen.data()) == VMFER_OK,
           "insert failed");
    for (int rep = 0; rep < 20; ++rep) {
      EXPECT(s->sample(s, n, 0.5, slot.data(), weight.data()) == VMFER_OK,
             "sample failed: " + err(s->last_error(s)));
      for (uint32_t i = 0; i < n; ++i) {
        EXPECT(slot[i] < 32, "sampled slot " + std::to_string(slot[i]) +
                                 " was never inserted");
        EXPECT(weight[i] > 0 && weight[i] <= 1,
               "weight " + std::to_string(weight[i]));
      }
    }
  });
  std::vector<float> td(n), grads(std::size_t(K) * n * d);
  std::vector<float> weights(std::size_t(n) * K, 0.0f),
      actions(std::size_t(n) * d);
  for (uint32_t i = 0; i < n; ++i) weights[std::size_t(i) * K] = 1.0f;
  for (std::size_t i = 0; i < actions.size(); ++i)
    actions[i] = float(std::cos(0.3 * double(i)));
  for (uint32_t i = 0; i < n; ++i) td[i] = 0.1f * float(i + 1);
  for (std::size_t i = 0; i < grads.size(); ++i)
    grads[i] = float(std::sin(0.37 * double(i)));
  // The blocks of every kind the sampler consumes (all known to the
  // checker, since its setup offers no other).
  CheckFeedback cf;
  auto feedback = [&](const float *tdp, const float *gp) {
    return cf.make(sam->wanted(), n, slot.data(), gen.data(), K, d, tdp, gp,
                   weights.data(), actions.data());
  };
  suite.run(
      who + "accepts the feedback it declares, and stale generations", [&] {
        if (sam->wanted().empty()) throw Skip("consumes no feedback");
        EXPECT(s->sample(s, n, 0.5, slot.data(), weight.data()) == VMFER_OK,
               "sample failed");
        std::fill(gen.begin(), gen.end(), 1);
        vmfer_feedback_t fb = feedback(td.data(), grads.data());
        EXPECT(s->update(s, &fb) == VMFER_OK,
               "update failed: " + err(s->last_error(s)));
        std::fill(gen.begin(), gen.end(),
                  0);  // feedback about older transitions
        EXPECT(s->update(s, &fb) == VMFER_OK,
               "stale feedback refused: " + err(s->last_error(s)));
      });
  suite.run(who + "slots out of range are refused with a message", [&] {
    SamplerHandle fresh(p, params, setup, svc, "sampler");
    const vmfer_sampler_t *f = fresh.raw();
    std::vector<uint64_t> big(n + 1), big_gen(n + 1, 1);
    std::vector<float> big_w(n + 1);
    const uint64_t beyond[1] = {cap}, one[1] = {1};
    EXPECT(f->insert(f, 1, beyond, one) != VMFER_OK,
           "insert of slot " + std::to_string(cap) + " (capacity " +
               std::to_string(cap) + ") accepted");
    EXPECT(f->last_error(f) && f->last_error(f)[0], "no last_error message");
    EXPECT(f->insert(f, 32, ins.data(), ins_gen.data()) == VMFER_OK,
           "insert failed after a refused one");
    // More than max_batch_size is outside the host's promise: a sampler may
    // serve it or refuse it, but must not write past what it was given.
    std::fill(big.begin(), big.end(), ~uint64_t(0));
    if (f->sample(f, n + 1, 0.5, big.data(), big_w.data()) == VMFER_OK)
      for (uint64_t v : big)
        EXPECT(v < 32, "sample of max_batch_size + 1 returned slot " +
                           std::to_string(v));
    EXPECT(f->sample(f, n, 0.5, slot.data(), weight.data()) == VMFER_OK,
           "sample failed after an oversized one");
    if (!fresh.wanted().empty()) {
      std::fill(gen.begin(), gen.end(), 1);
      const auto keep = slot[0];
      slot[0] = cap + 5;
      vmfer_feedback_t fb = feedback(td.data(), grads.data());
      EXPECT(f->update(f, &fb) != VMFER_OK,
             "feedback about slot " + std::to_string(cap + 5) + " accepted");
      slot[0] = keep;
    }
  });
  suite.run(who + "two live instances used in turn do not interfere", [&] {
    // The host runs two samplers at once (critic and actor stream), possibly
    // two instances of one plugin: each must own its state. A fixed script
    // of insert, sample and update on a fresh instance must draw the same
    // slots whether or not a second instance works in between.
    auto script = [&](const vmfer_sampler_t *x, const vmfer_sampler_t *y) {
      std::vector<uint64_t> drawn;
      std::vector<uint64_t> xs(n), xg(n, 1), ys(n), yg(n, 1);
      std::vector<float> xw(n), yw(n), other_td(n);
      for (uint32_t i = 0; i < n; ++i) other_td[i] = 3.0f - 0.1f * float(i);
      EXPECT(x->insert(x, 32, ins.data(), ins_gen.data()) == VMFER_OK,
             "insert failed");
      if (y) {
        std::vector<uint64_t> other(24), other_gen(24, 1);
        for (uint64_t i = 0; i < 24; ++i) other[i] = 40 + i;
        EXPECT(y->insert(y, 24, other.data(), other_gen.data()) == VMFER_OK,
               "insert into the second instance failed");
      }
      for (int rep = 0; rep < 12; ++rep) {
        EXPECT(x->sample(x, n, 0.5, xs.data(), xw.data()) == VMFER_OK,
               "sample failed: " + err(x->last_error(x)));
        drawn.insert(drawn.end(), xs.begin(), xs.end());
        if (y)
          EXPECT(y->sample(y, n, 0.5, ys.data(), yw.data()) == VMFER_OK,
                 "sample of the second instance failed");
        if (sam->wanted().empty()) continue;
        slot = xs;
        std::fill(gen.begin(), gen.end(), 1);
        vmfer_feedback_t fb = feedback(td.data(), grads.data());
        EXPECT(x->update(x, &fb) == VMFER_OK, "update failed");
        if (y) {
          slot = ys;
          vmfer_feedback_t fy = feedback(other_td.data(), grads.data());
          EXPECT(y->update(y, &fy) == VMFER_OK,
                 "update of the second instance failed");
        }
      }
      return drawn;
    };
    SamplerHandle alone(p, params, setup, svc, "sampler");
    const auto first = script(alone.raw(), nullptr);
    vmfer_sampler_setup_t other_setup = setup;
    other_setup.seed = 7;
    SamplerHandle a(p, params, setup, svc, "sampler");
    SamplerHandle b(p, params, other_setup, svc, "sampler");
    EXPECT(script(a.raw(), b.raw()) == first,
           "the slots drawn change when a second instance is used in "
           "between: instances share state");
  });
  suite.run(who + "non-finite feedback is refused with a message", [&] {
    if (sam->wanted().empty()) throw Skip("consumes no feedback");
    std::fill(gen.begin(), gen.end(), 1);
    std::vector<float> bad_td = td, bad_g = grads;
    bad_td[2] = std::numeric_limits<float>::quiet_NaN();
    bad_g[2] = std::numeric_limits<float>::quiet_NaN();
    vmfer_feedback_t fb = feedback(bad_td.data(), bad_g.data());
    EXPECT(s->update(s, &fb) != VMFER_OK, "NaN feedback accepted");
    EXPECT(s->last_error(s) && s->last_error(s)[0], "no last_error message");
  });
  suite.run(who + "save then load continues the same draws", [&] {
    MemoryOStream out;
    const int32_t st = s->save(s, out.c());
    if (st == VMFER_ERROR_UNSUPPORTED) throw Skip("save is unsupported");
    EXPECT(st == VMFER_OK, "save failed: " + err(s->last_error(s)));
    std::vector<uint64_t> first(n), second(n);
    EXPECT(s->sample(s, n, 0.5, first.data(), weight.data()) == VMFER_OK,
           "sample failed");
    MemoryIStream in(out.bytes());
    EXPECT(s->load(s, in.c()) == VMFER_OK,
           "load failed: " + err(s->last_error(s)));
    EXPECT(s->sample(s, n, 0.5, second.data(), weight.data()) == VMFER_OK,
           "sample failed");
    EXPECT(first == second, "draws after load differ");
  });
  check_sampler_bad_calls(suite, who, p, params, setup, svc, K, d);
  check_memory(suite, who,
               [&] { SamplerHandle again(p, params, setup, svc, "sampler"); });
  const std::vector<std::string> wanted = sam->wanted();
  check_training(
      suite, who, host, p,
      [&](const std::map<std::string, std::string> &plugins) {
        // td3, or the random algorithm without it; the sampler serves the
        // critic stream unless it consumes only what an actor step makes.
        const bool td3 = plugins.count("algorithm td3") > 0;
        const std::string alg = td3 ? "td3" : "random";
        bool td = false, actor = false;
        for (const std::string &kind : wanted) {
          if (kind == VMFER_FEEDBACK_TD_ERROR) {
            td = true;
            continue;
          }
          actor = true;
          if (kind != VMFER_FEEDBACK_ACTION_GRADIENTS &&
              kind != VMFER_FEEDBACK_ACTOR_WEIGHTS &&
              !(td3 && kind == VMFER_FEEDBACK_ACTOR_ACTIONS))
            throw Skip("consumes " + kind + ", which " + alg +
                       " does not make");
        }
        TrainingPlan plan{part("env", "pendulum") + part("algorithm", alg),
                          {"env pendulum", "algorithm " + alg}};
        if (td || !actor) {
          plan.config += part("critic_sampler", p.id);
        } else {
          plan.config +=
              part("critic_sampler", "uniform") + part("actor_sampler", p.id);
          plan.needs.push_back("sampler uniform");
        }
        return plan;
      });
}

int child_main(const std::string &library, int fd) {
  // The pipe stays with this process, not the host runs it starts.
  fcntl(fd, F_SETFD, FD_CLOEXEC);
  Suite suite(fd);
  PluginSet plugins;
  suite.run("loads and validates " + library, [&] {
    plugins.add_path(library);
    if (!plugins.refusals().empty())
      throw std::runtime_error(plugins.refusals().front());
  });
  // The ids, for the parent's check against the installed plugins.
  for (const Plugin &p : plugins.plugins())
    suite.note("I " + std::string(kind_name(p.kind)) + " " + p.id);
  Metrics metrics;
  Log log;
  log.min_stderr_level =
      VMFER_LOG_ERROR + 1;  // plugins' log lines are not checked
  Services svc("check", metrics, log);
  HostRunner host(library);
  for (const Plugin &p : plugins.plugins()) {
    switch (p.kind) {
      case Kind::Env:
        check_env(suite, p, svc, host);
        break;
      case Kind::Algorithm:
        check_algorithm(suite, p, svc, host);
        break;
      case Kind::Sampler:
        check_sampler(suite, p, svc, host);
        break;
    }
  }
  return suite.failures() ? 1 : 0;
}

}  // namespace

/// Where the results go: one line per check as they come (text), or one
/// JSON document at the end (--json), for tools.
class Output {
 public:
  explicit Output(bool json) : json_(json) {}
  void library(const std::string &path) {
    libs_.push_back({path, {}, {}});
    if (!json_) {
      std::printf("checking %s\n", path.c_str());
      std::fflush(stdout);
    }
  }
  /// result: "ok", "fail" or "skip".
  void check(const std::string &result, const std::string &name,
             const std::string &message) {
    libs_.back().checks.push_back({result, name, message});
    (result == "ok" ? passed_ : result == "skip" ? skipped_ : failed_)++;
    if (json_) return;
    if (result == "ok")
      std::printf("  ok    %s\n", name.c_str());
    else if (result == "skip")
      std::printf("  skip  %s (%s)\n", name.c_str(), message.c_str());
    else
      std::printf("  FAIL  %s: %s\n", name.c_str(), message.c_str());
    std::fflush(stdout);
  }
  void warning(const std::string &text) {
    libs_.back().warnings.push_back(text);
    if (!json_) std::printf("  warn  %s\n", text.c_str());
  }
  int finish() const {
    if (!json_) {
      std::printf("%d passed, %d failed, %d skipped\n", passed_, failed_,
                  skipped_);
    } else {
      std::string out = "{\"libraries\": [";
      for (std::size_t i = 0; i < libs_.size(); ++i) {
        const Lib &l = libs_[i];
        out += std::string(i ? ", " : "") + "{\"path\": " + quoted(l.path) +
               ", \"checks\": [";
        for (std::size_t j = 0; j < l.checks.size(); ++j)
          out += std::string(j ? ", " : "") +
                 "{\"name\": " + quoted(l.checks[j].name) +
                 ", \"result\": " + quoted(l.checks[j].result) +
                 ", \"message\": " + quoted(l.checks[j].message) + "}";
        out += "], \"warnings\": [";
        for (std::size_t j = 0; j < l.warnings.size(); ++j)
          out += std::string(j ? ", " : "") + quoted(l.warnings[j]);
        out += "]}";
      }
      out += "], \"passed\": " + std::to_string(passed_) +
             ", \"failed\": " + std::to_string(failed_) +
             ", \"skipped\": " + std::to_string(skipped_) + "}\n";
      std::fputs(out.c_str(), stdout);
    }
    return failed_ ? 1 : 0;
  }

 private:
  static std::string quoted(const std::string &s) {
    std::string q = "\"";
    for (unsigned char c : s) {
      if (c == '"' || c == '\\') {
        q += '\\';
        q += char(c);
      } else if (c < 0x20) {
        char buf[8];
        std::snprintf(buf, sizeof buf, "\\u%04x", c);
        q += buf;
      } else {
        q += char(c);
      }
    }
    return q + "\"";
  }
  struct Check {
    std::string result, name, message;
  };
  struct Lib {
    std::string path;
    std::vector<Check> checks;
    std::vector<std::string> warnings;
  };
  bool json_;
  std::vector<Lib> libs_;
  int passed_ = 0, failed_ = 0, skipped_ = 0;
};

/// Warns about ids of the checked library that an installed plugin (the
/// built-in folder, VMFER_PLUGIN_PATH) already offers: with both on the
/// search path the host loads the first one it finds and not the other.
static void warn_collisions(
    const std::string &library,
    const std::vector<std::pair<std::string, std::string>> &ids,
    std::unique_ptr<PluginSet> &installed, Output &out) {
  if (ids.empty()) return;
  if (!installed) {
    installed = std::make_unique<PluginSet>();
    installed->discover({});
  }
  std::error_code ec;
  const fs::path self = fs::weakly_canonical(library, ec);
  for (const auto &[kind, id] : ids)
    for (const Plugin &p : installed->plugins()) {
      if (kind_name(p.kind) != kind || p.id != id) continue;
      const fs::path other = fs::weakly_canonical(p.library->path, ec);
      if (other == self) continue;
      out.warning(kind + " '" + id + "' is also offered by " + p.library->path +
                  ": with both on the search path the host loads the first "
                  "it finds and not the other");
    }
}

int check_libraries(const std::vector<std::string> &libraries, unsigned timeout,
                    bool json) {
  Output out(json);
  std::unique_ptr<PluginSet> installed;  // discovered on first need
  for (const std::string &lib : libraries) {
    out.library(lib);
    int fds[2];
    if (pipe(fds) != 0) throw RunError("check: pipe failed");
    const pid_t parent = getpid();
    const pid_t pid = fork();
    if (pid < 0) throw RunError("check: fork failed");
    if (pid == 0) {
      close(fds[0]);
      // A checker that is itself killed (even by SIGKILL) takes its check
      // process with it: no plugin code is left running without a parent.
      prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (getppid() != parent) _exit(1);  // the parent died before prctl
      // A crash of the plugin kills the child with its signal, for the
      // parent to report (also when a sanitizer runtime installed handlers).
      for (int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL})
        std::signal(sig, SIG_DFL);
      // The child's stdout is the parent's: keep plugin output off a JSON
      // document.
      if (json) {
        const int null = open("/dev/null", O_WRONLY);
        if (null >= 0) dup2(null, STDOUT_FILENO);
      }
      alarm(timeout);
      _exit(child_main(lib, fds[1]));
    }
    close(fds[1]);
    std::FILE *in = fdopen(fds[0], "r");
    std::string running, call;  // the check, and the plugin call it made
    std::vector<std::pair<std::string, std::string>> ids;  // kind, id
    char line[8192];
    while (std::fgets(line, sizeof line, in)) {
      std::string l(line);
      if (!l.empty() && l.back() == '\n') l.pop_back();
      if (l.rfind("I ", 0) == 0) {
        const std::size_t space = l.find(' ', 2);
        if (space != std::string::npos)
          ids.emplace_back(l.substr(2, space - 2), l.substr(space + 1));
      } else if (l.rfind("B ", 0) == 0) {
        running = l.substr(2);
        call.clear();
      } else if (l.rfind("C ", 0) == 0) {
        call = l.substr(2);
      } else if (l == "P") {
        out.check("ok", running, "");
        running.clear();
      } else if (l.rfind("S ", 0) == 0) {
        out.check("skip", running, l.substr(2));
        running.clear();
      } else if (l.rfind("F ", 0) == 0) {
        out.check("fail", running, l.substr(2));
        running.clear();
      }
    }
    std::fclose(in);
    int status = 0;
    waitpid(pid, &status, 0);
    const std::string in_call =
        running.empty() || call.empty() ? "" : " in " + call;
    if (WIFSIGNALED(status)) {
      const int sig = WTERMSIG(status);
      out.check("fail", running.empty() ? "(between checks)" : running,
                "the check process died of signal " + std::to_string(sig) +
                    " (" + (sig == SIGALRM ? "time limit" : strsignal(sig)) +
                    ")" + (sig == SIGALRM ? "" : ": the plugin crashed") +
                    in_call);
    } else if (!running.empty()) {
      out.check("fail", running,
                "the check process exited (code " +
                    std::to_string(WEXITSTATUS(status)) + ") during the check" +
                    in_call);
    }
    warn_collisions(lib, ids, installed, out);
  }
  return out.finish();
}

namespace {

/// Folders stand for the *.so files in them (sorted).
std::vector<std::string> expand_libraries(const std::vector<std::string> &in) {
  std::vector<std::string> out;
  for (const auto &p : in) {
    std::error_code ec;
    if (!std::filesystem::is_directory(p, ec)) {
      out.push_back(p);
      continue;
    }
    std::vector<std::string> files;
    for (const auto &e : std::filesystem::directory_iterator(p, ec))
      if (e.path().extension() == ".so") files.push_back(e.path().string());
    std::sort(files.begin(), files.end());
    out.insert(out.end(), files.begin(), files.end());
  }
  return out;
}

}  // namespace

int check_command(const std::vector<std::string> &libraries_or_folders,
                  unsigned timeout_seconds, bool json) {
  return check_libraries(expand_libraries(libraries_or_folders),
                         timeout_seconds, json);
}

}  // namespace vmfer::host
