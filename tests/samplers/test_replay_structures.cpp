// The SDK's replay structures (sdk/vmfer/sdk/replay/) against brute force
// and closed forms.
#include <catch2/catch.hpp>

#include <vmfer/sdk/replay/rank_tree.hpp>
#include <vmfer/sdk/replay/sum_tree.hpp>
#include <vmfer/sdk/replay/vmf.hpp>
#include <vmfer/sdk/rng.hpp>

#include "../support/buffer.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <utility>
#include <vector>

using namespace vmfer::sdk;
using namespace vmfer::sdk::replay;

namespace {

// vMF fit of one sample from K gradient vectors of size d, with the actor
// weights w (K entries; empty: none, the first critic drives).
VmfStats fit_weighted(const std::vector<std::vector<float>> &g,
                      const std::vector<float> &w,
                      std::vector<double> *mu = nullptr) {
  const uint32_t k = static_cast<uint32_t>(g.size());
  const uint32_t d = static_cast<uint32_t>(g[0].size());
  std::vector<float> flat;  // K x 1 x d
  for (const auto &v : g) flat.insert(flat.end(), v.begin(), v.end());
  std::vector<double> scratch(2 * d);
  if (mu) mu->assign(d, -7.0);
  return vmf_fit(flat.data(), k, 1, d, 0, w.empty() ? nullptr : w.data(),
                 scratch.data(), mu ? mu->data() : nullptr);
}

// The same with critic `driver` alone driving the actor (w = e_driver).
VmfStats fit(const std::vector<std::vector<float>> &g, uint32_t driver = 0,
             std::vector<double> *mu = nullptr) {
  std::vector<float> w(g.size(), 0.0f);
  w[driver] = 1.0f;
  return fit_weighted(g, w, mu);
}

}  // namespace

TEST_CASE("vMF fit: K identical directions give R = 1 and a finite kappa",
          "[samplers][vmf]") {
  const auto s = fit({{3, 4, 0}, {0.3f, 0.4f, 0}, {6, 8, 0}});
  CHECK(s.r == Approx(1.0).margin(1e-9));
  CHECK(std::isfinite(s.kappa));
  // Guarded: R clamped so that 1 - R^2 = kKappaFloor; d = 3.
  CHECK(s.kappa == Approx(2.0 / kKappaFloor).epsilon(1e-3));
  CHECK(s.priority == Approx(std::exp(1.0)).epsilon(1e-9));
  // d = 1: directions are +-1 and the formula reduces to kappa = R, also at
  // the guard (not 0, as flooring only the denominator would give).
  const auto one = fit({{2}, {0.5f}});
  CHECK(one.r == Approx(1.0).margin(1e-9));
  CHECK(one.kappa == Approx(1.0).epsilon(1e-6));
  CHECK(vmf_kappa(0.3, 1) == Approx(0.3));
  // kappa grows with R up to the guard, for every d.
  for (uint32_t d : {1u, 2u, 6u}) {
    double last = -1.0;
    for (double r = 0.0; r <= 1.0; r += 1e-3) {
      const double k = vmf_kappa(std::min(r, 1.0), d);
      CHECK(k >= last);
      last = k;
    }
    CHECK(vmf_kappa(1.0, d) >= last);
  }
}

TEST_CASE("vMF fit: two opposite directions give R = 0, kappa = 0, p = 1",
          "[samplers][vmf]") {
  std::vector<double> mu;
  const auto s = fit({{1, 2}, {-2, -4}}, 0, &mu);
  CHECK(s.r == Approx(0.0).margin(1e-9));
  CHECK(s.kappa == Approx(0.0).margin(1e-8));
  CHECK(s.priority == Approx(1.0).epsilon(1e-9));
  for (double m : mu) CHECK(std::isfinite(m));
}

