// vmfer._Sampler: one sampler plugin instance driven from Python, with the
// generation of every slot kept here as the host's replay keeps it.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <string>
#include <vector>

#include "arrays.hpp"
#include "core/errors.hpp"
#include "feedback.hpp"
#include "plugins.hpp"
#include "state.hpp"
#include "stream.hpp"

namespace vmfer::py {

namespace {

const char *const kSamplerTag = "vmfer.python.sampler/1";

class SamplerCore {
 public:
  SamplerCore(const std::string &plugin, uint64_t capacity, uint32_t batch_size,
              uint64_t seed, uint32_t num_critics, uint32_t action_dim,
              const pyb::dict &params, const std::vector<std::string> &paths)
      : generation_(capacity ? capacity : 1, 0) {
    if (capacity < 1) throw pyb::value_error("capacity must be at least 1");
    if (batch_size < 1) throw pyb::value_error("batch_size must be at least 1");
    if ((num_critics == 0) != (action_dim == 0))
      throw pyb::value_error(
          "num_critics and action_dim go together: give both (for samplers "
          "that learn from action gradients) or neither");
    const host::Plugin &p = find_sampler(plugin, paths, "sampler", false);
    const host::ResolvedParams resolved = resolve_kwargs(p, params, "sampler");
    StreamSetup setup;
    setup.capacity = capacity;
    setup.batch_size = batch_size;
    setup.seed = seed;
    setup.num_critics = num_critics;
    setup.action_dim = action_dim;
    stream_ = std::make_unique<Stream>(p, resolved, setup, "sampler");
  }

  Stream &open() const {
    if (!stream_) throw host::RunError("the sampler is closed");
    return *stream_;
  }

  void insert(pyb::handle slots, pyb::handle generations) {
    Stream &s = open();
    const Input in(slots, "slots", Elem::Index);
    if (in.ndim() != 1) in.expect({-1}, "(n,)");
    const uint64_t n = in.dim(0);
    if (n == 0) return;
    if (n > UINT32_MAX)
      throw pyb::value_error("insert: too many slots at once");
    std::vector<uint64_t> gens(n);
    std::unique_ptr<Input> given;
    if (!generations.is_none()) {
      given = std::make_unique<Input>(generations, "generations", Elem::Index);
      given->expect({int64_t(n)}, "(n,)");
    }
    // The generations are written here first (a slot named twice gets two
    // new generations) and put back when the plugin refuses the call.
    std::vector<uint64_t> old(n);
    uint64_t added = 0;
    const auto undo = [&](uint64_t upto) {
      for (uint64_t i = upto; i-- > 0;) {
        const uint64_t slot = in.indices()[i];
        if (slot < generation_.size()) generation_[slot] = old[i];
      }
    };
    for (uint64_t i = 0; i < n; ++i) {
      const uint64_t slot = in.indices()[i];
      if (slot >= generation_.size()) {
        gens[i] = 1;  // the plugin names the slot (sdk check_insert)
        continue;
      }
      old[i] = generation_[slot];
      gens[i] = given ? given->indices()[i] : generation_[slot] + 1;
      if (gens[i] == 0) {
        undo(i);
        throw pyb::value_error("insert: generations[" + std::to_string(i) +
                               "] = 0 (generations start at 1)");
      }
      if (old[i] == 0) ++added;
      generation_[slot] = gens[i];
    }
    try {
      s.insert(uint32_t(n), in.indices(), gens.data());
    } catch (...) {
      undo(n);
      throw;
    }
    inserted_ += added;
  }

  pyb::tuple sample(pyb::handle n_obj, double progress) {
    Stream &s = open();
    const uint32_t n = batch_count(s, n_obj, "sample");
    void *slot_p = nullptr, *weight_p = nullptr, *gen_p = nullptr;
    pyb::object slots = new_array({n}, "uint64", &slot_p);
    pyb::object weights = new_array({n}, "float32", &weight_p);
    pyb::object gens = new_array({n}, "uint64", &gen_p);
    auto *slot = static_cast<uint64_t *>(slot_p);
    s.sample(n, progress, slot, static_cast<float *>(weight_p));
    auto *gen = static_cast<uint64_t *>(gen_p);
    for (uint32_t i = 0; i < n; ++i) gen[i] = generation_[slot[i]];
    return pyb::make_tuple(slots, weights, gens);
  }

