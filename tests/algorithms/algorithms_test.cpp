// Tests of the td3, sac and redq algorithm classes, instantiated in-process
// (and through the SDK's C tables where the contract is about status codes):
// action gradients against finite differences, the actor weights, TD errors,
// save/load, determinism and bad input.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "../../plugins/algorithms/redq/redq.hpp"
#include "../../plugins/algorithms/sac/sac.hpp"
#include "../../plugins/algorithms/td3/td3.hpp"
#include "alloc_counter.hpp"
#include "harness.hpp"

using namespace harness;
using vmfer::plugins::Redq;
using vmfer::plugins::Sac;
using vmfer::plugins::Td3;

namespace {

constexpr uint32_t kObs = 4, kAct = 2, kBatch = 16;

// A small instance: 32-32 networks (or hidden), K critics.
template <class A>
std::unique_ptr<A> make(RecordingHost &host, uint64_t seed, int critics,
                        uint32_t max_batch = kBatch, uint32_t threads = 1,
                        std::vector<int64_t> hidden = {32, 32}) {
  ParamTable params(A::descriptor());
  params.set("hidden", hidden).set("num_critics", critics);
  if constexpr (std::is_same_v<A, Redq>) params.set("target_subset", 2);
  Setup setup(kObs, kAct, max_batch, seed);
  setup.c.num_threads = threads;
  AlgorithmContext ctx{setup.c, Params(&params.c), Host(&host.c)};
  return std::make_unique<A>(ctx);
}

// The complete state blob of an algorithm.
template <class A>
std::vector<unsigned char> save_bytes(const A &alg) {
  Buffer buf;
  StateWriter w(&buf.out);
  alg.save(w);
  return buf.bytes;
}

// The actions at which the last actor step took its gradients, as
// actor_actions() reports them: TD3's mu(s), the deterministic action.
template <class A>
std::vector<float> actor_actions(A &alg, const Batch &b) {
  std::vector<float> a(std::size_t(b.c.size) * kAct);
  REQUIRE(alg.actor_actions() != nullptr);
  std::memcpy(a.data(), alg.actor_actions(), sizeof(float) * a.size());
  if constexpr (std::is_same_v<A, Td3>) {
    std::vector<float> mu(a.size());
    alg.act(b.c.size, b.obs.data(), true, mu.data());
    CHECK(mu == a);
  } else {
    CHECK(std::memcmp(a.data(), alg.last_actions(), sizeof(float) * a.size()) ==
          0);
  }
  return a;
}

template <class A>
void check_action_gradients(int critics) {
  RecordingHost host;
  auto alg = make<A>(host, 7, critics);
  Batch b(kBatch, kObs, kAct, 1);
  // A few updates so that the critics are not at their initialisation.
  for (int t = 0; t < 5; ++t) {
    alg->update_critic(b.c, nullptr);
    if (alg->actor_update_due()) alg->update_actor(b.c);
  }
  const int n = int(b.c.size);
  std::vector<float> grads(std::size_t(critics) * n * kAct, -1.0f);
  std::vector<float> weights(std::size_t(critics) * n, -1.0f);
  alg->action_gradients(b.c, grads.data(), weights.data());
  const std::vector<float> a = actor_actions(*alg, b);
  auto &q = alg->critics();
  std::vector<float> qk(std::size_t(critics) * n);
  for (int k = 0; k < critics; ++k) {
    q.forward(k, b.obs.data(), a.data(), n);
    std::memcpy(qk.data() + k * n, q.value(k), sizeof(float) * n);
  }
  // critic_values() reports the same Q_k(s_i, a_i), critic-major.
  REQUIRE(alg->has_critic_values());
  std::vector<float> values(qk.size(), -1.0f);
  alg->critic_values(uint32_t(n), b.obs.data(), a.data(), values.data());
  CHECK(values == qk);
  // g_k,i = dQ_k(s_i, a)/da at a_i, against central differences. A ReLU
  // kink inside [a - h, a + h] makes a difference quotient meaningless; such
  // entries show up as a disagreement between the forward and the backward
  // one-sided quotients and are skipped (at most a tenth of them).
  auto shifted = [&](int k, int j, float h) {
    std::vector<float> moved = a;
    for (int i = 0; i < n; ++i) moved[i * kAct + j] += h;
    q.forward(k, b.obs.data(), moved.data(), n);
    return std::vector<double>(q.value(k), q.value(k) + n);
  };
  const float h = 1e-3f;
  int skipped = 0, checked = 0;
  for (int k = 0; k < critics; ++k)
    for (int j = 0; j < int(kAct); ++j) {
      const auto up = shifted(k, j, h), mid = shifted(k, j, 0.0f),
                 down = shifted(k, j, -h);
      for (int i = 0; i < n; ++i) {
        const double fwd = (up[i] - mid[i]) / h, bwd = (mid[i] - down[i]) / h;
        if (std::fabs(fwd - bwd) > 0.02 * std::fabs(fwd) + 1e-3) {
          ++skipped;
          continue;
        }
        ++checked;
        INFO("critic " << k << " sample " << i << " dim " << j);
        CHECK(grads[(std::size_t(k) * n + i) * kAct + j] ==
              Approx((up[i] - down[i]) / (2.0 * h)).epsilon(2e-2).margin(2e-3));
      }
    }
  CHECK(skipped * 10 <= skipped + checked);
  // The critics' weights in the actor loss: e_1 for TD3, e_argmin for SAC,
  // 1/K for REDQ.
  for (int i = 0; i < n; ++i) {
    int driver = 0;
    for (int k = 1; k < critics; ++k)
      if (qk[k * n + i] < qk[driver * n + i]) driver = k;
    for (int k = 0; k < critics; ++k) {
      float expect = 0.0f;
      if constexpr (std::is_same_v<A, Td3>) expect = k == 0 ? 1.0f : 0.0f;
      if constexpr (std::is_same_v<A, Sac>) expect = k == driver ? 1.0f : 0.0f;
      if constexpr (std::is_same_v<A, Redq>) expect = 1.0f / float(critics);
      INFO("sample " << i << " critic " << k);
      CHECK(weights[std::size_t(i) * critics + k] == expect);
    }
  }
  // compute() changed nothing: update_actor_with_gradients reports the same
  // gradients for TD3 (deterministic actor).
  if constexpr (std::is_same_v<A, Td3>) {
    std::vector<float> again(grads.size());
    alg->update_actor_with_gradients(b.c, again.data(), nullptr);
    CHECK(again == grads);
  }
}

}  // namespace

