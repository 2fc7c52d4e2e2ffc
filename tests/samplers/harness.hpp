// tests/samplers/harness.hpp -- drives sampler plugins through their C
// tables, as the host does: dlopen the built library, create an instance
// with parameters resolved from the plugin's own schema (defaults plus
// overrides), a host that records metrics, and in-memory state streams.
// Used by the sampler tests and the sampler benchmark.
#pragma once

#include <dlfcn.h>

#include <cstdint>
#include <cstring>
#include <deque>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <vmfer/vmfer.h>

namespace vmfer_test {

/// Path of a built plugin library, e.g. plugin_path("per").
inline std::string plugin_path(const std::string &name) {
  return std::string(VMFER_PLUGIN_DIR) + "/vmfer-" + name + ".so";
}

/// Path of the built library that offers sampler `id` (per and per-rank in
/// vmfer-per.so, the vMF samplers in vmfer-vmf.so, uniform in its own).
inline std::string sampler_library(const std::string &id) {
  return plugin_path(id == "per-rank"          ? "per"
                     : id.rfind("vmf", 0) == 0 ? "vmf"
                                               : id);
}

/// A loaded plugin library (dlopen + init; deinit + dlclose at the end).
class Library {
 public:
  explicit Library(const std::string &path) {
    handle_ = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle_) throw std::runtime_error("dlopen failed: " + path);
    entry_ = static_cast<const vmfer_entry_t *>(dlsym(handle_, "vmfer_entry"));
    if (!entry_) throw std::runtime_error("no vmfer_entry in " + path);
    char err[VMFER_ERROR_BUFFER_SIZE] = {0};
    if (entry_->init(path.c_str(), err, sizeof err) != VMFER_OK)
      throw std::runtime_error(std::string("init failed: ") + err);
    factory_ = static_cast<const vmfer_sampler_factory_t *>(
        entry_->get_factory(VMFER_SAMPLER_FACTORY_ID));
    if (!factory_) throw std::runtime_error("no sampler factory in " + path);
  }
  ~Library() {
    entry_->deinit();
    dlclose(handle_);
  }
  Library(const Library &) = delete;
  Library &operator=(const Library &) = delete;

  const vmfer_sampler_factory_t *factory() const { return factory_; }
  const vmfer_plugin_desc_t *descriptor(const std::string &id) const {
    for (uint32_t i = 0; i < factory_->count(factory_); ++i) {
      const vmfer_plugin_desc_t *d = factory_->descriptor(factory_, i);
      if (id == d->id) return d;
    }
    return nullptr;
  }

 private:
  void *handle_ = nullptr;
  const vmfer_entry_t *entry_ = nullptr;
  const vmfer_sampler_factory_t *factory_ = nullptr;
};

/// A host that keeps every metric value reported.
struct RecordingHost {
  vmfer_host_t c{};
  std::map<std::string, std::vector<double>> metrics;

  RecordingHost() {
    c.abi_version = VMFER_ABI_VERSION_INIT;
    c.host_data = this;
    c.log = [](const vmfer_host_t *, int32_t, const char *) {};
    c.metric = [](const vmfer_host_t *h, const char *name, double v) {
      static_cast<RecordingHost *>(h->host_data)->metrics[name].push_back(v);
    };
    c.get_extension = [](const vmfer_host_t *, const char *) -> const void * {
      return nullptr;
    };
  }
  /// The last value reported under name (throws when none).
  double last(const std::string &name) const {
    auto it = metrics.find(name);
    if (it == metrics.end() || it->second.empty())
      throw std::runtime_error("metric not reported: " + name);
    return it->second.back();
  }
};

/// Parameter values: a plugin's schema defaults, overridden by name.
/// Values are written as numbers (bool/int/float) or strings.
struct Overrides {
  std::map<std::string, double> numbers;
  std::map<std::string, std::string> strings;
};

