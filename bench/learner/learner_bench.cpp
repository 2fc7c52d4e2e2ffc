// learner_bench: gradient updates per second of td3 and sac at Hopper sizes
// (obs 11, action 3) and HalfCheetah sizes (obs 17, action 6), 256-256
// networks, batch 256, K = 2, and of redq with its paper's ensemble (N = 10
// critics, M = 2 in the target, G = 20 critic updates per actor update),
// against the machine's float GEMM rate at 256 x 256 x 256 measured in the
// same run.
//
//   learner_bench [--threads N[,M...]] [--seconds S] [--repeat R]
//                 [--alg td3|sac|redq] [--task hopper|halfcheetah] [--actor
//                 plain|vmf]
//
// --threads is the setup's num_threads (run.threads); with a list, e.g.
// --threads 1,2, every configuration is timed at each count in turn within
// each repeat, and the table gains the rate of each count and its ratio to
// the first one's (ratios from adjacent windows, so a slow spell of a shared
// machine moves both sides). The algorithms compute with one BLAS thread
// per compute thread (sdk/vmfer/sdk/nn/workers.hpp), so the GEMM reference
// is the one-thread rate.
//
// The last three restrict the run to matching rows; --no-gemm skips the GEMM
// reference (for a profile of the updates alone, e.g. under perf record);
// --gemm-only prints the GEMM rate alone, the best of R windows of S seconds
// (what bench/e2e/e2e_updates.sh reports beside its rounds).
//
// The machine may be shared. Every rate is the best of R timed windows of S
// seconds, and "of GEMM" is the best rate over the best GEMM rate of the
// run. The GEMM rate is also measured for S/4 seconds before the first
// window and after every window, and "paired" is the median over the R
// windows of the first thread count's GFLOP/s over the mean of the two GEMM
// rates measured just before and just after that window: a slow spell of
// the machine that lasts a window then moves both sides of the ratio.
//
// One "update" is update_critic on a batch and, when actor_update_due(), the
// actor step: what the host does per environment step for td3 and sac, and
// one G-th of an environment step for redq (env steps/s = updates/s / 20). Two
// actor modes: "plain" (update_actor) and "vmf" (update_actor_with_gradients:
// all K action gradients, the extra critic pass of vMFER). The GFLOP of an
// update are counted from the layer shapes (2 m n k per product, matrix
// products only); "of GEMM" is the achieved GFLOP/s over the measured GEMM
// rate.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "../../plugins/algorithms/redq/redq.hpp"
#include "../../plugins/algorithms/sac/sac.hpp"
#include "../../plugins/algorithms/td3/td3.hpp"

using namespace vmfer;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// GFLOP/s of C = A B at 256 x 256 x 256 (float, beta = 0).
double gemm_rate(double budget) {
  const int n = 256;
  std::vector<float> a(n * n), b(n * n), c(n * n);
  sdk::Rng rng(1);
  for (auto &x : a) x = float(rng.normal());
  for (auto &x : b) x = float(rng.normal());
  for (int i = 0; i < 20; ++i)
    sdk::nn::gemm(false, false, n, n, n, 1, a.data(), n, b.data(), n, 0,
                  c.data(), n);
  long reps = 0;
  const auto t0 = Clock::now();
  double t = 0;
  do {
    for (int i = 0; i < 50; ++i)
      sdk::nn::gemm(false, false, n, n, n, 1, a.data(), n, b.data(), n, 0,
                    c.data(), n);
    reps += 50;
    t = seconds_since(t0);
  } while (t < budget);
  return 2.0 * n * n * n * reps / t / 1e9;
}

// Matrix-product FLOPs of one MLP pass over n columns.
struct MlpFlops {
  std::vector<int> s;
  double forward(int n) const {
    double f = 0;
    for (std::size_t l = 0; l + 1 < s.size(); ++l)
      f += 2.0 * n * s[l] * s[l + 1];
    return f;
  }
  // Hidden-layer input gradients (W^T G for l >= 1).
  double back_hidden(int n) const {
    double f = 0;
    for (std::size_t l = 1; l + 1 < s.size(); ++l)
      f += 2.0 * n * s[l] * s[l + 1];
    return f;
  }
  double back_params(int n) const { return forward(n); }  // dW_l
  double back_input(int n, int rows) const { return 2.0 * n * rows * s[1]; }
};

struct Case {
  const char *task;
  uint32_t obs, act;
};

// The algorithms timed, with their ensembles: K critics, M of them in the
// target, one actor step per `actor_every` critic steps.
struct Alg {
  const char *name;
  int K, M, actor_every;
};
constexpr Alg kAlgs[] = {
    {"td3", 2, 2, 2}, {"sac", 2, 2, 1}, {"redq", 10, 2, 20}};

