// Unit tests of the host's internals: replay ring, metrics, suggestions,
// parameter resolution.
#include <catch2/catch.hpp>

#include <cmath>
#include <set>

#include "core/config.hpp"
#include "core/errors.hpp"
#include "core/instances.hpp"
#include "core/params.hpp"
#include "core/seeds.hpp"
#include "core/text.hpp"
#include "train/replay.hpp"

using namespace vmfer::host;

namespace {
/// The elements of a resolved INT_LIST value (the host reads none itself).
std::vector<int64_t> list(const ResolvedParams &r, const char *name) {
  const ParamValue *v = r.get(name);
  REQUIRE(v);
  return v->list;
}

const vmfer_param_desc_t &entry(const std::vector<vmfer_param_desc_t> &schema,
                                const std::string &name) {
  for (const auto &p : schema)
    if (p.name == name) return p;
  FAIL("no entry " << name);
  return schema.front();
}
}  // namespace

TEST_CASE("suggestions pick the closest key", "[host]") {
  CHECK(edit_distance("kitten", "sitting") == 3);
  CHECK(closest("stepz", {"seed", "steps", "batch_size"}) == "steps");
  CHECK(closest("zzzzzz", {"seed", "steps"}).empty());
}

TEST_CASE("the replay ring overwrites the oldest slot and counts generations",
          "[host][replay]") {
  Replay r(3, 2, 1);
  float o[2] = {0, 0}, a[1] = {0}, n[2] = {0, 0};
  std::vector<uint64_t> slots;
  for (int i = 0; i < 5; ++i) {
    o[0] = float(i);
    slots.push_back(r.add(o, a, float(i), n, i == 4));
  }
  CHECK(slots == std::vector<uint64_t>{0, 1, 2, 0, 1});
  CHECK(r.size() == 3);
  CHECK(r.generation(0) == 2);
  CHECK(r.generation(2) == 1);
  BatchBuffers b(2, 2, 1);
  const uint64_t pick[2] = {1, 2};
  const float w[2] = {1.0f, 0.5f};
  r.gather(2, pick, w, b);
  CHECK(b.obs[0] == 4.0f);  // slot 1 now holds transition 4
  CHECK(b.reward[0] == 4.0f);
  CHECK(b.terminated[0] == 1.0f);
  CHECK(b.reward[1] == 2.0f);
  CHECK(b.weight[1] == 0.5f);
  CHECK(b.generation[0] == 2);

  Replay empty(4, 1, 1);
  const uint64_t never[1] = {3};
  CHECK_THROWS_AS(empty.gather(1, never, w, b), RunError);
}

TEST_CASE("metrics average per interval and drop non-finite values", "[host]") {
  Metrics m;
  m.add("a/x", 1.0);
  m.add("a/x", 3.0);
  m.add("a/y", NAN);
  auto row = m.flush();
  REQUIRE(row.size() == 1);
  CHECK(row[0].first == "a/x");
  CHECK(row[0].second == 2.0);
  CHECK(m.dropped_non_finite() == 1);
  CHECK(m.flush().empty());
}

TEST_CASE("parameters resolve to defaults and accept integers for floats",
          "[host][config]") {
  vmfer_param_desc_t p[2]{};
  p[0].name = "lr";
  p[0].doc = "learning rate";
  p[0].type = VMFER_PARAM_FLOAT;
  p[0].default_float = 3e-4;
  p[0].flags = VMFER_PARAM_HAS_MIN;
  p[0].min = 0;
  static const char *const modes[] = {"fast", "exact"};
  p[1].name = "mode";
  p[1].doc = "mode";
  p[1].type = VMFER_PARAM_CHOICE;
  p[1].default_string = "fast";
  p[1].choices = modes;
  p[1].choice_count = 2;

  ResolvedParams d = resolve_params(p, 2, nullptr, "algorithm", "test", {});
  CHECK(d.real("lr") == 3e-4);
  CHECK(d.string("mode") == "fast");

  toml::table t = toml::parse("lr = 1\nmode = \"exact\"\n");
  ResolvedParams v = resolve_params(p, 2, &t, "algorithm", "test", {});
  CHECK(v.real("lr") == 1.0);
  CHECK(v.string("mode") == "exact");

  // The C reader refuses a name or type the schema lacks.
  double f = 0;
  int64_t i = 0;
  CHECK(v.reader()->get_float(v.reader(), "lr", &f) == VMFER_OK);
  CHECK(f == 1.0);
  CHECK(v.reader()->get_int(v.reader(), "lr", &i) ==
        VMFER_ERROR_INVALID_ARGUMENT);
  CHECK(v.reader()->get_float(v.reader(), "nope", &f) ==
        VMFER_ERROR_INVALID_ARGUMENT);

  toml::table bad = toml::parse("mode = \"exakt\"\n");
  CHECK_THROWS_WITH(
      resolve_params(p, 2, &bad, "algorithm", "test", {}),
      Catch::Contains("expected one of fast, exact, got \"exakt\"; did you "
                      "mean 'exact'?"));
}

