#include "core/instances.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string_view>

#include "core/errors.hpp"
#include "core/guard.hpp"
#include "core/streams.hpp"

namespace vmfer::host {

const char *status_name(int32_t status) { return vmfer_status_name(status); }

namespace {

std::string bounded(const char *s) {
  if (!s) return "(no message)";
  std::string out(s, strnlen(s, VMFER_ERROR_BUFFER_SIZE * 4));
  return out.empty() ? "(no message)" : out;
}

[[noreturn]] void fail(const Identity &who, const char *call, int32_t status,
                       const char *last_error) {
  throw RunError(who.name() + ": " + call + " failed (" + status_name(status) +
                 "): " + bounded(last_error));
}

/// Throws ConfigError naming every NULL required member.
void require_members(const Identity &who,
                     std::initializer_list<std::pair<const char *, bool>> m,
                     const std::function<void()> &destroy) {
  std::string missing;
  for (const auto &[name, present] : m)
    if (!present) missing += std::string(missing.empty() ? "" : ", ") + name;
  if (missing.empty()) return;
  if (destroy) destroy();
  throw ConfigError(who.name() + " (" + who.file +
                    "): create returned an instance with NULL required "
                    "function(s): " +
                    missing);
}

template <class Create>
void create_or_throw(const Identity &who, Create &&create) {
  const InCall in_call(who, "create");
  char error[VMFER_ERROR_BUFFER_SIZE] = {0};
  const int32_t status = create(error, static_cast<uint32_t>(sizeof error));
  error[sizeof error - 1] = '\0';
  if (status != VMFER_OK)
    throw ConfigError(who.name() + " could not be created (" +
                      status_name(status) +
                      "): " + (error[0] ? error : "(no message)"));
}

/// save() of any instance kind into memory.
template <class T>
std::vector<uint8_t> save_state(const Identity &who, const T *t) {
  const InCall in_call(who, "save");
  MemoryOStream out;
  const int32_t st = t->save(t, out.c());
  if (st == VMFER_ERROR_UNSUPPORTED)
    throw SaveUnsupported(who.name() + " cannot save its state (" +
                          bounded(t->last_error(t)) + ")");
  if (st != VMFER_OK) fail(who, "save", st, t->last_error(t));
  return out.bytes();
}

template <class T>
void load_state(const Identity &who, const T *t,
                const std::vector<uint8_t> &state) {
  const InCall in_call(who, "load");
  MemoryIStream in(state);
  const int32_t st = t->load(t, in.c());
  if (st != VMFER_OK)
    throw ConfigError(who.name() +
                      " refused the state saved in the "
                      "checkpoint (" +
                      status_name(st) + "): " + bounded(t->last_error(t)));
}

bool all_finite(const float *v, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}

}  // namespace

// --- environment ------------------------------------------------------------

EnvHandle::EnvHandle(const Plugin &p, const ResolvedParams &params,
                     Services &services)
    : who_{services.part(), p.id, p.library->path} {
  auto f = static_cast<const vmfer_env_factory_t *>(p.factory);
  create_or_throw(who_, [&](char *err, uint32_t size) {
    return f->create(f, p.id.c_str(), params.reader(), services.c(), &e_, err,
                     size);
  });
  if (!e_) throw ConfigError(who_.name() + ": create returned no instance");
  require_members(who_,
                  {{"spec", e_->spec},
                   {"last_error", e_->last_error},
                   {"reset", e_->reset},
                   {"step", e_->step},
                   {"get_extension", e_->get_extension},
                   {"save", e_->save},
                   {"load", e_->load},
                   {"destroy", e_->destroy}},
                  [&] {
                    if (e_->destroy) e_->destroy(e_);
                    e_ = nullptr;
                  });
  spec_ = e_->spec(e_);
  std::string bad;
  if (!spec_)
    bad = "spec() returned NULL";
  else if (spec_->obs_dim == 0 || spec_->action_dim == 0)
    bad = "obs_dim and action_dim must be >= 1";
  else if (spec_->max_episode_steps == 0)
    bad = "max_episode_steps must be >= 1";
  else if (!spec_->action_low || !spec_->action_high)
    bad = "action bounds are NULL";
  else {
    for (uint32_t i = 0; i < spec_->action_dim && bad.empty(); ++i)
      if (!std::isfinite(spec_->action_low[i]) ||
          !std::isfinite(spec_->action_high[i]) ||
          spec_->action_low[i] > spec_->action_high[i])
        bad = "action bound " + std::to_string(i) + " is not a finite interval";
  }
  if (bad.empty()) {
    goal_ = static_cast<const vmfer_env_goal_t *>(
        e_->get_extension(e_, VMFER_EXT_ENV_GOAL));
    if ((spec_->goal_dim > 0) != (goal_ != nullptr))
      bad = "goal_dim and the " VMFER_EXT_ENV_GOAL " extension disagree";
    else if (goal_ &&
             (!goal_->goals || !goal_->compute_reward || !goal_->is_success))
      bad = "the goal extension has a NULL function";
  }
  if (!bad.empty()) {
    e_->destroy(e_);
    e_ = nullptr;
    throw ConfigError(who_.name() + " (" + who_.file +
                      "): invalid spec: " + bad);
  }
}

EnvHandle::~EnvHandle() {
  const InCall in_call(who_, "destroy");
  if (e_) e_->destroy(e_);
}

void EnvHandle::check(int32_t status, const char *call) const {
  if (status != VMFER_OK) fail(who_, call, status, e_->last_error(e_));
}

void EnvHandle::reset(uint64_t seed, float *obs) {
  const InCall in_call(who_, "reset");
  check(e_->reset(e_, seed, obs), "reset");
  for (uint32_t i = 0; i < spec_->obs_dim; ++i)
    if (!std::isfinite(obs[i]))
      throw RunError(who_.name() +
                     ": reset returned a non-finite observation[" +
                     std::to_string(i) + "] = " + std::to_string(obs[i]));
}

vmfer_step_result_t EnvHandle::step(const float *action, float *obs) {
  const InCall in_call(who_, "step");
  vmfer_step_result_t r{};
  check(e_->step(e_, action, obs, &r), "step");
  return r;
}

void EnvHandle::goals(float *achieved, float *desired) {
  const InCall in_call(who_, "goals");
  check(goal_->goals(e_, achieved, desired), "goals");
}

void EnvHandle::compute_reward(uint32_t n, const float *achieved,
                               const float *desired, float *reward) {
  const InCall in_call(who_, "compute_reward");
  char err[VMFER_ERROR_BUFFER_SIZE] = "";
  const int32_t st =
      goal_->compute_reward(e_, n, achieved, desired, reward, err, sizeof err);
  if (st != VMFER_OK)
    throw RunError(who_.name() + ": compute_reward failed (" + status_name(st) +
                   ")" + (err[0] ? std::string(": ") + err : std::string()));
  if (!all_finite(reward, n))
    throw RunError(who_.name() +
                   ": compute_reward returned a non-finite reward");
}

void EnvHandle::is_success(uint32_t n, const float *achieved,
                           const float *desired, float *success) {
  const InCall in_call(who_, "is_success");
  char err[VMFER_ERROR_BUFFER_SIZE] = "";
  const int32_t st =
      goal_->is_success(e_, n, achieved, desired, success, err, sizeof err);
  if (st != VMFER_OK)
    throw RunError(who_.name() + ": is_success failed (" + status_name(st) +
                   ")" + (err[0] ? std::string(": ") + err : std::string()));
  for (uint32_t i = 0; i < n; ++i)
    if (!(success[i] >= 0.0f && success[i] <= 1.0f))
      throw RunError(who_.name() + ": is_success returned " +
                     std::to_string(success[i]) + ", not in [0, 1]");
}

std::vector<uint8_t> EnvHandle::save() const { return save_state(who_, e_); }
void EnvHandle::load(const std::vector<uint8_t> &b) { load_state(who_, e_, b); }

// --- algorithm --------------------------------------------------------------

AlgorithmHandle::AlgorithmHandle(const Plugin &p, const ResolvedParams &params,
                                 const vmfer_algorithm_setup_t &setup,
                                 Services &services)
    : who_{services.part(), p.id, p.library->path},
      action_dim_(setup.action_dim),
      low_(setup.action_low, setup.action_low + setup.action_dim),
      high_(setup.action_high, setup.action_high + setup.action_dim) {
  auto f = static_cast<const vmfer_algorithm_factory_t *>(p.factory);
  create_or_throw(who_, [&](char *err, uint32_t size) {
    return f->create(f, p.id.c_str(), &setup, params.reader(), services.c(),
                     &a_, err, size);
  });
  if (!a_) throw ConfigError(who_.name() + ": create returned no instance");
  require_members(who_,
                  {{"info", a_->info},
                   {"last_error", a_->last_error},
                   {"act", a_->act},
                   {"update_critic", a_->update_critic},
                   {"actor_update_due", a_->actor_update_due},
                   {"update_actor", a_->update_actor},
                   {"get_extension", a_->get_extension},
                   {"save", a_->save},
                   {"load", a_->load},
                   {"destroy", a_->destroy}},
                  [&] {
                    if (a_->destroy) a_->destroy(a_);
                    a_ = nullptr;
                  });
  info_ = a_->info(a_);
  std::string bad;
  if (!info_)
    bad = "info() returned NULL";
  else if (info_->num_critics == 0 || info_->critic_updates_per_step == 0)
    bad = "num_critics and critic_updates_per_step must be >= 1";
  if (bad.empty()) bad = find_feedback();
  if (!bad.empty()) {
    a_->destroy(a_);
    a_ = nullptr;
    throw ConfigError(who_.name() + " (" + who_.file + "): " + bad);
  }
}

std::string AlgorithmHandle::find_feedback() {
  fb_ = static_cast<const vmfer_algorithm_feedback_t *>(
      a_->get_extension(a_, VMFER_EXT_ALGORITHM_FEEDBACK));
  if (!fb_) return "";
  if (!fb_->source_count || !fb_->source || !fb_->compute || !fb_->update_actor)
    return "the feedback extension has a NULL function";
  const uint32_t count = fb_->source_count(a_);
  for (uint32_t i = 0; i < count; ++i) {
    const vmfer_feedback_source_t *src = fb_->source(a_, i);
    if (!src || !src->kind)
      return "feedback source " + std::to_string(i) + " is NULL";
    const std::string kind(src->kind, strnlen(src->kind, VMFER_ID_SIZE));
    if (kind.size() >= VMFER_ID_SIZE || !is_feature_id(kind))
      return "feedback source " + std::to_string(i) + " has the kind '" + kind +
             "', not an id of the form <namespace>.<name>/<n>";
    for (const auto &known : sources_)
      if (kind == known.kind)
        return "feedback kind " + kind + " is listed twice";
    const uint32_t K = info_->num_critics;
    if (kind == VMFER_FEEDBACK_ACTION_GRADIENTS) {
      const auto *sh =
          static_cast<const vmfer_feedback_action_gradients_shape_t *>(
              src->shape);
      if (!sh || sh->num_critics != K || sh->action_dim != action_dim_)
        return "the shape of " + kind +
               " is missing or differs from K = " + std::to_string(K) +
               " critics and the action size " + std::to_string(action_dim_);
    } else if (kind == VMFER_FEEDBACK_ACTOR_WEIGHTS) {
      const auto *sh =
          static_cast<const vmfer_feedback_actor_weights_shape_t *>(src->shape);
      if (!sh || sh->num_critics != K)
        return "the shape of " + kind +
               " is missing or differs from K = " + std::to_string(K) +
               " critics";
    } else if (kind == VMFER_FEEDBACK_ACTOR_ACTIONS) {
      const auto *sh =
          static_cast<const vmfer_feedback_actor_actions_shape_t *>(src->shape);
      if (!sh || sh->action_dim != action_dim_)
        return "the shape of " + kind +
               " is missing or differs from the action size " +
               std::to_string(action_dim_);
    } else if (kind == VMFER_FEEDBACK_TD_ERROR) {
      return "feedback kind " + kind + " is made by the host, not an algorithm";
    }
    sources_.push_back({kind, src->shape});
  }
  return "";
}

AlgorithmHandle::~AlgorithmHandle() {
  const InCall in_call(who_, "destroy");
  if (a_) a_->destroy(a_);
}

void AlgorithmHandle::check(int32_t status, const char *call) const {
  if (status != VMFER_OK) fail(who_, call, status, a_->last_error(a_));
}

void AlgorithmHandle::act(uint32_t n, const float *obs, bool deterministic,
                          float *action) {
  const InCall in_call(who_, "act");
  check(a_->act(a_, n, obs, deterministic ? 1 : 0, action), "act");
  for (uint32_t i = 0; i < n; ++i)
    for (uint32_t j = 0; j < action_dim_; ++j) {
      float &x = action[std::size_t(i) * action_dim_ + j];
      const float lo = low_[j], hi = high_[j];
      if (x >= lo && x <= hi) continue;
      const float slack_lo = kActionSlack * std::max(1.0f, std::fabs(lo));
      const float slack_hi = kActionSlack * std::max(1.0f, std::fabs(hi));
      if (std::isfinite(x) && x >= lo - slack_lo && x <= hi + slack_hi) {
        x = std::min(std::max(x, lo), hi);
        continue;
      }
      throw RunError(who_.name() + ": act returned action[" +
                     std::to_string(j) + "] = " + std::to_string(x) +
                     (std::isfinite(x)
                          ? ", outside the action box [" + std::to_string(lo) +
                                ", " + std::to_string(hi) + "]"
                          : " (not finite)") +
                     (n > 1 ? " for observation " + std::to_string(i) : ""));
    }
}
void AlgorithmHandle::update_critic(const vmfer_batch_t &b, float *td) {
  const InCall in_call(who_, "update_critic");
  check(a_->update_critic(a_, &b, td), "update_critic");
}
bool AlgorithmHandle::actor_update_due() {
  const InCall in_call(who_, "actor_update_due");
  int32_t due = 0;
  check(a_->actor_update_due(a_, &due), "actor_update_due");
  if (due != 0 && due != 1)
    throw RunError(who_.name() + ": actor_update_due wrote " +
                   std::to_string(due) + ", not 0 or 1");
  return due == 1;
}
void AlgorithmHandle::update_actor(const vmfer_batch_t &b) {
  const InCall in_call(who_, "update_actor");
  check(a_->update_actor(a_, &b), "update_actor");
}
void AlgorithmHandle::check_blocks(uint32_t n, uint32_t count,
                                   const char *const *kinds,
                                   const vmfer_feedback_block_t *blocks,
                                   const char *call) const {
  const uint32_t K = info_->num_critics;
  const std::string where = who_.name() + ": " + call;
  for (uint32_t j = 0; j < count; ++j) {
    const vmfer_feedback_block_t &b = blocks[j];
    if (!b.kind || !b.data || std::strcmp(b.kind, kinds[j]) != 0)
      throw RunError(where + " wrote block " + std::to_string(j) +
                     " without data or not of the kind asked for (" + kinds[j] +
                     ")");
    if (std::strcmp(b.kind, VMFER_FEEDBACK_ACTION_GRADIENTS) == 0) {
      const auto &g =
          *static_cast<const vmfer_feedback_action_gradients_t *>(b.data);
      if (g.num_critics != K || g.action_dim != action_dim_ || !g.gradients)
        throw RunError(where + " returned action gradients of another shape");
      const std::size_t per = std::size_t(n) * action_dim_;
      const std::size_t total = per * K;
      if (!all_finite(g.gradients, total)) {
        std::size_t at = 0;
        while (at < total && std::isfinite(g.gradients[at])) ++at;
        throw RunError(where +
                       " returned a non-finite action gradient (critic " +
                       std::to_string(at / per) + ", sample " +
                       std::to_string(at % per / action_dim_) + ")");
      }
    } else if (std::strcmp(b.kind, VMFER_FEEDBACK_ACTOR_WEIGHTS) == 0) {
      const auto &w =
          *static_cast<const vmfer_feedback_actor_weights_t *>(b.data);
      if (w.num_critics != K || !w.weights)
        throw RunError(where + " returned actor weights of another shape");
      for (uint32_t i = 0; i < n; ++i) {
        double sum = 0;
        for (uint32_t k = 0; k < K; ++k) {
          const float x = w.weights[std::size_t(i) * K + k];
          if (!(std::isfinite(x) && x >= 0.0f))
            throw RunError(where + " returned actor weight " +
                           std::to_string(x) + " for sample " +
                           std::to_string(i) + ", critic " + std::to_string(k));
          sum += x;
        }
        if (std::fabs(sum - 1.0) > 1e-4)
          throw RunError(where + " returned actor weights summing to " +
                         std::to_string(sum) + " for sample " +
                         std::to_string(i) + ", not 1");
      }
    } else if (std::strcmp(b.kind, VMFER_FEEDBACK_ACTOR_ACTIONS) == 0) {
      const auto &a =
          *static_cast<const vmfer_feedback_actor_actions_t *>(b.data);
      if (a.action_dim != action_dim_ || !a.actions)
        throw RunError(where + " returned actor actions of another shape");
      for (uint32_t i = 0; i < n; ++i)
        for (uint32_t j = 0; j < action_dim_; ++j) {
          const float x = a.actions[std::size_t(i) * action_dim_ + j];
          const float slack = kActionSlack * std::max({1.0f, std::fabs(low_[j]),
                                                       std::fabs(high_[j])});
          if (!(std::isfinite(x) && x >= low_[j] - slack &&
                x <= high_[j] + slack))
            throw RunError(where + " returned actor action[" +
                           std::to_string(j) + "] = " + std::to_string(x) +
                           " for sample " + std::to_string(i) +
                           ", not finite inside the action box");
        }
    }
  }
}

void AlgorithmHandle::feedback(const vmfer_batch_t &b, uint32_t count,
                               const char *const *kinds,
                               vmfer_feedback_block_t *blocks, bool train) {
  const char *call = train ? "update_actor (with feedback)" : "feedback";
  for (uint32_t j = 0; j < count; ++j) blocks[j] = {nullptr, nullptr};
  {
    const InCall in_call(who_, call);
    check(train ? fb_->update_actor(a_, &b, count, kinds, blocks)
                : fb_->compute(a_, &b, count, kinds, blocks),
          call);
  }
  check_blocks(b.size, count, kinds, blocks, call);
}

std::vector<uint8_t> AlgorithmHandle::save() const {
  return save_state(who_, a_);
}
void AlgorithmHandle::load(const std::vector<uint8_t> &b) {
  load_state(who_, a_, b);
}

// --- sampler ----------------------------------------------------------------

namespace {

/// "a, b" of a list of ids, "none" when empty.
std::string id_list(const std::vector<std::string> &ids) {
  std::string out;
  for (const std::string &id : ids) out += (out.empty() ? "" : ", ") + id;
  return out.empty() ? "none" : out;
}

/// A sampler declares its feedback twice: in the descriptor's needs and in
/// its info(). The host computes only what info() names, so a kind the
/// stream delivers that the needs list but info() does not would never
/// reach the sampler; "" when the two agree.
std::string check_sampler_needs(const vmfer_plugin_desc_t &d,
                                const vmfer_sampler_setup_t &setup,
                                const std::vector<std::string> &wanted) {
  std::vector<std::string> needs;
  for (uint32_t i = 0; i < d.need_count; ++i) needs.emplace_back(d.needs[i]);
  for (const std::string &need : needs) {
    if (!vmfer_feedback_source_find(setup.sources, setup.source_count,
                                    need.c_str()) ||
        std::find(wanted.begin(), wanted.end(), need) != wanted.end())
      continue;
    return "the descriptor's needs list feedback kind " + need +
           ", which info() does not consume, so the sampler would never "
           "receive it (descriptor needs: " +
           id_list(needs) + "; info() feedback: " + id_list(wanted) +
           "): name each kind it learns from in both";
  }
  return "";
}

}  // namespace

SamplerHandle::SamplerHandle(const Plugin &p, const ResolvedParams &params,
                             const vmfer_sampler_setup_t &setup,
                             Services &services, const std::string &part)
    : who_{part, p.id, p.library->path}, capacity_(setup.capacity) {
  auto f = static_cast<const vmfer_sampler_factory_t *>(p.factory);
  create_or_throw(who_, [&](char *err, uint32_t size) {
    return f->create(f, p.id.c_str(), &setup, params.reader(), services.c(),
                     &s_, err, size);
  });
  if (!s_) throw ConfigError(who_.name() + ": create returned no instance");
  require_members(who_,
                  {{"info", s_->info},
                   {"last_error", s_->last_error},
                   {"insert", s_->insert},
                   {"sample", s_->sample},
                   {"update", s_->update},
                   {"get_extension", s_->get_extension},
                   {"save", s_->save},
                   {"load", s_->load},
                   {"destroy", s_->destroy}},
                  [&] {
                    if (s_->destroy) s_->destroy(s_);
                    s_ = nullptr;
                  });
  info_ = s_->info(s_);
  std::string bad = info_ ? check_info(setup) : "info() returned NULL";
  if (bad.empty()) bad = check_sampler_needs(*p.desc, setup, wanted_);
  if (bad.empty()) {
    const auto *refresh = static_cast<const vmfer_sampler_refresh_t *>(
        s_->get_extension(s_, VMFER_EXT_SAMPLER_REFRESH));
    if (refresh) {
      batches_ = refresh->batches_per_draw ? refresh->batches_per_draw(s_) : 0;
      if (batches_ == 0)
        bad =
            "the refresh extension asks for 0 batches per draw (or has a "
            "NULL function)";
    }
  }
  if (!bad.empty()) {
    s_->destroy(s_);
    s_ = nullptr;
    throw ConfigError(who_.name() + " (" + who_.file + "): " + bad);
  }
}

std::string SamplerHandle::check_info(const vmfer_sampler_setup_t &setup) {
  // Plugin-owned, so the host checks what the header says it must hold (as
  // the loader checks the descriptor's reserved field).
  if (info_->reserved != 0)
    return "info() has reserved = " + std::to_string(info_->reserved) +
           ", which must be zero";
  if (info_->feedback_count > 0 && !info_->feedback)
    return "info() lists feedback kinds through a NULL pointer";
  for (uint32_t i = 0; i < info_->feedback_count; ++i) {
    const char *k = info_->feedback[i];
    if (!k) return "info() lists a NULL feedback kind";
    const std::string kind(k, strnlen(k, VMFER_ID_SIZE));
    if (!vmfer_feedback_source_find(setup.sources, setup.source_count,
                                    kind.c_str()))
      return "consumes feedback of kind " + kind +
             ", which this stream does not deliver";
    if (std::find(wanted_.begin(), wanted_.end(), kind) != wanted_.end())
      return "lists feedback kind " + kind + " twice";
    wanted_.push_back(kind);
  }
  return "";
}

SamplerHandle::~SamplerHandle() {
  const InCall in_call(who_, "destroy");
  if (s_) s_->destroy(s_);
}

void SamplerHandle::check(int32_t status, const char *call) const {
  if (status != VMFER_OK) fail(who_, call, status, s_->last_error(s_));
}

void SamplerHandle::insert(uint32_t n, const uint64_t *slot,
                           const uint64_t *generation) {
  const InCall in_call(who_, "insert");
  check(s_->insert(s_, n, slot, generation), "insert");
}

void SamplerHandle::sample(uint32_t n, double progress, uint64_t *slot,
                           float *weight) {
  const InCall in_call(who_, "sample");
  check(s_->sample(s_, n, progress, slot, weight), "sample");
  for (uint32_t i = 0; i < n; ++i) {
    if (slot[i] >= capacity_)
      throw RunError(
          who_.name() + ": sample returned slot " + std::to_string(slot[i]) +
          " outside the replay (capacity " + std::to_string(capacity_) + ")");
    if (!(weight[i] > 0.0f && weight[i] <= 1.0f))
      throw RunError(who_.name() + ": sample returned importance weight " +
                     std::to_string(weight[i]) + " outside (0, 1]");
  }
}

void SamplerHandle::update(const vmfer_feedback_t &feedback) {
  const InCall in_call(who_, "update");
  check(s_->update(s_, &feedback), "update");
}

std::vector<uint8_t> SamplerHandle::save() const {
  return save_state(who_, s_);
}
void SamplerHandle::load(const std::vector<uint8_t> &b) {
  load_state(who_, s_, b);
}

}  // namespace vmfer::host
