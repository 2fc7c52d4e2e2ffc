// bench_in_situ: what a sampler costs beside a learner, in one
// process, with the sampler's structures as cold as the learner leaves them.
//
// bench_samplers times sample() and update() back to back, so a sampler's
// structures stay in the caches between calls. In a run, a TD3 update
// (about 4 ms of matrix products over several MB of weights, gradients and
// Adam moments) passes between one actor batch and the next and pushes
// them out. This program measures that case. Each sampler plugin (through
// its C table, as the host calls it) serves the actor stream of a td3
// learner at Hopper sizes (obs 11, action 3, 256-256, batch 256, K = 2, one
// thread), beside a replay of N rows that every batch is gathered from. One
// update is what the host does per environment step:
//
//   write a new row at the ring position and insert() it into the sampler;
//   gather a uniform critic batch, update_critic;
//   every second update: sample(256) from the sampler, gather that batch,
//   update_actor_with_gradients, update() the sampler with the feedback
//   (the K action gradients and the actor weights of the step).
//
// A sampler that consumes TD errors (per, per-rank) serves the critic
// stream instead: it draws the critic batch, whose TD errors it gets back
// through update(), and the actor batch is drawn uniformly outside it.
//
// The learner does the same work whatever the sampler (the gradients are
// taken even for uniform, which ignores them), so the difference between
// samplers is the sampler's own time plus what its memory traffic costs
// the products after it. The samplers take turns in blocks of U updates,
// each round starting one sampler further on; every block's rate (updates
// per second of process CPU time) is divided by the rate of the `uniform`
// block of the same round, and the median over the rounds is printed, with
// the time spent inside the sampler's calls per actor update.
//
// Every sampler is created with capacity N and filled with N rows first,
// all at their initial priority, as after the host's warm-up. The samplers
// have their own ring positions and generations, so a block touches the
// structures of its sampler alone.
//
// Usage: bench_in_situ [N] [ROUNDS] [UPDATES_PER_BLOCK] [SAMPLER ...]
//        (default 1000000 10 200 uniform vmf-uncertainty vmf-rank;
//        uniform must be among them)
//
// A SAMPLER is a plugin id of this build's libraries (per, per-rank,
// uniform, vmf-uncertainty, vmf-rank) or ID@LIBRARY, a sampler of any
// plugin library: a variant of a shipped sampler built elsewhere, or one of
// a user's own, timed in the same rounds as the shipped ones.
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

#include <vmfer/sdk/rng.hpp>

#include "../../plugins/algorithms/td3/td3.hpp"
#include "harness.hpp"

using namespace vmfer;
using namespace vmfer_test;
using Clock = std::chrono::steady_clock;

namespace {

constexpr uint32_t kBatch = 256, kObs = 11, kAct = 3, kCritics = 2;
// A replay row: obs, action, reward, next obs, terminal flag.
constexpr uint32_t kRow = 2 * kObs + kAct + 2;

double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// The q-quantile of v (0 <= q <= 1), the nearest rank.
double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[std::size_t(q * double(v.size() - 1) + 0.5)];
}

[[noreturn]] void fail(const std::string &what) {
  std::fprintf(stderr, "bench_in_situ: %s\n", what.c_str());
  std::exit(1);
}

/// One sampler plugin with its own view of the replay's ring: the next
/// slot to write and every slot's generation.
struct Arm {
  std::string id;
  std::unique_ptr<Library> lib;
  std::unique_ptr<Sampler> s;
  bool feedback = false;  // the sampler wants the action gradients
  bool critic = false;    // the sampler wants TD errors: the critic stream
  uint64_t ring = 0;
  std::vector<uint64_t> gen;
  // Per block: updates per CPU second; over all blocks: seconds in the
  // sampler's calls and actor updates.
  std::vector<double> rate;
  double sample_s = 0, update_s = 0, insert_s = 0;
  long actor_updates = 0;
};

