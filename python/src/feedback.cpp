#include "feedback.hpp"

#include <memory>
#include <string>

#include "arrays.hpp"

namespace vmfer::py {

uint32_t batch_count(const Stream &stream, pyb::handle n, const char *call) {
  const uint32_t max = stream.setup().batch_size;
  if (n.is_none()) return max;
  const long long v = n.cast<long long>();
  if (v < 1 || v > max)
    throw pyb::value_error(stream.part() + " '" + stream.id() + "': " + call +
                           ": n = " + std::to_string(v) +
                           " is outside 1 .. batch_size " +
                           std::to_string(max));
  return uint32_t(v);
}

void update_from_python(Stream &stream, const std::vector<uint64_t> &current,
                        pyb::handle slots, pyb::handle generations,
                        pyb::handle td_errors, pyb::handle action_gradients,
                        pyb::handle actor_weights, pyb::handle actor_actions) {
  const std::string who = stream.part() + " '" + stream.id() + "': update: ";
  const Input s(slots, "slots", Elem::Index);
  if (s.ndim() != 1) s.expect({-1}, "(n,)");
  const uint64_t n = s.dim(0);
  const uint32_t max = stream.setup().batch_size;
  if (n < 1 || n > max)
    throw pyb::value_error(who + "feedback size " + std::to_string(n) +
                           " is outside 1 .. batch_size " +
                           std::to_string(max));
  const int64_t N = int64_t(n);
  const Input g(generations, "generations", Elem::Index);
  g.expect({N}, "(n,)");
  for (uint64_t i = 0; i < n; ++i) {
    const uint64_t slot = s.indices()[i];
    if (slot >= current.size())
      throw pyb::value_error(
          who + "slot[" + std::to_string(i) + "] = " + std::to_string(slot) +
          " is outside the replay capacity " + std::to_string(current.size()));
    if (current[slot] == 0)
      throw pyb::value_error(who + "slot[" + std::to_string(i) +
                             "] = " + std::to_string(slot) +
                             " holds no transition (never inserted)");
  }
  const int64_t K = stream.setup().num_critics, A = stream.setup().action_dim;
  const bool alg_kinds = K > 0 && A > 0;
  std::unique_ptr<Input> td, grad, weight, action;
  Feedback f;
  if (!td_errors.is_none()) {
    if (!stream.setup().td_errors)
      throw pyb::value_error(who + "this stream delivers no TD errors");
    td = std::make_unique<Input>(td_errors, "td_errors", Elem::Float32);
    td->expect({N}, "(n,)");
    f.td = td->floats();
  }
  const auto need_alg = [&](const char *what) {
    if (!alg_kinds)
      throw pyb::value_error(
          who + what +
          " need num_critics and action_dim, which this sampler was not "
          "created with");
  };
  if (!action_gradients.is_none()) {
    need_alg("action gradients");
    grad = std::make_unique<Input>(action_gradients, "action_gradients",
                                   Elem::Float32);
    grad->expect({K, N, A}, "(num_critics, n, action_dim)");
    f.gradients = grad->floats();
  }
  if (!actor_weights.is_none()) {
    need_alg("actor weights");
    weight =
        std::make_unique<Input>(actor_weights, "actor_weights", Elem::Float32);
    weight->expect({N, K}, "(n, num_critics)");
    f.weights = weight->floats();
  }
  if (!actor_actions.is_none()) {
    need_alg("actor actions");
    action =
        std::make_unique<Input>(actor_actions, "actor_actions", Elem::Float32);
    action->expect({N, A}, "(n, action_dim)");
    f.actions = action->floats();
  }
  stream.update(uint32_t(n), s.indices(), g.indices(), f);
}

}  // namespace vmfer::py
