// vmfer/sdk/nn/critics.hpp -- an ensemble of K Q-networks with their target
// networks and optimisers, the common part of TD3, SAC and REDQ.
//
// Each critic Q_k maps the vector [s; a] (obs_dim + action_dim) to a scalar.
// For a batch of n samples (n x obs_dim and n x action_dim, as
// vmfer_batch_t):
//
//   td_step:     delta_k,i = Q_k(s_i, a_i) - y_i
//                L_k = (1/n) sum_i w_i delta_k,i^2       (one Adam step per k)
//                td_i = (1/K) sum_k |delta_k,i|           (before the step)
//   target_min:  min over a subset S of the targets, min_{k in S} Q'_k(s, a)
//   target_values: every target's Q'_k(s_i, a_i), K x n, for reductions
//                other than the min (ensemble_target.hpp: mean, mean - beta
//                std)
//   action_gradient: g_k,i = dQ_k(s_i, a)/da at a = a_i, from one backward
//                pass of critic k with respect to its action rows for the
//                whole batch (dY = 1, no parameter gradients)
//   soft_update: Q'_k <- (1 - tau) Q'_k + tau Q_k
//   values:      Q_k(s_i, a_i) of every critic, read-only (for tools)
//
// All buffers are sized at construction; nothing allocates per update. With
// Workers (workers.hpp) the critics are computed side by side, each whole on
// one thread, and combined in critic order: the same bits as one thread.
// forward(k, ..) and action_gradient(k, ..) of a single critic can instead
// split that critic's pass over the workers (Mlp::forward(n, workers)), for
// a caller outside each() that needs one critic only (TD3's actor step).
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <vmfer/batch.h>

#include "../error.hpp"
#include "../rng.hpp"
#include "../state.hpp"
#include "adam.hpp"
#include "mlp.hpp"
#include "workers.hpp"

namespace vmfer::sdk::nn {

/// Parses hidden layer sizes written as "256,256" (each 1..65536).
inline std::vector<int> parse_hidden(const std::string &text) {
  std::vector<int> sizes;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t comma = std::min(text.find(',', pos), text.size());
    const std::string item = text.substr(pos, comma - pos);
    char *end = nullptr;
    const long v = std::strtol(item.c_str(), &end, 10);
    if (item.empty() || *end != '\0' || v < 1 || v > 65536)
      throw InvalidArgument("hidden: '" + text +
                            "' is not a comma-separated list of layer sizes "
                            "in 1..65536 (e.g. \"256,256\")");
    sizes.push_back(int(v));
    pos = comma + 1;
  }
  return sizes;
}

/// {in, hidden..., out}.
inline std::vector<int> layer_sizes(int in, const std::vector<int> &hidden,
                                    int out) {
  std::vector<int> s{in};
  s.insert(s.end(), hidden.begin(), hidden.end());
  s.push_back(out);
  return s;
}

namespace detail {
// Throws NotFinite naming what, the field and the first bad index unless all
// count values are finite. Builds the message only on failure, so a check
// of a good batch allocates nothing.
inline void check_finite(const float *data, std::size_t count, const char *what,
                         const char *field) {
  for (std::size_t i = 0; i < count; ++i)
    if (!std::isfinite(data[i]))
      throw NotFinite(std::string(what) + ": " + field + "[" +
                      std::to_string(i) + "] is not finite (" +
                      std::to_string(data[i]) + ")");
}
}  // namespace detail

/// Checks a batch against the setup: size in 1..max_batch, dimensions, the
/// pointers and, for full = true, every field a critic update reads; for
/// full = false only the observations (what an actor step reads). Throws
/// InvalidArgument or NotFinite with the field's name; allocates nothing
/// when the batch is good.
inline void check_batch(const vmfer_batch_t &b, int obs_dim, int action_dim,
                        int max_batch, bool full, const char *what) {
  if (b.size < 1)
    throw InvalidArgument(std::string(what) + ": batch size is 0");
  if (b.size > uint32_t(max_batch))
    throw InvalidArgument(
        std::string(what) + ": batch of " + std::to_string(b.size) +
        " exceeds the setup's max_batch_size " + std::to_string(max_batch));
  if (b.obs_dim != uint32_t(obs_dim) || b.action_dim != uint32_t(action_dim))
    throw InvalidArgument(std::string(what) +
                          ": batch dimensions do not match the setup");
  if (b.obs == nullptr)
    throw InvalidArgument(std::string(what) + ": batch obs is NULL");
  const std::size_t n = b.size;
  detail::check_finite(b.obs, n * obs_dim, what, "obs");
  if (!full) return;
  if (!(b.action && b.reward && b.next_obs && b.terminated))
    throw InvalidArgument(std::string(what) + ": batch has a NULL field");
  detail::check_finite(b.action, n * action_dim, what, "action");
  detail::check_finite(b.reward, n, what, "reward");
  detail::check_finite(b.next_obs, n * obs_dim, what, "next_obs");
  detail::check_finite(b.terminated, n, what, "terminated");
  if (b.weight) detail::check_finite(b.weight, n, what, "weight");
}

