// sampler_draws: the draws a sampler plugin makes when driven from C++
// through its C table (tests/samplers/harness.hpp), for the Python tests to
// compare with the same calls made through the vmfer package.
//
// Usage: sampler_draws ID CAPACITY SEED ROUNDS [BATCHES]
// Setup: batch 64, K = 2 critics, action size A = 3, the stream delivering
// TD errors, action gradients and actor weights. Inserts slots
// 0 .. CAPACITY - 1 (generation 1), then for each round: draws BATCHES
// batches of 64 (default 1), each followed by its feedback, computed from
// integers so that Python computes the same float32 values:
//   td_error[i]       = ((slot * 37 + round * 11) % 101) / 100
//   gradient[k][i][j] = (((k * 131 + slot * 31 + j * 7 + round * 3) % 17) - 8)
//   / 4 actor weights     = e_1
// and prints each batch as one line "slot:weight slot:weight ...", the
// weight with 9 significant digits.
#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <string>
#include <vector>

#include "harness.hpp"

using namespace vmfer_test;

int main(int argc, char **argv) {
  if (argc < 5) {
    std::fprintf(stderr, "usage: sampler_draws ID CAPACITY SEED ROUNDS [B]\n");
    return 2;
  }
  const std::string id = argv[1];
  const uint64_t capacity = std::strtoull(argv[2], nullptr, 10);
  const uint64_t seed = std::strtoull(argv[3], nullptr, 10);
  const int rounds = std::atoi(argv[4]);
  const int batches = argc > 5 ? std::atoi(argv[5]) : 1;
  const uint32_t n = 64, K = 2, A = 3;
  Library lib(sampler_library(id));
  std::string err;
  Overrides o;
  if (batches > 1) o.numbers["batches_per_actor_update"] = batches;
  auto s = create(lib, id, make_setup(capacity, K, A, n, seed), o, &err);
  if (!s) {
    std::fprintf(stderr, "create %s: %s\n", id.c_str(), err.c_str());
    return 1;
  }
  std::vector<uint64_t> all(capacity), gen(capacity, 1);
  std::iota(all.begin(), all.end(), 0);
  s->insert(all, gen);
  const std::vector<std::string> kinds = s->feedback();
  const bool td = kinds == std::vector<std::string>{VMFER_FEEDBACK_TD_ERROR};
  std::vector<uint64_t> slot(n);
  std::vector<float> w(n);
  for (int r = 0; r < rounds; ++r)
    for (int b = 0; b < batches; ++b) {
      if (s->sample(n, 0.25, slot.data(), w.data()) != VMFER_OK) {
        std::fprintf(stderr, "sample: %s\n", s->error().c_str());
        return 1;
      }
      for (uint32_t i = 0; i < n; ++i)
        std::printf("%s%llu:%.9g", i ? " " : "", (unsigned long long)slot[i],
                    double(w[i]));
      std::printf("\n");
      if (kinds.empty()) continue;
      TdFeedback t;
      GradFeedback g;
      if (td) {
        t.slot = slot;
        t.gen.assign(n, 1);
        for (uint32_t i = 0; i < n; ++i)
          t.td.push_back(float((slot[i] * 37 + uint64_t(r) * 11) % 101) /
                         100.0f);
      } else {
        g.k = K;
        g.d = A;
        g.slot = slot;
        g.gen.assign(n, 1);
        g.driver.assign(n, 0);
        for (uint32_t k = 0; k < K; ++k)
          for (uint32_t i = 0; i < n; ++i)
            for (uint32_t j = 0; j < A; ++j)
              g.grads.push_back(float(int64_t((k * 131 + slot[i] * 31 + j * 7 +
                                               uint64_t(r) * 3) %
                                              17) -
                                      8) /
                                4.0f);
      }
      if (s->update(td ? t.fb() : g.fb()) != VMFER_OK) {
        std::fprintf(stderr, "update: %s\n", s->error().c_str());
        return 1;
      }
    }
  return 0;
}
