// Checkpoints and `vmfer train --resume`: a resumed run is the uninterrupted
// run (same CSV rows, same final state), a checkpoint survives kill -9 at
// any moment, and a bad checkpoint or a changed configuration is refused
// with a message, touching nothing.
#include <catch2/catch.hpp>

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "../../support/process.hpp"
#include "core/checkpoint.hpp"

using vmfer::test::Result;
using vmfer::test::run;
using vmfer::test::sh;
using vmfer::test::slurp;
using vmfer::test::TempDir;
namespace fs = std::filesystem;
namespace vh = vmfer::host;

namespace {

const std::string kExe = VMFER_EXE;

Result cli(const std::string &args) {
  return run("env -u VMFER_PLUGIN_PATH " + sh(kExe) + " " + args);
}

/// Starts vmfer in the background; returns its pid.
pid_t spawn(const std::vector<std::string> &args) {
  const pid_t pid = fork();
  if (pid == 0) {
    std::vector<char *> argv;
    argv.push_back(const_cast<char *>(kExe.c_str()));
    for (const auto &a : args) argv.push_back(const_cast<char *>(a.c_str()));
    argv.push_back(nullptr);
    const int devnull = ::open("/dev/null", O_WRONLY);
    dup2(devnull, STDOUT_FILENO);
    dup2(devnull, STDERR_FILENO);
    unsetenv("VMFER_PLUGIN_PATH");
    execv(kExe.c_str(), argv.data());
    _exit(127);
  }
  return pid;
}

int wait_exit(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

std::vector<std::string> train_args(const std::vector<std::string> &sets,
                                    const std::string &out) {
  std::vector<std::string> a = {"train", "--out", out};
  for (const auto &s : sets) {
    a.push_back("--set");
    a.push_back(s);
  }
  return a;
}

std::string train_cmd(const std::vector<std::string> &sets,
                      const std::string &out) {
  std::string c = "train --out " + sh(out);
  for (const auto &s : sets) c += " --set " + sh(s);
  return c;
}

/// A CSV file without the columns that measure time, which differ between
/// any two runs.
std::vector<std::vector<std::string>> rows_without_time(
    const std::string &path) {
  std::ifstream f(path);
  std::vector<std::vector<std::string>> rows;
  std::vector<std::size_t> keep;
  std::string line;
  bool header = true;
  while (std::getline(f, line)) {
    std::vector<std::string> cells;
    std::string cell;
    std::stringstream s(line);
    while (std::getline(s, cell, ',')) cells.push_back(cell);
    if (!line.empty() && line.back() == ',') cells.emplace_back();
    if (header) {
      for (std::size_t i = 0; i < cells.size(); ++i)
        if (cells[i] != "wall_time_s" && cells[i] != "cpu_time_s" &&
            cells[i] != "steps_per_s")
          keep.push_back(i);
      header = false;
    }
    std::vector<std::string> kept;
    for (std::size_t i : keep) kept.push_back(i < cells.size() ? cells[i] : "");
    rows.push_back(kept);
  }
  return rows;
}

std::string state_of(const std::string &run_dir) {
  const std::string s = slurp(run_dir + "/status.toml");
  const auto at = s.find("state = '");
  if (at == std::string::npos) return "";
  return s.substr(at + 9, s.find('\'', at + 9) - at - 9);
}

uint64_t step_of(const std::string &run_dir) {
  const std::string s = slurp(run_dir + "/status.toml");
  const auto at = s.find("step = ");
  return at == std::string::npos ? 0 : std::stoull(s.substr(at + 7));
}

/// Compares two finished runs: CSV rows (time columns aside) and every
/// state section of their final checkpoints, byte for byte.
void require_same_run(const std::string &a, const std::string &b) {
  CHECK(rows_without_time(a + "/eval.csv") ==
        rows_without_time(b + "/eval.csv"));
  CHECK(rows_without_time(a + "/train.csv") ==
        rows_without_time(b + "/train.csv"));
  const vh::CheckpointReader ca(a + "/checkpoint.vmfer"),
      cb(b + "/checkpoint.vmfer");
  for (const char *s : {"algorithm", "critic_sampler", "env", "replay"}) {
    INFO("section " << s);
    CHECK(ca.read(s) == cb.read(s));
  }
  for (const char *s : {"actor_sampler", "hindsight"}) {
    INFO("section " << s);
    REQUIRE(ca.has(s) == cb.has(s));
    if (ca.has(s)) CHECK(ca.read(s) == cb.read(s));
  }
}

/// Runs `sets` straight into A, and into B stopped by SIGINT once half the
/// steps are done, then resumed; the two runs must be the same.
void check_resume_equivalence(const std::vector<std::string> &sets,
                              uint64_t steps) {
  TempDir tmp;
  const std::string a = tmp / "straight", b = tmp / "resumed";
  std::vector<std::string> s = sets;
  s.push_back("run.steps=" + std::to_string(steps));
  s.push_back("run.checkpoint_every=" + std::to_string(steps / 2));
  s.push_back("run.progress=off");
  const Result ra = cli(train_cmd(s, a));
  REQUIRE(ra.code == 0);

  const pid_t pid = spawn(train_args(s, b));
  // Stop somewhere after the half-way checkpoint.
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (step_of(b) < steps / 2 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  kill(pid, SIGINT);
  const int code = wait_exit(pid);
  REQUIRE(code == 130);
  REQUIRE(state_of(b) == "interrupted");
  const uint64_t stopped = step_of(b);
  CHECK(stopped >= steps / 2);
  CHECK(stopped < steps);
  const Result rb = cli("train --resume " + sh(b));
  INFO(rb.err);
  REQUIRE(rb.code == 0);
  CHECK(rb.err.find("resumed") != std::string::npos);
  REQUIRE(state_of(b) == "finished");
  require_same_run(a, b);
}

const std::vector<std::string> kSmallPendulum = {
    "run.warmup_steps=200", "run.batch_size=32", "run.eval_every=250",
    "run.eval_episodes=2",  "run.log_every=100", "algorithm.hidden=32,32"};

}  // namespace

TEST_CASE(
    "a resumed TD3 + vmf-uncertainty run on hopper equals the "
    "uninterrupted run",
    "[checkpoint][mujoco]") {
  check_resume_equivalence(
      {"env.plugin=hopper", "algorithm.plugin=td3",
       "actor_sampler.plugin=vmf-uncertainty",
       "actor_sampler.batches_per_actor_update=3", "run.warmup_steps=300",
       "run.batch_size=64", "run.eval_every=400", "run.eval_episodes=2",
       "run.log_every=100", "algorithm.hidden=64,64"},
      1600);
}

TEST_CASE("a resumed SAC + per run on hopper equals the uninterrupted run",
          "[checkpoint][mujoco]") {
  check_resume_equivalence(
      {"env.plugin=hopper", "algorithm.plugin=sac", "critic_sampler.plugin=per",
       "actor_sampler.plugin=same", "run.warmup_steps=300", "run.batch_size=64",
       "run.eval_every=400", "run.eval_episodes=2", "run.log_every=100",
       "algorithm.hidden=64,64"},
      1600);
}

TEST_CASE("a resumed TD3 + HER run on reach equals the uninterrupted run",
          "[checkpoint][mujoco]") {
  check_resume_equivalence(
      {"env.plugin=reach", "algorithm.plugin=td3", "replay.her=future",
       "actor_sampler.plugin=vmf-rank", "run.warmup_steps=300",
       "run.batch_size=64", "run.eval_every=400", "run.eval_episodes=2",
       "run.log_every=100", "algorithm.hidden=64,64"},
      1600);
}

TEST_CASE("kill -9 at random moments never leaves a run that cannot resume",
          "[checkpoint]") {
  TempDir tmp;
  const std::string a = tmp / "straight", b = tmp / "killed";
  std::vector<std::string> s = kSmallPendulum;
  // A checkpoint every 25 steps: most kills land in or near a write.
  s.insert(s.end(),
           {"run.steps=5000", "run.checkpoint_every=40", "run.progress=off",
            "actor_sampler.plugin=vmf-rank", "algorithm.hidden=64,64"});
  REQUIRE(cli(train_cmd(s, a)).code == 0);

  std::mt19937 rng(12345);
  std::uniform_int_distribution<int> delay_ms(5, 150);
  pid_t pid = spawn(train_args(s, b));
  while (!fs::exists(b + "/checkpoint.vmfer"))
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  int kills = 0;
  for (; kills < 200; ++kills) {
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms(rng)));
    kill(pid, SIGKILL);
    const int code = wait_exit(pid);
    if (code == 0) break;  // finished before the kill
    REQUIRE(code == 128 + SIGKILL);
    // The checkpoint on disk is always a complete one.
    REQUIRE_NOTHROW(vh::CheckpointReader(b + "/checkpoint.vmfer"));
    pid = spawn({"train", "--resume", b});
  }
  if (state_of(b) != "finished") REQUIRE(wait_exit(pid) == 0);
  INFO("kills: " << kills);
  CHECK(kills >= 5);
  REQUIRE(state_of(b) == "finished");
  require_same_run(a, b);
}