TEST_CASE("td3 action gradients are dQ_k/da at mu(s), weights e_1",
          "[algorithms][td3]") {
  check_action_gradients<Td3>(3);
}

TEST_CASE("sac action gradients are dQ_k/da at the sample, weights e_argmin",
          "[algorithms][sac]") {
  check_action_gradients<Sac>(3);
}

TEST_CASE("redq action gradients are dQ_k/da at the sample, weights 1/K",
          "[algorithms][redq]") {
  check_action_gradients<Redq>(5);
}

TEST_CASE("td3's actor gradient is the gradient of -mean Q_1(s, mu(s))",
          "[algorithms]") {
  // The actor step's parameter gradients, composed of Q_1's action gradient
  // and the tanh head, against central differences of the actor loss in the
  // actor's parameters (the critics stay fixed during an actor step).
  RecordingHost host;
  auto alg = make<Td3>(host, 11, 2);
  Batch b(kBatch, kObs, kAct, 3);
  for (int t = 0; t < 6; ++t) alg->update_critic(b.c, nullptr);
  const int n = int(b.c.size);
  auto &actor = alg->actor();
  const std::size_t count = actor.num_params();
  const std::vector<float> before(actor.params(), actor.params() + count);
  auto loss = [&] {
    std::vector<float> a(std::size_t(n) * kAct);
    alg->act(b.c.size, b.obs.data(), true, a.data());
    alg->critics().forward(0, b.obs.data(), a.data(), n);
    double l = 0;
    for (int i = 0; i < n; ++i) l -= alg->critics().value(0)[i];
    return l / n;
  };
  const double l0 = loss();
  alg->update_actor(b.c);
  const std::vector<float> grads(actor.grads(), actor.grads() + count);
  // One Adam step on a fresh optimiser moves every parameter by about lr
  // against its gradient's sign: the loss must go down.
  CHECK(loss() < l0);
  std::copy(before.begin(), before.end(), actor.params());
  int checked = 0;
  for (std::size_t p = 0; p < count; p += count / 40) {
    const float keep = actor.params()[p], h = 1e-2f;
    actor.params()[p] = keep + h;
    const double up = loss();
    actor.params()[p] = keep - h;
    const double down = loss();
    actor.params()[p] = keep;
    const double fd = (up - down) / (2.0 * h);
    INFO("parameter " << p);
    CHECK(grads[p] == Approx(fd).epsilon(5e-2).margin(2e-4));
    ++checked;
  }
  CHECK(checked >= 40);
}

