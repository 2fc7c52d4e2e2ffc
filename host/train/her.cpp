#include "train/her.hpp"

#include <algorithm>

#include "core/checkpoint.hpp"
#include "core/errors.hpp"

namespace vmfer::host {

namespace {
uint64_t splitmix(uint64_t &state) {
  uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
}  // namespace

Hindsight::Hindsight(uint64_t capacity, uint32_t obs_dim, uint32_t goal_dim,
                     double k, uint64_t seed)
    : capacity_(capacity),
      obs_dim_(obs_dim),
      goal_dim_(goal_dim),
      p_relabel_(1.0 - 1.0 / (1.0 + k)),
      rng_(seed),
      achieved_next_(capacity * goal_dim),
      episode_(capacity, ~uint64_t{0}) {}

double Hindsight::uniform() { return double(splitmix(rng_) >> 11) * 0x1.0p-53; }

void Hindsight::on_add(uint64_t slot, uint64_t episode,
                       const float *achieved_next) {
  // The ring overwrites the oldest slot; forget its episode if this was the
  // episode's newest transition (then the whole episode is gone).
  const uint64_t old = episode_[slot];
  if (old != ~uint64_t{0}) {
    auto it = last_slot_.find(old);
    if (it != last_slot_.end() && it->second == slot) last_slot_.erase(it);
  }
  episode_[slot] = episode;
  last_slot_[episode] = slot;
  std::copy_n(achieved_next, goal_dim_,
              achieved_next_.data() + slot * goal_dim_);
}

uint32_t Hindsight::relabel(BatchBuffers &b, uint32_t n, EnvHandle &env) {
  picked_.clear();
  ach_.resize(std::size_t(n) * goal_dim_);
  goal_.resize(std::size_t(n) * goal_dim_);
  for (uint32_t i = 0; i < n; ++i) {
    if (uniform() >= p_relabel_) continue;
    const uint64_t s = b.slot[i];
    const uint64_t last = last_slot_.at(episode_[s]);
    // Transitions of one episode occupy consecutive slots of the ring.
    const uint64_t later = (last + capacity_ - s) % capacity_;
    const uint64_t future =
        (s + uint64_t(uniform() * double(later + 1))) % capacity_;
    const float *g = achieved_next_.data() + future * goal_dim_;
    const std::size_t m = picked_.size();
    std::copy_n(achieved_next_.data() + s * goal_dim_, goal_dim_,
                ach_.data() + m * goal_dim_);
    std::copy_n(g, goal_dim_, goal_.data() + m * goal_dim_);
    const std::size_t row = std::size_t(i) * (obs_dim_ + goal_dim_) + obs_dim_;
    std::copy_n(g, goal_dim_, b.obs.data() + row);
    std::copy_n(g, goal_dim_, b.next_obs.data() + row);
    picked_.push_back(i);
  }
  if (picked_.empty()) return 0;
  const uint32_t m = uint32_t(picked_.size());
  reward_.resize(m);
  env.compute_reward(m, ach_.data(), goal_.data(), reward_.data());
  for (uint32_t j = 0; j < m; ++j) b.reward[picked_[j]] = reward_[j];
  return m;
}

void Hindsight::save(CheckpointWriter &out) const {
  StateOut s;
  s.put(capacity_);
  s.put(goal_dim_);
  s.put(rng_);
  s.put_vector(achieved_next_);
  s.put_vector(episode_);
  std::vector<std::pair<uint64_t, uint64_t>> last(last_slot_.begin(),
                                                  last_slot_.end());
  std::sort(last.begin(), last.end());
  s.put_vector(last);
  out.section("hindsight", s.bytes());
}

void Hindsight::load(const CheckpointReader &in) {
  const std::vector<uint8_t> bytes = in.read("hindsight");
  StateIn s(bytes, "hindsight");
  if (s.get<uint64_t>() != capacity_ || s.get<uint32_t>() != goal_dim_)
    throw ConfigError(in.path() +
                      ": the checkpoint's hindsight index has another shape");
  rng_ = s.get<uint64_t>();
  auto achieved = s.get_vector<float>();
  auto episode = s.get_vector<uint64_t>();
  const auto last = s.get_vector<std::pair<uint64_t, uint64_t>>();
  s.finish();
  if (achieved.size() != achieved_next_.size() ||
      episode.size() != episode_.size())
    throw ConfigError(in.path() + ": the hindsight section is damaged");
  achieved_next_ = std::move(achieved);
  episode_ = std::move(episode);
  last_slot_.clear();
  for (const auto &[e, slot] : last) last_slot_[e] = slot;
}

}  // namespace vmfer::host
