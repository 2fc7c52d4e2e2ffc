// vmfer/sdk/replay/prefetch.hpp -- a hint to start loading a cache line, for
// the batched descents of the replay structures (sum_tree.hpp,
// rank_tree.hpp), which ask for the nodes of a whole group before reading
// the first, so that their cache misses overlap.
#pragma once

namespace vmfer::sdk::replay {

/// Asks the CPU to start loading the cache line (64 bytes) that holds p. A
/// hint only: it changes no value.
inline void prefetch(const void *p) {
#if defined(__GNUC__) || defined(__clang__)
  __builtin_prefetch(p);
  // The empty asm statement counts as a side effect. Without it g++ 12
  // judges a function that only reads memory and prefetches pure, and drops
  // the calls to it when their result is unused.
  asm volatile("" : : "r"(p));
#else
  (void)p;
#endif
}

}  // namespace vmfer::sdk::replay