TEST_CASE("vMF fit: a pair at 90 degrees gives the closed-form kappa",
          "[samplers][vmf]") {
  // x1 = (1, 0), x2 = (0, 1): xbar = (1/2, 1/2), R = 1/sqrt(2), mu = (1,1)/
  // sqrt(2); kappa = R (d - R^2) / (1 - R^2) = (1/sqrt2)(2 - 1/2)/(1/2)
  // = 3/sqrt(2); p = exp(xbar . x1) = exp(1/2).
  std::vector<double> mu;
  const auto s = fit({{2, 0}, {0, 5}}, 0, &mu);
  CHECK(s.r == Approx(1.0 / std::sqrt(2.0)).epsilon(1e-7));
  CHECK(s.kappa == Approx(3.0 / std::sqrt(2.0)).epsilon(1e-7));
  CHECK(s.priority == Approx(std::exp(0.5)).epsilon(1e-7));
  CHECK(mu[0] == Approx(1.0 / std::sqrt(2.0)).epsilon(1e-7));
  CHECK(mu[1] == Approx(1.0 / std::sqrt(2.0)).epsilon(1e-7));
  // Angle theta in general, K = 2: R = cos(theta / 2), p = exp(R^2).
  const double th = 1.1;
  const auto t = fit(
      {{1, 0},
       {static_cast<float>(std::cos(th)), static_cast<float>(std::sin(th))}});
  CHECK(t.r == Approx(std::cos(th / 2)).epsilon(1e-6));
  CHECK(t.priority == Approx(std::exp(t.r * t.r)).epsilon(1e-6));
}

TEST_CASE("vMF fit: the driving critic selects x in p = exp(xbar . x)",
          "[samplers][vmf]") {
  // x = (1,0), (1,0), (0,1): xbar = (2/3, 1/3).
  CHECK(fit({{1, 0}, {1, 0}, {0, 1}}, 0).priority ==
        Approx(std::exp(2.0 / 3.0)).epsilon(1e-7));
  CHECK(fit({{1, 0}, {1, 0}, {0, 1}}, 2).priority ==
        Approx(std::exp(1.0 / 3.0)).epsilon(1e-7));
}

TEST_CASE("vMF fit: x is the direction of the weighted actor gradient",
          "[samplers][vmf]") {
  // g = (2, 0), (0, 1): x_1 = (1, 0), x_2 = (0, 1), xbar = (1/2, 1/2).
  const std::vector<std::vector<float>> g = {{2, 0}, {0, 1}};
  // REDQ's mean, w = (1/2, 1/2): sum w g = (1, 1/2), x = (2, 1)/sqrt 5.
  CHECK(fit_weighted(g, {0.5f, 0.5f}).priority ==
        Approx(std::exp((0.5 * 2 + 0.5 * 1) / std::sqrt(5.0))).epsilon(1e-7));
  // A one-hot w is the driving critic's own x, bit for bit, and no weights
  // at all mean the first critic.
  CHECK(fit_weighted(g, {1.0f, 0.0f}).priority == fit_weighted(g, {}).priority);
  CHECK(fit_weighted(g, {1.0f, 0.0f}).priority ==
        Approx(std::exp(0.5)).epsilon(1e-8));
  CHECK(fit_weighted(g, {0.0f, 1.0f}).priority ==
        Approx(std::exp(0.5)).epsilon(1e-8));
  // The weights change only x, never R.
  CHECK(fit_weighted(g, {0.5f, 0.5f}).r == fit_weighted(g, {1.0f, 0.0f}).r);
}

TEST_CASE("vMF fit: zero gradients give no NaN", "[samplers][vmf]") {
  std::vector<double> mu;
  const auto s = fit({{0, 0, 0}, {0, 0, 0}}, 1, &mu);
  CHECK(s.r == 0.0);
  CHECK(s.kappa == 0.0);
  CHECK(s.priority == 1.0);
  for (double m : mu) CHECK(m == 0.0);
  const auto half = fit({{0, 0}, {1, 0}}, 0);  // one zero gradient
  CHECK(half.r == Approx(0.5).epsilon(1e-8));
  CHECK(std::isfinite(half.kappa));
  CHECK(half.priority == 1.0);  // x_driver = 0
}

TEST_CASE("vMF fit reads the critic-major [K][n][d] layout",
          "[samplers][vmf]") {
  // n = 2 samples, K = 2, d = 2: sample 0 agrees, sample 1 is opposite.
  const float g[] = {/*k0 i0*/ 1, 0, /*k0 i1*/ 0, 1,
                     /*k1 i0*/ 1, 0, /*k1 i1*/ 0, -1};
  std::vector<double> scratch(4);
  CHECK(vmf_fit(g, 2, 2, 2, 0, nullptr, scratch.data()).r ==
        Approx(1.0).margin(1e-9));
  CHECK(vmf_fit(g, 2, 2, 2, 1, nullptr, scratch.data()).r ==
        Approx(0.0).margin(1e-9));
}

