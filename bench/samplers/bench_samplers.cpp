// bench_samplers: cost of one actor-stream step of every sampler plugin,
// through the plugins' C tables as the host calls them.
//
// For each sampler and N in {1e5, 1e6, 2e6} (or the sizes given on the
// command line): create with capacity N, insert N transitions, give every
// slot one feedback so priorities differ (steady state), then time
// `iterations` rounds of sample(256) + update(256 samples of feedback about
// the slots just drawn). Feedback is TD errors |N(0,1)| for per/per-rank
// and K = 2 critics x d = 6 Gaussian action gradients for the vMF
// samplers; it is generated outside the timed region.
//
// Also times std::sort of N (priority, slot) pairs: the cost of the full
// re-sort per actor update that rank-based sampling avoids.
//
// Last, the structures alone: the RankTree's select, draw + select, and
// re-keying random slots with set() one at a time against set_many() of
// batches of 256, in turns on the same tree; and the SumTree's find() and
// set() one at a time against find_many() and set_many() of 256.
//
// Usage: bench_samplers [iterations] [N ...]   (default 2000 1e5 1e6 2e6)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

#include <vmfer/sdk/replay/rank_tree.hpp>
#include <vmfer/sdk/replay/sum_tree.hpp>
#include <vmfer/sdk/rng.hpp>

#include "harness.hpp"

using namespace vmfer_test;
using Clock = std::chrono::steady_clock;