namespace {

/// A finished small pendulum run to damage in various ways.
struct Fixture {
  TempDir tmp;
  std::string dir = tmp / "run";
  std::vector<std::string> sets = [] {
    auto s = kSmallPendulum;
    s.insert(s.end(), {"run.steps=600", "run.progress=off"});
    return s;
  }();
  Fixture() { REQUIRE(cli(train_cmd(sets, dir)).code == 0); }
  std::string ckpt() const { return dir + "/checkpoint.vmfer"; }
  std::vector<char> bytes() const {
    std::ifstream f(ckpt(), std::ios::binary);
    return {std::istreambuf_iterator<char>(f), {}};
  }
  void write(const std::vector<char> &b) const {
    std::ofstream(ckpt(), std::ios::binary | std::ios::trunc)
        .write(b.data(), std::streamsize(b.size()));
  }
  /// Every file of the run folder and its contents.
  std::map<std::string, std::string> snapshot() const {
    std::map<std::string, std::string> m;
    for (const auto &e : fs::directory_iterator(dir))
      m[e.path().filename().string()] = slurp(e.path().string());
    return m;
  }
  /// Rewrites the checkpoint (valid checksums) with its manifest edited.
  void edit_manifest(const std::function<void(std::string &)> &edit) const {
    edit_section("manifest", edit);
  }
  /// Rewrites the checkpoint (valid checksums) with one text section edited.
  void edit_section(const std::string &name,
                    const std::function<void(std::string &)> &edit) const {
    std::map<std::string, std::vector<uint8_t>> sections;
    {
      const vh::CheckpointReader in(ckpt());
      for (const char *s :
           {"manifest", "config", "host", "replay", "env", "eval_env",
            "algorithm", "critic_sampler", "actor_sampler"})
        sections[s] = in.read(s);
    }
    std::string m(sections[name].begin(), sections[name].end());
    edit(m);
    sections[name].assign(m.begin(), m.end());
    fs::create_directories(tmp / "other");
    vh::CheckpointWriter w(tmp / "other");
    for (const auto &[name, bytes] : sections) w.section(name, bytes);
    w.commit();
    fs::copy_file(tmp / "other/checkpoint.vmfer", ckpt(),
                  fs::copy_options::overwrite_existing);
  }
  /// Resuming is refused with exit 2, a message containing `what`, and no
  /// file of the run folder changes.
  void refused(const std::string &args, const std::string &what) const {
    const auto before = snapshot();
    const Result r = cli("train --resume " + sh(dir) + " " + args);
    INFO(r.err);
    CHECK(r.code == 2);
    CHECK(r.err.find(what) != std::string::npos);
    CHECK(snapshot() == before);
  }
};

}  // namespace