TEST_CASE("SumTree and MinTree save and load their exact state",
          "[samplers][structures]") {
  SumTree t(5);
  MinTree m(5);
  for (uint64_t i = 0; i < 5; ++i) {
    t.set(i, 0.1 * double(i + 1));
    m.set(i, 0.1 * double(i + 1));
  }
  t.set(2, 7.0);  // the running sum of squares drifts from a resync
  vmfer::test::Buffer buf;
  StateWriter w(&buf.out);
  t.save(w);
  m.save(w);
  SumTree u(5);
  MinTree v(5);
  StateReader r(&buf.in);
  u.load(r);
  v.load(r);
  CHECK(u.total() == t.total());
  CHECK(u.sum_squares() == t.sum_squares());
  for (uint64_t i = 0; i < 5; ++i) CHECK(u.get(i) == t.get(i));
  CHECK(u.find(0.35) == t.find(0.35));
  CHECK(v.min() == m.min());
  // The same further changes give the same sums, bit for bit.
  t.set(4, 2.5);
  u.set(4, 2.5);
  CHECK(u.sum_squares() == t.sum_squares());
  // Another capacity, a negative leaf: refused, the tree unchanged.
  buf.pos = 0;
  SumTree small(4);
  StateReader r2(&buf.in);
  CHECK_THROWS_AS(small.load(r2), IoError);
  vmfer::test::Buffer bad;
  StateWriter wb(&bad.out);
  wb.vector(std::vector<double>{1.0, -1.0, 0.0, 0.0, 0.0});
  wb.value(0.0);
  wb.value(std::uint64_t(0));
  StateReader rb(&bad.in);
  CHECK_THROWS_AS(u.load(rb), IoError);
  CHECK(u.get(4) == 2.5);
}

TEST_CASE("SumTree: totals, prefix search and sum of squares",
          "[samplers][structures]") {
  SumTree t(5);  // padded to 8 leaves
  const double p[] = {1, 0, 2, 3, 4};
  for (int i = 0; i < 5; ++i) t.set(i, p[i]);
  CHECK(t.total() == 10.0);
  CHECK(t.sum_squares() == Approx(30.0));
  CHECK(t.find(0.0) == 0);
  CHECK(t.find(0.999) == 0);
  CHECK(t.find(1.0) == 2);  // leaf 1 has zero mass and is skipped
  CHECK(t.find(2.999) == 2);
  CHECK(t.find(3.0) == 3);
  CHECK(t.find(6.0) == 4);
  CHECK(t.find(9.999) == 4);
  CHECK(t.find(10.0) == 4);  // u == total after rounding: last non-empty
  CHECK(t.find(50.0) == 4);
  t.set(4, 0.5);
  CHECK(t.total() == 6.5);
  CHECK(t.sum_squares() == Approx(14.25));
  MinTree m(5);
  CHECK(std::isinf(m.min()));
  for (int i = 0; i < 5; ++i) m.set(i, p[i] + 1);
  CHECK(m.min() == 1.0);
  m.set(1, 9);  // the minimum leaves
  CHECK(m.min() == 2.0);
}

// The complete binary sum tree of sum_tree.hpp's file comment, every node
// in memory (node 1 the root, node k's children 2k and 2k + 1): SumTree
// stores it in blocks and must give its sums and descents bit for bit.
struct BinarySumTree {
  std::uint64_t leaves;
  std::vector<double> node;
  explicit BinarySumTree(std::uint64_t capacity)
      : leaves(next_power_of_two(capacity < 1 ? 1 : capacity)),
        node(2 * leaves, 0.0) {}
  void set(std::uint64_t i, double v) {
    std::uint64_t k = leaves + i;
    node[k] = v;
    for (k >>= 1; k >= 1; k >>= 1) node[k] = node[2 * k] + node[2 * k + 1];
  }
  std::uint64_t find(double u) const {
    std::uint64_t k = 1;
    while (k < leaves) {
      const double left = node[2 * k];
      if (u < left || node[2 * k + 1] <= 0.0) {
        k = 2 * k;
      } else {
        u -= left;
        k = 2 * k + 1;
      }
    }
    return k - leaves;
  }
};

