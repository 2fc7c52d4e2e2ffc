// Feedback from Python: the arrays of an update() call checked against the
// stream's shapes (n, K, A) and the slots' current generations, then passed
// to the stream.
#pragma once

#include <pybind11/pybind11.h>

#include <cstdint>
#include <vector>

#include "stream.hpp"

namespace vmfer::py {

namespace pyb = pybind11;

/// The arrays of one update() call. slots (n,) and generations (n,) are
/// those of a draw; td_errors (n,), action_gradients (K, n, A),
/// actor_weights (n, K) and actor_actions (n, A) may each be None. `current`
/// holds the generation of every slot now (0: never written): slots outside
/// the capacity or never written are refused, and samples whose slot has
/// been written again since the draw are ignored by the sampler (their
/// generation no longer matches).
void update_from_python(Stream &stream, const std::vector<uint64_t> &current,
                        pyb::handle slots, pyb::handle generations,
                        pyb::handle td_errors, pyb::handle action_gradients,
                        pyb::handle actor_weights, pyb::handle actor_actions);

/// The number of samples a call asks for: batch_size when n is None,
/// otherwise n, which must lie in 1 .. batch_size.
uint32_t batch_count(const Stream &stream, pyb::handle n, const char *call);

}  // namespace vmfer::py
