// check/algorithm.cpp -- the basic contract of an algorithm plugin: act,
// the critic and actor updates, a refused batch, feedback blocks,
// independent instances, save and load; then the gradient, feedback and
// bad-call checks, memory and a short training run.
#include "check/algorithm.hpp"

#include <cmath>
#include <limits>
#include <memory>

#include "check/training.hpp"
#include "core/streams.hpp"

namespace vmfer::host::check {

AlgorithmCase::AlgorithmCase(Suite &suite_, const Plugin &p_,
                             const ResolvedParams &params_, Services &svc_)
    : suite(suite_),
      p(p_),
      params(params_),
      svc(svc_),
      who("algorithm " + p_.id + ": "),
      setup{kObsDim, kActionDim, kLow, kHigh, kBatch, 1, 12345},
      obs(kBatch * kObsDim),
      act(kBatch * kActionDim),
      rew(kBatch),
      next(kBatch * kObsDim),
      term(kBatch, 0.0f),
      w(kBatch, 1.0f),
      slots(kBatch) {
  const uint32_t n = kBatch, od = kObsDim, ad = kActionDim;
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
  batch = vmfer_batch_t{n,           od,         ad,          0,
                        obs.data(),  act.data(), rew.data(),  next.data(),
                        term.data(), w.data(),   slots.data()};
}

namespace {

constexpr uint32_t n = AlgorithmCase::kBatch, ad = AlgorithmCase::kActionDim;

void act_in_box(AlgorithmCase &c, const vmfer_algorithm_t *x) {
  c.suite.run(c.who + "act returns finite actions inside the box", [&] {
    for (int det = 0; det < 2; ++det) {
      std::vector<float> out(n * ad, std::numeric_limits<float>::quiet_NaN());
      EXPECT(x->act(x, n, c.obs.data(), det, out.data()) == VMFER_OK,
             "act failed: " + err(x->last_error(x)));
      for (uint32_t i = 0; i < n * ad; ++i)
        EXPECT(std::isfinite(out[i]) && out[i] >= c.kLow[i % ad] &&
                   out[i] <= c.kHigh[i % ad],
               "action " + std::to_string(out[i]) + " outside the box");
    }
  });
}

void td_errors_valid(AlgorithmCase &c, const vmfer_algorithm_t *x) {
  c.suite.run(
      c.who + "update_critic reports finite non-negative TD errors", [&] {
        std::vector<float> td(n, -1.0f);
        EXPECT(x->update_critic(x, &c.batch, td.data()) == VMFER_OK,
               "update_critic failed: " + err(x->last_error(x)));
        for (float v : td)
          EXPECT(std::isfinite(v) && v >= 0, "TD error " + std::to_string(v));
        EXPECT(x->update_critic(x, &c.batch, nullptr) == VMFER_OK,
               "update_critic without TD failed");
      });
}

void update_actor_succeeds(AlgorithmCase &c, const vmfer_algorithm_t *x) {
  c.suite.run(c.who + "update_actor succeeds", [&] {
    int32_t due = -1;
    EXPECT(x->actor_update_due(x, &due) == VMFER_OK,
           "actor_update_due failed: " + err(x->last_error(x)));
    EXPECT(due == 0 || due == 1,
           "actor_update_due wrote " + std::to_string(due));
    EXPECT(x->update_actor(x, &c.batch) == VMFER_OK,
           "update_actor failed: " + err(x->last_error(x)));
  });
}

void non_finite_batch_refused(AlgorithmCase &c, const vmfer_algorithm_t *x) {
  c.suite.run(
      c.who + "a non-finite batch is refused and the instance stays usable",
      [&] {
        std::vector<float> bad = c.rew;
        bad[5] = std::numeric_limits<float>::infinity();
        vmfer_batch_t b = c.batch;
        b.reward = bad.data();
        EXPECT(x->update_critic(x, &b, nullptr) != VMFER_OK,
               "a batch with an infinite reward was accepted");
        EXPECT(x->last_error(x) && x->last_error(x)[0],
               "no last_error message");
        std::vector<float> out(n * ad);
        EXPECT(x->act(x, n, c.obs.data(), 1, out.data()) == VMFER_OK &&
                   finite(out),
               "act fails after the refused batch");
      });
}

void feedback_blocks_complete(AlgorithmCase &c, AlgorithmHandle &alg) {
  c.suite.run(c.who + "feedback blocks are complete and finite", [&] {
    // AlgorithmHandle::feedback checks the blocks of the kinds this host
    // knows (shape, finite values, weights summing to 1); here every kind
    // is asked for, alone and from an actor update.
    const vmfer_algorithm_t *x = alg.raw();
    std::vector<const char *> kinds;
    for (const auto &src : alg.feedback_sources())
      kinds.push_back(src.kind.c_str());
    std::vector<vmfer_feedback_block_t> blocks(kinds.size());
    alg.feedback(c.batch, uint32_t(kinds.size()), kinds.data(), blocks.data(),
                 false);
    alg.feedback(c.batch, uint32_t(kinds.size()), kinds.data(), blocks.data(),
                 true);
    const auto *fb = static_cast<const vmfer_algorithm_feedback_t *>(
        x->get_extension(x, VMFER_EXT_ALGORITHM_FEEDBACK));
    const char *unknown[1] = {"org.example.no-such-kind/1"};
    vmfer_feedback_block_t one{};
    EXPECT(fb->compute(x, &c.batch, 1, unknown, &one) != VMFER_OK,
           "compute accepted a kind it does not make");
    EXPECT(x->last_error(x) && x->last_error(x)[0], "no last_error message");
  });
}

/// A fixed script of exploring act, critic and actor updates on a, with b
/// (when not NULL) working on another batch in between; the actions of a.
std::vector<float> script(AlgorithmCase &c, const vmfer_batch_t &other_batch,
                          const vmfer_algorithm_t *a,
                          const vmfer_algorithm_t *b) {
  std::vector<float> out(n * ad), scratch(n * ad), acts;
  for (int t = 0; t < 6; ++t) {
    EXPECT(a->act(a, n, c.obs.data(), 0, out.data()) == VMFER_OK, "act failed");
    acts.insert(acts.end(), out.begin(), out.end());
    if (b)
      EXPECT(b->act(b, n, c.next.data(), 0, scratch.data()) == VMFER_OK,
             "act of the second instance failed");
    EXPECT(a->update_critic(a, &c.batch, nullptr) == VMFER_OK,
           "update_critic failed");
    if (b)
      EXPECT(b->update_critic(b, &other_batch, nullptr) == VMFER_OK,
             "update_critic of the second instance failed");
    int32_t due = 0;
    if (a->actor_update_due(a, &due) == VMFER_OK && due == 1)
      EXPECT(a->update_actor(a, &c.batch) == VMFER_OK, "update_actor failed");
    if (b && b->actor_update_due(b, &due) == VMFER_OK && due == 1)
      EXPECT(b->update_actor(b, &other_batch) == VMFER_OK,
             "update_actor of the second instance failed");
  }
  EXPECT(a->act(a, n, c.obs.data(), 1, out.data()) == VMFER_OK, "act failed");
  acts.insert(acts.end(), out.begin(), out.end());
  return acts;
}

void instances_independent(AlgorithmCase &c) {
  c.suite.run(c.who + "two live instances used in turn do not interfere", [&] {
    // A fixed script on a fresh instance must end in the same deterministic
    // actions whether or not a second instance (another seed, another
    // batch) works in between.
    std::vector<float> other_rew(n);
    for (uint32_t i = 0; i < n; ++i) other_rew[i] = 2.0f - 0.2f * float(i);
    vmfer_batch_t other_batch = c.batch;
    other_batch.reward = other_rew.data();
    AlgorithmHandle alone(c.p, c.params, c.setup, c.svc);
    const auto first = script(c, other_batch, alone.raw(), nullptr);
    vmfer_algorithm_setup_t other_setup = c.setup;
    other_setup.seed = 777;
    AlgorithmHandle a(c.p, c.params, c.setup, c.svc);
    AlgorithmHandle b(c.p, c.params, other_setup, c.svc);
    EXPECT(script(c, other_batch, a.raw(), b.raw()) == first,
           "the actions change when a second instance is used in between: "
           "instances share state");
  });
}

void save_load_same_actions(AlgorithmCase &c, const vmfer_algorithm_t *x) {
  c.suite.run(c.who + "save then load gives the same actions", [&] {
    MemoryOStream out;
    const int32_t st = x->save(x, out.c());
    if (st == VMFER_ERROR_UNSUPPORTED) throw Skip("save is unsupported");
    EXPECT(st == VMFER_OK, "save failed: " + err(x->last_error(x)));
    std::vector<float> before(n * ad), after(n * ad);
    EXPECT(x->act(x, n, c.obs.data(), 1, before.data()) == VMFER_OK,
           "act failed");
    EXPECT(x->update_critic(x, &c.batch, nullptr) == VMFER_OK,
           "update_critic failed");
    EXPECT(x->update_actor(x, &c.batch) == VMFER_OK, "update_actor failed");
    MemoryIStream in(out.bytes());
    EXPECT(x->load(x, in.c()) == VMFER_OK,
           "load failed: " + err(x->last_error(x)));
    EXPECT(x->act(x, n, c.obs.data(), 1, after.data()) == VMFER_OK,
           "act failed");
    EXPECT(before == after, "deterministic actions differ after load");
  });
}

}  // namespace

void check_algorithm(Suite &suite, const Plugin &p, Services &svc,
                     HostRunner &host) {
  const ResolvedParams params = defaults(p);
  AlgorithmCase c(suite, p, params, svc);
  std::unique_ptr<AlgorithmHandle> alg;
  suite.run(c.who + "creates with default parameters and valid info", [&] {
    alg = std::make_unique<AlgorithmHandle>(p, params, c.setup, svc);
  });
  if (!alg) return;
  const vmfer_algorithm_t *x = alg->raw();
  act_in_box(c, x);
  td_errors_valid(c, x);
  update_actor_succeeds(c, x);
  non_finite_batch_refused(c, x);
  if (!alg->feedback_sources().empty()) feedback_blocks_complete(c, *alg);
  instances_independent(c);
  save_load_same_actions(c, x);
  check_algorithm_gradients(c, *alg);
  check_algorithm_feedback(c, *alg);
  check_algorithm_bad_calls(c);
  check_memory(suite, c.who,
               [&] { AlgorithmHandle again(p, params, c.setup, svc); });
  const uint32_t ratio = alg->info().critic_updates_per_step;
  check_training(suite, c.who, host, p, [&](const auto &) {
    return TrainingPlan{part("env", "pendulum") + part("algorithm", p.id),
                        {"env pendulum", "sampler uniform"},
                        training_run(ratio)};
  });
}

}  // namespace vmfer::host::check