TEST_CASE(
    "SumTree gives the sums and draws of the binary sum tree, bit for "
    "bit",
    "[samplers][structures]") {
  Rng rng(7);
  // Leaves 2^0 .. 2^20: the top stored depth 0, 1 and 2, one to seven
  // stored depths, descents one by one and batched (from 2^19 leaves).
  for (std::uint64_t capacity : {1u, 2u, 3u, 4u, 5u, 8u, 9u, 16u, 33u, 64u,
                                 100u, 513u, 4097u, 70000u, 524288u, 600001u}) {
    INFO("capacity " << capacity);
    SumTree tree(capacity);
    BinarySumTree ref(capacity);
    for (int round = 0; round < 6; ++round) {
      // Values over many magnitudes (sums that round, leaves too small to
      // change their parent's sum) and zeros (subtrees without mass).
      const std::size_t n =
          round == 0 ? std::size_t(capacity) : 1 + rng.below(200);
      for (std::size_t j = 0; j < n; ++j) {
        const std::uint64_t i = round == 0 ? j : rng.below(capacity);
        const double v =
            rng.below(5) == 0
                ? 0.0
                : rng.uniform() * std::ldexp(1.0, int(rng.below(80)) - 40);
        tree.set(i, v);
        ref.set(i, v);
      }
      REQUIRE(tree.total() == ref.node[1]);
      if (!(ref.node[1] > 0.0)) continue;
      // Draws, the prefix sums of a few leaves (the edges of intervals),
      // the total and beyond (rounding past the end).
      std::vector<double> u;
      for (int j = 0; j < 200; ++j) u.push_back(rng.uniform() * ref.node[1]);
      for (int j = 0; j < 20; ++j) {
        const std::uint64_t leaf = rng.below(capacity);
        double prefix = 0.0;
        for (std::uint64_t i = 0; i < leaf; ++i) prefix += tree.get(i);
        u.push_back(prefix);
        u.push_back(std::nextafter(prefix, 0.0));
      }
      u.push_back(ref.node[1]);
      u.push_back(std::nextafter(ref.node[1], 0.0));
      u.push_back(2.0 * ref.node[1]);
      std::vector<std::uint64_t> got(u.size());
      tree.find_many(u.data(), u.size(), got.data());
      for (std::size_t j = 0; j < u.size(); ++j) {
        INFO("u = " << u[j]);
        REQUIRE(tree.find(u[j]) == ref.find(u[j]));
        REQUIRE(got[j] == ref.find(u[j]));
      }
    }
    // assign() builds the same sums.
    std::vector<double> values(capacity);
    for (std::uint64_t i = 0; i < capacity; ++i) values[i] = tree.get(i);
    SumTree built(capacity);
    built.assign(values);
    REQUIRE(built.total() == ref.node[1]);
  }
}

TEST_CASE("RankTree matches a full sort under random changes",
          "[samplers][structures]") {
  // Small: one or two levels, many ties. Large: several inner levels, leaf
  // splits, merges and root growth and shrinkage (a phase that erases
  // almost everything, then refills).
  struct Case {
    uint64_t cap;
    int steps;
    int check_every;
    uint64_t distinct;
  };
  const Case c =
      GENERATE(Case{300, 4000, 97, 20}, Case{20000, 120000, 20000, 1u << 30});
  RankTree tree(c.cap);
  std::vector<double> key(c.cap, 0.0);
  std::vector<uint64_t> salt(c.cap, 0);
  std::vector<bool> in(c.cap, false);
  Rng rng(7);
  auto check = [&] {
    std::vector<uint64_t> order;
    for (uint64_t i = 0; i < c.cap; ++i)
      if (in[i]) order.push_back(i);
    std::sort(order.begin(), order.end(), [&](uint64_t a, uint64_t b) {
      const uint64_t ta = RankTree::tag(a, salt[a]);
      const uint64_t tb = RankTree::tag(b, salt[b]);
      return key[a] > key[b] || (key[a] == key[b] && ta < tb);
    });
    REQUIRE(tree.size() == order.size());
    for (uint64_t r = 1; r <= order.size(); ++r) {
      REQUIRE(tree.select(r) == order[r - 1]);
      REQUIRE(tree.rank_of(order[r - 1]) == r);
    }
  };
  for (int step = 0; step < c.steps; ++step) {
    const uint64_t s = rng.below(c.cap);
    // Steps in the third fifth mostly erase, so the tree shrinks.
    const bool draining = step > c.steps * 2 / 5 && step < c.steps * 3 / 5;
    if (rng.uniform() < (draining ? 0.9 : 0.15)) {
      tree.erase(s);
      in[s] = false;
    } else {
      key[s] = static_cast<double>(rng.below(c.distinct));
      salt[s] = rng.below(3);  // a new generation now and then
      tree.set(s, key[s], salt[s]);
      in[s] = true;
    }
    if (step % c.check_every == 0 || step == c.steps - 1 ||
        step == c.steps * 3 / 5 - 1)
      check();
  }
  // Drain completely, then use it again.
  for (uint64_t i = 0; i < c.cap; ++i) {
    tree.erase(i);
    in[i] = false;
  }
  CHECK(tree.size() == 0);
  for (uint64_t i = 0; i < c.cap; i += 3) {
    key[i] = static_cast<double>(i % 7);
    salt[i] = 0;
    tree.set(i, key[i]);
    in[i] = true;
  }
  check();
}

