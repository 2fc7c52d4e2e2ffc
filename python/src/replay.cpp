// vmfer._Replay: transitions in a ring of `capacity` slots (structure of
// arrays, float32, allocated once, as host/train/replay.cpp holds them,
// with truncation kept beside termination), a critic stream and, unless
// the actor reuses the critic batch ("same"), an actor stream, as
// host/train/run.cpp sets them up.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "arrays.hpp"
#include "core/errors.hpp"
#include "core/seeds.hpp"
#include "feedback.hpp"
#include "plugins.hpp"
#include "state.hpp"
#include "stream.hpp"

namespace vmfer::py {

namespace {

const char *const kReplayTag = "vmfer.python.replay/1";

class ReplayCore {
 public:
  ReplayCore(uint64_t capacity, uint32_t obs_dim, uint32_t action_dim,
             const std::string &critic, const std::string &actor, uint64_t seed,
             uint32_t batch_size, uint32_t num_critics,
             const pyb::dict &critic_params, const pyb::dict &actor_params,
             const std::vector<std::string> &paths)
      : capacity_(capacity), od_(obs_dim), ad_(action_dim) {
    if (capacity < 1) throw pyb::value_error("capacity must be at least 1");
    if (obs_dim < 1 || action_dim < 1)
      throw pyb::value_error("obs_dim and action_dim must be at least 1");
    if (batch_size < 1) throw pyb::value_error("batch_size must be at least 1");
    const bool same = actor == "same";
    if (same && !actor_params.empty())
      throw host::ConfigError(
          "actor_params: [actor_sampler] '" +
          std::string(pyb::str(actor_params.begin()->first)) +
          "' has no meaning with plugin = \"same\" (the actor reuses the "
          "critic batch)");
    // Critic stream: TD errors, and the algorithm's kinds when the actor
    // trains on the critic batch; actor stream: the algorithm's kinds.
    StreamSetup cs;
    cs.capacity = capacity;
    cs.batch_size = batch_size;
    cs.seed = host::derive(seed, host::kCriticSampler);
    cs.num_critics = same ? num_critics : 0;
    cs.action_dim = same && num_critics ? action_dim : 0;
    const host::Plugin &cp =
        find_sampler(critic, paths, "critic_sampler", false);
    critic_ = std::make_unique<Stream>(
        cp, resolve_kwargs(cp, critic_params, "critic_sampler"), cs,
        "critic_sampler");
    if (!same) {
      StreamSetup as = cs;
      as.td_errors = false;
      as.seed = host::derive(seed, host::kActorSampler);
      as.num_critics = num_critics;
      as.action_dim = num_critics ? action_dim : 0;
      const host::Plugin &ap =
          find_sampler(actor, paths, "actor_sampler", true);
      actor_ = std::make_unique<Stream>(
          ap, resolve_kwargs(ap, actor_params, "actor_sampler"), as,
          "actor_sampler");
    }
    allocate();
  }

  void allocate() {
    try {
      obs_.assign(capacity_ * od_, 0.0f);
      action_.assign(capacity_ * ad_, 0.0f);
      reward_.assign(capacity_, 0.0f);
      next_obs_.assign(capacity_ * od_, 0.0f);
      terminated_.assign(capacity_, 0.0f);
      truncated_.assign(capacity_, 0.0f);
      generation_.assign(capacity_, 0);
    } catch (const std::bad_alloc &) {
      throw host::RunError(
          "replay: cannot allocate " + std::to_string(capacity_) +
          " transitions of " + std::to_string(od_) + " observation and " +
          std::to_string(ad_) + " action floats; lower the capacity");
    }
  }

  void check_open() const {
    if (!critic_) throw host::RunError("the replay buffer is closed");
  }
  Stream &stream(int which) const {
    check_open();
    if (which == 0) return *critic_;
    if (!actor_)
      throw pyb::value_error(
          "actor_sampler is \"same\": the actor trains on the critic batch "
          "(sample() and update the critic batch)");
    return *actor_;
  }

