#include "train/replay.hpp"

#include <algorithm>
#include <string>

#include "core/checkpoint.hpp"
#include "core/errors.hpp"

namespace vmfer::host {

BatchBuffers::BatchBuffers(uint32_t n, uint32_t od, uint32_t ad)
    : obs(std::size_t(n) * od),
      action(std::size_t(n) * ad),
      reward(n),
      next_obs(std::size_t(n) * od),
      terminated(n),
      weight(n),
      slot(n),
      generation(n),
      obs_dim(od),
      action_dim(ad) {}

vmfer_batch_t BatchBuffers::view(uint32_t n) const {
  vmfer_batch_t b{};
  b.size = n;
  b.obs_dim = obs_dim;
  b.action_dim = action_dim;
  b.obs = obs.data();
  b.action = action.data();
  b.reward = reward.data();
  b.next_obs = next_obs.data();
  b.terminated = terminated.data();
  b.weight = weight.data();
  b.slot = slot.data();
  return b;
}

Replay::Replay(uint64_t capacity, uint32_t obs_dim, uint32_t action_dim)
    : capacity_(capacity), obs_dim_(obs_dim), action_dim_(action_dim) {
  try {
    obs_.resize(capacity * obs_dim);
    action_.resize(capacity * action_dim);
    reward_.resize(capacity);
    next_obs_.resize(capacity * obs_dim);
    terminated_.resize(capacity);
    generation_.resize(capacity);
  } catch (const std::bad_alloc &) {
    const double bytes =
        double(capacity) * (2.0 * obs_dim + action_dim + 2) * 4.0 +
        double(capacity) * 8.0;
    throw RunError("replay: cannot allocate " + std::to_string(capacity) +
                   " transitions of " + std::to_string(obs_dim) +
                   " observation and " + std::to_string(action_dim) +
                   " action floats (" + std::to_string(bytes / 1e9) +
                   " GB); lower replay.capacity" +
                   (obs_dim > 100000 ? ", or check the environment's "
                                       "observation size"
                                     : ""));
  }
}

uint64_t Replay::add(const float *obs, const float *action, float reward,
                     const float *next_obs, bool terminated) {
  const uint64_t s = next_;
  std::copy_n(obs, obs_dim_, obs_.data() + s * obs_dim_);
  std::copy_n(action, action_dim_, action_.data() + s * action_dim_);
  reward_[s] = reward;
  std::copy_n(next_obs, obs_dim_, next_obs_.data() + s * obs_dim_);
  terminated_[s] = terminated ? 1.0f : 0.0f;
  ++generation_[s];
  next_ = (next_ + 1) % capacity_;
  size_ = std::min(size_ + 1, capacity_);
  return s;
}

void Replay::gather(uint32_t n, const uint64_t *slots, const float *weights,
                    BatchBuffers &out) const {
  for (uint32_t i = 0; i < n; ++i) {
    const uint64_t s = slots[i];
    if (s >= capacity_ || generation_[s] == 0)
      throw RunError("replay: a sampler drew slot " + std::to_string(s) +
                     ", which holds no transition");
    std::copy_n(obs_.data() + s * obs_dim_, obs_dim_,
                out.obs.data() + std::size_t(i) * obs_dim_);
    std::copy_n(action_.data() + s * action_dim_, action_dim_,
                out.action.data() + std::size_t(i) * action_dim_);
    out.reward[i] = reward_[s];
    std::copy_n(next_obs_.data() + s * obs_dim_, obs_dim_,
                out.next_obs.data() + std::size_t(i) * obs_dim_);
    out.terminated[i] = terminated_[s];
    out.weight[i] = weights[i];
    out.slot[i] = s;
    out.generation[i] = generation_[s];
  }
}

namespace {
struct ReplayHead {
  uint64_t capacity, next, size;
  uint32_t obs_dim, action_dim;
};
}  // namespace

void Replay::save(CheckpointWriter &out) const {
  const ReplayHead h{capacity_, next_, size_, obs_dim_, action_dim_};
  const uint64_t n = size_;
  const uint64_t bytes = sizeof h +
                         n * (2 * obs_dim_ + action_dim_ + 2) * sizeof(float) +
                         n * sizeof(uint64_t);
  out.begin("replay", bytes);
  out.write(&h, sizeof h);
  out.write(obs_.data(), n * obs_dim_ * sizeof(float));
  out.write(action_.data(), n * action_dim_ * sizeof(float));
  out.write(reward_.data(), n * sizeof(float));
  out.write(next_obs_.data(), n * obs_dim_ * sizeof(float));
  out.write(terminated_.data(), n * sizeof(float));
  out.write(generation_.data(), n * sizeof(uint64_t));
  out.end();
}

void Replay::load(const CheckpointReader &in) {
  ReplayHead h{};
  if (in.size("replay") < sizeof h)
    throw ConfigError(in.path() + ": the replay section is damaged");
  in.read_into("replay", 0, &h, sizeof h);
  if (h.capacity != capacity_ || h.obs_dim != obs_dim_ ||
      h.action_dim != action_dim_ || h.size > capacity_ ||
      h.next >= std::max<uint64_t>(capacity_, 1))
    throw ConfigError(in.path() + ": the checkpoint's replay (capacity " +
                      std::to_string(h.capacity) + ", observation " +
                      std::to_string(h.obs_dim) + ", action " +
                      std::to_string(h.action_dim) +
                      ") does not match this run's");
  const uint64_t n = h.size;
  const uint64_t bytes = sizeof h +
                         n * (2 * obs_dim_ + action_dim_ + 2) * sizeof(float) +
                         n * sizeof(uint64_t);
  if (in.size("replay") != bytes)
    throw ConfigError(in.path() + ": the replay section has the wrong size");
  uint64_t at = sizeof h;
  const auto part = [&](void *dst, uint64_t size) {
    in.read_into("replay", at, dst, size);
    at += size;
  };
  part(obs_.data(), n * obs_dim_ * sizeof(float));
  part(action_.data(), n * action_dim_ * sizeof(float));
  part(reward_.data(), n * sizeof(float));
  part(next_obs_.data(), n * obs_dim_ * sizeof(float));
  part(terminated_.data(), n * sizeof(float));
  part(generation_.data(), n * sizeof(uint64_t));
  next_ = h.next;
  size_ = h.size;
}

}  // namespace vmfer::host