namespace {

// Checks that two trees hold the same slots in the same order: size, every
// slot's membership and key (bit for bit: set() keeps the sign of a zero
// key as given), select(r) for every rank and rank_of(s) for every slot.
void require_same_tree(const RankTree &got, const RankTree &want) {
  REQUIRE(got.size() == want.size());
  REQUIRE(got.levels() >= 1);
  for (uint64_t s = 0; s < want.capacity(); ++s) {
    REQUIRE(got.contains(s) == want.contains(s));
    const double a = got.key(s), b = want.key(s);
    REQUIRE(std::memcmp(&a, &b, sizeof a) == 0);
    if (want.contains(s)) REQUIRE(got.rank_of(s) == want.rank_of(s));
  }
  for (uint64_t r = 1; r <= want.size(); ++r)
    REQUIRE(got.select(r) == want.select(r));
  // select_many over every rank, in an order that is not the rank order
  // (groups of descents that part at the root), against select().
  std::vector<uint64_t> ranks(want.size()), slots(want.size());
  for (uint64_t i = 0; i < ranks.size(); ++i)
    ranks[i] = 1 + (i * 7919) % want.size();
  got.select_many(ranks.data(), ranks.size(), slots.data());
  for (uint64_t i = 0; i < ranks.size(); ++i)
    REQUIRE(slots[i] == want.select(ranks[i]));
}

}  // namespace

TEST_CASE("RankTree::set_many leaves the order of set() called in turn",
          "[samplers][structures]") {
  // The reference applies each batch with one set() per element, in order;
  // the tree under test with one set_many(). Batches repeat slots (the
  // last key wins), re-key a slot to its current key (a no-op) or to the
  // key of another slot, mix +0.0 and -0.0, change salts, and follow
  // erase()s of slots they set again. The large case holds more than
  // 131072 entries, where set_many warms its groups (RankTree::kWarmFrom),
  // and both cases grow from empty (leaf and root splits) and drain
  // (merges, a shrinking root) in between.
  struct Case {
    uint64_t cap;
    int batches;
    int check_every;
    uint64_t distinct;  // keys drawn from 0 .. distinct-1 (ties when small)
  };
  const Case c = GENERATE(Case{300, 3000, 50, 12}, Case{20000, 800, 100, 500},
                          Case{140000, 120, 40, 1u << 30});
  RankTree want(c.cap), got(c.cap);
  Rng rng(11);
  std::vector<uint64_t> slot, salt, erased;
  std::vector<double> key;
  uint64_t next = 0, largest = 0;  // the filling cursor; the largest size
  auto draw_key = [&]() -> double {
    const double u = rng.uniform();
    if (u < 0.05) return 0.0;
    if (u < 0.10) return -0.0;
    if (u < 0.25) {  // the current key of some slot
      const uint64_t other = rng.below(c.cap);
      if (want.contains(other)) return want.key(other);
    }
    return static_cast<double>(rng.below(c.distinct));
  };
  for (int b = 0; b < c.batches; ++b) {
    // Phases: fill (mostly new slots), steady, drain (mostly erases),
    // steady again.
    const double phase = static_cast<double>(b) / c.batches;
    const bool fill = phase < 0.3;
    const bool drain = phase > 0.5 && phase < 0.7;
    const uint64_t n =
        rng.uniform() < 0.05 ? 1 + rng.below(2000) : 1 + rng.below(256);
    slot.clear();
    key.clear();
    salt.clear();
    const uint64_t pool = 1 + rng.below(c.cap);  // small pools repeat slots
    for (uint64_t i = 0; i < n; ++i) {
      uint64_t s = rng.below(pool);
      if (i > 0 && rng.uniform() < 0.1) s = slot[rng.below(i)];  // repeat
      if (!erased.empty() && rng.uniform() < 0.2)
        s = erased[rng.below(erased.size())];
      slot.push_back(s);
      key.push_back(want.contains(s) && rng.uniform() < 0.1 ? want.key(s)
                                                            : draw_key());
      salt.push_back(rng.uniform() < 0.8 ? s % 3 : rng.below(3));
    }
    // Erase some slots first (both trees, the same way).
    erased.clear();
    const uint64_t erases = drain  ? 1 + 4 * c.cap / c.batches
                            : fill ? 0
                                   : rng.below(n / 4 + 1);
    for (uint64_t i = 0; i < erases; ++i) {
      const uint64_t s = rng.below(c.cap);
      want.erase(s);
      got.erase(s);
      erased.push_back(s);
    }
    if (drain) {  // a drained tree sets few slots
      slot.resize(std::min<std::size_t>(slot.size(), 8));
      key.resize(slot.size());
      salt.resize(slot.size());
    }
    if (fill) {  // and a filling tree sets the next slots, as a ring does
      const uint64_t more = 1 + 4 * c.cap / c.batches;
      for (uint64_t i = 0; i < more && next < c.cap; ++i, ++next) {
        slot.push_back(next);
        key.push_back(draw_key());
        salt.push_back(1);
      }
    }
    for (std::size_t i = 0; i < slot.size(); ++i)
      want.set(slot[i], key[i], salt[i]);
    got.set_many(slot.data(), key.data(), salt.data(), slot.size());
    largest = std::max(largest, want.size());
    if (b % c.check_every == 0 || b == c.batches - 1) {
      INFO("batch " << b << " of " << slot.size() << " in a tree of "
                    << want.size());
      require_same_tree(got, want);
    }
  }
  if (c.cap > 131072) REQUIRE(largest > 131072);
  // Drain both completely, then refill with one batch.
  for (uint64_t s = 0; s < c.cap; ++s) {
    want.erase(s);
    got.erase(s);
  }
  REQUIRE(got.size() == 0);
  slot.clear();
  key.clear();
  for (uint64_t s = 0; s < c.cap; s += 2) {
    slot.push_back(s);
    key.push_back(static_cast<double>(s % 5));
    want.set(s, key.back());
  }
  got.set_many(slot.data(), key.data(), nullptr, slot.size());  // salts 0
  require_same_tree(got, want);
}