TEST_CASE("list-of-integer parameters: arrays, the older string form, ranges",
          "[host][params]") {
  const int64_t def[] = {256, 256};
  vmfer_param_desc_t p{};
  p.name = "hidden";
  p.doc = "hidden layer sizes";
  p.type = VMFER_PARAM_INT_LIST;
  p.flags = VMFER_PARAM_HAS_MIN | VMFER_PARAM_HAS_MAX;
  p.min = 1;
  p.max = 65536;
  p.default_list = def;
  p.default_list_count = 2;
  CHECK(describe_type(p) == "list of int in [1, 65536]");
  CHECK(describe_default(p) == "[256, 256]");

  ResolvedParams d = resolve_params(&p, 1, nullptr, "algorithm", "test", {});
  CHECK(list(d, "hidden") == std::vector<int64_t>{256, 256});
  const int64_t *out = nullptr;
  uint32_t n = 0;
  REQUIRE(d.reader()->get_int_list(d.reader(), "hidden", &out, &n) == VMFER_OK);
  CHECK(n == 2);
  CHECK(out[1] == 256);
  int64_t i = 0;
  CHECK(d.reader()->get_int(d.reader(), "hidden", &i) ==
        VMFER_ERROR_INVALID_ARGUMENT);

  toml::table t = toml::parse("hidden = [400, 300, 7]\n");
  CHECK(list(resolve_params(&p, 1, &t, "algorithm", "test", {}), "hidden") ==
        std::vector<int64_t>{400, 300, 7});
  toml::table old = toml::parse("hidden = \"64,32\"\n");
  CHECK(list(resolve_params(&p, 1, &old, "algorithm", "test", {}), "hidden") ==
        std::vector<int64_t>{64, 32});
  toml::table empty = toml::parse("hidden = []\n");
  CHECK(list(resolve_params(&p, 1, &empty, "algorithm", "test", {}), "hidden")
            .empty());
  toml::table table;
  resolve_params(&p, 1, &t, "algorithm", "test", {}).to_toml(table);
  REQUIRE(table["hidden"].as_array());
  CHECK(table["hidden"].as_array()->size() == 3);

  for (const char *bad :
       {"hidden = [256, 0]", "hidden = [256, 1.5]", "hidden = \"abc\"",
        "hidden = \"64,,32\"", "hidden = 256"}) {
    INFO(bad);
    toml::table b = toml::parse(bad);
    CHECK_THROWS_WITH(resolve_params(&p, 1, &b, "algorithm", "test", {}),
                      Catch::Contains("hidden: expected list of int"));
  }
}