TEST_CASE("damaged, foreign and mismatched checkpoints are refused",
          "[checkpoint]") {
  Fixture f;
  const std::vector<char> good = f.bytes();
  REQUIRE(good.size() > 1000);

  SECTION("a flipped byte in the body") {
    auto b = good;
    b[b.size() / 2] ^= 0x40;
    f.write(b);
    f.refused("", "corrupted (checksum mismatch)");
  }
  SECTION("a truncated file") {
    auto b = good;
    b.resize(b.size() - 100);
    f.write(b);
    f.refused("", "truncated");
  }
  SECTION("an empty file") {
    f.write({});
    f.refused("", "not a vmfer checkpoint");
  }
  SECTION("a file that is not a checkpoint") {
    const std::string text = "this is not a checkpoint, but long enough";
    f.write(std::vector<char>(text.begin(), text.end()));
    f.refused("", "wrong magic");
  }
  SECTION("another format version") {
    auto b = good;
    const uint32_t v = 99;
    std::memcpy(b.data() + 8, &v, 4);
    const uint32_t c =
        uint32_t(crc32(0, reinterpret_cast<const Bytef *>(b.data()), 28));
    std::memcpy(b.data() + 28, &c, 4);
    f.write(b);
    f.refused("", "checkpoint format 99");
  }
  SECTION("no checkpoint") {
    fs::remove(f.ckpt());
    f.refused("", "no checkpoint");
  }
  SECTION("a changed configuration names the keys") {
    f.refused("--set run.steps=700 --set algorithm.tau=0.01",
              "run.steps: 600 in the checkpoint, 700 now");
    f.refused("--set algorithm.tau=0.01", "algorithm.tau");
  }
  SECTION("a plugin of another version") {
    f.edit_manifest([](std::string &m) {
      const auto at = m.find("version = '", m.find("[plugins.algorithm]"));
      REQUIRE(at != std::string::npos);
      m.replace(at, m.find('\'', at + 11) + 1 - at, "version = '0.0.1'");
    });
    f.refused("", "was version 0.0.1, but the plugin found is version");
  }
  SECTION("a plugin that is no longer found") {
    f.edit_manifest([](std::string &m) {
      const auto at = m.find("id = 'td3'");
      REQUIRE(at != std::string::npos);
      m.replace(at, 10, "id = 'my-td3'");
    });
    f.refused("", "the run's algorithm 'my-td3' 1.0.0 (");
    f.refused("", "is not found; add its folder to plugin_paths");
  }
  SECTION("a value in an older accepted form is the same configuration") {
    // Before list parameters, hidden sizes were written "64,64"; such a
    // checkpoint and config.toml resume (here: as finished), not refused.
    const auto old_form = [](std::string &text) {
      const auto at = text.find("hidden = [");
      REQUIRE(at != std::string::npos);
      const auto end = text.find(']', at);
      std::string list = text.substr(at + 10, end - at - 10);
      list.erase(std::remove(list.begin(), list.end(), ' '), list.end());
      text.replace(at, end + 1 - at, "hidden = '" + list + "'");
    };
    f.edit_section("config", old_form);
    std::string config = slurp(f.dir + "/config.toml");
    old_form(config);
    std::ofstream(f.dir + "/config.toml", std::ios::trunc) << config;
    const Result r = cli("train --resume " + sh(f.dir));
    INFO(r.err);
    CHECK(r.code == 0);
    CHECK(r.err.find("already finished") != std::string::npos);
    // A real difference is still found after the old form is read.
    f.refused("--set algorithm.tau=0.01", "algorithm.tau");
  }
  SECTION("an intact checkpoint of a finished run resumes as finished") {
    const Result r = cli("train --resume " + sh(f.dir));
    CHECK(r.code == 0);
    CHECK(r.err.find("already finished") != std::string::npos);
  }
}