TEST_CASE(
    "RankTree::set_many of drawn slots (removals from select_many's "
    "hints) leaves the order of set() called in turn",
    "[samplers][structures]") {
  // As a rank sampler does: draw slots with select_many, then re-key them
  // with set_many. In between, now and then, other changes that the hints
  // must survive or be dropped for: single set()s of drawn slots (moved in
  // or out of their leaf), erase()s and new slots (splits, merges, frees),
  // and a second select_many before the re-key. A drain phase takes leaves
  // down to a quarter full, where a removal must merge.
  struct Case {
    uint64_t cap;
    int rounds;
    uint64_t distinct;
  };
  const Case c = GENERATE(Case{300, 1500, 12}, Case{140000, 150, 1u << 30});
  RankTree want(c.cap), got(c.cap);
  Rng rng(23);
  for (uint64_t s = 0; s < c.cap; ++s) {
    const double k = static_cast<double>(rng.below(c.distinct));
    want.set(s, k, 1);
    got.set(s, k, 1);
  }
  std::vector<uint64_t> ranks, drawn, salt;
  std::vector<double> key;
  for (int round = 0; round < c.rounds; ++round) {
    const double phase = static_cast<double>(round) / c.rounds;
    const bool drain = phase > 0.4 && phase < 0.6;
    const bool refill = phase >= 0.6 && phase < 0.7;
    if (want.size() == 0) break;
    const uint64_t n = 1 + rng.below(300);
    ranks.resize(n);
    drawn.resize(n);
    for (uint64_t &r : ranks) r = 1 + rng.below(want.size());
    got.select_many(ranks.data(), n, drawn.data());
    if (rng.uniform() < 0.2) {  // a second draw before the re-key
      std::vector<uint64_t> more(n);
      got.select_many(ranks.data(), n, more.data());
      REQUIRE(more == drawn);
    }
    const double u = rng.uniform();
    if (u < 0.15) {  // a drawn slot re-keyed on its own
      const uint64_t s = drawn[rng.below(n)];
      const double k = rng.uniform() < 0.5 ? want.key(s) + 0.5 : -1.0;
      want.set(s, k, 1);
      got.set(s, k, 1);
    } else if (u < 0.25 || drain) {  // erases (merges, frees)
      const uint64_t count = drain ? 1 + c.cap / 200 : 1 + rng.below(4);
      for (uint64_t i = 0; i < count; ++i) {
        const uint64_t s = rng.below(c.cap);
        want.erase(s);
        got.erase(s);
      }
    } else if (u < 0.35 || refill) {  // new slots (splits)
      const uint64_t count = refill ? 1 + c.cap / 50 : 1 + rng.below(4);
      for (uint64_t i = 0; i < count; ++i) {
        const uint64_t s = rng.below(c.cap);
        if (want.contains(s)) continue;
        const double k = static_cast<double>(rng.below(c.distinct));
        want.set(s, k, 2);
        got.set(s, k, 2);
      }
    }
    key.resize(n);
    salt.resize(n);
    for (uint64_t i = 0; i < n; ++i) {
      key[i] = rng.uniform() < 0.1 && want.contains(drawn[i])
                   ? want.key(drawn[i])
                   : static_cast<double>(rng.below(c.distinct));
      salt[i] = rng.uniform() < 0.9 ? 1 : 3;  // mostly the tag drawn
    }
    for (uint64_t i = 0; i < n; ++i) want.set(drawn[i], key[i], salt[i]);
    got.set_many(drawn.data(), key.data(), salt.data(), n);
    if (round % (c.rounds / 15) == 0 || round == c.rounds - 1) {
      INFO("round " << round << " in a tree of " << want.size());
      require_same_tree(got, want);
    }
  }
  require_same_tree(got, want);
}

