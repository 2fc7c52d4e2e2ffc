// check/algorithm_bad_calls.cpp -- a fixed-seed sequence of calls with bad
// arguments to a fresh algorithm instance, each of which the contract
// refuses; after each, the instance must still act.
#include <cmath>
#include <functional>

#include "check/algorithm.hpp"

namespace vmfer::host::check {

namespace {

/// The calls that take a batch (batch.h).
const char *const kBatchCalls[4] = {"update_critic", "update_actor",
                                    "feedback compute",
                                    "feedback update_actor"};

/// One fresh instance, arrays big enough for every bad shape, and the
/// seeded draws of the calls.
struct AlgorithmBadCalls {
  explicit AlgorithmBadCalls(AlgorithmCase &c);
  AlgorithmHandle alg;
  const vmfer_algorithm_t *x;
  const uint32_t od, ad, m, cap;
  std::vector<float> obs, act, rew, next, term, w, out, q;
  std::vector<uint64_t> slots;
  const vmfer_algorithm_feedback_t *fb = nullptr;
  const char *kind = nullptr;
  vmfer_feedback_block_t block{};
  const vmfer_algorithm_critic_values_t *cv = nullptr;
  Refuser<vmfer_algorithm_t> refuse;
  Suite &suite;
  Draw draw{0x766d666572};