TEST_CASE("a checkpoint that is not a regular file is named for what it is",
          "[checkpoint]") {
  Fixture f;
  const auto resume = [&] {
    const Result r = cli("train --resume " + sh(f.dir));
    INFO(r.err);
    CHECK(r.code == 2);
    CHECK(r.err.find("no checkpoint") == std::string::npos);
    return r.err;
  };
  fs::remove(f.ckpt());
  fs::create_directory(f.ckpt());
  CHECK_THAT(resume(), Catch::Contains("checkpoint.vmfer: a folder, not a "
                                       "checkpoint file"));
  fs::remove(f.ckpt());
  REQUIRE(::mkfifo(f.ckpt().c_str(), 0644) == 0);
  CHECK_THAT(resume(), Catch::Contains("checkpoint.vmfer: a FIFO (named "
                                       "pipe), not a checkpoint file"));
  fs::remove(f.ckpt());
  fs::create_symlink("/dev/zero", f.ckpt());
  CHECK_THAT(resume(),
             Catch::Contains("checkpoint.vmfer: a symbolic link to /dev/zero, "
                             "a device, not a checkpoint file"));
}

TEST_CASE("a second interrupt ends the process at once", "[checkpoint]") {
  TempDir tmp;
  const std::string dir = tmp / "run";
  auto s = kSmallPendulum;
  s.insert(s.end(), {"run.steps=100000", "run.progress=off"});
  const pid_t pid = spawn(train_args(s, dir));
  while (!fs::exists(dir + "/status.toml"))
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  kill(pid, SIGINT);
  kill(pid, SIGINT);
  CHECK(wait_exit(pid) == 130);
}

