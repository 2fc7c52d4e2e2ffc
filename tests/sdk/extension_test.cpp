// A plugin offers an extension of its own by overriding extension(id): the
// SDK's glue asks the object before its own tables (for environments, for
// every id but vmfer.env.goal/1 and vmfer.env.render/1), and object_of()
// turns the C instance the table's functions get back into the object.
#include <catch2/catch.hpp>

#include <cstring>
#include <memory>
#include <stdexcept>

#include <vmfer/sdk/plugin.hpp>

using namespace vmfer::sdk;

namespace {

constexpr const char *kOwn = "org.example.probe/1";

struct probe_env_t {
  int (*tag)(const vmfer_env_t *env);
};
struct probe_algorithm_t {
  int (*tag)(const vmfer_algorithm_t *algorithm);
};
struct probe_sampler_t {
  int (*tag)(const vmfer_sampler_t *sampler);
};

bool is(const char *id, const char *want) { return std::strcmp(id, want) == 0; }

class ProbeEnv final : public Env {
 public:
  int tag = 11;
  static int tag_of(const vmfer_env_t *env) {
    return static_cast<ProbeEnv &>(object_of(env)).tag;
  }
  EnvSpec spec() const override { return {1, 1, 0, 10, {-1.0f}, {1.0f}}; }
  void reset(uint64_t, float *obs) override { obs[0] = 0.0f; }
  vmfer_step_result_t step(const float *, float *obs) override {
    obs[0] = 0.0f;
    return {};
  }
  const void *extension(const char *id) const override {
    static const probe_env_t table = {&tag_of};
    static const vmfer_env_goal_t goal = {};
    if (is(id, kOwn)) return &table;
    if (is(id, VMFER_EXT_ENV_GOAL)) return &goal;  // the SDK's id: not asked
    if (is(id, "org.example.throws/1")) throw std::runtime_error("no");
    return nullptr;
  }
};

class ProbeAlgorithm final : public Algorithm {
 public:
  int tag = 22;
  bool own_feedback = false;
  static int tag_of(const vmfer_algorithm_t *algorithm) {
    return static_cast<ProbeAlgorithm &>(object_of(algorithm)).tag;
  }
  vmfer_algorithm_info_t info() const override { return {1, 1}; }
  void act(uint32_t, const float *, bool, float *) override {}
  void update_critic(const vmfer_batch_t &, float *) override {}
  bool actor_update_due() override { return false; }
  void update_actor(const vmfer_batch_t &) override {}
  bool has_action_gradients() const override { return true; }
  const void *extension(const char *id) const override {
    static const probe_algorithm_t table = {&tag_of};
    static const vmfer_algorithm_feedback_t feedback = {};
    if (is(id, kOwn)) return &table;
    if (own_feedback && is(id, VMFER_EXT_ALGORITHM_FEEDBACK)) return &feedback;
    if (is(id, "org.example.throws/1")) throw std::runtime_error("no");
    return nullptr;
  }
};

class ProbeSampler final : public Sampler {
 public:
  int tag = 33;
  bool own_refresh = false;
  static int tag_of(const vmfer_sampler_t *sampler) {
    return static_cast<ProbeSampler &>(object_of(sampler)).tag;
  }
  uint32_t batches_per_draw() const override { return 2; }
  void insert(uint32_t, const uint64_t *, const uint64_t *) override {}
  void sample(uint32_t, double, uint64_t *, float *) override {}
  const void *extension(const char *id) const override {
    static const probe_sampler_t table = {&tag_of};
    static const vmfer_sampler_refresh_t refresh = {};
    if (is(id, kOwn)) return &table;
    if (own_refresh && is(id, VMFER_EXT_SAMPLER_REFRESH)) return &refresh;
    if (is(id, "org.example.throws/1")) throw std::runtime_error("no");
    return nullptr;
  }
};

}  // namespace

TEST_CASE("an environment's own extension, the SDK's goal and render ids",
          "[sdk]") {
  detail::EnvInstance in(std::make_unique<ProbeEnv>());
  const vmfer_env_t *c = &in.c;
  const auto *own = static_cast<const probe_env_t *>(c->get_extension(c, kOwn));
  REQUIRE(own != nullptr);
  CHECK(own->tag(c) == 11);
  // goal_dim is 0: the SDK answers its goal id with nullptr, whatever the
  // object's extension() would return.
  CHECK(c->get_extension(c, VMFER_EXT_ENV_GOAL) == nullptr);
  CHECK(c->get_extension(c, VMFER_EXT_ENV_RENDER) == nullptr);
  CHECK(c->get_extension(c, "org.example.throws/1") == nullptr);
  CHECK(c->get_extension(c, "org.example.none/1") == nullptr);
  CHECK(c->get_extension(c, nullptr) == nullptr);
}

TEST_CASE("an algorithm's own extension is asked before the SDK's", "[sdk]") {
  auto obj = std::make_unique<ProbeAlgorithm>();
  ProbeAlgorithm *alg = obj.get();
  vmfer_algorithm_setup_t setup{};
  setup.obs_dim = setup.action_dim = setup.max_batch_size = 1;
  detail::AlgorithmInstance in(std::move(obj), setup);
  const vmfer_algorithm_t *c = &in.c;
  CHECK(&object_of(c) == alg);
  const auto *own =
      static_cast<const probe_algorithm_t *>(c->get_extension(c, kOwn));
  REQUIRE(own != nullptr);
  CHECK(own->tag(c) == 22);
  const void *sdk_feedback = c->get_extension(c, VMFER_EXT_ALGORITHM_FEEDBACK);
  REQUIRE(sdk_feedback != nullptr);
  // The plugin's own table for an id the SDK knows replaces the SDK's.
  alg->own_feedback = true;
  const void *replaced = c->get_extension(c, VMFER_EXT_ALGORITHM_FEEDBACK);
  CHECK(replaced != nullptr);
  CHECK(replaced != sdk_feedback);
  CHECK(c->get_extension(c, VMFER_EXT_ALGORITHM_CRITIC_VALUES) == nullptr);
  CHECK(c->get_extension(c, "org.example.throws/1") == nullptr);
}

TEST_CASE("a sampler's own extension is asked before the SDK's", "[sdk]") {
  auto obj = std::make_unique<ProbeSampler>();
  ProbeSampler *sampler = obj.get();
  detail::SamplerInstance in(std::move(obj));
  const vmfer_sampler_t *c = &in.c;
  CHECK(&object_of(c) == sampler);
  const auto *own =
      static_cast<const probe_sampler_t *>(c->get_extension(c, kOwn));
  REQUIRE(own != nullptr);
  CHECK(own->tag(c) == 33);
  const auto *refresh = static_cast<const vmfer_sampler_refresh_t *>(
      c->get_extension(c, VMFER_EXT_SAMPLER_REFRESH));
  REQUIRE(refresh != nullptr);
  REQUIRE(refresh->batches_per_draw != nullptr);
  CHECK(refresh->batches_per_draw(c) == 2);
  sampler->own_refresh = true;
  const auto *replaced = static_cast<const vmfer_sampler_refresh_t *>(
      c->get_extension(c, VMFER_EXT_SAMPLER_REFRESH));
  REQUIRE(replaced != nullptr);
  CHECK(replaced != refresh);
  CHECK(c->get_extension(c, "org.example.throws/1") == nullptr);
}