  void update(pyb::handle slots, pyb::handle generations, pyb::handle td,
              pyb::handle grads, pyb::handle weights, pyb::handle actions) {
    update_from_python(open(), generation_, slots, generations, td, grads,
                       weights, actions);
  }

  pyb::dict metrics(bool flush) {
    pyb::dict out;
    const std::string prefix = open().part() + "/";
    for (const auto &[name, value] : open().metrics(flush))
      out[pyb::str(name.substr(prefix.size()))] = value;
    return out;
  }

  pyb::bytes save() const {
    const Stream &s = open();
    StateWriter w(kSamplerTag);
    w.text(s.id());
    w.put(s.setup().capacity);
    w.put(s.setup().num_critics);
    w.put(s.setup().action_dim);
    w.put(inserted_);
    w.raw(generation_.data(), generation_.size() * sizeof(uint64_t));
    w.blob(s.save());
    return to_bytes(w.bytes);
  }

  void load(pyb::handle state) {
    Stream &s = open();
    const std::vector<uint8_t> bytes = from_bytes(state, "load");
    const std::string who = "sampler '" + s.id() + "': load";
    StateReader r(bytes, kSamplerTag, who);
    const std::string id = r.text();
    const auto capacity = r.get<uint64_t>();
    const auto k = r.get<uint32_t>(), a = r.get<uint32_t>();
    if (id != s.id() || capacity != s.setup().capacity ||
        k != s.setup().num_critics || a != s.setup().action_dim)
      throw host::ConfigError(
          who + ": the state was saved by sampler '" + id + "' (capacity " +
          std::to_string(capacity) + ", num_critics " + std::to_string(k) +
          ", action_dim " + std::to_string(a) + "), not this one's");
    const auto inserted = r.get<uint64_t>();
    std::vector<uint64_t> gens(generation_.size());
    r.raw(gens.data(), gens.size() * sizeof(uint64_t));
    const std::vector<uint8_t> blob = r.blob();
    r.finish();
    s.load(blob);  // the plugin keeps its old state when it refuses
    generation_ = std::move(gens);
    inserted_ = inserted;
  }

  void close() { stream_.reset(); }
  bool closed() const { return !stream_; }
  uint64_t inserted() const { return inserted_; }

 private:
  std::vector<uint64_t> generation_;
  uint64_t inserted_ = 0;
  std::unique_ptr<Stream> stream_;
};

}  // namespace

void bind_sampler(pyb::module_ &m) {
  pyb::class_<SamplerCore>(m, "_Sampler")
      .def(pyb::init<const std::string &, uint64_t, uint32_t, uint64_t,
                     uint32_t, uint32_t, const pyb::dict &,
                     const std::vector<std::string> &>(),
           pyb::arg("plugin"), pyb::arg("capacity"), pyb::arg("batch_size"),
           pyb::arg("seed"), pyb::arg("num_critics"), pyb::arg("action_dim"),
           pyb::arg("params"), pyb::arg("paths"))
      .def("insert", &SamplerCore::insert)
      .def("sample", &SamplerCore::sample)
      .def("update", &SamplerCore::update)
      .def("metrics", &SamplerCore::metrics)
      .def("save", &SamplerCore::save)
      .def("load", &SamplerCore::load)
      .def("close", &SamplerCore::close)
      .def_property_readonly("closed", &SamplerCore::closed)
      .def_property_readonly("size", &SamplerCore::inserted)
      .def_property_readonly(
          "feedback", [](const SamplerCore &c) { return c.open().wanted(); })
      .def_property_readonly("batches_per_draw", [](const SamplerCore &c) {
        return c.open().batches_per_draw();
      });
}

}  // namespace vmfer::py
