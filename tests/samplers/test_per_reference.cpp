// per with the vMFER reference code's settings (docs/samplers.md): new
// transitions at a fixed priority (initial_priority, the reference's 1e-8)
// and a fixed beta (beta_anneal = false), against the default, which gives
// a new transition the largest priority seen.
#include <catch2/catch.hpp>

#include <cmath>
#include <numeric>
#include <string>
#include <vector>

#include "harness.hpp"

using namespace vmfer_test;

namespace {

Library &per_lib() {
  static Library lib(plugin_path("per"));
  return lib;
}

/// per on 128 slots with the parameters o: slots 0 .. 99 stored and given
/// TD errors 0.5 .. 2, then slot 100 inserted new.
std::unique_ptr<Sampler> per_with_new_slot(Overrides o) {
  std::string err;
  auto s = create(per_lib(), "per", make_setup(128), std::move(o), &err);
  INFO(err);
  REQUIRE(s);
  std::vector<uint64_t> slot(100), gen(100, 1);
  std::iota(slot.begin(), slot.end(), 0);
  REQUIRE(s->insert(slot, gen) == VMFER_OK);
  TdFeedback f;
  f.slot = slot;
  f.gen = gen;
  for (int i = 0; i < 100; ++i) f.td.push_back(0.5f + 1.5f * i / 99.0f);
  REQUIRE(s->update(f.fb()) == VMFER_OK);
  REQUIRE(s->insert({100}, {1}) == VMFER_OK);
  return s;
}

/// How often slot 100 is among `draws` draws at progress 0.
double share_of_new(Sampler &s, int draws = 100000) {
  std::vector<uint64_t> slot(250);
  std::vector<float> w(250);
  int hits = 0;
  for (int done = 0; done < draws; done += 250) {
    REQUIRE(s.sample(250, 0.0, slot.data(), w.data()) == VMFER_OK);
    for (uint64_t x : slot) hits += x == 100;
  }
  return double(hits) / draws;
}

const Overrides kReference = {{{"alpha", 0.6},
                               {"beta0", 0.6},
                               {"beta_anneal", 0.0},
                               {"initial_priority", 1e-8}},
                              {}};

}  // namespace

TEST_CASE("per: a new transition at initial_priority 1e-8 is rarely drawn",
          "[samplers][per]") {
  // p = (|delta| + eps)^0.6 for |delta| in [0.5, 2]: sum p about 113, so
  // P(new) = 1e-8 / 113, and 1e5 draws give it with probability ~1e-5.
  auto reference = per_with_new_slot(kReference);
  CHECK(share_of_new(*reference) == 0.0);
  // The default: the largest priority seen, 2^0.6 = 1.52, P about 1.3%.
  auto schaul = per_with_new_slot({{{"alpha", 0.6}}, {}});
  const double p_max = std::pow(2.0 + 1e-6, 0.6);
  double total = p_max;
  for (int i = 0; i < 100; ++i)
    total += std::pow(0.5 + 1.5 * i / 99.0 + 1e-6, 0.6);
  CHECK(share_of_new(*schaul) == Approx(p_max / total).epsilon(0.1));
}

TEST_CASE(
    "per with a fixed beta: w = (N P(i))^-beta / max_j (N P(j))^-beta at "
    "every progress",
    "[samplers][per]") {
  auto s = per_with_new_slot(kReference);
  // N = 101 stored; the largest weight belongs to the new slot (p = 1e-8).
  std::vector<double> p(101);
  for (int i = 0; i < 100; ++i)
    p[i] = std::pow(0.5 + 1.5 * i / 99.0 + 1e-6, 0.6);
  p[100] = 1e-8;
  const double total = std::accumulate(p.begin(), p.end(), 0.0);
  double w_max = 0.0;
  for (double pi : p) w_max = std::max(w_max, std::pow(101 * pi / total, -0.6));
  for (double progress : {0.0, 0.4, 1.0}) {
    std::vector<uint64_t> slot(256);
    std::vector<float> w(256);
    REQUIRE(s->sample(256, progress, slot.data(), w.data()) == VMFER_OK);
    for (int i = 0; i < 256; ++i) {
      REQUIRE(slot[i] < 100);
      const double expected = std::pow(101 * p[slot[i]] / total, -0.6) / w_max;
      CHECK(w[i] == Approx(expected).epsilon(1e-5));
      CHECK(w[i] == Approx(std::pow(1e-8 / p[slot[i]], 0.6)).epsilon(1e-5));
    }
  }
}

TEST_CASE("per: initial_priority also applies to an overwritten slot",
          "[samplers][per]") {
  auto s = per_with_new_slot(kReference);
  REQUIRE(s->insert({7}, {2}) == VMFER_OK);  // slot 7 overwritten
  std::vector<uint64_t> slot(250);
  std::vector<float> w(250);
  int hits = 0;
  for (int r = 0; r < 400; ++r) {
    REQUIRE(s->sample(250, 0.0, slot.data(), w.data()) == VMFER_OK);
    for (uint64_t x : slot) hits += x == 7 || x == 100;
  }
  CHECK(hits == 0);
}