// FLOPs per update (one critic step + actor steps amortised).
double update_flops(const Alg &alg, bool vmf, const Case &c, int n) {
  const bool td3 = !std::strcmp(alg.name, "td3");
  const int K = alg.K;
  const MlpFlops critic{{int(c.obs + c.act), 256, 256, 1}};
  const MlpFlops actor{{int(c.obs), 256, 256, int(td3 ? c.act : 2 * c.act)}};
  // Critic step: the next action (target actor or policy), M target
  // critics, K critics forward + backward with parameter gradients.
  double f =
      actor.forward(n) + alg.M * critic.forward(n) +
      K * (critic.forward(n) + critic.back_params(n) + critic.back_hidden(n));
  // Actor step: actor forward, critics forward + input gradient (TD3 plain:
  // Q_1 only; SAC, REDQ and vMF: all K), actor backward without input
  // gradient.
  const int passes = (td3 && !vmf) ? 1 : K;
  const double a = actor.forward(n) +
                   passes * (critic.forward(n) + critic.back_hidden(n) +
                             critic.back_input(n, int(c.act))) +
                   actor.back_params(n) + actor.back_hidden(n);
  return f + a / alg.actor_every;
}

template <class A>
double run(A &alg, const vmfer_batch_t &batch, bool vmf, int K, double budget,
           long &count, int chunk) {
  std::vector<float> td(batch.size),
      grads(std::size_t(K) * batch.size * batch.action_dim);
  std::vector<float> weights(std::size_t(K) * batch.size);
  auto step = [&] {
    alg.update_critic(batch, td.data());
    if (alg.actor_update_due()) {
      if (vmf)
        alg.update_actor_with_gradients(batch, grads.data(), weights.data());
      else
        alg.update_actor(batch);
    }
  };
  // Whole actor periods: chunk is a multiple of the algorithm's.
  for (int i = 0; i < 2 * chunk; ++i) step();
  count = 0;
  const auto t0 = Clock::now();
  double t = 0;
  do {
    for (int i = 0; i < chunk; ++i) step();
    count += chunk;
    t = seconds_since(t0);
  } while (t < budget);
  return count / t;
}

}  // namespace