/// Draws m distinct indices of 0..k-1 into out (partial Fisher-Yates over
/// scratch, which holds k entries). m == k gives 0..k-1 in order without
/// drawing.
inline void random_subset(Rng &rng, uint32_t k, uint32_t m,
                          std::vector<uint32_t> &scratch, uint32_t *out) {
  for (uint32_t i = 0; i < k; ++i) scratch[i] = i;
  if (m >= k) {
    std::memcpy(out, scratch.data(), k * sizeof(uint32_t));
    return;
  }
  for (uint32_t i = 0; i < m; ++i) {
    const uint32_t j = i + uint32_t(rng.below(k - i));
    std::swap(scratch[i], scratch[j]);
    out[i] = scratch[i];
  }
}

class CriticEnsemble {
 public:
  struct TdStats {
    double loss = 0;    ///< sum over critics of L_k
    double mean_q = 0;  ///< mean of Q_k(s_i, a_i) over critics and samples
  };

  CriticEnsemble() = default;
  CriticEnsemble(int obs_dim, int action_dim, const std::vector<int> &hidden,
                 int num_critics, int max_batch, AdamConfig adam, Rng &rng)
      : obs_dim_(obs_dim), action_dim_(action_dim) {
    require(num_critics >= 1, "critic ensemble needs at least one critic");
    const auto sizes = layer_sizes(obs_dim + action_dim, hidden, 1);
    for (int k = 0; k < num_critics; ++k) {
      q_.emplace_back(sizes, max_batch, rng);
      q_target_.push_back(q_.back());
      opt_.emplace_back(q_.back().num_params(), adam);
    }
    ones_.assign(max_batch, 1.0f);
    dy_.assign(std::size_t(num_critics) * max_batch, 0.0f);
    abs_delta_.assign(std::size_t(num_critics) * max_batch, 0.0f);
    per_critic_.assign(num_critics, {});
  }

  /// The threads the critics are computed on (nullptr: the caller's only);
  /// not owned, must outlive this ensemble's calls.
  void set_workers(Workers *workers) { workers_ = workers; }
  /// Runs task(k) for every critic index k in 0..count-1, side by side on
  /// the workers when there are any.
  template <class Task>
  void each(int count, Task &&task) {
    if (workers_)
      workers_->run(count, task);
    else
      for (int k = 0; k < count; ++k) task(k);
  }

  int size() const { return int(q_.size()); }
  Mlp &critic(int k) { return q_[k]; }
  const Mlp &critic(int k) const { return q_[k]; }
  Mlp &target(int k) { return q_target_[k]; }

  /// Q_k(s, a) for n samples; value(k) holds the n results. split_over
  /// (nullptr: on the calling thread) spreads the pass over those workers
  /// (Mlp::forward); never from inside each().
  void forward(int k, const float *obs, const float *act, int n,
               Workers *split_over = nullptr) {
    fill_input(q_[k], obs, act, n);
    q_[k].forward(n, split_over);
  }
  const float *value(int k) const { return q_[k].output(); }

  /// Q_k(s_i, a_i) of every critic into out, K x n critic-major (k * n + i).
  /// Overwrites only the forward buffers, which every update recomputes.
  void values(const float *obs, const float *act, int n, float *out) {
    each(size(), [&](int k) {
      forward(k, obs, act, n);
      std::memcpy(out + std::size_t(k) * n, value(k), sizeof(float) * n);
    });
  }

  /// out_i = min_{k in subset} Q'_k(s_i, a_i), subset of m >= 1 indices.
  void target_min(const float *obs, const float *act, int n,
                  const uint32_t *subset, int m, float *out) {
    each(m, [&](int j) {
      Mlp &net = q_target_[subset[j]];
      fill_input(net, obs, act, n);
      net.forward(n);
    });
    for (int j = 0; j < m; ++j) {
      const float *q = q_target_[subset[j]].output();
      if (j == 0) {
        std::memcpy(out, q, sizeof(float) * n);
      } else {
        for (int i = 0; i < n; ++i) out[i] = std::min(out[i], q[i]);
      }
    }
  }