TEST_CASE("an interrupt before the run begins ends the process at once",
          "[checkpoint]") {
  // broken-hang-init never returns from its entry's init, so discovery waits
  // for the loader's time-out (20 s) in its probe process. SIGINT goes to
  // the whole process group, as Ctrl-C in a terminal, so that the probe ends
  // too. Had the signal only been noted, the loader would go on and the run
  // would begin (a run folder, exit 130 after step 0, or 0).
  TempDir tmp;
  const std::string dir = tmp / "run", config = tmp / "c.toml",
                    err = tmp / "stderr.txt";
  std::ofstream(config) << "plugin_paths = [\"" VMFER_TEST_PLUGIN_DIR
                           "/hanging\"]\n[run]\nsteps = 300\n"
                           "progress = \"off\"\n";
  const pid_t pid = fork();
  if (pid == 0) {
    setpgid(0, 0);
    const int fd = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, STDERR_FILENO);
    unsetenv("VMFER_PLUGIN_PATH");
    execl(kExe.c_str(), kExe.c_str(), "train", config.c_str(), "--out",
          dir.c_str(), static_cast<char *>(nullptr));
    _exit(127);
  }
  setpgid(pid, pid);  // either side may run first
  std::this_thread::sleep_for(std::chrono::seconds(2));  // in discovery
  kill(-pid, SIGINT);
  CHECK(wait_exit(pid) == 130);
  CHECK_FALSE(fs::exists(dir));
  CHECK_THAT(slurp(err), Catch::Contains("interrupted before the run began"));
}