  pyb::object add(pyb::handle obs, pyb::handle action, pyb::handle reward,
                  pyb::handle next_obs, pyb::handle terminated,
                  pyb::handle truncated);
  pyb::tuple sample(int which, pyb::handle n_obj, double progress);
  void update(int which, pyb::handle slots, pyb::handle generations,
              pyb::handle td, pyb::handle grads, pyb::handle weights,
              pyb::handle actions) {
    update_from_python(stream(which), generation_, slots, generations, td,
                       grads, weights, actions);
  }
  pyb::dict metrics(bool flush) {
    check_open();
    pyb::dict out;
    for (Stream *s : {critic_.get(), actor_.get()})
      if (s)
        for (const auto &[name, value] : s->metrics(flush))
          out[pyb::str(name)] = value;
    return out;
  }
  pyb::bytes save() const;
  void load(pyb::handle state);
  void close() {
    actor_.reset();
    critic_.reset();
  }

  uint64_t capacity_;
  uint32_t od_, ad_;
  uint64_t next_ = 0, size_ = 0;
  std::vector<float> obs_, action_, reward_, next_obs_, terminated_, truncated_;
  std::vector<uint64_t> generation_;
  std::unique_ptr<Stream> critic_, actor_;
};

pyb::object ReplayCore::add(pyb::handle obs, pyb::handle action,
                            pyb::handle reward, pyb::handle next_obs,
                            pyb::handle terminated, pyb::handle truncated) {
  check_open();
  // One transition (obs of shape (obs_dim,)) or m of them ((m, obs_dim)).
  const Input o(obs, "obs", Elem::Float32);
  const bool one = o.ndim() == 1;
  if (!one) o.expect({-1, od_}, "(m, obs_dim)");
  if (one) o.expect({od_}, "(obs_dim,)");
  const uint64_t m = one ? 1 : o.dim(0);
  const int64_t M = int64_t(m);
  const auto rows = [&](pyb::handle h, const char *name, int64_t width,
                        const char *what, const char *what1,
                        Elem elem = Elem::Float32) {
    auto in = std::make_unique<Input>(h, name, elem);
    if (one && width > 0) in->expect({width}, what1);
    if (one && width == 0) in->expect({}, what1);
    if (!one && width > 0) in->expect({M, width}, what);
    if (!one && width == 0) in->expect({M}, what);
    return in;
  };
  const auto a =
      rows(action, "action", ad_, "(m, action_dim)", "(action_dim,)");
  const auto r = rows(reward, "reward", 0, "(m,)", "()");
  const auto no = rows(next_obs, "next_obs", od_, "(m, obs_dim)", "(obs_dim,)");
  const auto te = rows(terminated, "terminated", 0, "(m,)", "()", Elem::Flag);
  const auto tr = rows(truncated, "truncated", 0, "(m,)", "()", Elem::Flag);
  for (const Input *in : {&o, static_cast<const Input *>(a.get()),
                          static_cast<const Input *>(r.get()),
                          static_cast<const Input *>(no.get())})
    for (uint64_t j = 0; j < in->size(); ++j)
      if (!std::isfinite(in->floats()[j]))
        throw pyb::value_error("add: a non-finite value in the transition (" +
                               std::to_string(in->floats()[j]) + ")");
  void *slot_p = nullptr;
  pyb::object slots = new_array({Py_ssize_t(m)}, "uint64", &slot_p);
  auto *slot = static_cast<uint64_t *>(slot_p);
  std::vector<uint64_t> gens(m);
  for (uint64_t i = 0; i < m; ++i) {
    const uint64_t s = (next_ + i) % capacity_;
    slot[i] = s;
    gens[i] = generation_[s] + 1;
  }
  // The samplers first: a refusal leaves the storage as it was.
  for (uint64_t first = 0; first < m; first += UINT32_MAX) {
    const uint32_t k = uint32_t(std::min<uint64_t>(m - first, UINT32_MAX));
    critic_->insert(k, slot + first, gens.data() + first);
    if (actor_) actor_->insert(k, slot + first, gens.data() + first);
  }
  for (uint64_t i = 0; i < m; ++i) {
    const uint64_t s = slot[i];
    std::copy_n(o.floats() + i * od_, od_, obs_.data() + s * od_);
    std::copy_n(a->floats() + i * ad_, ad_, action_.data() + s * ad_);
    reward_[s] = r->floats()[i];
    std::copy_n(no->floats() + i * od_, od_, next_obs_.data() + s * od_);
    terminated_[s] = te->flags()[i];
    truncated_[s] = tr->flags()[i];
    generation_[s] = gens[i];
  }
  next_ = (next_ + m) % capacity_;
  size_ = std::min(size_ + m, capacity_);
  return slots;
}

pyb::tuple ReplayCore::sample(int which, pyb::handle n_obj, double progress) {
  Stream &s = stream(which);
  const uint32_t n = batch_count(s, n_obj, "sample");
  void *p[9];
  pyb::object o = new_array({n, od_}, "float32", &p[0]);
  pyb::object a = new_array({n, ad_}, "float32", &p[1]);
  pyb::object r = new_array({n}, "float32", &p[2]);
  pyb::object no = new_array({n, od_}, "float32", &p[3]);
  pyb::object te = new_array({n}, "float32", &p[4]);
  pyb::object tr = new_array({n}, "float32", &p[5]);
  pyb::object w = new_array({n}, "float32", &p[6]);
  pyb::object sl = new_array({n}, "uint64", &p[7]);
  pyb::object g = new_array({n}, "uint64", &p[8]);
  auto *slot = static_cast<uint64_t *>(p[7]);
  s.sample(n, progress, slot, static_cast<float *>(p[6]));
  for (uint32_t i = 0; i < n; ++i) {
    const uint64_t k = slot[i];
    if (generation_[k] == 0)
      throw host::RunError("replay: a sampler drew slot " + std::to_string(k) +
                           ", which holds no transition");
    std::copy_n(obs_.data() + k * od_, od_,
                static_cast<float *>(p[0]) + i * od_);
    std::copy_n(action_.data() + k * ad_, ad_,
                static_cast<float *>(p[1]) + i * ad_);
    static_cast<float *>(p[2])[i] = reward_[k];
    std::copy_n(next_obs_.data() + k * od_, od_,
                static_cast<float *>(p[3]) + i * od_);
    static_cast<float *>(p[4])[i] = terminated_[k];
    static_cast<float *>(p[5])[i] = truncated_[k];
    static_cast<uint64_t *>(p[8])[i] = generation_[k];
  }
  return pyb::make_tuple(o, a, r, no, te, tr, w, sl, g);
}

pyb::bytes ReplayCore::save() const {
  check_open();
  StateWriter w(kReplayTag);
  w.put(capacity_);
  w.put(od_);
  w.put(ad_);
  w.put(next_);
  w.put(size_);
  const uint64_t n = size_;
  w.raw(obs_.data(), n * od_ * sizeof(float));
  w.raw(action_.data(), n * ad_ * sizeof(float));
  w.raw(reward_.data(), n * sizeof(float));
  w.raw(next_obs_.data(), n * od_ * sizeof(float));
  w.raw(terminated_.data(), n * sizeof(float));
  w.raw(truncated_.data(), n * sizeof(float));
  w.raw(generation_.data(), n * sizeof(uint64_t));
  w.text(critic_->id());
  w.blob(critic_->save());
  w.text(actor_ ? actor_->id() : "same");
  if (actor_) w.blob(actor_->save());
  return to_bytes(w.bytes);
}

void ReplayCore::load(pyb::handle state) {
  check_open();
  const std::vector<uint8_t> bytes = from_bytes(state, "load");
  StateReader r(bytes, kReplayTag, "replay: load");
  const auto cap = r.get<uint64_t>();
  const auto od = r.get<uint32_t>(), ad = r.get<uint32_t>();
  const auto next = r.get<uint64_t>(), size = r.get<uint64_t>();
  if (cap != capacity_ || od != od_ || ad != ad_ || size > cap || next >= cap)
    throw host::ConfigError("replay: load: the state's replay (capacity " +
                            std::to_string(cap) + ", observation " +
                            std::to_string(od) + ", action " +
                            std::to_string(ad) + ") does not match this one's");
  // Read everything before changing anything.
  std::vector<float> o(size * od), a(size * ad), rw(size), no(size * od),
      te(size), tr(size);
  std::vector<uint64_t> g(size);
  r.raw(o.data(), o.size() * sizeof(float));
  r.raw(a.data(), a.size() * sizeof(float));
  r.raw(rw.data(), rw.size() * sizeof(float));
  r.raw(no.data(), no.size() * sizeof(float));
  r.raw(te.data(), te.size() * sizeof(float));
  r.raw(tr.data(), tr.size() * sizeof(float));
  r.raw(g.data(), g.size() * sizeof(uint64_t));
  const std::string cid = r.text();
  const std::vector<uint8_t> cblob = r.blob();
  const std::string aid = r.text();
  std::vector<uint8_t> ablob;
  if (aid != "same") ablob = r.blob();
  r.finish();
  if (cid != critic_->id() || aid != (actor_ ? actor_->id() : "same"))
    throw host::ConfigError(
        "replay: load: the state was saved with samplers '" + cid + "' and '" +
        aid + "', not '" + critic_->id() + "' and '" +
        (actor_ ? actor_->id() : "same") + "'");
  // A refusal of the actor's state after the critic's was taken would
  // leave them apart: the critic's old state is put back.
  const std::vector<uint8_t> critic_before = critic_->save();
  critic_->load(cblob);
  if (actor_) {
    try {
      actor_->load(ablob);
    } catch (...) {
      critic_->load(critic_before);
      throw;
    }
  }
  std::copy(o.begin(), o.end(), obs_.begin());
  std::copy(a.begin(), a.end(), action_.begin());
  std::copy(rw.begin(), rw.end(), reward_.begin());
  std::copy(no.begin(), no.end(), next_obs_.begin());
  std::copy(te.begin(), te.end(), terminated_.begin());
  std::copy(tr.begin(), tr.end(), truncated_.begin());
  std::fill(generation_.begin(), generation_.end(), 0);
  std::copy(g.begin(), g.end(), generation_.begin());
  next_ = next;
  size_ = size;
}

}  // namespace

void bind_replay(pyb::module_ &m) {
  pyb::class_<ReplayCore>(m, "_Replay")
      .def(pyb::init<uint64_t, uint32_t, uint32_t, const std::string &,
                     const std::string &, uint64_t, uint32_t, uint32_t,
                     const pyb::dict &, const pyb::dict &,
                     const std::vector<std::string> &>())
      .def("add", &ReplayCore::add)
      .def("sample", &ReplayCore::sample)
      .def("update", &ReplayCore::update)
      .def("metrics", &ReplayCore::metrics)
      .def("save", &ReplayCore::save)
      .def("load", &ReplayCore::load)
      .def("close", &ReplayCore::close)
      .def_property_readonly("closed",
                             [](const ReplayCore &c) { return !c.critic_; })
      .def_property_readonly("size",
                             [](const ReplayCore &c) { return c.size_; })
      .def("feedback", [](const ReplayCore &c,
                          int which) { return c.stream(which).wanted(); })
      .def("batches_per_draw", [](const ReplayCore &c, int which) {
        return c.stream(which).batches_per_draw();
      });
}

}  // namespace vmfer::py