  vmfer_batch_t batch(uint32_t size, uint32_t o, uint32_t a) {
    return vmfer_batch_t{size,        o,          a,           0,
                         obs.data(),  act.data(), rew.data(),  next.data(),
                         term.data(), w.data(),   slots.data()};
  }
  int32_t batch_call(uint32_t which, const vmfer_batch_t *b);
  void wrong_shape(uint32_t which);
  void non_finite_obs(uint32_t which);
  void non_finite_critic_field();
  void act_non_finite();
  void q_values_bad_size();
  void q_values_non_finite();
  void still_acts(int round);
};

AlgorithmBadCalls::AlgorithmBadCalls(AlgorithmCase &c)
    : alg(c.p, c.params, c.setup, c.svc),
      x(alg.raw()),
      od(c.setup.obs_dim),
      ad(c.setup.action_dim),
      m(c.setup.max_batch_size),
      cap(m + 1),
      obs(std::size_t(cap) * (od + 1)),
      act(std::size_t(cap) * (ad + 1)),
      rew(cap),
      next(obs.size()),
      term(cap, 0.0f),
      w(cap, 1.0f),
      out(act.size()),
      q(std::size_t(alg.info().num_critics) * cap),
      slots(cap),
      refuse(c.suite, x),
      suite(c.suite) {
  for (std::size_t i = 0; i < obs.size(); ++i) {
    obs[i] = float(std::sin(0.3 * double(i)));
    next[i] = float(std::cos(0.2 * double(i)));
  }
  for (std::size_t i = 0; i < act.size(); ++i) {
    const uint32_t j = uint32_t(i % ad);
    act[i] = c.setup.action_low[j] +
             0.5f * (c.setup.action_high[j] - c.setup.action_low[j]);
  }
  for (uint32_t i = 0; i < cap; ++i) {
    rew[i] = float(i % 3) - 1.0f;
    slots[i] = i;
  }
  fb = static_cast<const vmfer_algorithm_feedback_t *>(
      alg.feedback_sources().empty()
          ? nullptr
          : x->get_extension(x, VMFER_EXT_ALGORITHM_FEEDBACK));
  kind = fb ? alg.feedback_sources()[0].kind.c_str() : nullptr;
  cv = static_cast<const vmfer_algorithm_critic_values_t *>(
      x->get_extension(x, VMFER_EXT_ALGORITHM_CRITIC_VALUES));
}

int32_t AlgorithmBadCalls::batch_call(uint32_t which, const vmfer_batch_t *b) {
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
}

/// A batch of the wrong size or shape, or none.
void AlgorithmBadCalls::wrong_shape(uint32_t which) {
  const uint32_t how = draw.below(5);
  const vmfer_batch_t b = batch(how == 0   ? 0
                                : how == 1 ? m + 1
                                           : m,
                                od + (how == 2), ad + (how == 3));
  const char *what[5] = {"a batch of size 0", "a batch of max_batch_size + 1",
                         "a batch of obs_dim + 1", "a batch of action_dim + 1",
                         "a NULL batch"};
  refuse(std::string(kBatchCalls[which]) + " with " + what[how],
         VMFER_ERROR_INVALID_ARGUMENT,
         [&] { return batch_call(which, how == 4 ? nullptr : &b); });
}

void AlgorithmBadCalls::non_finite_obs(uint32_t which) {
  const uint32_t n = 1 + draw.below(m), i = draw.below(n * od);
  const float keep = obs[i], bad = draw.non_finite();
  obs[i] = bad;
  const vmfer_batch_t b = batch(n, od, ad);
  refuse(std::string(kBatchCalls[which]) + " with obs[" + std::to_string(i) +
             "] = " + str(bad),
         VMFER_ERROR_NOT_FINITE, [&] { return batch_call(which, &b); });
  obs[i] = keep;
}

/// A non-finite value in a field only the critic step reads.
void AlgorithmBadCalls::non_finite_critic_field() {
  const uint32_t n = 1 + draw.below(m), field = draw.below(5);
  std::vector<float> *const fields[5] = {&act, &rew, &next, &term, &w};
  const char *field_names[5] = {"action", "reward", "next_obs", "terminated",
                                "weight"};
  const uint32_t per = field == 0 ? ad : field == 2 ? od : 1;
  const uint32_t i = draw.below(n * per);
  float &v = (*fields[field])[i];
  const float keep = v, bad = draw.non_finite();
  v = bad;
  const vmfer_batch_t b = batch(n, od, ad);
  refuse(std::string("update_critic with ") + field_names[field] + "[" +
             std::to_string(i) + "] = " + str(bad),
         VMFER_ERROR_NOT_FINITE,
         [&] { return x->update_critic(x, &b, nullptr); });
  v = keep;
}

void AlgorithmBadCalls::act_non_finite() {
  const uint32_t n = 1 + draw.below(m), i = draw.below(n * od);
  const float keep = obs[i], bad = draw.non_finite();
  obs[i] = bad;
  const int32_t det = int32_t(draw.below(2));
  refuse("act (deterministic = " + std::to_string(det) + ") with obs[" +
             std::to_string(i) + "] = " + str(bad),
         VMFER_ERROR_NOT_FINITE,
         [&] { return x->act(x, n, obs.data(), det, out.data()); });
  obs[i] = keep;
}

/// q_values of a bad size or with a NULL pointer.
void AlgorithmBadCalls::q_values_bad_size() {
  const uint32_t how = draw.below(5);
  const char *what[5] = {"n = 0", "n = max_batch_size + 1", "a NULL obs",
                         "a NULL action", "a NULL q_out"};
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
}

void AlgorithmBadCalls::q_values_non_finite() {
  const uint32_t n = 1 + draw.below(m);
  const bool in_obs = draw.below(2) == 0;
  std::vector<float> &v = in_obs ? obs : act;
  const uint32_t i = draw.below(n * (in_obs ? od : ad));
  const float keep = v[i], bad = draw.non_finite();
  v[i] = bad;
  refuse(std::string("q_values with ") + (in_obs ? "obs[" : "action[") +
             std::to_string(i) + "] = " + str(bad),
         VMFER_ERROR_NOT_FINITE,
         [&] { return cv->q_values(x, n, obs.data(), act.data(), q.data()); });
  v[i] = keep;
}

/// Still usable: act (and now and then a critic step) on good input.
void AlgorithmBadCalls::still_acts(int round) {
  suite.call("act after a refused call");
  EXPECT(x->act(x, m, obs.data(), 1, out.data()) == VMFER_OK &&
             finite(std::vector<float>(out.begin(),
                                       out.begin() + std::size_t(m) * ad)),
         "act fails after a refused call: " + err(x->last_error(x)));
  if (round % 16 == 15) {
    const vmfer_batch_t b = batch(m, od, ad);
    suite.call("update_critic after refused calls");
    EXPECT(x->update_critic(x, &b, nullptr) == VMFER_OK,
           "update_critic fails after refused calls: " + err(x->last_error(x)));
  }
}

}  // namespace

void check_algorithm_bad_calls(AlgorithmCase &c) {
  c.suite.run(c.who + "bad arguments are refused with a message (seeded calls)",
              [&] {
                AlgorithmBadCalls b(c);
                const uint32_t batch_calls = b.fb ? 4 : 2;
                for (int round = 0; round < 96; ++round) {
                  const uint32_t which = b.draw.below(batch_calls);
                  switch (b.draw.below(b.cv ? 7 : 5)) {
                    case 0:
                      b.wrong_shape(which);
                      break;
                    case 1:
                      b.non_finite_obs(which);
                      break;
                    case 2:
                      b.non_finite_critic_field();
                      break;
                    case 3:
                    case 4:
                      b.act_non_finite();
                      break;
                    case 5:
                      b.q_values_bad_size();
                      break;
                    default:
                      b.q_values_non_finite();
                  }
                  b.still_acts(round);
                }
              });
}

}  // namespace vmfer::host::check
