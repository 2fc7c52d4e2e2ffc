// check/algorithm_feedback.cpp -- the feedback extension of an algorithm
// (vmfer.algorithm.feedback/1): compute() gives the blocks update_actor()
// gives from the same state, and update_actor with feedback trains exactly
// as update_actor.
#include <cstring>

#include "check/algorithm.hpp"
#include "core/streams.hpp"

namespace vmfer::host::check {

/// Whether the algorithm makes feedback of the kind.
bool makes(const AlgorithmHandle &alg, const char *kind) {
  for (const auto &src : alg.feedback_sources())
    if (src.kind == kind) return true;
  return false;
}

namespace {

/// The kinds this checker can read that the algorithm makes, in the
/// algorithm's order.
std::vector<const char *> known_kinds(const AlgorithmHandle &alg) {
  std::vector<const char *> kinds;
  for (const auto &src : alg.feedback_sources())
    for (const char *k :
         {VMFER_FEEDBACK_ACTION_GRADIENTS, VMFER_FEEDBACK_ACTOR_WEIGHTS,
          VMFER_FEEDBACK_ACTOR_ACTIONS})
      if (src.kind == k) kinds.push_back(k);
  return kinds;
}

}  // namespace

std::vector<std::vector<float>> copy_blocks(
    const AlgorithmHandle &alg, const std::vector<const char *> &kinds,
    const std::vector<vmfer_feedback_block_t> &blocks, uint32_t n) {
  const std::size_t K = alg.info().num_critics;
  std::vector<std::vector<float>> out;
  for (std::size_t j = 0; j < kinds.size(); ++j) {
    const void *data = blocks[j].data;
    if (kinds[j] == std::string(VMFER_FEEDBACK_ACTION_GRADIENTS)) {
      const auto &g =
          *static_cast<const vmfer_feedback_action_gradients_t *>(data);
      out.emplace_back(g.gradients, g.gradients + K * n * g.action_dim);
    } else if (kinds[j] == std::string(VMFER_FEEDBACK_ACTOR_WEIGHTS)) {
      const auto &w =
          *static_cast<const vmfer_feedback_actor_weights_t *>(data);
      out.emplace_back(w.weights, w.weights + K * n);
    } else {
      const auto &a =
          *static_cast<const vmfer_feedback_actor_actions_t *>(data);
      out.emplace_back(a.actions, a.actions + std::size_t(n) * a.action_dim);
    }
  }
  return out;
}

/// The state blob of the algorithm; Skip when it cannot save.
std::vector<uint8_t> saved_or_skip(const vmfer_algorithm_t *x,
                                   const char *why) {
  MemoryOStream out;
  const int32_t st = x->save(x, out.c());
  if (st == VMFER_ERROR_UNSUPPORTED)
    throw Skip(std::string("save is unsupported: ") + why);
  EXPECT(st == VMFER_OK, "save failed: " + err(x->last_error(x)));
  return out.bytes();
}

void load_state(const vmfer_algorithm_t *x, const std::vector<uint8_t> &state) {
  MemoryIStream in(state);
  EXPECT(x->load(x, in.c()) == VMFER_OK,
         "load failed: " + err(x->last_error(x)));
}

namespace {

void compute_matches_update_actor(AlgorithmCase &c, AlgorithmHandle &alg) {
  c.suite.run(
      c.who + "compute gives the blocks update_actor gives from the same state",
      [&] {
        const vmfer_algorithm_t *x = alg.raw();
        const uint32_t n = c.batch.size;
        const std::vector<const char *> kinds = known_kinds(alg);
        if (alg.feedback_sources().empty()) throw Skip("no feedback extension");
        if (kinds.empty())
          throw Skip("makes no feedback kind this checker reads");
        const auto state =
            saved_or_skip(x, "the state cannot be restored between the calls");
        std::vector<vmfer_feedback_block_t> blocks(kinds.size());
        c.suite.call("feedback compute");
        alg.feedback(c.batch, uint32_t(kinds.size()), kinds.data(),
                     blocks.data(), false);
        const auto computed = copy_blocks(alg, kinds, blocks, n);
        load_state(x, state);
        c.suite.call("feedback update_actor");
        alg.feedback(c.batch, uint32_t(kinds.size()), kinds.data(),
                     blocks.data(), true);
        const auto trained = copy_blocks(alg, kinds, blocks, n);
        load_state(x, state);
        for (std::size_t j = 0; j < kinds.size(); ++j)
          for (std::size_t i = 0; i < computed[j].size(); ++i)
            if (std::memcmp(&computed[j][i], &trained[j][i], sizeof(float)) !=
                0)
              throw std::runtime_error(
                  std::string(kinds[j]) + " entry " + std::to_string(i) + ": " +
                  str(trained[j][i]) + " from update_actor, " +
                  str(computed[j][i]) + " from compute");
      });
}

/// The evaluation policy on the batch's observations and next
/// observations.
std::vector<float> eval_actions(const vmfer_algorithm_t *x,
                                const vmfer_batch_t &batch) {
  const uint32_t n = batch.size, d = batch.action_dim;
  std::vector<float> out(std::size_t(2) * n * d);
  for (int half = 0; half < 2; ++half)
    EXPECT(x->act(x, n, half ? batch.next_obs : batch.obs, 1,
                  out.data() + std::size_t(half) * n * d) == VMFER_OK,
           "act failed: " + err(x->last_error(x)));
  return out;
}

void feedback_trains_as_update_actor(AlgorithmCase &c, AlgorithmHandle &alg) {
  c.suite.run(
      c.who + "update_actor with feedback trains exactly as update_actor", [&] {
        const vmfer_algorithm_t *x = alg.raw();
        const vmfer_batch_t &batch = c.batch;
        const uint32_t n = batch.size, d = batch.action_dim;
        if (alg.feedback_sources().empty()) throw Skip("no feedback extension");
        const auto state =
            saved_or_skip(x, "the state cannot be restored between the calls");
        std::vector<const char *> kinds;
        for (const auto &src : alg.feedback_sources())
          kinds.push_back(src.kind.c_str());
        std::vector<vmfer_feedback_block_t> blocks(kinds.size());
        // The evaluation policy after each kind of step. Making the blocks
        // may draw random numbers that update_actor does not (as compute
        // may), so only outputs that do not depend on the random generator
        // are compared.
        const auto now = eval_actions(x, batch);
        load_state(x, state);
        std::vector<float> scratch(std::size_t(n) * d);
        EXPECT(x->act(x, n, batch.obs, 0, scratch.data()) == VMFER_OK,
               "act failed: " + err(x->last_error(x)));
        if (eval_actions(x, batch) != now)
          throw Skip("the evaluation policy draws random numbers");
        load_state(x, state);
        c.suite.call("update_actor");
        EXPECT(x->update_actor(x, &batch) == VMFER_OK,
               "update_actor failed: " + err(x->last_error(x)));
        const auto plain = eval_actions(x, batch);
        load_state(x, state);
        c.suite.call("feedback update_actor");
        alg.feedback(batch, uint32_t(kinds.size()), kinds.data(), blocks.data(),
                     true);
        const auto with = eval_actions(x, batch);
        load_state(x, state);
        EXPECT(with == plain,
               "the evaluation actions after update_actor with feedback "
               "differ from those after update_actor");
      });
}

}  // namespace

void check_algorithm_feedback(AlgorithmCase &c, AlgorithmHandle &alg) {
  compute_matches_update_actor(c, alg);
  feedback_trains_as_update_actor(c, alg);
}

}  // namespace vmfer::host::check