/// vmfer_params_t over a descriptor and overrides.
class ParamReader {
 public:
  ParamReader(const vmfer_plugin_desc_t *desc, Overrides o)
      : desc_(desc), o_(std::move(o)) {
    c_.ctx = this;
    c_.get_bool = [](const vmfer_params_t *p, const char *n, int32_t *out) {
      const auto *self = static_cast<const ParamReader *>(p->ctx);
      const vmfer_param_desc_t *d = self->find(n, VMFER_PARAM_BOOL);
      if (!d) return VMFER_ERROR_INVALID_ARGUMENT;
      auto it = self->o_.numbers.find(n);
      *out = it != self->o_.numbers.end()
                 ? (it->second != 0)
                 : static_cast<int32_t>(d->default_int);
      return VMFER_OK;
    };
    c_.get_int = [](const vmfer_params_t *p, const char *n, int64_t *out) {
      const auto *self = static_cast<const ParamReader *>(p->ctx);
      const vmfer_param_desc_t *d = self->find(n, VMFER_PARAM_INT);
      if (!d) return VMFER_ERROR_INVALID_ARGUMENT;
      auto it = self->o_.numbers.find(n);
      *out = it != self->o_.numbers.end() ? static_cast<int64_t>(it->second)
                                          : d->default_int;
      return VMFER_OK;
    };
    c_.get_float = [](const vmfer_params_t *p, const char *n, double *out) {
      const auto *self = static_cast<const ParamReader *>(p->ctx);
      const vmfer_param_desc_t *d = self->find(n, VMFER_PARAM_FLOAT);
      if (!d) return VMFER_ERROR_INVALID_ARGUMENT;
      auto it = self->o_.numbers.find(n);
      *out = it != self->o_.numbers.end() ? it->second : d->default_float;
      return VMFER_OK;
    };
    c_.get_string = [](const vmfer_params_t *p, const char *n,
                       const char **out) {
      const auto *self = static_cast<const ParamReader *>(p->ctx);
      const vmfer_param_desc_t *d = self->find(n, VMFER_PARAM_STRING);
      if (!d) d = self->find(n, VMFER_PARAM_CHOICE);
      if (!d) return VMFER_ERROR_INVALID_ARGUMENT;
      auto it = self->o_.strings.find(n);
      *out =
          it != self->o_.strings.end() ? it->second.c_str() : d->default_string;
      return VMFER_OK;
    };
  }
  const vmfer_params_t *raw() const { return &c_; }

 private:
  const vmfer_param_desc_t *find(const char *name, int32_t type) const {
    for (uint32_t i = 0; i < desc_->param_count; ++i)
      if (std::strcmp(desc_->params[i].name, name) == 0 &&
          desc_->params[i].type == type)
        return &desc_->params[i];
    return nullptr;
  }
  const vmfer_plugin_desc_t *desc_;
  Overrides o_;
  vmfer_params_t c_{};
};

/// A sampler instance, destroyed at scope exit.
class Sampler {
 public:
  Sampler(const vmfer_sampler_t *s, std::unique_ptr<RecordingHost> host)
      : s_(s), host_(std::move(host)) {}
  ~Sampler() {
    if (s_) s_->destroy(s_);
  }
  Sampler(const Sampler &) = delete;
  Sampler &operator=(const Sampler &) = delete;

  const vmfer_sampler_info_t &info() const { return *s_->info(s_); }
  /// The kinds info() lists.
  std::vector<std::string> feedback() const {
    std::vector<std::string> out;
    for (uint32_t i = 0; i < info().feedback_count; ++i)
      out.push_back(info().feedback[i]);
    return out;
  }
  /// Batches per actor update: the refresh extension's, 1 without it.
  uint32_t batches_per_draw() const {
    const auto *r = static_cast<const vmfer_sampler_refresh_t *>(
        s_->get_extension(s_, VMFER_EXT_SAMPLER_REFRESH));
    return r ? r->batches_per_draw(s_) : 1;
  }
  std::string error() const { return s_->last_error(s_); }
  RecordingHost &host() { return *host_; }

  int32_t insert(const std::vector<uint64_t> &slot,
                 const std::vector<uint64_t> &gen) {
    return s_->insert(s_, static_cast<uint32_t>(slot.size()), slot.data(),
                      gen.data());
  }
  int32_t sample(uint32_t n, double progress, uint64_t *slot, float *w) {
    return s_->sample(s_, n, progress, slot, w);
  }
  int32_t update(const vmfer_feedback_t &fb) { return s_->update(s_, &fb); }

  /// Saves the state into a byte string (throws on failure).
  std::string save() const {
    std::string blob;
    vmfer_ostream_t out{
        &blob,
        [](const vmfer_ostream_t *o, const void *b, uint64_t n) -> int64_t {
          static_cast<std::string *>(o->ctx)->append(
              static_cast<const char *>(b), n);
          return static_cast<int64_t>(n);
        }};
    if (s_->save(s_, &out) != VMFER_OK)
      throw std::runtime_error("save failed: " + error());
    return blob;
  }
  /// Loads a byte string; returns the status.
  int32_t load(const std::string &blob) {
    struct Cursor {
      const std::string *blob;
      std::size_t pos;
    } cur{&blob, 0};
    vmfer_istream_t in{
        &cur, [](const vmfer_istream_t *i, void *b, uint64_t n) -> int64_t {
          auto *c = static_cast<Cursor *>(i->ctx);
          const std::size_t left = c->blob->size() - c->pos;
          const std::size_t k = n < left ? n : left;
          std::memcpy(b, c->blob->data() + c->pos, k);
          c->pos += k;
          return static_cast<int64_t>(k);
        }};
    return s_->load(s_, &in);
  }

 private:
  const vmfer_sampler_t *s_;
  std::unique_ptr<RecordingHost> host_;
};

/// Which feedback sources a test setup offers (bit flags).
enum SourceKinds : uint32_t {
  kTdErrors = 1,
  kActionGradients = 2,
  kActorWeights = 4,
  kAllKinds = 7
};