TEST_CASE(
    "RankTree::set_many: a duplicate ends at its last key, an empty "
    "batch and a NaN change nothing",
    "[samplers][structures]") {
  RankTree t(10);
  for (uint64_t s = 0; s < 10; ++s) t.set(s, static_cast<double>(s));
  // Slot 3 moves to the top and then to the bottom; slot 5 moves away and
  // back to its own key.
  const uint64_t slot[] = {3, 5, 3, 5};
  const double key[] = {100.0, 50.0, -1.0, 5.0};
  const uint64_t salt[] = {0, 0, 0, 0};
  t.set_many(slot, key, salt, 4);
  CHECK(t.size() == 10);
  CHECK(t.key(3) == -1.0);
  CHECK(t.rank_of(3) == 10);
  CHECK(t.key(5) == 5.0);
  CHECK(t.rank_of(5) == 5);  // keys 9 8 7 6 5 ...
  CHECK(t.select(1) == 9);

  t.set_many(slot, key, salt, 0);
  CHECK(t.rank_of(3) == 10);

  const uint64_t slot2[] = {0, 1};
  const double key2[] = {1000.0, std::nan("")};
  CHECK_THROWS_AS(t.set_many(slot2, key2, nullptr, 2), InvalidArgument);
  CHECK(t.key(0) == 0.0);  // the valid first element was not applied
  CHECK(t.select(1) == 9);
  CHECK_THROWS_AS(t.set(0, std::nan("")), InvalidArgument);
  CHECK(t.rank_of(0) == 9);
}

TEST_CASE("RankTree tie tags are unique, keep the slot and do not follow it",
          "[samplers][structures]") {
  // Low 32 bits: the slot; high 32 bits: a hash, so among equal keys the
  // order of slots 0..999 is far from 0..999 and changes with the salt.
  uint64_t inversions = 0, moved = 0;
  for (uint64_t i = 0; i < 1000; ++i) {
    CHECK((RankTree::tag(i, 5) & 0xffffffffULL) == i);
    if (RankTree::tag(i, 1) != RankTree::tag(i, 2)) ++moved;
    if (i > 0 && RankTree::tag(i, 1) < RankTree::tag(i - 1, 1)) ++inversions;
  }
  CHECK(moved == 1000);
  CHECK(inversions > 400);  // about 500 for a random order, 0 for slot order
  CHECK(inversions < 600);
}

TEST_CASE("RankCdf draws ranks with P(r) = r^-alpha / C(N)",
          "[samplers][structures]") {
  const double alpha = 0.7;
  RankCdf cdf(50, alpha);
  const uint64_t n = 8;  // a buffer smaller than the capacity
  double c = 0.0, sq = 0.0;
  for (uint64_t r = 1; r <= n; ++r) {
    c += std::pow(r, -alpha);
    sq += std::pow(r, -2 * alpha);
  }
  CHECK(cdf.total(n) == Approx(c));
  CHECK(cdf.ess_fraction(n) == Approx(c * c / (n * sq)));
  // Inverse CDF at the interval edges.
  CHECK(cdf.draw(0.0, n) == 1);
  CHECK(cdf.draw(0.999999, n) == n);
  CHECK(cdf.draw(std::nextafter(1.0 / c, 0.0), n) == 1);
  CHECK(cdf.draw(1.0 / c + 1e-9, n) == 2);
  Rng rng(3);
  std::vector<double> count(n + 1, 0.0);
  const int draws = 200000;
  for (int i = 0; i < draws; ++i) count[cdf.draw(rng.uniform(), n)] += 1;
  double tv = 0.0;
  for (uint64_t r = 1; r <= n; ++r)
    tv += std::fabs(count[r] / draws - cdf.probability(r, n));
  CHECK(tv / 2 < 0.01);
}

