#include "stream.hpp"

#include <pybind11/pybind11.h>

#include <cmath>
#include <cstring>

#include "core/errors.hpp"

namespace vmfer::py {

namespace pyb = pybind11;

Stream::Stream(const host::Plugin &plugin, const host::ResolvedParams &params,
               const StreamSetup &setup, const std::string &part)
    : part_(part), id_(plugin.id), setup_(setup) {
  services_ = std::make_unique<host::Services>(part, metrics_, log_);
  const vmfer_feedback_action_gradients_shape_t grad{setup.num_critics,
                                                     setup.action_dim};
  const vmfer_feedback_actor_weights_shape_t weights{setup.num_critics, 0};
  const vmfer_feedback_actor_actions_shape_t actions{setup.action_dim};
  std::vector<vmfer_feedback_source_t> sources;
  if (setup.td_errors) sources.push_back({VMFER_FEEDBACK_TD_ERROR, nullptr});
  if (setup.num_critics > 0 && setup.action_dim > 0) {
    sources.push_back({VMFER_FEEDBACK_ACTION_GRADIENTS, &grad});
    sources.push_back({VMFER_FEEDBACK_ACTOR_WEIGHTS, &weights});
    sources.push_back({VMFER_FEEDBACK_ACTOR_ACTIONS, &actions});
  }
  vmfer_sampler_setup_t ss{};
  ss.capacity = setup.capacity;
  ss.max_batch_size = setup.batch_size;
  ss.source_count = uint32_t(sources.size());
  ss.sources = sources.empty() ? nullptr : sources.data();
  ss.seed = setup.seed;
  handle_ = std::make_unique<host::SamplerHandle>(plugin, params, ss,
                                                  *services_, part);
  wants_td_ = handle_->wants(VMFER_FEEDBACK_TD_ERROR);
  wants_grad_ = handle_->wants(VMFER_FEEDBACK_ACTION_GRADIENTS);
  wants_weights_ = handle_->wants(VMFER_FEEDBACK_ACTOR_WEIGHTS);
  wants_actions_ = handle_->wants(VMFER_FEEDBACK_ACTOR_ACTIONS);
  e1_.assign(std::size_t(setup.batch_size) * setup.num_critics, 0.0f);
  for (uint32_t i = 0; i < setup.batch_size && setup.num_critics; ++i)
    e1_[std::size_t(i) * setup.num_critics] = 1.0f;
}

void Stream::insert(uint32_t n, const uint64_t *slot,
                    const uint64_t *generation) {
  handle_->insert(n, slot, generation);
}

void Stream::sample(uint32_t n, double progress, uint64_t *slot,
                    float *weight) {
  handle_->sample(n, progress, slot, weight);
}

void Stream::check_feedback(uint32_t n, const Feedback &f) const {
  const std::string who = part_ + " '" + id_ + "': update: ";
  if (f.td)
    for (uint32_t i = 0; i < n; ++i)
      if (f.td[i] < 0.0f)
        throw pyb::value_error(who + "td_errors[" + std::to_string(i) +
                               "] = " + std::to_string(f.td[i]) +
                               " is negative (TD errors are |delta|)");
  if (f.weights) {
    const uint32_t K = setup_.num_critics;
    for (uint32_t i = 0; i < n; ++i) {
      double sum = 0;
      for (uint32_t k = 0; k < K; ++k) {
        const float x = f.weights[std::size_t(i) * K + k];
        if (!(std::isfinite(x) && x >= 0.0f))
          throw pyb::value_error(who + "actor weight " + std::to_string(x) +
                                 " for sample " + std::to_string(i) +
                                 ", critic " + std::to_string(k));
        sum += x;
      }
      if (std::fabs(sum - 1.0) > 1e-4)
        throw pyb::value_error(who + "actor weights summing to " +
                               std::to_string(sum) + " for sample " +
                               std::to_string(i) + ", not 1");
    }
  }
  if (f.actions)
    for (std::size_t j = 0; j < std::size_t(n) * setup_.action_dim; ++j)
      if (!std::isfinite(f.actions[j]))
        throw pyb::value_error(who + "a non-finite actor action (sample " +
                               std::to_string(j / setup_.action_dim) + ")");
}

void Stream::update(uint32_t n, const uint64_t *slot,
                    const uint64_t *generation, const Feedback &f) {
  check_feedback(n, f);
  const bool td = wants_td_ && f.td;
  const bool alg = wants_grad_ ? f.gradients != nullptr
                               : (wants_actions_ && f.actions) ||
                                     (wants_weights_ && f.weights);
  if (handle_->wanted().empty()) return;  // uniform: learns from nothing
  if (!td && !alg) {
    std::string kinds;
    for (const auto &k : handle_->wanted())
      kinds += (kinds.empty() ? "" : ", ") + k;
    throw pyb::value_error(
        part_ + " '" + id_ + "': update: no feedback of a kind it consumes (" +
        kinds + "); pass " +
        (wants_td_ ? "td_errors" : "action_gradients (and actor_weights)"));
  }
  // Every check before the first update(), so that a refused call changes
  // nothing.
  if (alg && wants_actions_ && !f.actions)
    throw pyb::value_error(part_ + " '" + id_ +
                           "': update: it consumes the actor actions "
                           "(" VMFER_FEEDBACK_ACTOR_ACTIONS
                           "); pass actor_actions");
  vmfer_feedback_t fb{};
  fb.size = n;
  fb.slot = slot;
  fb.generation = generation;
  if (td) {
    const vmfer_feedback_td_error_t block{f.td};
    const vmfer_feedback_block_t b{VMFER_FEEDBACK_TD_ERROR, &block};
    fb.block_count = 1;
    fb.blocks = &b;
    handle_->update(fb);
  }
  if (!alg) return;
  const uint32_t K = setup_.num_critics, A = setup_.action_dim;
  const vmfer_feedback_action_gradients_t grad{K, A, f.gradients};
  const vmfer_feedback_actor_weights_t weights{
      K, 0, f.weights ? f.weights : e1_.data()};
  const vmfer_feedback_actor_actions_t actions{A, 0, f.actions};
  vmfer_feedback_block_t blocks[3];
  uint32_t count = 0;
  if (wants_grad_) blocks[count++] = {VMFER_FEEDBACK_ACTION_GRADIENTS, &grad};
  if (wants_weights_)
    blocks[count++] = {VMFER_FEEDBACK_ACTOR_WEIGHTS, &weights};
  if (wants_actions_)
    blocks[count++] = {VMFER_FEEDBACK_ACTOR_ACTIONS, &actions};
  fb.block_count = count;
  fb.blocks = blocks;
  handle_->update(fb);
}

std::vector<std::pair<std::string, double>> Stream::metrics(bool flush) {
  if (flush) return metrics_.flush();
  std::vector<std::pair<std::string, double>> out;
  for (const auto &a : metrics_.accumulators())
    if (a.count) out.emplace_back(a.name, a.sum / double(a.count));
  return out;
}

}  // namespace vmfer::py