TEST_CASE("a signal while the host leaves a finished run changes nothing",
          "[checkpoint]") {
  // fragile-slow-exit takes 2 s to destroy its instance, after the run has
  // written its last checkpoint and status.toml: SIGTERM comes then.
  TempDir tmp;
  const std::string dir = tmp / "run", config = tmp / "c.toml";
  std::ofstream(config) << "plugin_paths = [\"" VMFER_TEST_PLUGIN_DIR "\"]\n"
                        << "[run]\nsteps = 300\nwarmup_steps = 100\n"
                           "eval_episodes = 0\nprogress = \"off\"\n"
                           "[env]\nplugin = \"pendulum\"\n"
                           "[algorithm]\nplugin = \"fragile-slow-exit\"\n";
  const pid_t pid = spawn({"train", config, "--out", dir});
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (state_of(dir) != "finished" &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  REQUIRE(state_of(dir) == "finished");
  kill(pid, SIGTERM);
  CHECK(wait_exit(pid) == 0);
  CHECK(state_of(dir) == "finished");
  CHECK(step_of(dir) == 300);
}

TEST_CASE("the run folder is made only once every plugin instance exists",
          "[checkpoint]") {
  TempDir tmp;
  const std::string dir = tmp / "run";
  const Result r =
      cli("train --out " + sh(dir) + " --set algorithm.hidden=abc");
  CHECK(r.code == 2);
  CHECK_FALSE(fs::exists(dir));
}

namespace {

/// The pid a run folder's .lock holds (0: no lock file).
long lock_pid(const std::string &dir) {
  const std::string s = slurp(dir + "/.lock");
  return s.empty() ? 0 : std::atol(s.c_str());
}

/// A pendulum run stopped by SIGINT once it has written a checkpoint.
void interrupted_run(const std::string &dir) {
  auto s = kSmallPendulum;
  s.insert(s.end(), {"run.steps=10000000", "run.checkpoint_every=500",
                     "run.progress=off"});
  const pid_t pid = spawn(train_args(s, dir));
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!fs::exists(dir + "/checkpoint.vmfer") &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  kill(pid, SIGINT);
  REQUIRE(wait_exit(pid) == 130);
  REQUIRE(state_of(dir) == "interrupted");
}

/// The first column of a CSV file, header aside.
std::vector<uint64_t> steps_in(const std::string &path) {
  std::ifstream f(path);
  std::vector<uint64_t> steps;
  std::string line;
  std::getline(f, line);
  while (std::getline(f, line)) steps.push_back(std::stoull(line));
  return steps;
}

}  // namespace

TEST_CASE("a run folder is written by one process at a time", "[checkpoint]") {
  // Two `--resume` of one folder at once both trained: one failed replacing
  // the checkpoint, the other finished with every step in eval.csv twice.
  TempDir tmp;
  const std::string dir = tmp / "run";
  interrupted_run(dir);
  CHECK_FALSE(fs::exists(dir + "/.lock"));  // let go when the run ended
  const pid_t first = spawn({"train", "--resume", dir});
  struct Reap {  // a failed REQUIRE leaves no process behind
    pid_t pid;
    bool waited = false;
    ~Reap() {
      if (!waited) {
        kill(pid, SIGKILL);
        wait_exit(pid);
      }
    }
  } reap{first};
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (lock_pid(dir) != first && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  REQUIRE(lock_pid(dir) == first);
  const std::string holder = "in use by process " + std::to_string(first);
  const Result second = cli("train --resume " + sh(dir));
  CHECK(second.code == 1);
  CHECK_THAT(second.err, Catch::Contains(holder));
  const Result render =
      cli("render " + sh(dir) + " --out " + sh(tmp / "r.webp"));
  CHECK(render.code == 1);
  CHECK_THAT(render.err, Catch::Contains(holder));
  CHECK_FALSE(fs::exists(tmp / "r.webp"));
  // The first goes on alone and ends as any interrupted run (once it has
  // begun training: an interrupt before ends the process at once).
  while (slurp(dir + "/log.txt").find("resumed") == std::string::npos &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  kill(first, SIGINT);
  reap.waited = true;
  CHECK(wait_exit(first) == 130);
  CHECK(state_of(dir) == "interrupted");
  CHECK_FALSE(fs::exists(dir + "/.lock"));
  for (const char *file : {"/eval.csv", "/train.csv"}) {
    INFO(file);
    const std::vector<uint64_t> steps = steps_in(dir + file);
    CHECK(std::adjacent_find(steps.begin(), steps.end(),
                             std::greater_equal<uint64_t>()) == steps.end());
  }
}

TEST_CASE("the lock of a process that has ended is taken over",
          "[checkpoint]") {
  TempDir tmp;
  const std::string dir = tmp / "run";
  auto s = kSmallPendulum;
  s.insert(s.end(), {"run.steps=600", "run.progress=off"});
  REQUIRE(cli(train_cmd(s, dir)).code == 0);
  // A process killed while it owned the folder leaves its pid behind, and a
  // dead writer's checkpoint temporary.
  const pid_t dead = fork();
  if (dead == 0) _exit(0);
  wait_exit(dead);
  std::ofstream(dir + "/.lock") << dead << "\n";
  const std::string leftover =
      dir + "/checkpoint.vmfer.tmp." + std::to_string(dead) + ".0";
  std::ofstream(leftover) << "half a checkpoint";
  const Result r = cli("train --resume " + sh(dir));
  INFO(r.err);
  CHECK(r.code == 0);
  CHECK_THAT(r.err, Catch::Contains("took over the stale lock of process " +
                                    std::to_string(dead)));
  CHECK_THAT(r.err, Catch::Contains("already finished"));
  CHECK_FALSE(fs::exists(dir + "/.lock"));
  CHECK_FALSE(fs::exists(leftover));
}

TEST_CASE("a log.txt that is a link is not followed on resume",
          "[checkpoint]") {
  // Resume appended to whatever log.txt pointed at, outside the run folder.
  TempDir tmp;
  const std::string dir = tmp / "run";
  interrupted_run(dir);
  const std::string outside = tmp / "outside.txt";
  std::ofstream(outside) << "not the run's\n";
  fs::remove(dir + "/log.txt");
  fs::create_symlink(outside, dir + "/log.txt");
  const Result r = cli("train --resume " + sh(dir));
  INFO(r.err);
  CHECK(r.code == 1);
  CHECK_THAT(r.err, Catch::Contains("log.txt: is a symbolic link"));
  CHECK(slurp(outside) == "not the run's\n");
}

TEST_CASE("a plugin that calls exit() mid-run ends it as a failure",
          "[checkpoint]") {
  // quitter-env calls exit(0) at its 50th step: the process ended with 0,
  // nothing on stderr or in log.txt, status.toml still "running".
  TempDir tmp;
  const std::string dir = tmp / "run", config = tmp / "c.toml";
  std::ofstream(config) << "plugin_paths = [\"" VMFER_TEST_PLUGIN_DIR "\"]\n"
                        << "[run]\nsteps = 300\nwarmup_steps = 100\n"
                           "eval_episodes = 0\nprogress = \"off\"\n"
                           "[env]\nplugin = \"quitter-env\"\nexit_at = 50\n"
                           "[algorithm]\nplugin = \"td3\"\n";
  const Result r = cli("train " + sh(config) + " --out " + sh(dir));
  INFO(r.err);
  CHECK(r.code == 1);
  const std::string where = "exit() in env 'quitter-env'";
  CHECK_THAT(r.err, Catch::Contains(where) && Catch::Contains("call step"));
  const std::string log = slurp(dir + "/log.txt");
  CHECK_THAT(log, Catch::Contains(where) && Catch::Contains("call step"));
  CHECK(state_of(dir) != "finished");
}