namespace {

constexpr uint32_t kBatch = 256;
constexpr uint32_t kCritics = 2;
constexpr uint32_t kActionDim = 6;

double seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

struct Result {
  double insert_us_per_256;  // insert() of 256 new slots
  double sample_us;          // sample(256)
  double update_us;          // update(256)
};

/// Fills feedback for the given slots with fresh random values.
void fill(vmfer::sdk::Rng &rng, bool td, const std::vector<uint64_t> &slot,
          TdFeedback &t, GradFeedback &g) {
  if (td) {
    t.slot = slot;
    t.gen.assign(slot.size(), 1);
    t.td.resize(slot.size());
    for (float &x : t.td) x = static_cast<float>(std::abs(rng.normal()));
  } else {
    g.k = kCritics;
    g.d = kActionDim;
    g.slot = slot;
    g.gen.assign(slot.size(), 1);
    g.driver.assign(slot.size(), 0);
    g.grads.resize(static_cast<std::size_t>(kCritics) * slot.size() *
                   kActionDim);
    for (float &x : g.grads) x = static_cast<float>(rng.normal());
  }
}

Result run(const std::string &id, uint64_t n, int iterations) {
  Library lib(sampler_library(id));
  std::string err;
  auto s =
      create(lib, id, make_setup(n, kCritics, kActionDim, kBatch, 1), {}, &err);
  if (!s) {
    std::fprintf(stderr, "create %s: %s\n", id.c_str(), err.c_str());
    std::exit(1);
  }
  const std::vector<std::string> kinds = s->feedback();
  const bool td = kinds == std::vector<std::string>{VMFER_FEEDBACK_TD_ERROR};
  const bool any = !kinds.empty();
  vmfer::sdk::Rng rng(5);
  TdFeedback t;
  GradFeedback g;
  Result r{};

  // Insert every slot, in batches of 256.
  std::vector<uint64_t> slot(kBatch), gen(kBatch, 1);
  double insert_s = 0.0;
  for (uint64_t first = 0; first < n; first += kBatch) {
    const uint64_t m = std::min<uint64_t>(kBatch, n - first);
    slot.resize(m);
    gen.resize(m);
    std::iota(slot.begin(), slot.end(), first);
    const auto a = Clock::now();
    s->insert(slot, gen);
    insert_s += seconds(a, Clock::now());
  }
  r.insert_us_per_256 = insert_s * 1e6 / (static_cast<double>(n) / kBatch);

  // One feedback per slot: distinct priorities, as in a long run.
  if (any) {
    for (uint64_t first = 0; first < n; first += kBatch) {
      const uint64_t m = std::min<uint64_t>(kBatch, n - first);
      slot.resize(m);
      std::iota(slot.begin(), slot.end(), first);
      fill(rng, td, slot, t, g);
      s->update(td ? t.fb() : g.fb());
    }
  }

  // Timed rounds.
  slot.resize(kBatch);
  std::vector<float> w(kBatch);
  double sample_s = 0.0, update_s = 0.0;
  for (int it = 0; it < iterations; ++it) {
    const auto a = Clock::now();
    if (s->sample(kBatch, 0.5, slot.data(), w.data()) != VMFER_OK) {
      std::fprintf(stderr, "%s: %s\n", id.c_str(), s->error().c_str());
      std::exit(1);
    }
    const auto b = Clock::now();
    sample_s += seconds(a, b);
    if (any) {
      fill(rng, td, slot, t, g);
      const auto c = Clock::now();
      if (s->update(td ? t.fb() : g.fb()) != VMFER_OK) {
        std::fprintf(stderr, "%s: %s\n", id.c_str(), s->error().c_str());
        std::exit(1);
      }
      update_s += seconds(c, Clock::now());
    }
  }
  r.sample_us = sample_s * 1e6 / iterations;
  r.update_us = update_s * 1e6 / iterations;
  return r;
}

/// The rank structure alone: N slots with uniform random keys, then
/// nanoseconds per select(uniform rank), per draw + select with
/// P ~ 1/rank, and per slot re-keyed (random slot, random key) by set() and
/// by set_many() of batches of 256; and the tree's depth. The two re-keys
/// take turns on the same tree, a batch of 256 each (generated outside the
/// timed region, the first of each pair alternating), so a slow spell of
/// the machine affects both alike.
void rank_tree_alone(uint64_t n) {
  using vmfer::sdk::replay::RankCdf;
  using vmfer::sdk::replay::RankTree;
  vmfer::sdk::Rng rng(3);
  RankTree tree(n);
  RankCdf cdf(n, 1.0);
  for (uint64_t i = 0; i < n; ++i) tree.set(i, rng.uniform());
  const int reps = 200000;
  uint64_t sink = 0;
  auto a = Clock::now();
  for (int i = 0; i < reps; ++i) sink += tree.select(1 + rng.below(n));
  auto b = Clock::now();
  for (int i = 0; i < reps; ++i)
    sink += tree.select(cdf.draw(rng.uniform(), n));
  auto c = Clock::now();
  std::vector<uint64_t> slot(kBatch), salt(kBatch, 0);
  std::vector<double> key(kBatch);
  double single_s = 0.0, batch_s = 0.0;
  uint64_t rekeyed = 0;  // slots re-keyed by each of the two
  for (int round = 0; rekeyed < static_cast<uint64_t>(reps); ++round) {
    rekeyed += kBatch;
    const bool batch_first = round % 2 == 1;
    for (bool batched : {batch_first, !batch_first}) {
      for (uint32_t j = 0; j < kBatch; ++j) {
        slot[j] = rng.below(n);
        key[j] = rng.uniform();
      }
      const auto t0 = Clock::now();
      if (batched) {
        tree.set_many(slot.data(), key.data(), salt.data(), kBatch);
      } else {
        for (uint32_t j = 0; j < kBatch; ++j) tree.set(slot[j], key[j]);
      }
      (batched ? batch_s : single_s) += seconds(t0, Clock::now());
    }
  }
  const double per_slot = 1e9 / static_cast<double>(rekeyed);
  std::printf("| %llu | %u | %.0f | %.0f | %.0f | %.0f | %.2f |%s\n",
              static_cast<unsigned long long>(n), tree.levels(),
              seconds(a, b) * 1e9 / reps, seconds(b, c) * 1e9 / reps,
              single_s * per_slot, batch_s * per_slot, batch_s / single_s,
              sink == 42 ? " " : "");
}

// The SumTree of n slots alone: proportional draws and priority changes of
// batches of 256, one at a time and batched, in turns on the same tree.
void sum_tree_alone(uint64_t n) {
  using vmfer::sdk::replay::SumTree;
  vmfer::sdk::Rng rng(5);
  SumTree tree(n);
  for (uint64_t i = 0; i < n; ++i) tree.set(i, 0.5 + rng.uniform());
  std::vector<double> u(kBatch), value(kBatch);
  std::vector<uint64_t> slot(kBatch), found(kBatch);
  double find_s = 0, find_many_s = 0, set_s = 0, set_many_s = 0;
  uint64_t sink = 0;
  const int rounds = 1000;
  for (int round = 0; round < rounds; ++round) {
    const bool batch_first = round % 2 == 1;
    for (bool batched : {batch_first, !batch_first}) {
      const double total = tree.total();
      for (uint32_t j = 0; j < kBatch; ++j) {
        u[j] = rng.uniform() * total;
        slot[j] = rng.below(n);
        value[j] = 0.5 + rng.uniform();
      }
      const auto t0 = Clock::now();
      if (batched) {
        tree.find_many(u.data(), kBatch, found.data());
      } else {
        for (uint32_t j = 0; j < kBatch; ++j) found[j] = tree.find(u[j]);
      }
      const auto t1 = Clock::now();
      if (batched) {
        tree.set_many(slot.data(), value.data(), kBatch);
      } else {
        for (uint32_t j = 0; j < kBatch; ++j) tree.set(slot[j], value[j]);
      }
      const auto t2 = Clock::now();
      (batched ? find_many_s : find_s) += seconds(t0, t1);
      (batched ? set_many_s : set_s) += seconds(t1, t2);
      sink += found[round % kBatch];
    }
  }
  const double per = 1e9 / (double(rounds) * kBatch);
  std::printf("| %llu | %.0f | %.0f | %.0f | %.0f |%s\n",
              static_cast<unsigned long long>(n), find_s * per,
              find_many_s * per, set_s * per, set_many_s * per,
              sink == 42 ? " " : "");
}

/// Milliseconds of one std::sort of n (priority, slot) pairs, descending.
double full_sort_ms(uint64_t n) {
  vmfer::sdk::Rng rng(9);
  std::vector<std::pair<double, uint64_t>> v(n);
  for (uint64_t i = 0; i < n; ++i) v[i] = {rng.uniform(), i};
  const auto a = Clock::now();
  std::sort(v.begin(), v.end(), [](const auto &x, const auto &y) {
    return x.first > y.first || (x.first == y.first && x.second < y.second);
  });
  return seconds(a, Clock::now()) * 1e3;
}

}  // namespace

