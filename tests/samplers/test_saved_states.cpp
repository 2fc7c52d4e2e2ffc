// The saved states of the prioritised samplers keep the layout of 1.0, so
// that a checkpoint of an earlier run resumes: saved_states.inc holds the
// states that the 1.0 plugins (commit b90146f) saved after the calls of
// drive() below, and the draws that followed. Today's plugins must save the
// same bytes after the same calls, and, loading the 1.0 state, draw the
// same slots with the same weights.
//
// saved_states.inc was written by this file built as a program against the
// 1.0 plugin libraries:
//   c++ -std=c++17 -DVMFER_WRITE_STATES -I abi -I sdk
//       -DVMFER_PLUGIN_DIR='"<1.0 plugins>"'
//       tests/samplers/test_saved_states.cpp -ldl -o write
//   ./write > tests/samplers/saved_states.inc
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <numeric>
#include <string>
#include <vector>

#include <vmfer/sdk/rng.hpp>

#include "harness.hpp"

using namespace vmfer_test;

namespace {

struct Case {
  const char *id;
  Overrides params;
};

/// The samplers and parameters whose states are held, the layouts of both
/// kinds of state with both indexes and both initial-priority rules.
std::vector<Case> cases() {
  return {{"per", {}},
          {"per", {{{"beta_anneal", 0.0}, {"beta0", 0.6}}, {}}},
          {"per-rank", {}},
          {"vmf-uncertainty", {}},
          {"vmf-rank", {{}, {{"initial_priority", "max"}}}}};
}

constexpr uint64_t kCapacity = 64;
constexpr uint32_t kBatch = 32;

/// Fills 48 of 64 slots, then 6 rounds of a draw, feedback about it (some
/// of it stale) and 5 new transitions over the ring: the sampler `s` of
/// `id` ends with priorities, overwritten slots and an advanced generator.
void drive(Sampler &s, const std::string &id) {
  const bool td = id.rfind("per", 0) == 0;
  std::vector<uint64_t> gen(kCapacity, 0);
  uint64_t ring = 0;
  auto write = [&](uint64_t n) {
    std::vector<uint64_t> slot(n), g(n);
    for (uint64_t i = 0; i < n; ++i, ++ring) {
      slot[i] = ring % kCapacity;
      g[i] = ++gen[slot[i]];
    }
    s.insert(slot, g);
  };
  write(48);
  vmfer::sdk::Rng rng(5);
  std::vector<uint64_t> slot(kBatch);
  std::vector<float> w(kBatch);
  for (int r = 0; r < 6; ++r) {
    s.sample(kBatch, r / 6.0, slot.data(), w.data());
    std::vector<uint64_t> g(kBatch);
    for (uint32_t i = 0; i < kBatch; ++i)
      g[i] = gen[slot[i]] - (i % 7 == 0 ? 1 : 0);
    if (td) {
      TdFeedback f;
      f.slot = slot;
      f.gen = g;
      for (uint32_t i = 0; i < kBatch; ++i)
        f.td.push_back(float(std::abs(rng.normal())));
      s.update(f.fb());
    } else {
      GradFeedback f;
      f.slot = slot;
      f.gen = g;
      for (uint32_t i = 0; i < 2 * kBatch * 2; ++i)
        f.grads.push_back(float(rng.normal()));
      f.driver.assign(kBatch, 0);
      s.update(f.fb());
    }
    write(5);
  }
}

std::string hex(const std::string &bytes) {
  static const char digits[] = "0123456789abcdef";
  std::string out;
  for (unsigned char c : bytes) {
    out += digits[c >> 4];
    out += digits[c & 15];
  }
  return out;
}

}  // namespace

#ifdef VMFER_WRITE_STATES

int main() {
  std::printf(
      "// Written by test_saved_states.cpp with the 1.0 plugins (b90146f):\n"
      "// per case, the saved state in hex, then the slots and the weights\n"
      "// (float bits) of the 32 draws at progress 0.7 after it.\n");
  std::printf("const SavedState kSavedStates[] = {\n");
  for (const Case &c : cases()) {
    Library lib(sampler_library(c.id));
    auto s =
        create(lib, c.id, make_setup(kCapacity, 2, 2, kBatch, 9), c.params);
    drive(*s, c.id);
    const std::string blob = s->save();
    std::vector<uint64_t> slot(kBatch);
    std::vector<float> w(kBatch);
    s->sample(kBatch, 0.7, slot.data(), w.data());
    std::printf("    {\"%s\",\n     \"%s\",\n     {", c.id, hex(blob).c_str());
    for (uint32_t i = 0; i < kBatch; ++i)
      std::printf("%s%llu", i ? ", " : "",
                  static_cast<unsigned long long>(slot[i]));
    std::printf("},\n     {");
    for (uint32_t i = 0; i < kBatch; ++i) {
      uint32_t bits;
      std::memcpy(&bits, &w[i], sizeof bits);
      std::printf("%s0x%08x", i ? ", " : "", bits);
    }
    std::printf("}},\n");
  }
  std::printf("};\n");
  return 0;
}

#else

#include <catch2/catch.hpp>

namespace {
struct SavedState {
  const char *id;
  const char *state;      // hex
  uint64_t slot[kBatch];  // the draws after it
  uint32_t weight[kBatch];
};
#include "saved_states.inc"
}  // namespace

TEST_CASE("the prioritised samplers save and load the states of 1.0",
          "[samplers][state]") {
  const auto all = cases();
  REQUIRE(all.size() == sizeof kSavedStates / sizeof kSavedStates[0]);
  for (std::size_t k = 0; k < all.size(); ++k) {
    const Case &c = all[k];
    const SavedState &saved = kSavedStates[k];
    INFO(c.id << ", case " << k);
    REQUIRE(std::string(saved.id) == c.id);
    Library lib(sampler_library(c.id));
    const auto setup = make_setup(kCapacity, 2, 2, kBatch, 9);
    auto s = create(lib, c.id, setup, c.params);
    REQUIRE(s);
    drive(*s, c.id);
    const std::string blob = s->save();
    CHECK(hex(blob) == saved.state);

    // A fresh instance resumes from the state that 1.0 saved.
    std::string old_blob;
    for (const char *h = saved.state; h[0] && h[1]; h += 2)
      old_blob += char(std::stoi(std::string(h, 2), nullptr, 16));
    auto t = create(lib, c.id, setup, c.params);
    REQUIRE(t);
    REQUIRE(t->load(old_blob) == VMFER_OK);
    std::vector<uint64_t> slot(kBatch);
    std::vector<float> w(kBatch);
    REQUIRE(t->sample(kBatch, 0.7, slot.data(), w.data()) == VMFER_OK);
    for (uint32_t i = 0; i < kBatch; ++i) {
      uint32_t bits;
      std::memcpy(&bits, &w[i], sizeof bits);
      CHECK(slot[i] == saved.slot[i]);
      CHECK(bits == saved.weight[i]);
    }
  }
}

#endif