std::unique_ptr<Arm> make_arm(const std::string &id, uint64_t n) {
  auto arm = std::make_unique<Arm>();
  arm->id = id;
  const std::size_t at = id.find('@');
  const std::string plugin = id.substr(0, at);
  arm->lib = std::make_unique<Library>(
      at != std::string::npos ? id.substr(at + 1) : sampler_library(plugin));
  std::string err;
  arm->s = create(*arm->lib, plugin, make_setup(n, kCritics, kAct, kBatch, 1),
                  {}, &err);
  if (!arm->s) fail("create " + id + ": " + err);
  const std::vector<std::string> kinds = arm->s->feedback();
  auto wants = [&](const char *kind) {
    return std::find(kinds.begin(), kinds.end(), kind) != kinds.end();
  };
  arm->feedback = wants(VMFER_FEEDBACK_ACTION_GRADIENTS);
  arm->critic = wants(VMFER_FEEDBACK_TD_ERROR);
  if (!kinds.empty() && arm->feedback == arm->critic)
    fail(id + " wants feedback other than action gradients or TD errors");
  // The warm-up: every slot written once, generation 1.
  arm->gen.assign(n, 1);
  std::vector<uint64_t> slot(kBatch), gen(kBatch, 1);
  for (uint64_t first = 0; first < n; first += kBatch) {
    const uint64_t m = std::min<uint64_t>(kBatch, n - first);
    slot.resize(m);
    gen.resize(m);
    std::iota(slot.begin(), slot.end(), first);
    if (arm->s->insert(slot, gen) != VMFER_OK)
      fail(id + ": insert: " + arm->s->error());
  }
  return arm;
}

}  // namespace

