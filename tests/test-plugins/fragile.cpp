// fragile: a valid algorithm (random actions, no learning) with at most one
// flaw, chosen by a FRAGILE_* definition, that only the deeper checks of
// `vmfer check` reach:
//   FRAGILE_LEAK       every instance keeps 64 KiB after destroy()
//   FRAGILE_CRASH_NAN  act() dereferences NULL on a NaN observation
//   FRAGILE_SLOW_EXIT  destroy() takes 2 s (a plugin releasing much memory)
// Without a flaw the library passes every check. ALG_ID names the plugin.
#include <vmfer/sdk/vmfer.hpp>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <thread>
#include <vector>

#ifndef ALG_ID
#define ALG_ID "fragile"
#endif

namespace {

using namespace vmfer::sdk;

#ifdef FRAGILE_LEAK
// The leaked blocks, chained through their first word: written, so they
// are resident, and never freed.
void *g_leaked = nullptr;
void leak() {
  constexpr std::size_t kBytes = 64 * 1024;
  auto *block = static_cast<unsigned char *>(std::malloc(kBytes));
  if (!block) return;
  std::memset(block, 0x5a, kBytes);
  std::memcpy(block, &g_leaked, sizeof g_leaked);
  g_leaked = block;
}
#endif

class Fragile final : public Algorithm {
 public:
  static Descriptor descriptor() {
    return {ALG_ID,
            "Fragile test algorithm",
            "1.0.0",
            "Random actions, no learning; a test double of vmfer check.",
            {}};
  }
  explicit Fragile(const AlgorithmContext &ctx)
      : low_(ctx.setup.action_low, ctx.setup.action_low + ctx.setup.action_dim),
        high_(ctx.setup.action_high,
              ctx.setup.action_high + ctx.setup.action_dim),
        obs_dim_(ctx.setup.obs_dim),
        rng_(ctx.setup.seed) {
#ifdef FRAGILE_LEAK
    leak();
#endif
  }
#ifdef FRAGILE_SLOW_EXIT
  ~Fragile() override { std::this_thread::sleep_for(std::chrono::seconds(2)); }
#endif
  vmfer_algorithm_info_t info() const override { return {1, 1}; }
  void act(uint32_t n, const float *obs, bool, float *action) override {
#ifdef FRAGILE_CRASH_NAN
    for (std::size_t i = 0; i < std::size_t(n) * obs_dim_; ++i)
      if (std::isnan(obs[i])) {
        volatile int *null = nullptr;
        *null = 1;  // the bug: a NaN is used as an index, say
      }
#endif
    require_finite(obs, std::size_t(n) * obs_dim_, "act: obs");
    const std::size_t d = low_.size();
    for (uint32_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < d; ++j)
        action[i * d + j] = float(rng_.uniform(low_[j], high_[j]));
  }
  void update_critic(const vmfer_batch_t &b, float *td) override {
    const std::size_t n = b.size;
    require_finite(b.obs, n * b.obs_dim, "batch obs");
    require_finite(b.action, n * b.action_dim, "batch action");
    require_finite(b.reward, n, "batch reward");
    require_finite(b.next_obs, n * b.obs_dim, "batch next_obs");
    require_finite(b.terminated, n, "batch terminated");
    if (b.weight) require_finite(b.weight, n, "batch weight");
    if (td)
      for (std::size_t i = 0; i < n; ++i) td[i] = 0.0f;
  }
  bool actor_update_due() override { return true; }
  void update_actor(const vmfer_batch_t &b) override {
    require_finite(b.obs, std::size_t(b.size) * b.obs_dim, "batch obs");
  }
  void save(StateWriter &w) const override {
    w.begin("fragile", 1);
    w.value(rng_.state());
  }
  void load(StateReader &r) override {
    r.expect("fragile", 1);
    rng_.set_state(r.value<Rng::State>());
  }

 private:
  std::vector<float> low_, high_;
  uint32_t obs_dim_;
  Rng rng_;
};

}  // namespace

VMFER_PLUGIN_LIBRARY(Fragile)