TEST_CASE("the host's schemas say when a number has no maximum",
          "[host][params]") {
  // seed and steps have a minimum and no maximum: describe says so, and
  // their entries carry no upper bound.
  const vmfer_param_desc_t &seed = entry(run_schema(), "seed");
  const vmfer_param_desc_t &steps = entry(run_schema(), "steps");
  CHECK(describe_type(seed) == "int >= 0");
  CHECK(describe_type(steps) == "int >= 1");
  CHECK((seed.flags & VMFER_PARAM_HAS_MAX) == 0);
  CHECK((steps.flags & VMFER_PARAM_HAS_MAX) == 0);
  CHECK(describe_type(entry(run_schema(), "batch_size")) ==
        "int in [1, 65536]");
  CHECK(describe_type(entry(replay_schema(), "her_k")) == "float >= 0");

  // A range is written as one: a maximum equal to the minimum is a range of
  // one value, not "no maximum".
  const vmfer_param_desc_t one = int_param("n", 5, in_range(5, 5), "n");
  CHECK(describe_type(one) == "int in [5, 5]");
  toml::table six = toml::parse("n = 6\n");
  CHECK_THROWS_WITH(resolve_params(&one, 1, &six, "run", "the host", {}),
                    Catch::Contains("expected int in [5, 5], got 6"));
  const vmfer_param_desc_t open = int_param("n", 5, at_least(1), "n");
  toml::table big = toml::parse("n = 1000000000000\n");
  CHECK(resolve_params(&open, 1, &big, "run", "the host", {}).integer("n") ==
        1000000000000);
}

TEST_CASE("plugin metrics are attributed to their part and averaged",
          "[host]") {
  Metrics m;
  Log log;
  Services critic("critic_sampler", m, log), actor("actor_sampler", m, log);
  // Both parts report a metric of the same name through the C table.
  critic.c()->metric(critic.c(), "kappa_mean", 1.0);
  actor.c()->metric(actor.c(), "kappa_mean", 4.0);
  critic.c()->metric(critic.c(), "kappa_mean", 3.0);
  actor.c()->metric(actor.c(), "", 9.0);  // empty names are ignored
  const auto row = m.flush();
  REQUIRE(row.size() == 2);
  CHECK(row[0].first == "critic_sampler/kappa_mean");
  CHECK(row[0].second == 2.0);
  CHECK(row[1].first == "actor_sampler/kappa_mean");
  CHECK(row[1].second == 4.0);
  // A new interval starts empty but keeps the columns' order.
  actor.c()->metric(actor.c(), "kappa_mean", 5.0);
  const auto next = m.flush();
  REQUIRE(next.size() == 1);
  CHECK(next[0].first == "actor_sampler/kappa_mean");
}

TEST_CASE("mix is splitmix64's output function", "[host][seeds]") {
  // The first outputs of splitmix64 seeded with 0 and with 1234567 (the
  // test vectors of the reference implementation by S. Vigna).
  CHECK(mix(0) == 0xe220a8397b1dcdafULL);
  CHECK(mix(1234567) == 6457827717110365317ULL);
  CHECK(mix(1234567 + 0x9e3779b97f4a7c15ULL) == 3203168211198807973ULL);
}

TEST_CASE("seed derivation is pinned: changing it changes every run",
          "[host][seeds]") {
  CHECK(derive(0, kTrainEpisode, 0) == 4964578127960768432ULL);
  CHECK(derive(0, kTrainEpisode, 1) == 5067554077270220563ULL);
  CHECK(derive(0, kAlgorithm) == 4054333711111971272ULL);
  CHECK(derive(1, kAlgorithm) == 15354349423939954581ULL);
  CHECK(derive(42, kEvalEpisode, 3) == 2065760409411080217ULL);
  for (uint64_t seed : {0ull, 7ull, 123456789ull})
    for (uint64_t s = kTrainEpisode; s <= kHindsight; ++s)
      for (uint64_t i = 0; i < 3; ++i)
        CHECK(derive(seed, s, i) == mix(mix(mix(seed) ^ s) ^ i));
  HostRng r(derive(0, kWarmup));
  CHECK(r.uniform() == 0.34220829410727593);
  CHECK(r.uniform() == 0.58888019594873964);
  CHECK(r.state() == derive(0, kWarmup) + 2);
}

TEST_CASE("derived seeds differ across streams, indices and run seeds",
          "[host][seeds]") {
  std::set<uint64_t> seen;
  std::size_t n = 0;
  for (uint64_t seed = 0; seed < 20; ++seed)
    for (uint64_t s = kTrainEpisode; s <= kHindsight; ++s)
      for (uint64_t i = 0; i < 50; ++i, ++n) seen.insert(derive(seed, s, i));
  CHECK(seen.size() == n);
}
