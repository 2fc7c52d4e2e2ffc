// libFuzzer target: the loader's validation of a plugin descriptor and its
// parameter schema, on a fake descriptor built from the input bytes. Strings
// point into the input and need not be terminated; the validator must stay
// within its documented bounds.
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <vmfer/vmfer.h>

#include "core/loader.hpp"

namespace {

/// Reads the input front to back; past its end it yields zeros.
struct Bytes {
  const uint8_t *p, *end;
  template <class T>
  T get() {
    T v{};
    const std::size_t n = std::min<std::size_t>(sizeof v, std::size_t(end - p));
    std::memcpy(&v, p, n);
    p += n;
    return v;
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  // The strings live in a padded copy (so that bounded reads stay inside
  // it); the first half of the input chooses the fields.
  std::vector<char> text(data, data + size);
  text.resize(size + 2 * VMFER_DESCRIPTION_SIZE, 'x');
  Bytes b{data, data + size};
  const auto str = [&]() -> const char * {
    const uint16_t at = b.get<uint16_t>();
    if (at == 0xffff) return nullptr;
    return text.data() + at % (size + 1);
  };
  const uint32_t n_params = b.get<uint8_t>() % (VMFER_MAX_PARAMS + 2);
  std::vector<vmfer_param_desc_t> params(n_params);
  std::vector<std::vector<const char *>> choices(n_params);
  for (uint32_t i = 0; i < n_params; ++i) {
    vmfer_param_desc_t &p = params[i];
    p.name = str();
    p.doc = str();
    p.type = b.get<int8_t>();
    p.flags = b.get<uint8_t>();
    p.default_list_count = b.get<uint8_t>() & 1;  // a list without data
    p.min = b.get<double>();
    p.max = b.get<double>();
    p.default_int = b.get<int64_t>();
    p.default_float = b.get<double>();
    p.default_string = str();
    const uint32_t nc = b.get<uint8_t>() % (VMFER_PARAM_MAX_CHOICES + 2);
    for (uint32_t c = 0; c < nc; ++c) choices[i].push_back(str());
    p.choices = nc ? choices[i].data() : nullptr;
    p.choice_count = nc;
  }
  vmfer_plugin_desc_t d{};
  d.id = str();
  d.name = str();
  d.version = str();
  d.description = str();
  d.reserved = b.get<uint8_t>() & 1;
  d.params = n_params ? params.data() : nullptr;
  d.param_count = n_params;
  (void)vmfer::host::validate_descriptor(&d);
  return 0;
}