TEMPLATE_TEST_CASE("update_actor with gradients trains exactly as update_actor",
                   "[algorithms]", Td3, Sac, Redq) {
  RecordingHost host;
  auto a = make<TestType>(host, 3, 3), b = make<TestType>(host, 3, 3);
  Batch batch(kBatch, kObs, kAct, 2);
  a->update_critic(batch.c, nullptr);
  b->update_critic(batch.c, nullptr);
  std::vector<float> grads(3 * kBatch * kAct);
  a->update_actor(batch.c);
  b->update_actor_with_gradients(batch.c, grads.data(), nullptr);
  const auto &pa = a->actor(), &pb = b->actor();
  CHECK(std::memcmp(pa.params(), pb.params(),
                    sizeof(float) * pa.num_params()) == 0);
}

TEMPLATE_TEST_CASE(
    "TD errors are the mean |Q_k - y| before the step and fall "
    "when the critics fit",
    "[algorithms]", Td3, Sac, Redq) {
  RecordingHost host;
  ParamTable params(TestType::descriptor());
  // discount 0: y = r, so |Q_k - y| can be checked from outside.
  params.set("hidden", std::vector<int64_t>{32, 32})
      .set("num_critics", 3)
      .set("discount", 0.0);
  Setup setup(kObs, kAct, kBatch, 5);
  TestType alg(AlgorithmContext{setup.c, Params(&params.c), Host(&host.c)});
  Batch b(kBatch, kObs, kAct, 4);
  std::vector<float> td(kBatch), first(kBatch);
  alg.update_critic(b.c, first.data());
  for (int t = 0; t < 300; ++t) alg.update_critic(b.c, nullptr);
  // Expected: (1/K) sum_k |Q_k(s_i, a_i) - r_i| with the current critics.
  std::vector<double> expect(kBatch, 0.0);
  for (int k = 0; k < 3; ++k) {
    alg.critics().forward(k, b.obs.data(), b.action.data(), kBatch);
    for (uint32_t i = 0; i < kBatch; ++i)
      expect[i] += std::fabs(alg.critics().value(k)[i] - b.reward[i]) / 3.0;
  }
  alg.update_critic(b.c, td.data());
  double before = 0, after = 0;
  for (uint32_t i = 0; i < kBatch; ++i) {
    CHECK(td[i] == Approx(expect[i]).margin(1e-5));
    before += first[i];
    after += td[i];
  }
  CHECK(after < 0.5 * before);
  CHECK(host.metrics.count("critic_loss") == 1);
  CHECK(host.metrics.count("q_mean") == 1);
}

TEMPLATE_TEST_CASE("save -> load -> act gives identical actions and updates",
                   "[algorithms]", Td3, Sac, Redq) {
  RecordingHost host;
  auto alg = make<TestType>(host, 11, 3);
  Batch b(kBatch, kObs, kAct, 6);
  for (int t = 0; t < 4; ++t) {
    alg->update_critic(b.c, nullptr);
    if (alg->actor_update_due()) alg->update_actor(b.c);
  }
  Buffer buf;
  StateWriter w(&buf.out);
  alg->save(w);
  auto copy = make<TestType>(host, 999, 3);  // another seed: all of it reloaded
  StateReader r(&buf.in);
  copy->load(r);
  std::vector<float> x(kBatch * kAct), y(kBatch * kAct);
  for (bool deterministic : {true, false}) {
    alg->act(kBatch, b.obs.data(), deterministic, x.data());
    copy->act(kBatch, b.obs.data(), deterministic, y.data());
    CHECK(x == y);
  }
  std::vector<float> tx(kBatch), ty(kBatch);
  alg->update_critic(b.c, tx.data());
  copy->update_critic(b.c, ty.data());
  CHECK(tx == ty);
  SECTION("a blob of another algorithm or shape is refused") {
    buf.pos = 0;
    auto other = make<TestType>(host, 1, 4);
    StateReader r2(&buf.in);
    CHECK_THROWS_AS(other->load(r2), IoError);
  }
}

