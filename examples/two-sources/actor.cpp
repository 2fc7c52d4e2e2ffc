// The actor's reduction of the critics in lower-mean (lower_mean.hpp): the
// mean of the L lowest critics of each sample, its weights and its
// gradient, from the critics' values and action gradients.
#include <algorithm>
#include <cstddef>

#include "lower_mean.hpp"

// S_i = the L critics of lowest Q_k(s_i, a_i); Q_pi = (1/L) sum_{k in S_i} Q_k
void LowerMean::actor_q(int n, float *q_pi, float *weights_out) {
  const int K = num_critics(), L = lowest_;
  const float inv_l = 1.0f / float(L);
  for (int i = 0; i < n; ++i) {
    auto q = [&](uint32_t k) { return critics_.value(int(k))[i]; };
    for (int k = 0; k < K; ++k) order_[k] = uint32_t(k);
    std::stable_sort(order_.begin(), order_.end(),
                     [&](uint32_t a, uint32_t b) { return q(a) < q(b); });
    float sum = 0.0f;
    for (int l = 0; l < L; ++l) {
      chosen_[std::size_t(i) * L + l] = order_[l];
      sum += q(order_[l]);
    }
    q_pi[i] = inv_l * sum;
  }
  if (!weights_out) return;  // w_ik = 1/L for k in S_i, else 0
  std::fill(weights_out, weights_out + std::size_t(n) * K, 0.0f);
  for (int i = 0; i < n; ++i)
    for (int l = 0; l < L; ++l)
      weights_out[std::size_t(i) * K + chosen_[std::size_t(i) * L + l]] = inv_l;
}

// dL_pi/da_i = -(1/(n L)) sum_{k in S_i} g_k(s_i); grads is K x n x A
void LowerMean::actor_q_gradient(int n, const float *grads, float *dl_da) {
  const int L = lowest_;
  const std::size_t per_critic = std::size_t(n) * act_dim_;
  const float c = -1.0f / (float(n) * float(L));
  for (int i = 0; i < n; ++i) {
    float *out = dl_da + std::size_t(i) * act_dim_;
    std::fill(out, out + act_dim_, 0.0f);
    for (int l = 0; l < L; ++l) {
      const float *g = grads + chosen_[std::size_t(i) * L + l] * per_critic +
                       std::size_t(i) * act_dim_;
      for (int j = 0; j < act_dim_; ++j) out[j] += c * g[j];
    }
  }
}