TEST_CASE("RankCdf::draw gives the smallest rank with C(r) > u C(n)",
          "[samplers][structures]") {
  // Against std::upper_bound on the same table (the same sums in the same
  // order), whatever the exponent: the draw's start comes from an
  // approximation of C, which must never change the result.
  Rng rng(17);
  const uint64_t capacity = 20000;
  for (double alpha : {0.0, 0.3, 0.7, 1.0 - 1e-12, 1.0, 1.3, 3.0, 10.0}) {
    INFO("alpha " << alpha);
    RankCdf cdf(capacity, alpha);
    std::vector<double> table(capacity);
    double c = 0.0;
    for (uint64_t r = 1; r <= capacity; ++r)
      table[r - 1] = c += std::pow(static_cast<double>(r), -alpha);
    auto expected = [&](double u, uint64_t n) {
      const double target = u * table[n - 1];
      const auto it =
          std::upper_bound(table.begin(), table.begin() + n, target);
      return std::min<uint64_t>(uint64_t(it - table.begin()), n - 1) + 1;
    };
    for (uint64_t n : {uint64_t(1), uint64_t(2), uint64_t(3), uint64_t(10),
                       uint64_t(977), capacity}) {
      INFO("n " << n);
      std::vector<double> us = {0.0, 1e-300, std::nextafter(1.0, 0.0)};
      for (int i = 0; i < 2000; ++i) us.push_back(rng.uniform());
      // At and next to the edges of the ranks' intervals.
      for (uint64_t r = 1; r <= n; r += 1 + r / 8) {
        const double edge = table[r - 1] / table[n - 1];
        us.push_back(edge);
        us.push_back(std::nextafter(edge, 0.0));
        if (edge < 1.0) us.push_back(std::nextafter(edge, 1.0));
      }
      us.erase(std::remove_if(us.begin(), us.end(),
                              [](double u) { return !(u < 1.0); }),
               us.end());
      for (double u : us) {
        INFO("u " << u);
        REQUIRE(cdf.draw(u, n) == expected(u, n));
      }
      std::vector<uint64_t> ranks(us.size());
      cdf.draw_many(us.data(), us.size(), n, ranks.data());
      for (std::size_t i = 0; i < us.size(); ++i) {
        INFO("draw_many, u " << us[i]);
        REQUIRE(ranks[i] == expected(us[i], n));
      }
    }
  }
}

TEST_CASE(
    "SumTree::find_many and set_many, MinTree::set_many equal find and set "
    "in turn",
    "[samplers][replay]") {
  Rng rng(41);
  // The last two batch their descents (2^19 leaves and more).
  for (std::uint64_t capacity : {1u, 2u, 7u, 1000u, 70000u, 524288u, 600001u}) {
    INFO("capacity " << capacity);
    SumTree one(capacity), many(capacity);
    MinTree min_one(capacity), min_many(capacity);
    std::vector<std::uint64_t> slots;
    std::vector<double> values;
    for (int round = 0; round < 20; ++round) {
      // A batch with repeated slots and zero values, as a sampler's
      // feedback may hold.
      const std::size_t n = 1 + rng.below(300);
      slots.resize(n);
      values.resize(n);
      for (std::size_t j = 0; j < n; ++j) {
        slots[j] = rng.below(capacity);
        values[j] = rng.below(8) == 0 ? 0.0 : rng.uniform() * 3.0;
      }
      for (std::size_t j = 0; j < n; ++j) {
        one.set(slots[j], values[j]);
        min_one.set(slots[j], values[j] + 1.0);
      }
      many.set_many(slots.data(), values.data(), n);
      for (double &v : values) v += 1.0;
      min_many.set_many(slots.data(), values.data(), n);
      for (std::uint64_t i = 0; i < capacity; ++i) {
        REQUIRE(many.get(i) == one.get(i));
        REQUIRE(min_many.get(i) == min_one.get(i));
      }
      REQUIRE(min_many.min() == min_one.min());
      REQUIRE(many.total() == one.total());
      REQUIRE(many.sum_squares() == one.sum_squares());
      if (!(one.total() > 0.0)) continue;
      std::vector<double> u(n);
      for (double &x : u) x = rng.uniform() * one.total();
      u[0] = one.total();  // rounding past the end: the last non-zero leaf
      std::vector<std::uint64_t> got(n);
      many.find_many(u.data(), n, got.data());
      for (std::size_t j = 0; j < n; ++j) REQUIRE(got[j] == one.find(u[j]));
    }
  }
}