TEMPLATE_TEST_CASE("the same seed gives bit-identical training", "[algorithms]",
                   Td3, Sac, Redq) {
  RecordingHost host;
  auto a = make<TestType>(host, 21, 2), b = make<TestType>(host, 21, 2);
  std::vector<float> ta(kBatch), tb(kBatch), ga(2 * kBatch * kAct),
      gb(2 * kBatch * kAct);
  for (int t = 0; t < 6; ++t) {
    Batch batch(kBatch, kObs, kAct, 100 + t);
    a->update_critic(batch.c, ta.data());
    b->update_critic(batch.c, tb.data());
    REQUIRE(ta == tb);
    if (a->actor_update_due()) {
      REQUIRE(b->actor_update_due());
      a->update_actor_with_gradients(batch.c, ga.data(), nullptr);
      b->update_actor_with_gradients(batch.c, gb.data(), nullptr);
      REQUIRE(ga == gb);
    }
  }
  Batch probe(kBatch, kObs, kAct, 7);
  std::vector<float> xa(kBatch * kAct), xb(kBatch * kAct);
  a->act(kBatch, probe.obs.data(), false, xa.data());
  b->act(kBatch, probe.obs.data(), false, xb.data());
  CHECK(xa == xb);
  auto c = make<TestType>(host, 22, 2);
  std::vector<float> xc(kBatch * kAct);
  c->act(kBatch, probe.obs.data(), true, xc.data());
  a->act(kBatch, probe.obs.data(), true, xa.data());
  CHECK(xa != xc);  // another seed, other initial weights
}

TEMPLATE_TEST_CASE("two threads train bit-identically to one", "[algorithms]",
                   Td3, Sac, Redq) {
  // The critics are spread over the threads (2 and 3 critics: an even and
  // an odd split), and the passes of the actor (and TD3's critic 1 in the
  // plain actor step) are split over them from 64 samples on (Mlp::
  // kMinSplitColumns; with 256-256 networks, whose middle layer is large
  // enough to split): batches of 256 and 100 (uneven parts) are split, 37
  // and 16 are not. The actor steps alternate between the plain update and
  // the one with every critic's action gradients. Every result after every
  // step, and the whole state after every fourth step and the last, must be
  // the same bits as with one thread (a bit of the state that differed
  // after one step would carry into every later state; the state blob is
  // what takes the time under a sanitizer). (REDQ steps its actor once per
  // 20 critic steps.)
  constexpr uint32_t kMaxBatch = 256;
  const std::vector<int64_t> hidden = {256, 256};
  const int steps = std::is_same_v<TestType, Redq> ? 40 : 8;
  for (int critics : {2, 3})
    for (uint32_t n : {256u, 100u, 37u, 16u}) {
      INFO(critics << " critics, batches of " << n);
      RecordingHost host;
      auto one = make<TestType>(host, 31, critics, kMaxBatch, 1, hidden),
           two = make<TestType>(host, 31, critics, kMaxBatch, 2, hidden);
      const std::size_t K = std::size_t(critics);
      std::vector<float> td1(n), td2(n), g1(K * n * kAct), g2(K * n * kAct),
          w1(K * n), w2(K * n), q1(K * n), q2(K * n);
      int actor_steps = 0;
      for (int t = 0; t < steps; ++t) {
        Batch batch(n, kObs, kAct, 300 + t);
        one->update_critic(batch.c, td1.data());
        two->update_critic(batch.c, td2.data());
        REQUIRE(td1 == td2);
        REQUIRE(one->actor_update_due() == two->actor_update_due());
        if (one->actor_update_due()) {
          if (actor_steps++ % 2 == 0) {
            one->update_actor(batch.c);
            two->update_actor(batch.c);
          } else {
            one->update_actor_with_gradients(batch.c, g1.data(), w1.data());
            two->update_actor_with_gradients(batch.c, g2.data(), w2.data());
            REQUIRE(g1 == g2);
            REQUIRE(w1 == w2);
          }
          REQUIRE(std::memcmp(one->actor_actions(), two->actor_actions(),
                              sizeof(float) * n * kAct) == 0);
        }
        one->critic_values(n, batch.obs.data(), batch.action.data(), q1.data());
        two->critic_values(n, batch.obs.data(), batch.action.data(), q2.data());
        REQUIRE(q1 == q2);
        if (t % 4 == 3 || t + 1 == steps)
          REQUIRE(save_bytes(*one) == save_bytes(*two));
      }
      CHECK(actor_steps >= 2);
      Batch probe(n, kObs, kAct, 9);
      std::vector<float> a1(n * kAct), a2(n * kAct);
      one->act(n, probe.obs.data(), false, a1.data());
      two->act(n, probe.obs.data(), false, a2.data());
      CHECK(a1 == a2);
      one->act(n, probe.obs.data(), true, a1.data());
      two->act(n, probe.obs.data(), true, a2.data());
      CHECK(a1 == a2);
    }
}