int main(int argc, char **argv) {
  int iterations = 2000;
  std::vector<uint64_t> sizes = {100000, 1000000, 2000000};
  if (argc > 1) iterations = std::max(1, std::atoi(argv[1]));
  if (argc > 2) {
    sizes.clear();
    for (int i = 2; i < argc; ++i)
      sizes.push_back(static_cast<uint64_t>(std::atof(argv[i])));
  }
  const char *ids[] = {"uniform", "per", "per-rank", "vmf-uncertainty",
                       "vmf-rank"};
  std::printf("batch %u, K = %u, d = %u, %d timed rounds per row\n\n", kBatch,
              kCritics, kActionDim, iterations);
  std::printf(
      "| sampler | N | sample 256 (us) | update 256 (us) | sample + update "
      "(us) | insert 256 (us) |\n");
  std::printf("|---|---:|---:|---:|---:|---:|\n");
  for (uint64_t n : sizes) {
    for (const char *id : ids) {
      const Result r = run(id, n, iterations);
      std::printf("| %s | %llu | %.1f | %.1f | %.1f | %.1f |\n", id,
                  static_cast<unsigned long long>(n), r.sample_us, r.update_us,
                  r.sample_us + r.update_us, r.insert_us_per_256);
      std::fflush(stdout);
    }
  }
  std::printf("\n| full std::sort of N (priority, slot) pairs | N | ms |\n");
  std::printf("|---|---:|---:|\n");
  for (uint64_t n : sizes)
    std::printf("| | %llu | %.1f |\n", static_cast<unsigned long long>(n),
                full_sort_ms(n));
  std::printf(
      "\n| RankTree alone: N | levels | select, uniform rank (ns) | draw + "
      "select, P ~ 1/rank (ns) | set (ns) | set_many of 256 (ns per slot) | "
      "set_many / set |\n");
  std::printf("|---:|---:|---:|---:|---:|---:|---:|\n");
  for (uint64_t n : sizes) rank_tree_alone(n);
  std::printf(
      "\n| SumTree alone: N | find (ns) | find_many of 256 (ns per draw) | "
      "set (ns) | set_many of 256 (ns per slot) |\n");
  std::printf("|---:|---:|---:|---:|---:|\n");
  for (uint64_t n : sizes) sum_tree_alone(n);
  return 0;
}
