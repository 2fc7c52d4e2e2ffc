// The aggregate statistics of host/report/robust.hpp on fixtures whose values
// are computed by hand.
#include <catch2/catch.hpp>

#include <vector>

#include "report/robust.hpp"

using namespace vmfer::host::robust;

TEST_CASE("the IQM leaves out the lowest and highest quarter",
          "[report][robust]") {
  // 8 scores: floor(8/4) = 2 cut at each end, mean of 3, 4, 5, 6.
  CHECK(iqm(std::vector<double>{8, 1, 7, 2, 6, 3, 5, 4}) == Approx(4.5));
  // 5 scores: 1 cut at each end, so an outlier does not move it.
  CHECK(iqm(std::vector<double>{1, 2, 3, 4, 100}) == Approx(3.0));
  CHECK(iqm(std::vector<double>{1, 2, 3, 4, 1e9}) == Approx(3.0));
  // 4 scores: one cut at each end.
  CHECK(iqm(std::vector<double>{10, 1, 3, 2}) == Approx(2.5));
  // 12 scores: 3 cut at each end, the mean of 4..9.
  CHECK(iqm(std::vector<double>{1, 2, 3, 4, 5, 6, 7, 8, 9, 100, 200, 300}) ==
        Approx(6.5));
  // 3 scores: floor(3/4) = 0, the plain mean.
  CHECK(iqm(std::vector<double>{1, 2, 6}) == Approx(3.0));
  // Tasks pooled: {1, 2} and {3, 4, 5, 6, 7, 8} are the 8 above.
  CHECK(iqm(TaskScores{{1, 2}, {3, 4, 5, 6, 7, 8}}) == Approx(4.5));
}

TEST_CASE("the probability of improvement counts pairs, ties a half",
          "[report][robust]") {
  // Disjoint sets: 1 or 0.
  CHECK(probability_of_improvement({{5, 6, 7}}, {{1, 2, 3}}) == 1.0);
  CHECK(probability_of_improvement({{1, 2, 3}}, {{5, 6, 7}}) == 0.0);
  // {1, 3} against {2}: one pair above, one below.
  CHECK(probability_of_improvement({{1, 3}}, {{2}}) == 0.5);
  // Ties: {2, 2} against {2, 3}: pairs 0.5, 0, 0.5, 0 -> 0.25.
  CHECK(probability_of_improvement({{2, 2}}, {{2, 3}}) == 0.25);
  // Averaged over tasks: 1 on the first, 0.5 on the second.
  CHECK(probability_of_improvement({{9}, {1, 3}}, {{0}, {2}}) == 0.75);
}

TEST_CASE("the performance profile is the fraction of runs above each tau",
          "[report][robust]") {
  const std::vector<double> p =
      performance_profile({{0.5, 1.0}, {1.5, 2.0}}, {0.0, 1.0, 1.75, 2.0});
  REQUIRE(p.size() == 4);
  CHECK(p[0] == 1.0);
  CHECK(p[1] == 0.5);  // strictly above: 1.0 is not
  CHECK(p[2] == 0.25);
  CHECK(p[3] == 0.0);
}

namespace {
/// n scores of one task spread evenly over [0, 1], and a second task the
/// same shifted by one: the same spread at any n.
TaskScores spread(int n) {
  TaskScores s(2);
  for (int i = 0; i < n; ++i) {
    s[0].push_back(double(i) / (n - 1));
    s[1].push_back(1.0 + double(i) / (n - 1));
  }
  return s;
}
}  // namespace

TEST_CASE(
    "bootstrap intervals are seeded, hold the point and shrink with more runs",
    "[report][robust]") {
  const Interval a = iqm_interval(spread(5), 2000, 7);
  const Interval b = iqm_interval(spread(5), 2000, 7);
  CHECK(a.lo == b.lo);
  CHECK(a.hi == b.hi);
  // Another seed, other resamples (40 runs: enough distinct IQMs to tell).
  CHECK(iqm_interval(spread(40), 2000, 8).lo !=
        iqm_interval(spread(40), 2000, 7).lo);
  CHECK(a.lo <= a.point);
  CHECK(a.point <= a.hi);
  CHECK(a.point == Approx(iqm(spread(5))));
  const Interval wide = iqm_interval(spread(4), 2000, 7);
  const Interval narrow = iqm_interval(spread(40), 2000, 7);
  CHECK(narrow.hi - narrow.lo < 0.5 * (wide.hi - wide.lo));
}

TEST_CASE("the interval of P(X > Y) of disjoint sets is the point itself",
          "[report][robust]") {
  const Interval above =
      improvement_interval({{5, 6, 7}}, {{1, 2, 3}}, 1000, 1);
  CHECK(above.point == 1.0);
  CHECK(above.lo == 1.0);
  CHECK(above.hi == 1.0);
  const Interval below = improvement_interval({{1, 2}}, {{5, 6, 7}}, 1000, 1);
  CHECK(below.lo == 0.0);
  CHECK(below.hi == 0.0);
  // Overlapping sets: an interval around the point, inside [0, 1].
  const Interval mixed =
      improvement_interval({{1, 3, 5}}, {{2, 4, 6}}, 4000, 1);
  CHECK(mixed.point == Approx(1.0 / 3.0));  // 3 of 9 pairs above
  CHECK(mixed.lo < mixed.point);
  CHECK(mixed.hi > mixed.point);
  CHECK(mixed.lo >= 0.0);
  CHECK(mixed.hi <= 1.0);
}

TEST_CASE("the profile band holds the profile", "[report][robust]") {
  const std::vector<double> taus{0.25, 0.75, 1.25};
  const std::vector<Interval> band =
      profile_intervals(spread(6), taus, 1000, 3);
  const std::vector<double> p = performance_profile(spread(6), taus);
  REQUIRE(band.size() == 3);
  for (std::size_t k = 0; k < 3; ++k) {
    CHECK(band[k].point == p[k]);
    CHECK(band[k].lo <= p[k]);
    CHECK(band[k].hi >= p[k]);
  }
}