TEMPLATE_TEST_CASE("bad input gives a clear error, no crash", "[algorithms]",
                   Td3, Sac, Redq) {
  RecordingHost host;
  SECTION("an ensemble size below 2") {
    CHECK_THROWS_WITH(make<TestType>(host, 1, 1),
                      Catch::Contains("num_critics must be >= 2"));
  }
  SECTION("through the C table") {
    std::unique_ptr<vmfer::sdk::detail::AlgorithmInstance> in(
        wrap(make<TestType>(host, 1, 2), kBatch, kObs, kAct));
    const vmfer_algorithm_t *c = &in->c;
    Batch b(kBatch, kObs, kAct, 3);
    std::vector<float> td(kBatch);
    REQUIRE(c->update_critic(c, &b.c, td.data()) == VMFER_OK);

    vmfer_batch_t empty = b.c;
    empty.size = 0;
    CHECK(c->update_critic(c, &empty, td.data()) ==
          VMFER_ERROR_INVALID_ARGUMENT);
    CHECK_THAT(c->last_error(c), Catch::Contains("batch size is 0"));
    CHECK(c->update_actor(c, &empty) == VMFER_ERROR_INVALID_ARGUMENT);

    vmfer_batch_t big = b.c;
    big.size = kBatch + 1;
    CHECK(c->update_critic(c, &big, td.data()) == VMFER_ERROR_INVALID_ARGUMENT);
    CHECK_THAT(c->last_error(c), Catch::Contains("max_batch_size"));

    b.reward[3] = std::nanf("");
    CHECK(c->update_critic(c, &b.c, td.data()) == VMFER_ERROR_NOT_FINITE);
    CHECK_THAT(c->last_error(c), Catch::Contains("reward[3]"));
    b.reward[3] = 0.0f;
    b.obs[5] = INFINITY;
    CHECK(c->update_critic(c, &b.c, td.data()) == VMFER_ERROR_NOT_FINITE);
    CHECK(c->update_actor(c, &b.c) == VMFER_ERROR_NOT_FINITE);
    const auto *ext = static_cast<const vmfer_algorithm_feedback_t *>(
        c->get_extension(c, VMFER_EXT_ALGORITHM_FEEDBACK));
    REQUIRE(ext != nullptr);
    const char *kinds[] = {VMFER_FEEDBACK_ACTION_GRADIENTS};
    vmfer_feedback_block_t block{};
    CHECK(ext->compute(c, &b.c, 1, kinds, &block) == VMFER_ERROR_NOT_FINITE);
    CHECK_THAT(c->last_error(c), Catch::Contains("obs[5]"));
    float action[kAct];
    CHECK(c->act(c, 1, b.obs.data() + kObs, 1, action) ==
          VMFER_ERROR_NOT_FINITE);
    b.obs[5] = 0.0f;
    // The instance still works after the refused calls.
    CHECK(c->update_critic(c, &b.c, td.data()) == VMFER_OK);
    for (float v : td) CHECK(std::isfinite(v));
  }
}