int main(int argc, char **argv) {
  std::vector<int> threads = {1};
  int repeat = 3;
  std::string only_alg, only_task, only_actor;
  bool measure_gemm = true, gemm_only = false;
  double budget = 2.0;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) {
      threads.clear();
      for (const char *p = argv[++i]; *p;) {
        char *end = nullptr;
        const long t = std::strtol(p, &end, 10);
        if (end == p || t < 1 || t > 64) {
          std::fprintf(stderr, "--threads: a list of counts 1..64, e.g. 1,2\n");
          return 2;
        }
        threads.push_back(int(t));
        p = *end == ',' ? end + 1 : end;
      }
      if (threads.empty()) threads = {1};
    } else if (!std::strcmp(argv[i], "--seconds") && i + 1 < argc)
      budget = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--no-gemm"))
      measure_gemm = false;
    else if (!std::strcmp(argv[i], "--gemm-only"))
      gemm_only = true;
    else if (!std::strcmp(argv[i], "--alg") && i + 1 < argc)
      only_alg = argv[++i];
    else if (!std::strcmp(argv[i], "--task") && i + 1 < argc)
      only_task = argv[++i];
    else if (!std::strcmp(argv[i], "--actor") && i + 1 < argc)
      only_actor = argv[++i];
    else if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc)
      repeat = std::max(1, std::atoi(argv[++i]));
    else {
      std::fprintf(
          stderr,
          "usage: %s [--threads N[,M...]] [--seconds S] [--repeat R] [--alg A] "
          "[--task T] [--actor plain|vmf] [--no-gemm | --gemm-only]\n",
          argv[0]);
      return 2;
    }
  }
  sdk::nn::set_blas_threads(1);
  if (gemm_only) {
    double best = 0;
    for (int r = 0; r < repeat; ++r) best = std::max(best, gemm_rate(budget));
    std::printf(
        "sgemm 256x256x256: %.1f GFLOP/s (best of %d windows of %g s, "
        "one BLAS thread)\n",
        best, repeat, budget);
    return 0;
  }
  const char *coretype = std::getenv("OPENBLAS_CORETYPE");
  std::printf("openblas_get_corename: %s (OPENBLAS_CORETYPE=%s)\n",
              sdk::nn::blas_corename(), coretype ? coretype : "(unset)");
  std::printf("BLAS threads: %d\n", openblas_get_num_threads());
  double gemm = 0;         // the best GEMM rate of the run
  double gemm_before = 0;  // the last one measured
  struct Row {
    const char *alg, *task;
    bool vmf;
    std::vector<double> ups;  // per thread count
    double gflop;
    double paired;  // median over windows of GFLOP/s / adjacent GEMM rate
  };
  std::vector<Row> rows;

  vmfer_host_t host{};
  host.metric = [](const vmfer_host_t *, const char *, double) {};
  host.log = [](const vmfer_host_t *, int32_t, const char *) {};
  const int n = 256;
  for (const Case c : {Case{"hopper", 11, 3}, Case{"halfcheetah", 17, 6}}) {
    std::vector<float> low(c.act, -1.0f), high(c.act, 1.0f);
    vmfer_algorithm_setup_t setup{c.obs,       c.act, low.data(), high.data(),
                                  uint32_t(n), 1,     0};
    sdk::Rng rng(3);
    std::vector<float> obs(n * c.obs), act(n * c.act), rew(n), next(n * c.obs),
        term(n, 0.0f);
    for (auto &x : obs) x = float(rng.normal());
    for (auto &x : next) x = float(rng.normal());
    for (auto &x : act) x = float(rng.uniform(-1, 1));
    for (auto &x : rew) x = float(rng.normal());
    const vmfer_batch_t batch{uint32_t(n), c.obs,      c.act,      0,
                              obs.data(),  act.data(), rew.data(), next.data(),
                              term.data(), nullptr,    nullptr};
    for (const Alg &a : kAlgs)
      for (bool vmf : {false, true}) {
        const char *alg_name = a.name;
        const char *actor_name = vmf ? "vmf" : "plain";
        if ((!only_alg.empty() && only_alg != alg_name) ||
            (!only_task.empty() && only_task != c.task) ||
            (!only_actor.empty() && only_actor != actor_name))
          continue;
        const double gflop = update_flops(a, vmf, c, n) / 1e9;
        std::vector<double> best(threads.size(), 0.0), paired;
        for (int r = 0; r < repeat; ++r) {
          if (measure_gemm && gemm_before == 0) {
            gemm_before = gemm_rate(budget / 4);
            gemm = std::max(gemm, gemm_before);
          }
          double first = 0;  // this window's rate at threads[0]
          for (std::size_t t = 0; t < threads.size(); ++t) {
            setup.num_threads = uint32_t(threads[t]);
            long count = 0;
            double ups = 0;
            const int chunk = a.actor_every > 10 ? a.actor_every : 10;
            if (a.name == std::string("td3")) {
              plugins::Td3 alg(setup, plugins::Td3::Config{}, sdk::Host(&host));
              ups = run(alg, batch, vmf, a.K, budget, count, chunk);
            } else if (a.name == std::string("sac")) {
              plugins::Sac alg(setup, plugins::Sac::Config{}, sdk::Host(&host));
              ups = run(alg, batch, vmf, a.K, budget, count, chunk);
            } else {
              plugins::Redq alg(setup, plugins::Redq::Config{},
                                sdk::Host(&host));
              ups = run(alg, batch, vmf, a.K, budget, count, chunk);
            }
            best[t] = std::max(best[t], ups);
            if (t == 0) first = ups;
          }
          if (measure_gemm) {
            const double gemm_after = gemm_rate(budget / 4);
            gemm = std::max(gemm, gemm_after);
            paired.push_back(first * gflop /
                             (0.5 * (gemm_before + gemm_after)));
            gemm_before = gemm_after;
          }
        }
        std::sort(paired.begin(), paired.end());
        rows.push_back({a.name, c.task, vmf, best, gflop,
                        paired.empty() ? 0.0 : paired[paired.size() / 2]});
      }
  }
  if (measure_gemm)
    std::printf("sgemm 256x256x256: %.1f GFLOP/s (best of the run)\n\n", gemm);
  else
    std::printf("sgemm 256x256x256: not measured (--no-gemm)\n\n");
  // The first thread count's rate, its share of the GEMM rate, then each
  // further count's rate and its ratio to the first.
  std::printf("%-4s %-12s %-5s %12s %10s %10s %10s %8s", "alg", "task", "actor",
              "GFLOP/upd", "updates/s", "GFLOP/s", "of GEMM", "paired");
  for (std::size_t t = 1; t < threads.size(); ++t)
    std::printf("  %9s %7s", ("upd/s@" + std::to_string(threads[t])).c_str(),
                "ratio");
  std::printf("   (threads %d", threads[0]);
  for (std::size_t t = 1; t < threads.size(); ++t)
    std::printf(", %d", threads[t]);
  std::printf(")\n");
  for (const Row &r : rows) {
    std::printf("%-4s %-12s %-5s %12.3f %10.1f %10.1f %9.0f%% %7.0f%%", r.alg,
                r.task, r.vmf ? "vmf" : "plain", r.gflop, r.ups[0],
                r.ups[0] * r.gflop,
                measure_gemm ? 100.0 * r.ups[0] * r.gflop / gemm : 0.0,
                100.0 * r.paired);
    for (std::size_t t = 1; t < r.ups.size(); ++t)
      std::printf("  %9.1f %6.2fx", r.ups[t], r.ups[t] / r.ups[0]);
    std::printf("\n");
  }
  return 0;
}