/// The default setup of the tests: capacity, and a stream that delivers TD
/// errors and the action gradients and actor weights of K critics with
/// action size d (or the kinds in `kinds`). The sources live until the
/// process ends.
inline vmfer_sampler_setup_t make_setup(uint64_t capacity, uint32_t k = 2,
                                        uint32_t d = 2,
                                        uint32_t max_batch = 256,
                                        uint64_t seed = 1,
                                        uint32_t kinds = kAllKinds) {
  struct Sources {
    vmfer_feedback_action_gradients_shape_t grad;
    vmfer_feedback_actor_weights_shape_t weight;
    std::vector<vmfer_feedback_source_t> list;
  };
  static std::deque<Sources> pool;
  Sources &src = pool.emplace_back();
  src.grad = {k, d};
  src.weight = {k, 0};
  if (kinds & kTdErrors) src.list.push_back({VMFER_FEEDBACK_TD_ERROR, nullptr});
  if (kinds & kActionGradients)
    src.list.push_back({VMFER_FEEDBACK_ACTION_GRADIENTS, &src.grad});
  if (kinds & kActorWeights)
    src.list.push_back({VMFER_FEEDBACK_ACTOR_WEIGHTS, &src.weight});
  vmfer_sampler_setup_t s{};
  s.capacity = capacity;
  s.max_batch_size = max_batch;
  s.source_count = static_cast<uint32_t>(src.list.size());
  s.sources = src.list.empty() ? nullptr : src.list.data();
  s.seed = seed;
  return s;
}

/// Creates plugin `id`; on failure returns nullptr and writes *error.
inline std::unique_ptr<Sampler> create(const Library &lib,
                                       const std::string &id,
                                       const vmfer_sampler_setup_t &setup,
                                       Overrides o = {},
                                       std::string *error = nullptr,
                                       int32_t *status = nullptr) {
  const vmfer_plugin_desc_t *desc = lib.descriptor(id);
  if (!desc) throw std::runtime_error("library lacks plugin " + id);
  ParamReader params(desc, std::move(o));
  auto host = std::make_unique<RecordingHost>();
  const vmfer_sampler_t *s = nullptr;
  char err[VMFER_ERROR_BUFFER_SIZE] = {0};
  const int32_t st =
      lib.factory()->create(lib.factory(), id.c_str(), &setup, params.raw(),
                            &host->c, &s, err, sizeof err);
  if (status) *status = st;
  if (error) *error = err;
  if (st != VMFER_OK) return nullptr;
  return std::make_unique<Sampler>(s, std::move(host));
}

/// Feedback with TD errors for the given slots and generations. The
/// returned feedback points into this object.
struct TdFeedback {
  std::vector<uint64_t> slot, gen;
  std::vector<float> td;
  mutable vmfer_feedback_td_error_t block{};
  mutable vmfer_feedback_block_t blocks[1]{};
  vmfer_feedback_t fb() const {
    block = {td.data()};
    blocks[0] = {VMFER_FEEDBACK_TD_ERROR, &block};
    vmfer_feedback_t f{};
    f.size = static_cast<uint32_t>(slot.size());
    f.block_count = 1;
    f.slot = slot.data();
    f.generation = gen.data();
    f.blocks = blocks;
    return f;
  }
};

/// Feedback with action gradients (grads: K x n x d, critic-major) and the
/// actor weights: `weights` (n x K) when set, else e_driver[i] per sample
/// (with_weights = false leaves the weights out). The returned feedback
/// points into this object.
struct GradFeedback {
  uint32_t k = 2, d = 2;
  std::vector<uint64_t> slot, gen;
  std::vector<float> grads;
  std::vector<uint32_t> driver;
  std::vector<float> weights;
  bool with_weights = true;
  mutable std::vector<float> w_;
  mutable vmfer_feedback_action_gradients_t grad_block{};
  mutable vmfer_feedback_actor_weights_t weight_block{};
  mutable vmfer_feedback_block_t blocks[2]{};
  vmfer_feedback_t fb() const {
    const std::size_t n = slot.size();
    if (!weights.empty()) {
      w_ = weights;
    } else {
      w_.assign(n * k, 0.0f);
      for (std::size_t i = 0; i < n && i < driver.size(); ++i)
        if (driver[i] < k) w_[i * k + driver[i]] = 1.0f;
    }
    grad_block = {k, d, grads.data()};
    weight_block = {k, 0, w_.data()};
    blocks[0] = {VMFER_FEEDBACK_ACTION_GRADIENTS, &grad_block};
    blocks[1] = {VMFER_FEEDBACK_ACTOR_WEIGHTS, &weight_block};
    vmfer_feedback_t f{};
    f.size = static_cast<uint32_t>(n);
    f.block_count = with_weights ? 2 : 1;
    f.slot = slot.data();
    f.generation = gen.data();
    f.blocks = blocks;
    return f;
  }
};

}  // namespace vmfer_test