TEMPLATE_TEST_CASE(
    "the C tables offer the actor actions and the critic values, read-only",
    "[algorithms]", Td3, Sac, Redq) {
  RecordingHost host;
  std::unique_ptr<vmfer::sdk::detail::AlgorithmInstance> in(
      wrap(make<TestType>(host, 5, 3), kBatch, kObs, kAct));
  const vmfer_algorithm_t *c = &in->c;
  auto &alg = static_cast<TestType &>(*in->obj);
  Batch b(kBatch, kObs, kAct, 6);
  REQUIRE(c->update_critic(c, &b.c, nullptr) == VMFER_OK);
  const auto *fb = static_cast<const vmfer_algorithm_feedback_t *>(
      c->get_extension(c, VMFER_EXT_ALGORITHM_FEEDBACK));
  REQUIRE(fb != nullptr);
  REQUIRE(fb->source_count(c) == 3);
  const vmfer_feedback_source_t *src = fb->source(c, 2);
  REQUIRE(src != nullptr);
  CHECK(std::string(src->kind) == VMFER_FEEDBACK_ACTOR_ACTIONS);
  CHECK(static_cast<const vmfer_feedback_actor_actions_shape_t *>(src->shape)
            ->action_dim == kAct);
  CHECK(fb->source(c, 3) == nullptr);

  const char *kinds[] = {VMFER_FEEDBACK_ACTOR_ACTIONS,
                         VMFER_FEEDBACK_ACTION_GRADIENTS};
  vmfer_feedback_block_t blocks[2] = {};
  REQUIRE(fb->compute(c, &b.c, 2, kinds, blocks) == VMFER_OK);
  CHECK(std::string(blocks[0].kind) == VMFER_FEEDBACK_ACTOR_ACTIONS);
  const auto &actions =
      *static_cast<const vmfer_feedback_actor_actions_t *>(blocks[0].data);
  CHECK(actions.action_dim == kAct);
  CHECK(actions.reserved == 0);
  const std::vector<float> a(actions.actions,
                             actions.actions + std::size_t(kBatch) * kAct);
  CHECK(std::memcmp(a.data(), alg.actor_actions(), sizeof(float) * a.size()) ==
        0);

  const auto *cv = static_cast<const vmfer_algorithm_critic_values_t *>(
      c->get_extension(c, VMFER_EXT_ALGORITHM_CRITIC_VALUES));
  REQUIRE(cv != nullptr);
  std::vector<float> q(3 * kBatch), again(q.size());
  REQUIRE(cv->q_values(c, kBatch, b.obs.data(), a.data(), q.data()) ==
          VMFER_OK);
  for (int k = 0; k < 3; ++k) {
    alg.critics().forward(k, b.obs.data(), a.data(), int(kBatch));
    CHECK(std::memcmp(q.data() + k * kBatch, alg.critics().value(k),
                      sizeof(float) * kBatch) == 0);
  }
  // Read-only: the state is byte-identical before and after.
  const auto before = save_bytes(alg);
  REQUIRE(cv->q_values(c, kBatch, b.obs.data(), a.data(), again.data()) ==
          VMFER_OK);
  CHECK(again == q);
  CHECK(save_bytes(alg) == before);

  CHECK(cv->q_values(c, 0, b.obs.data(), a.data(), q.data()) ==
        VMFER_ERROR_INVALID_ARGUMENT);
  CHECK(cv->q_values(c, kBatch + 1, b.obs.data(), a.data(), q.data()) ==
        VMFER_ERROR_INVALID_ARGUMENT);
  CHECK_THAT(c->last_error(c), Catch::Contains("max_batch_size"));
  CHECK(cv->q_values(c, kBatch, b.obs.data(), a.data(), nullptr) ==
        VMFER_ERROR_INVALID_ARGUMENT);
  std::vector<float> bad = a;
  bad[3] = std::nanf("");
  CHECK(cv->q_values(c, kBatch, b.obs.data(), bad.data(), q.data()) ==
        VMFER_ERROR_NOT_FINITE);
  CHECK_THAT(c->last_error(c), Catch::Contains("action[3]"));

  // A batch of other dimensions is refused by every call that takes one.
  vmfer_batch_t wide = b.c;
  wide.obs_dim = kObs + 1;
  CHECK(c->update_critic(c, &wide, nullptr) == VMFER_ERROR_INVALID_ARGUMENT);
  CHECK_THAT(c->last_error(c), Catch::Contains("differ from the setup's"));
  CHECK(c->update_actor(c, &wide) == VMFER_ERROR_INVALID_ARGUMENT);
  CHECK(fb->compute(c, &wide, 2, kinds, blocks) ==
        VMFER_ERROR_INVALID_ARGUMENT);
  CHECK(c->update_actor(c, nullptr) == VMFER_ERROR_INVALID_ARGUMENT);
}

