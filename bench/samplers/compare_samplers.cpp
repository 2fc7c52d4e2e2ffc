// compare_samplers: the same sampler from two plugin libraries, driven by
// the same calls, must draw the same slots with the same weights, report
// the same metrics and save the same bytes; and each one's saved state,
// loaded by the other, must go on the same. For a change that is meant to
// leave a sampler's behaviour alone (a restructuring, a faster structure):
// build the libraries before and after it, and compare them.
//
// The calls are a run in miniature: a buffer filled to two thirds, then
// rounds of sample(), feedback about the drawn slots (one in ten about a
// stale generation), and new transitions written over the ring, with the
// progress rising from 0 to 1; every 25 rounds both states are saved,
// compared, and swapped (each instance loads the other's state).
//
// Usage: compare_samplers OLD.so NEW.so ID [CAPACITY] [ROUNDS] [NAME=VALUE...]
//        (default capacity 4096, 300 rounds; NAME=VALUE sets a parameter
//        of both, a number or a string)
// Prints "same" and exits 0, or names the first difference and exits 1.
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <numeric>
#include <string>
#include <vector>

#include <vmfer/sdk/rng.hpp>

#include "harness.hpp"

using namespace vmfer_test;

namespace {

[[noreturn]] void differ(const std::string &what) {
  std::printf("differ: %s\n", what.c_str());
  std::exit(1);
}

Overrides parse(int argc, char **argv, int from) {
  Overrides o;
  for (int i = from; i < argc; ++i) {
    const std::string a = argv[i];
    const std::size_t eq = a.find('=');
    if (eq == std::string::npos) differ("not NAME=VALUE: " + a);
    const std::string name = a.substr(0, eq), value = a.substr(eq + 1);
    char *end = nullptr;
    const double v = std::strtod(value.c_str(), &end);
    if (value == "true" || value == "false")
      o.numbers[name] = value == "true";
    else if (end && *end == '\0' && !value.empty())
      o.numbers[name] = v;
    else
      o.strings[name] = value;
  }
  return o;
}

/// Both instances get fb: the same status, or a difference.
void both_update(Sampler &a, Sampler &b, const vmfer_feedback_t &fb, int r) {
  const int32_t sa = a.update(fb), sb = b.update(fb);
  if (sa != sb || (sa != VMFER_OK && a.error() != b.error()))
    differ("update of round " + std::to_string(r) + ": " + a.error() + " / " +
           b.error());
}

}  // namespace

int main(int argc, char **argv) {
  if (argc < 4) {
    std::fprintf(stderr,
                 "usage: compare_samplers OLD.so NEW.so ID [CAPACITY] "
                 "[ROUNDS] [NAME=VALUE...]\n");
    return 2;
  }
  const std::string id = argv[3];
  const uint64_t cap = argc > 4 ? std::strtoull(argv[4], nullptr, 10) : 4096;
  const int rounds = argc > 5 ? std::atoi(argv[5]) : 300;
  const Overrides o = parse(argc, argv, 6);
  constexpr uint32_t kBatch = 256, kK = 2, kD = 3;
  Library old_lib(argv[1]), new_lib(argv[2]);
  const auto setup = make_setup(cap, kK, kD, kBatch, 7);
  std::string ea, eb;
  auto a = create(old_lib, id, setup, o, &ea);
  auto b = create(new_lib, id, setup, o, &eb);
  if (!a || !b) differ("create: " + ea + " / " + eb);
  const std::vector<std::string> kinds = a->feedback();
  if (kinds != b->feedback()) differ("the feedback kinds");
  if (a->batches_per_draw() != b->batches_per_draw())
    differ("batches_per_draw");
  const bool td = !kinds.empty() && kinds[0] == VMFER_FEEDBACK_TD_ERROR;

  std::vector<uint64_t> gen(cap, 0);
  uint64_t ring = 0;
  auto write = [&](uint64_t n) {  // n new transitions at the ring position
    std::vector<uint64_t> slot(n), g(n);
    for (uint64_t i = 0; i < n; ++i, ++ring) {
      slot[i] = ring % cap;
      g[i] = ++gen[slot[i]];
    }
    if (a->insert(slot, g) != VMFER_OK || b->insert(slot, g) != VMFER_OK)
      differ("insert: " + a->error() + " / " + b->error());
  };
  write(2 * cap / 3);

  vmfer::sdk::Rng rng(3);
  std::vector<uint64_t> sa(kBatch), sb(kBatch);
  std::vector<float> wa(kBatch), wb(kBatch);
  for (int r = 0; r < rounds; ++r) {
    const double progress = double(r) / rounds;
    if (a->sample(kBatch, progress, sa.data(), wa.data()) != VMFER_OK ||
        b->sample(kBatch, progress, sb.data(), wb.data()) != VMFER_OK)
      differ("sample: " + a->error() + " / " + b->error());
    if (sa != sb) differ("the slots of round " + std::to_string(r));
    if (wa != wb) differ("the weights of round " + std::to_string(r));
    std::vector<uint64_t> g(kBatch);
    for (uint32_t i = 0; i < kBatch; ++i)
      g[i] = gen[sa[i]] - (rng.below(10) == 0 ? 1 : 0);  // some stale
    if (td) {
      TdFeedback f;
      f.slot = sa;
      f.gen = g;
      for (uint32_t i = 0; i < kBatch; ++i)
        f.td.push_back(float(std::abs(rng.normal()) * (r % 3)));
      both_update(*a, *b, f.fb(), r);
    } else if (!kinds.empty()) {
      GradFeedback f;
      f.k = kK;
      f.d = kD;
      f.slot = sa;
      f.gen = g;
      for (uint32_t i = 0; i < kK * kBatch * kD; ++i)
        f.grads.push_back(float(rng.normal()));
      f.driver.assign(kBatch, 0);
      both_update(*a, *b, f.fb(), r);
    }
    write(1 + rng.below(40));
    if (r % 25 == 24) {
      const std::string blob_a = a->save(), blob_b = b->save();
      if (blob_a != blob_b)
        differ("the saved state of round " + std::to_string(r));
      if (a->load(blob_b) != VMFER_OK || b->load(blob_a) != VMFER_OK)
        differ("load: " + a->error() + " / " + b->error());
    }
  }
  if (a->host().metrics != b->host().metrics) differ("the metrics");
  std::printf("same: %s, %d rounds at capacity %llu\n", id.c_str(), rounds,
              static_cast<unsigned long long>(cap));
  return 0;
}