  /// out[k * n + i] = Q'_k(s_i, a_i) for every target k (K x n floats,
  /// critic-major), the input of ensemble_target().
  void target_values(const float *obs, const float *act, int n, float *out) {
    each(size(), [&](int k) {
      Mlp &net = q_target_[k];
      fill_input(net, obs, act, n);
      net.forward(n);
      std::memcpy(out + std::size_t(k) * n, net.output(), sizeof(float) * n);
    });
  }

  /// One Adam step of every critic on L_k = (1/n) sum_i w_i (Q_k - y_i)^2
  /// (w = nullptr: all ones). td_out (nullptr allowed): (1/K) sum_k |delta|.
  TdStats td_step(const float *obs, const float *act, const float *y,
                  const float *w, int n, float *td_out) {
    TdStats stats;
    const int K = size();
    const float inv_k = 1.0f / float(K);
    const float two_over_n = 2.0f / float(n);
    // Critic k on its own (side by side on the workers): its loss, its
    // gradient and its Adam step.
    each(K, [&](int k) {
      forward(k, obs, act, n);
      const float *q = q_[k].output();
      float *dy = dy_.data() + std::size_t(k) * n;
      float *abs_delta = abs_delta_.data() + std::size_t(k) * n;
      double loss = 0, sum_q = 0;
      for (int i = 0; i < n; ++i) {
        const float delta = q[i] - y[i];
        const float wi = w ? w[i] : 1.0f;
        loss += double(wi) * delta * delta;
        sum_q += q[i];
        dy[i] = two_over_n * wi * delta;  // dL_k/dQ_k,i
        abs_delta[i] = std::fabs(delta);
      }
      per_critic_[k] = {loss, sum_q};
      q_[k].backward(n, dy, /*param_grads=*/true);
      opt_[k].step(q_[k].params(), q_[k].grads());
    });
    // The sums over critics, in critic order.
    if (td_out) std::fill(td_out, td_out + n, 0.0f);
    for (int k = 0; k < K; ++k) {
      stats.loss += per_critic_[k].loss / n;
      stats.mean_q += per_critic_[k].sum_q / (double(n) * K);
      if (td_out) {
        const float *abs_delta = abs_delta_.data() + std::size_t(k) * n;
        for (int i = 0; i < n; ++i) td_out[i] += inv_k * abs_delta[i];
      }
    }
    return stats;
  }

  /// g_k = dQ_k/da (n x action_dim) at the inputs of the last forward(k).
  /// split_over as for forward().
  void action_gradient(int k, int n, float *out,
                       Workers *split_over = nullptr) {
    q_[k].backward(n, ones_.data(), /*param_grads=*/false, out, obs_dim_,
                   split_over);
  }

  void soft_update(float tau) {
    each(size(), [&](int k) { q_target_[k].soft_update_from(q_[k], tau); });
  }

  void save(StateWriter &w) const {
    w.value(uint32_t(q_.size()));
    for (int k = 0; k < size(); ++k) {
      q_[k].save(w);
      q_target_[k].save(w);
      opt_[k].save(w);
    }
  }
  void load(StateReader &r) {
    if (r.value<uint32_t>() != q_.size())
      throw IoError("state holds another number of critics");
    for (int k = 0; k < size(); ++k) {
      q_[k].load(r);
      q_target_[k].load(r);
      opt_[k].load(r);
    }
  }

 private:
  // The critic input [s; a]: n x (obs_dim + action_dim).
  void fill_input(Mlp &net, const float *obs, const float *act, int n) const {
    float *x = net.input();
    const int d = obs_dim_ + action_dim_;
    for (int i = 0; i < n; ++i) {
      std::memcpy(x + std::size_t(i) * d, obs + std::size_t(i) * obs_dim_,
                  sizeof(float) * obs_dim_);
      std::memcpy(x + std::size_t(i) * d + obs_dim_,
                  act + std::size_t(i) * action_dim_,
                  sizeof(float) * action_dim_);
    }
  }

  int obs_dim_ = 0, action_dim_ = 0;
  std::vector<Mlp> q_, q_target_;
  std::vector<Adam> opt_;
  std::vector<float> ones_;
  // Per critic, K x max_batch: dL_k/dQ_k and |Q_k - y| of the last td_step.
  std::vector<float> dy_, abs_delta_;
  struct Sums {
    double loss = 0, sum_q = 0;
  };
  std::vector<Sums> per_critic_;
  Workers *workers_ = nullptr;
};

}  // namespace vmfer::sdk::nn