TEST_CASE("schedules: td3 policy delay, sac every step, redq once per G",
          "[algorithms]") {
  RecordingHost host;
  Batch b(kBatch, kObs, kAct, 8);
  auto td3 = make<Td3>(host, 1, 2);
  auto sac = make<Sac>(host, 1, 2);
  auto redq = make<Redq>(host, 1, 4);
  CHECK(td3->info().critic_updates_per_step == 1);
  CHECK(sac->info().critic_updates_per_step == 1);
  CHECK(redq->info().critic_updates_per_step == 20);
  CHECK(redq->info().num_critics == 4);
  int td3_due = 0, sac_due = 0, redq_due = 0;
  for (int t = 0; t < 40; ++t) {
    td3->update_critic(b.c, nullptr);
    sac->update_critic(b.c, nullptr);
    redq->update_critic(b.c, nullptr);
    td3_due += td3->actor_update_due();
    sac_due += sac->actor_update_due();
    redq_due += redq->actor_update_due();
  }
  CHECK(td3_due == 20);
  CHECK(sac_due == 40);
  CHECK(redq_due == 2);
  sac->update_actor(b.c);
  CHECK(host.metrics.count("alpha") == 1);
  CHECK(host.metrics.count("actor_loss") == 1);
}

TEMPLATE_TEST_CASE("updates, gradients and act allocate nothing",
                   "[algorithms]", Td3, Sac, Redq) {
  RecordingHost host;
  auto alg = make<TestType>(host, 4, 3);
  Batch b(kBatch, kObs, kAct, 9);
  std::vector<float> td(kBatch), grads(3 * kBatch * kAct), act(kBatch * kAct);
  std::vector<float> weights(3 * kBatch);
  auto round = [&] {
    alg->update_critic(b.c, td.data());
    if (alg->actor_update_due()) alg->update_actor(b.c);
    alg->update_critic(b.c, td.data());
    if (alg->actor_update_due())
      alg->update_actor_with_gradients(b.c, grads.data(), weights.data());
    alg->action_gradients(b.c, grads.data(), weights.data());
    alg->act(kBatch, b.obs.data(), false, act.data());
    alg->act(1, b.obs.data(), true, act.data());
  };
  for (int i = 0; i < 25; ++i) round();  // every metric name seen once
  if (!alloc_counter::available()) {
    WARN("allocation counting is off in sanitizer builds");
    return;
  }
  alloc_counter::start();
  for (int i = 0; i < 25; ++i) round();
  CHECK(alloc_counter::stop() == 0);
}

TEMPLATE_TEST_CASE("importance weights scale each sample's critic loss",
                   "[algorithms]", Td3, Sac, Redq) {
  // With discount 0 the target is r. Batch A: n samples, weight 1 on sample 0
  // and 1e-12 on the others; batch B: n copies of sample 0, weight 1. Their
  // critic gradients are proportional, and Adam's first step (g / |g|) is the
  // same for both; without the weights it would follow the mean of A.
  RecordingHost host;
  ParamTable params(TestType::descriptor());
  params.set("hidden", std::vector<int64_t>{32, 32})
      .set("num_critics", 2)
      .set("discount", 0.0);
  Setup setup(kObs, kAct, kBatch, 8);
  TestType a(AlgorithmContext{setup.c, Params(&params.c), Host(&host.c)});
  TestType b(AlgorithmContext{setup.c, Params(&params.c), Host(&host.c)});
  Batch weighted(kBatch, kObs, kAct, 10), copies(kBatch, kObs, kAct, 10);
  for (uint32_t i = 0; i < kBatch; ++i) {
    weighted.weight[i] = i == 0 ? 1.0f : 1e-12f;
    copies.weight[i] = 1.0f;
    std::memcpy(&copies.obs[i * kObs], &weighted.obs[0], sizeof(float) * kObs);
    std::memcpy(&copies.next_obs[i * kObs], &weighted.next_obs[0],
                sizeof(float) * kObs);
    std::memcpy(&copies.action[i * kAct], &weighted.action[0],
                sizeof(float) * kAct);
    copies.reward[i] = weighted.reward[0];
    copies.terminated[i] = weighted.terminated[0];
  }
  const std::vector<float> before(
      a.critics().critic(0).params(),
      a.critics().critic(0).params() + a.critics().critic(0).num_params());
  a.update_critic(weighted.c, nullptr);
  b.update_critic(copies.c, nullptr);
  const auto &qa = a.critics().critic(0), &qb = b.critics().critic(0);
  double max_diff = 0, max_step = 0;
  for (std::size_t p = 0; p < qa.num_params(); ++p) {
    max_diff =
        std::max(max_diff, double(std::fabs(qa.params()[p] - qb.params()[p])));
    max_step =
        std::max(max_step, double(std::fabs(qa.params()[p] - before[p])));
  }
  CHECK(max_step > 1e-4);            // Adam moved the parameters by about lr
  CHECK(max_diff < 0.1 * max_step);  // and the same way for both batches
}
