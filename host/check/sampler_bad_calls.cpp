// check/sampler_bad_calls.cpp -- a fixed-seed sequence of calls with bad
// arguments to a fresh sampler instance, each of which the contract
// refuses. A twin instance gets the same calls except the refused updates:
// both must keep drawing the same slots, since a refused update leaves the
// state unchanged.
#include <algorithm>
#include <cmath>
#include <functional>

#include "check/sampler.hpp"

namespace vmfer::host::check {

namespace {

struct SamplerBadCalls {
  explicit SamplerBadCalls(SamplerCase &c);
  SamplerHandle sam, twin_handle;
  const vmfer_sampler_t *s, *twin;
  const uint32_t K, d, m, cap;
  const uint64_t capacity;
  const std::vector<std::string> &wanted;
  Refuser<vmfer_sampler_t> refuse;
  Suite &suite;
  std::vector<uint64_t> ins, gen1;
  // The feedback arrays, big enough for every bad shape below.
  std::vector<uint64_t> slot, gen;
  std::vector<float> td, grads, weights, actions;
  CheckFeedback cf;
  std::vector<uint64_t> drawn, twin_drawn, xs, ys;
  std::vector<float> xw, yw, drawn_w, twin_w;
  Draw draw{0x73616d70};

  vmfer_feedback_t feedback(uint32_t size) {
    return cf.make(wanted, size, slot.data(), gen.data(), K, d, td.data(),
                   grads.data(), weights.data(), actions.data());
  }
  void good_values(int round);
  void insert_beyond_capacity();
  void update_bad_size();
  void update_slot_beyond_capacity();
  void update_non_finite();
  void update_other_shape();
  void draw_both();
  void learn_both(int round);
};

SamplerBadCalls::SamplerBadCalls(SamplerCase &c)
    : sam(c.p, c.params, c.setup, c.svc, "sampler"),
      twin_handle(c.p, c.params, c.setup, c.svc, "sampler"),
      s(sam.raw()),
      twin(twin_handle.raw()),
      K(c.K),
      d(c.d),
      m(c.setup.max_batch_size),
      cap(m + 1),
      capacity(c.setup.capacity),
      wanted(sam.wanted()),
      refuse(c.suite, s),
      suite(c.suite),
      ins(32),
      gen1(std::max<uint32_t>(cap, 32), 1),
      slot(cap),
      gen(cap, 1),
      td(cap),
      grads(std::size_t(K + 1) * cap * (d + 1)),
      weights(std::size_t(cap) * (K + 1), 0.0f),
      actions(std::size_t(cap) * (d + 1)),
      xs(m),
      ys(m),
      xw(m),
      yw(m) {
  for (uint64_t i = 0; i < 32; ++i) ins[i] = i;
}

/// Good values, changing with the round so that priorities move.
void SamplerBadCalls::good_values(int round) {
  std::fill(weights.begin(), weights.end(), 0.0f);
  for (uint32_t i = 0; i < cap; ++i) {
    td[i] = 0.1f + 0.05f * float((i + uint32_t(round)) % 7);
    weights[std::size_t(i) * K] = 1.0f;  // the first critic drives
  }
  for (std::size_t i = 0; i < grads.size(); ++i)
    grads[i] = float(std::sin(0.37 * double(i) + 0.1 * round));
  for (std::size_t i = 0; i < actions.size(); ++i)
    actions[i] = float(std::cos(0.3 * double(i) + 0.1 * round));
}

/// Insert a slot beyond the capacity (both instances).
void SamplerBadCalls::insert_beyond_capacity() {
  const uint32_t n = 1 + draw.below(8), at = draw.below(n);
  std::vector<uint64_t> bad(n);
  for (uint32_t i = 0; i < n; ++i) bad[i] = draw.below(32);
  bad[at] = draw.below(2) ? capacity + draw.below(1000) : ~uint64_t(0);
  refuse("insert of slot " + std::to_string(bad[at]) + " (capacity " +
             std::to_string(capacity) + ")",
         kAnyError, [&] { return s->insert(s, n, bad.data(), gen1.data()); });
  suite.call("insert into the twin");
  EXPECT(twin->insert(twin, n, bad.data(), gen1.data()) != VMFER_OK,
         "the twin accepted the insert of slot " + std::to_string(bad[at]));
}

/// No sample, or more than max_batch_size.
void SamplerBadCalls::update_bad_size() {
  const bool none = draw.below(2) == 0;
  const vmfer_feedback_t fb = feedback(none ? 0 : m + 1);
  refuse(std::string("update with feedback of size ") +
             (none ? "0" : "max_batch_size + 1"),
         kAnyError, [&] { return s->update(s, &fb); });
}

void SamplerBadCalls::update_slot_beyond_capacity() {
  const uint32_t at = draw.below(m);
  slot[at] = capacity + draw.below(1000);
  const vmfer_feedback_t fb = feedback(m);
  refuse("update about slot " + std::to_string(slot[at]) + " (capacity " +
             std::to_string(capacity) + ")",
         kAnyError, [&] { return s->update(s, &fb); });
}

/// A non-finite value in a block of a kind it consumes.
void SamplerBadCalls::update_non_finite() {
  const std::string &kind = wanted[draw.below(uint32_t(wanted.size()))];
  const uint32_t n = 1 + draw.below(m);
  std::vector<float> &v = kind == VMFER_FEEDBACK_TD_ERROR           ? td
                          : kind == VMFER_FEEDBACK_ACTION_GRADIENTS ? grads
                          : kind == VMFER_FEEDBACK_ACTOR_WEIGHTS    ? weights
                                                                    : actions;
  const uint32_t per = kind == VMFER_FEEDBACK_TD_ERROR           ? 1
                       : kind == VMFER_FEEDBACK_ACTION_GRADIENTS ? K * d
                       : kind == VMFER_FEEDBACK_ACTOR_WEIGHTS    ? K
                                                                 : d;
  const uint32_t i = draw.below(n * per);
  const float bad = draw.non_finite();
  v[i] = bad;
  const vmfer_feedback_t fb = feedback(n);
  refuse(
      "update with " + kind + " entry " + std::to_string(i) + " = " + str(bad),
      VMFER_ERROR_NOT_FINITE, [&] { return s->update(s, &fb); });
}

/// A block of another shape than the setup's source.
void SamplerBadCalls::update_other_shape() {
  std::vector<std::string> shaped;
  for (const std::string &k : wanted)
    if (k != VMFER_FEEDBACK_TD_ERROR) shaped.push_back(k);
  if (shaped.empty()) return;
  const std::string &kind = shaped[draw.below(uint32_t(shaped.size()))];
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
  refuse("update with " + kind + " of " + what, VMFER_ERROR_INVALID_ARGUMENT,
         [&] { return s->update(s, &fb); });
}

/// Both instances draw; the draws are kept for the comparison at the end.
void SamplerBadCalls::draw_both() {
  suite.call("sample after a refused call");
  EXPECT(s->sample(s, m, 0.5, xs.data(), xw.data()) == VMFER_OK,
         "sample fails after a refused call: " + err(s->last_error(s)));
  EXPECT(twin->sample(twin, m, 0.5, ys.data(), yw.data()) == VMFER_OK,
         "sample of the twin failed: " + err(twin->last_error(twin)));
  for (uint64_t v : xs)
    EXPECT(v < 32, "sampled slot " + std::to_string(v) + " was never inserted");
  drawn.insert(drawn.end(), xs.begin(), xs.end());
  twin_drawn.insert(twin_drawn.end(), ys.begin(), ys.end());
  drawn_w.insert(drawn_w.end(), xw.begin(), xw.end());
  twin_w.insert(twin_w.end(), yw.begin(), yw.end());
}

/// Now and then both learn from good feedback about what they drew.
void SamplerBadCalls::learn_both(int round) {
  if (wanted.empty() || round % 4 != 3) return;
  good_values(round);
  std::fill(gen.begin(), gen.end(), 1);
  std::copy(xs.begin(), xs.end(), slot.begin());
  vmfer_feedback_t fb = feedback(m);
  suite.call("update after refused calls");
  EXPECT(s->update(s, &fb) == VMFER_OK,
         "update fails after refused calls: " + err(s->last_error(s)));
  std::copy(ys.begin(), ys.end(), slot.begin());
  fb = feedback(m);
  EXPECT(twin->update(twin, &fb) == VMFER_OK,
         "update of the twin failed: " + err(twin->last_error(twin)));
}

void bad_calls(SamplerBadCalls &b) {
  b.suite.call("insert");
  EXPECT(
      b.s->insert(b.s, 32, b.ins.data(), b.gen1.data()) == VMFER_OK &&
          b.twin->insert(b.twin, 32, b.ins.data(), b.gen1.data()) == VMFER_OK,
      "insert failed");
  for (int round = 0; round < 64; ++round) {
    b.good_values(round);
    std::copy(b.xs.begin(), b.xs.end(), b.slot.begin());
    b.slot[b.m] = 0;
    std::fill(b.gen.begin(), b.gen.end(), 1);
    switch (b.wanted.empty() ? 0 : b.draw.below(6)) {
      case 0:
        b.insert_beyond_capacity();
        break;
      case 1:
        b.update_bad_size();
        break;
      case 2:
        b.update_slot_beyond_capacity();
        break;
      case 3:
      case 4:
        b.update_non_finite();
        break;
      default:
        b.update_other_shape();
    }
    b.draw_both();
    b.learn_both(round);
  }
  EXPECT(b.drawn == b.twin_drawn && b.drawn_w == b.twin_w,
         "the draws differ from those of a twin that got no refused "
         "update: a refused update changed the state");
}

}  // namespace

void check_sampler_bad_calls(SamplerCase &c) {
  c.suite.run(c.who +
                  "bad arguments are refused with a message, the state "
                  "unchanged (seeded calls)",
              [&] {
                SamplerBadCalls b(c);
                bad_calls(b);
              });
}

}  // namespace vmfer::host::check