int main(int argc, char **argv) {
  const uint64_t n = argc > 1 ? std::strtoull(argv[1], nullptr, 10) : 1000000;
  const int rounds = argc > 2 ? std::atoi(argv[2]) : 10;
  const int per_block = argc > 3 ? std::atoi(argv[3]) : 200;
  std::vector<std::string> ids;
  for (int i = 4; i < argc; ++i) ids.push_back(argv[i]);
  if (ids.empty()) ids = {"uniform", "vmf-uncertainty", "vmf-rank"};
  if (n < kBatch || rounds < 1 || per_block < 2)
    fail(
        "usage: bench_in_situ [N >= 256] [ROUNDS >= 1] [UPDATES >= 2] "
        "[SAMPLER ...]");
  const auto base = std::find(ids.begin(), ids.end(), "uniform");
  if (base == ids.end()) fail("the samplers must include uniform");
  const std::size_t base_index = std::size_t(base - ids.begin());

  vmfer::sdk::Rng rng(11);
  std::vector<float> replay(n * kRow);
  for (float &x : replay) x = float(rng.normal());
  for (uint64_t s = 0; s < n; ++s) replay[s * kRow + kRow - 1] = 0.0f;
  std::vector<std::unique_ptr<Arm>> arms;
  for (const std::string &id : ids) {
    try {
      arms.push_back(make_arm(id, n));
    } catch (const std::exception &e) {  // the harness's dlopen and create
      fail(id + ": " + e.what());
    }
  }

  vmfer_host_t host{};
  host.metric = [](const vmfer_host_t *, const char *, double) {};
  host.log = [](const vmfer_host_t *, int32_t, const char *) {};
  std::vector<float> low(kAct, -1.0f), high(kAct, 1.0f);
  const vmfer_algorithm_setup_t setup{kObs,   kAct, low.data(), high.data(),
                                      kBatch, 1,    0};
  plugins::Td3 td3(setup, plugins::Td3::Config{}, sdk::Host(&host));

  std::vector<float> obs(kBatch * kObs), act(kBatch * kAct), rew(kBatch),
      next(kBatch * kObs), term(kBatch);
  const vmfer_batch_t batch{kBatch,      kObs,       kAct,       0,
                            obs.data(),  act.data(), rew.data(), next.data(),
                            term.data(), nullptr,    nullptr};
  // The host's gather: the batch's rows into the learner's arrays.
  auto gather = [&](const uint64_t *slot) {
    for (uint32_t i = 0; i < kBatch; ++i) {
      const float *r = &replay[slot[i] * kRow];
      std::memcpy(&obs[i * kObs], r, kObs * sizeof(float));
      std::memcpy(&act[i * kAct], r + kObs, kAct * sizeof(float));
      rew[i] = r[kObs + kAct];
      std::memcpy(&next[i * kObs], r + kObs + kAct + 1, kObs * sizeof(float));
      term[i] = r[kRow - 1];
    }
  };
  std::vector<float> td(kBatch), weight(kBatch);
  GradFeedback fb;
  fb.k = kCritics;
  fb.d = kAct;
  fb.slot.resize(kBatch);
  fb.gen.resize(kBatch);
  fb.grads.resize(std::size_t(kCritics) * kBatch * kAct);
  fb.weights.resize(std::size_t(kCritics) * kBatch);
  std::vector<uint64_t> slot(kBatch), one_slot(1), one_gen(1);
  TdFeedback td_fb;
  td_fb.gen.resize(kBatch);
  // A batch from the arm's sampler, timed.
  auto draw = [&](Arm &a, uint64_t *out) {
    const auto ts = Clock::now();
    if (a.s->sample(kBatch, 0.5, out, weight.data()) != VMFER_OK)
      fail(a.id + ": sample: " + a.s->error());
    a.sample_s += since(ts);
  };

  auto block = [&](Arm &a, bool timed) {
    const double c0 = cpu_seconds();
    for (int u = 0; u < per_block; ++u) {
      const uint64_t s = a.ring++ % n;
      float *row = &replay[s * kRow];
      for (uint32_t j = 0; j + 1 < kRow; ++j) row[j] = float(rng.normal());
      one_slot[0] = s;
      one_gen[0] = ++a.gen[s];
      const auto ti = Clock::now();
      if (a.s->insert(one_slot, one_gen) != VMFER_OK)
        fail(a.id + ": insert: " + a.s->error());
      a.insert_s += since(ti);
      if (a.critic) {
        draw(a, slot.data());
      } else {
        for (uint64_t &x : slot) x = rng.below(n);
      }
      gather(slot.data());
      td3.update_critic(batch, td.data());
      if (a.critic) {
        td_fb.slot = slot;
        for (uint32_t i = 0; i < kBatch; ++i) td_fb.gen[i] = a.gen[slot[i]];
        td_fb.td = td;
        const vmfer_feedback_t f = td_fb.fb();
        const auto tu = Clock::now();
        if (a.s->update(f) != VMFER_OK)
          fail(a.id + ": update: " + a.s->error());
        a.update_s += since(tu);
      }
      if (!td3.actor_update_due()) continue;
      if (a.critic) {
        for (uint64_t &x : fb.slot) x = rng.below(n);
      } else {
        draw(a, fb.slot.data());
      }
      gather(fb.slot.data());
      td3.update_actor_with_gradients(batch, fb.grads.data(),
                                      fb.weights.data());
      ++a.actor_updates;
      if (!a.feedback) continue;
      for (uint32_t i = 0; i < kBatch; ++i) fb.gen[i] = a.gen[fb.slot[i]];
      const vmfer_feedback_t f = fb.fb();  // built outside the timed call
      const auto tu = Clock::now();
      if (a.s->update(f) != VMFER_OK) fail(a.id + ": update: " + a.s->error());
      a.update_s += since(tu);
    }
    if (timed) a.rate.push_back(per_block / (cpu_seconds() - c0));
  };
  // One untimed round first (the learner's and the structures' first
  // touches), then the timed ones; the counters restart after it.
  for (auto &a : arms) block(*a, false);
  for (auto &a : arms) {
    a->sample_s = a->update_s = a->insert_s = 0;
    a->actor_updates = 0;
  }
  for (int r = 0; r < rounds; ++r)
    for (std::size_t i = 0; i < arms.size(); ++i)
      block(*arms[(std::size_t(r) + i) % arms.size()], true);

  std::printf(
      "td3 at Hopper sizes, N = %llu, %d rounds of %d updates per sampler\n",
      static_cast<unsigned long long>(n), rounds, per_block);
  std::printf("%-18s %10s %10s %15s   %s\n", "sampler", "updates/s",
              "to uniform", "(middle half)",
              "us per actor update: sample / update / 2 inserts");
  const Arm &b = *arms[base_index];
  for (const auto &a : arms) {
    std::vector<double> ratio;
    for (int r = 0; r < rounds; ++r) ratio.push_back(a->rate[r] / b.rate[r]);
    const double per = a->actor_updates > 0 ? 1e6 / a->actor_updates : 0.0;
    std::printf("%-18s %10.1f %10.3f  (%.3f to %.3f)   %.1f / %.1f / %.1f\n",
                a->id.c_str(), quantile(a->rate, 0.5), quantile(ratio, 0.5),
                quantile(ratio, 0.25), quantile(ratio, 0.75), a->sample_s * per,
                a->update_s * per, 2 * a->insert_s * per);
  }
  return 0;
}
