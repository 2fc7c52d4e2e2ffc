// check/sampler.cpp -- the basic contract of a sampler plugin: an empty
// buffer, draws and their weights, the feedback it declares, slots out of
// range, independent instances, non-finite feedback, save and load; then
// the feedback rounds (sampler_feedback.cpp), the bad calls, memory and a
// short training run.
#include "check/sampler.hpp"

#include <cmath>
#include <limits>
#include <memory>

#include "check/training.hpp"
#include "core/streams.hpp"

namespace vmfer::host::check {

SamplerCase::SamplerCase(Suite &suite_, const Plugin &p_,
                         const ResolvedParams &params_, Services &svc_)
    : suite(suite_),
      p(p_),
      params(params_),
      svc(svc_),
      who("sampler " + p_.id + ": "),
      // The checker's stream delivers every kind this host knows.
      sources{{VMFER_FEEDBACK_TD_ERROR, nullptr},
              {VMFER_FEEDBACK_ACTION_GRADIENTS, &grad_shape},
              {VMFER_FEEDBACK_ACTOR_WEIGHTS, &weight_shape},
              {VMFER_FEEDBACK_ACTOR_ACTIONS, &action_shape}},
      setup{cap, n, 4, sources, 99} {}

namespace {

constexpr uint32_t K = SamplerCase::K, d = SamplerCase::d, n = SamplerCase::n;
constexpr uint64_t cap = SamplerCase::cap;

/// The instance the basic checks share, in turn, and their arrays: the
/// slots drawn (and fed back), 32 slots inserted, and feedback values.
struct SamplerRun {
  explicit SamplerRun(SamplerHandle &handle);
  SamplerHandle &sam;
  const vmfer_sampler_t *s;
  std::vector<uint64_t> slot, gen;
  std::vector<float> weight;
  std::vector<uint64_t> ins, ins_gen;
  std::vector<float> td, grads, weights, actions;
  // The blocks of every kind the sampler consumes (all known to the
  // checker, since its setup offers no other).
  CheckFeedback cf;
  vmfer_feedback_t feedback(const float *tdp, const float *gp) {
    return cf.make(sam.wanted(), n, slot.data(), gen.data(), K, d, tdp, gp,
                   weights.data(), actions.data());
  }
};

SamplerRun::SamplerRun(SamplerHandle &handle)
    : sam(handle),
      s(handle.raw()),
      slot(n),
      gen(n),
      weight(n),
      ins(32),
      ins_gen(32, 1),
      td(n),
      grads(std::size_t(K) * n * d),
      weights(std::size_t(n) * K, 0.0f),
      actions(std::size_t(n) * d) {
  for (uint64_t i = 0; i < 32; ++i) ins[i] = i;
  for (uint32_t i = 0; i < n; ++i) weights[std::size_t(i) * K] = 1.0f;
  for (std::size_t i = 0; i < actions.size(); ++i)
    actions[i] = float(std::cos(0.3 * double(i)));
  for (uint32_t i = 0; i < n; ++i) td[i] = 0.1f * float(i + 1);
  for (std::size_t i = 0; i < grads.size(); ++i)
    grads[i] = float(std::sin(0.37 * double(i)));
}

void empty_refused(SamplerCase &c, SamplerRun &r) {
  c.suite.run(c.who + "sampling an empty buffer is refused", [&] {
    EXPECT(r.s->sample(r.s, n, 0.0, r.slot.data(), r.weight.data()) != VMFER_OK,
           "sampled nothing");
  });
}

void samples_inserted(SamplerCase &c, SamplerRun &r) {
  c.suite.run(c.who + "samples inserted slots with weights in (0, 1]", [&] {
    const vmfer_sampler_t *s = r.s;
    EXPECT(s->insert(s, 32, r.ins.data(), r.ins_gen.data()) == VMFER_OK,
           "insert failed");
    for (int rep = 0; rep < 20; ++rep) {
      EXPECT(s->sample(s, n, 0.5, r.slot.data(), r.weight.data()) == VMFER_OK,
             "sample failed: " + err(s->last_error(s)));
      for (uint32_t i = 0; i < n; ++i) {
        EXPECT(r.slot[i] < 32, "sampled slot " + std::to_string(r.slot[i]) +
                                   " was never inserted");
        EXPECT(r.weight[i] > 0 && r.weight[i] <= 1,
               "weight " + std::to_string(r.weight[i]));
      }
    }
  });
}

void accepts_declared_feedback(SamplerCase &c, SamplerRun &r) {
  c.suite.run(
      c.who + "accepts the feedback it declares, and stale generations", [&] {
        const vmfer_sampler_t *s = r.s;
        if (r.sam.wanted().empty()) throw Skip("consumes no feedback");
        EXPECT(s->sample(s, n, 0.5, r.slot.data(), r.weight.data()) == VMFER_OK,
               "sample failed");
        std::fill(r.gen.begin(), r.gen.end(), 1);
        vmfer_feedback_t fb = r.feedback(r.td.data(), r.grads.data());
        EXPECT(s->update(s, &fb) == VMFER_OK,
               "update failed: " + err(s->last_error(s)));
        std::fill(r.gen.begin(), r.gen.end(),
                  0);  // feedback about older transitions
        EXPECT(s->update(s, &fb) == VMFER_OK,
               "stale feedback refused: " + err(s->last_error(s)));
      });
}

void out_of_range_refused(SamplerCase &c, SamplerRun &r) {
  c.suite.run(c.who + "slots out of range are refused with a message", [&] {
    SamplerHandle fresh(c.p, c.params, c.setup, c.svc, "sampler");
    const vmfer_sampler_t *f = fresh.raw();
    std::vector<uint64_t> big(n + 1);
    std::vector<float> big_w(n + 1);
    const uint64_t beyond[1] = {cap}, one[1] = {1};
    EXPECT(f->insert(f, 1, beyond, one) != VMFER_OK,
           "insert of slot " + std::to_string(cap) + " (capacity " +
               std::to_string(cap) + ") accepted");
    EXPECT(f->last_error(f) && f->last_error(f)[0], "no last_error message");
    EXPECT(f->insert(f, 32, r.ins.data(), r.ins_gen.data()) == VMFER_OK,
           "insert failed after a refused one");
    // More than max_batch_size is outside the host's promise: a sampler may
    // serve it or refuse it, but must not write past what it was given.
    std::fill(big.begin(), big.end(), ~uint64_t(0));
    if (f->sample(f, n + 1, 0.5, big.data(), big_w.data()) == VMFER_OK)
      for (uint64_t v : big)
        EXPECT(v < 32, "sample of max_batch_size + 1 returned slot " +
                           std::to_string(v));
    EXPECT(f->sample(f, n, 0.5, r.slot.data(), r.weight.data()) == VMFER_OK,
           "sample failed after an oversized one");
    if (!fresh.wanted().empty()) {
      std::fill(r.gen.begin(), r.gen.end(), 1);
      const auto keep = r.slot[0];
      r.slot[0] = cap + 5;
      vmfer_feedback_t fb = r.feedback(r.td.data(), r.grads.data());
      EXPECT(f->update(f, &fb) != VMFER_OK,
             "feedback about slot " + std::to_string(cap + 5) + " accepted");
      r.slot[0] = keep;
    }
  });
}

/// A fixed script of insert, sample and update on x, with y (when not
/// NULL) working on other slots in between; the slots x drew.
std::vector<uint64_t> script(SamplerRun &r, const vmfer_sampler_t *x,
                             const vmfer_sampler_t *y) {
  std::vector<uint64_t> drawn;
  std::vector<uint64_t> xs(n), ys(n);
  std::vector<float> xw(n), yw(n), other_td(n);
  for (uint32_t i = 0; i < n; ++i) other_td[i] = 3.0f - 0.1f * float(i);
  EXPECT(x->insert(x, 32, r.ins.data(), r.ins_gen.data()) == VMFER_OK,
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
    if (r.sam.wanted().empty()) continue;
    r.slot = xs;
    std::fill(r.gen.begin(), r.gen.end(), 1);
    vmfer_feedback_t fb = r.feedback(r.td.data(), r.grads.data());
    EXPECT(x->update(x, &fb) == VMFER_OK, "update failed");
    if (y) {
      r.slot = ys;
      vmfer_feedback_t fy = r.feedback(other_td.data(), r.grads.data());
      EXPECT(y->update(y, &fy) == VMFER_OK,
             "update of the second instance failed");
    }
  }
  return drawn;
}

void instances_independent(SamplerCase &c, SamplerRun &r) {
  c.suite.run(c.who + "two live instances used in turn do not interfere", [&] {
    // The host runs two samplers at once (critic and actor stream), possibly
    // two instances of one plugin: each must own its state. A fixed script
    // of insert, sample and update on a fresh instance must draw the same
    // slots whether or not a second instance works in between.
    SamplerHandle alone(c.p, c.params, c.setup, c.svc, "sampler");
    const auto first = script(r, alone.raw(), nullptr);
    vmfer_sampler_setup_t other_setup = c.setup;
    other_setup.seed = 7;
    SamplerHandle a(c.p, c.params, c.setup, c.svc, "sampler");
    SamplerHandle b(c.p, c.params, other_setup, c.svc, "sampler");
    EXPECT(script(r, a.raw(), b.raw()) == first,
           "the slots drawn change when a second instance is used in "
           "between: instances share state");
  });
}

void non_finite_refused(SamplerCase &c, SamplerRun &r) {
  c.suite.run(c.who + "non-finite feedback is refused with a message", [&] {
    const vmfer_sampler_t *s = r.s;
    if (r.sam.wanted().empty()) throw Skip("consumes no feedback");
    std::fill(r.gen.begin(), r.gen.end(), 1);
    std::vector<float> bad_td = r.td, bad_g = r.grads;
    bad_td[2] = std::numeric_limits<float>::quiet_NaN();
    bad_g[2] = std::numeric_limits<float>::quiet_NaN();
    vmfer_feedback_t fb = r.feedback(bad_td.data(), bad_g.data());
    EXPECT(s->update(s, &fb) != VMFER_OK, "NaN feedback accepted");
    EXPECT(s->last_error(s) && s->last_error(s)[0], "no last_error message");
  });
}

void save_load_same_draws(SamplerCase &c, SamplerRun &r) {
  c.suite.run(c.who + "save then load continues the same draws", [&] {
    const vmfer_sampler_t *s = r.s;
    MemoryOStream out;
    const int32_t st = s->save(s, out.c());
    if (st == VMFER_ERROR_UNSUPPORTED) throw Skip("save is unsupported");
    EXPECT(st == VMFER_OK, "save failed: " + err(s->last_error(s)));
    std::vector<uint64_t> first(n), second(n);
    EXPECT(s->sample(s, n, 0.5, first.data(), r.weight.data()) == VMFER_OK,
           "sample failed");
    MemoryIStream in(out.bytes());
    EXPECT(s->load(s, in.c()) == VMFER_OK,
           "load failed: " + err(s->last_error(s)));
    EXPECT(s->sample(s, n, 0.5, second.data(), r.weight.data()) == VMFER_OK,
           "sample failed");
    EXPECT(first == second, "draws after load differ");
  });
}

/// td3, or the random algorithm without it; the sampler serves the critic
/// stream unless it consumes only what an actor step makes.
TrainingPlan training_plan(const std::string &id,
                           const std::vector<std::string> &wanted,
                           const std::map<std::string, std::string> &plugins) {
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
      throw Skip("consumes " + kind + ", which " + alg + " does not make");
  }
  TrainingPlan plan{part("env", "pendulum") + part("algorithm", alg),
                    {"env pendulum", "algorithm " + alg}};
  if (td || !actor) {
    plan.config += part("critic_sampler", id);
  } else {
    plan.config +=
        part("critic_sampler", "uniform") + part("actor_sampler", id);
    plan.needs.push_back("sampler uniform");
  }
  return plan;
}

}  // namespace

void check_sampler(Suite &suite, const Plugin &p, Services &svc,
                   HostRunner &host) {
  const ResolvedParams params = defaults(p);
  SamplerCase c(suite, p, params, svc);
  std::unique_ptr<SamplerHandle> sam;
  suite.run(c.who + "creates with default parameters and valid info", [&] {
    sam = std::make_unique<SamplerHandle>(p, params, c.setup, svc, "sampler");
  });
  if (!sam) return;
  SamplerRun r(*sam);
  empty_refused(c, r);
  samples_inserted(c, r);
  accepts_declared_feedback(c, r);
  out_of_range_refused(c, r);
  instances_independent(c, r);
  non_finite_refused(c, r);
  save_load_same_draws(c, r);
  check_sampler_feedback(c, sam->wanted());
  check_sampler_bad_calls(c);
  check_memory(suite, c.who, [&] {
    SamplerHandle again(p, params, c.setup, svc, "sampler");
  });
  const std::vector<std::string> wanted = sam->wanted();
  check_training(suite, c.who, host, p,
                 [&](const std::map<std::string, std::string> &plugins) {
                   return training_plan(p.id, wanted, plugins);
                 });
}

}  // namespace vmfer::host::check
