// vmfer/sdk/replay/rank_tree.hpp -- exact rank-based sampling without
// re-sorting: an order-statistic tree over replay slots and the inverse CDF
// of P(rank) proportional to rank^-alpha.
//
// Rank-based prioritisation (Schaul et al. 2016, Sec. 3.3; vMFER Eq. 2)
// sorts the N stored transitions by priority, largest first, and draws
//
//   P(i) = rank(i)^-alpha / sum_{r=1..N} r^-alpha .
//
// Sorting the whole buffer per update (what a reference implementation does
// with a full argsort) costs O(N log N). Instead:
//
//  1. RankTree keeps the slots ordered by the key (priority descending)
//     in an order-statistic B+tree: every inner node stores how many
//     entries lie below each child, so "the r-th slot in order" (select)
//     and "the order position of a slot" (rank_of) take O(log N), and
//     changing a slot's priority is a removal plus an insertion, O(log N).
//     Ties in priority are broken by a pseudo-random tag of (slot,
//     generation), so ranks are a total order, exactly reproducible, and
//     unrelated to a transition's age among equals.
//  2. RankCdf tabulates C(r) = sum_{j<=r} j^-alpha once for r up to the
//     capacity. A rank is drawn by inverse CDF: u ~ U[0, C(N)), r = the
//     smallest rank with C(r) > u. This is exact for every N <= capacity,
//     with no segment approximation. The search starts at the rank a
//     closed-form approximation of C gives, and gallops from there, so
//     that a draw reads the table at one or two places instead of the
//     twenty of a binary search at 1e6 ranks (cache misses when the table
//     is cold).
//
// Sampling a slot is therefore: r ~ RankCdf, slot = RankTree::select(r)
// (for a batch: RankCdf::draw_many, then RankTree::select_many).
// Memory: 17 bytes per slot plus 16 to 32 bytes per stored entry (leaves
// between half and completely full; nodes are allocated in 2 MB chunks) for
// the tree, 16 bytes per slot for the tables.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <memory>
#include <new>
#include <string>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif
#if defined(__SSE2__) && defined(__x86_64__)
#include <emmintrin.h>
#endif

#include "../error.hpp"
#include "prefetch.hpp"

namespace vmfer::sdk::replay {

/// Order-statistic B+tree over slots 0 .. capacity-1 in rank order: key
/// descending, then tie tag ascending; each slot is in the tree at most
/// once.
///
/// Ties: equal keys are common (every unevaluated transition of a vMF
/// sampler has p = 1; a one-dimensional action gives only two distinct
/// priorities). Ordering them by slot index would systematically favour
/// some part of the ring. Instead each entry carries a tag whose high 32 bits
/// are a hash of (slot, salt) and whose low 32 bits are the slot (so tags are
/// unique). The samplers pass the slot's generation as the salt, so every
/// new transition gets a fresh pseudo-random place among its equals that is
/// unrelated to its age, and the order is still exactly reproducible (see
/// tag()). Because tags are unique, the order is a function of the set of
/// (key, tag) entries alone, whatever sequence of operations built the tree.
///
/// Leaves hold up to kLeafCap (key, tag) entries in rank order; inner nodes
/// hold up to kInnerCap children with the number of entries below each
/// child and a separator per child (a lower bound, in rank order, of the
/// child's entries; child 0's is unused). With a fanout of 64 a tree over
/// 2e6 slots is 4 levels deep and its inner nodes take a few MB, so one
/// operation costs a few cache misses where a binary search tree costs
/// about 2 ln N (one per node on the path).
///
///   select(r)  descend, skipping whole children by their counts  O(log N)
///   select_many  a batch of select()s with their cache misses overlapped
///   set(s, k)  remove s's entry (found by its old key), insert (k, s):
///              counts adjusted on the two paths, full nodes split  O(log N)
///   set_many   a batch of set()s with their cache misses overlapped
///
/// Deletion frees empty nodes and merges a leaf that falls below a quarter
/// full into a neighbour when both fit in one leaf; inner nodes are not
/// rebalanced (deletion without rebalancing; depth only grows by root
/// splits). Nodes live in pools of 2 MB chunks (stable addresses) with free
/// lists, so nothing is allocated once the pools reach their working size.
class RankTree {
 public:
  static constexpr std::uint32_t kNil =
      std::numeric_limits<std::uint32_t>::max();
  static constexpr std::uint32_t kLeafCap = 64;
  static constexpr std::uint32_t kInnerCap = 64;

  explicit RankTree(std::uint64_t capacity)
      : entry_(capacity, Entry{0.0, 0}),
        in_(capacity, 0),
        leaves_(capacity >= kHugeFrom),
        inners_(capacity >= kHugeFrom) {
    require(capacity < kNil, "RankTree: capacity must be below 2^32 - 1");
    root_ = leaves_.make();
  }

  /// The tie tag of slot with salt: among equal keys, smaller tags rank
  /// first. High 32 bits: splitmix64 of (slot, salt); low 32 bits: slot.
  static std::uint64_t tag(std::uint64_t slot, std::uint64_t salt) {
    std::uint64_t x =
        slot * 0x9e3779b97f4a7c15ULL + salt + 0x632be59bd9b4e019ULL;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    x ^= x >> 31;
    return (x & 0xffffffff00000000ULL) | (slot & 0xffffffffULL);
  }

  std::uint64_t capacity() const { return in_.size(); }
  /// Number of slots in the tree (N).
  std::uint64_t size() const { return total_; }
  /// Levels from the root to the leaves (1 = the root is a leaf).
  std::uint32_t levels() const { return height_ + 1; }
  bool contains(std::uint64_t slot) const { return in_[slot] != 0; }
  double key(std::uint64_t slot) const { return entry_[slot].key; }

  /// Inserts slot with key and tie salt, or moves it there if present.
  /// The key must not be NaN (it would have no place in the order).
  /// O(log N).
  void set(std::uint64_t slot, double key, std::uint64_t salt = 0) {
    require(!std::isnan(key), "RankTree::set: the key is NaN");
    const Entry e{key, tag(slot, salt)};
    if (in_[slot]) {
      if (same_place(entry_[slot], e)) return;
      remove_entry(entry_[slot]);
    }
    entry_[slot] = e;
    in_[slot] = kIn;
    add_entry(e);
  }

  /// The same as set(slots[i], keys[i], salts ? salts[i] : 0) for i = 0 ..
  /// n-1 in that order, and leaves the same order, key() and contains()
  /// (a slot given more than once ends with its last key), but faster for
  /// a large tree. Throws before changing anything if a key is NaN.
  ///
  /// One set() is a removal and an insertion, each a descent from the root
  /// to a leaf. At 1e6 slots the tree (about 40 MB) is far larger than the
  /// caches, so every descent waits for several memory loads, one after the
  /// other, and a batch of 256 waits for thousands of them in turn. Here the
  /// batch is known in advance, so the waits can overlap:
  ///
  ///  1. Bookkeeping: the slots' entries are prefetched, then updated in
  ///     batch order exactly as set() updates them, recording each distinct
  ///     slot's entry from before the batch. Since the order depends only
  ///     on the final set of entries (tags are unique), the tree then needs
  ///     just one removal (the entry before the batch, if the slot was in
  ///     the tree) and one insertion (its final entry) per slot whose entry
  ///     changed its place; the intermediate entries of a slot given twice
  ///     never enter the tree.
  ///  2. The removals, then the insertions, are applied in groups of
  ///     kGroup. Before a group is applied, all its operations walk down
  ///     the tree together, one level at a time, and prefetch the node each
  ///     of them will search at the next level (warm()). The loads of a
  ///     level overlap, so the group waits about one memory latency per
  ///     level instead of one per operation and level. The group is then
  ///     applied by the ordinary removal and insertion, which find their
  ///     nodes in the cache. A tree of fewer than kWarmFrom entries mostly
  ///     sits in the cache already, and is not warmed.
  ///
  ///  3. Before them, the removals of slots that select_many() drew since
  ///     the tree last changed shape start at the leaf where it found them
  ///     (remove_hinted()): the entry is checked to be in that leaf, the
  ///     path's counts are decremented, and no inner node is searched. A
  ///     removal whose entry is no longer there, or that would leave its
  ///     leaf a quarter full or less (a merge or a free), takes the descent.
  ///
  /// warm() only reads the tree, and a removal from the leaf does what the
  /// descent's removal does, so the result is that of the same removals and
  /// insertions done one by one, whatever their grouping and hints.
  void set_many(const std::uint64_t *slots, const double *keys,
                const std::uint64_t *salts, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) {
      require(!std::isnan(keys[i]), "RankTree::set_many: a key is NaN");
      prefetch(&in_[slots[i]], 1);
      prefetch(&entry_[slots[i]], sizeof(Entry));
    }
    touched_.reserve(n);  // the bookkeeping cannot fail halfway
    removals_.reserve(n);
    insertions_.reserve(n);
    // 1. In batch order, as set() does it; kTouched marks a slot whose
    // entry from before the batch is already in touched_.
    touched_.clear();
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint64_t s = slots[i];
      const Entry e{keys[i], tag(s, salts ? salts[i] : 0)};
      if (in_[s] && same_place(entry_[s], e)) continue;
      if (!(in_[s] & kTouched)) touched_.push_back({s, in_[s] != 0, entry_[s]});
      entry_[s] = e;
      in_[s] = kIn | kTouched;
    }
    removals_.clear();
    insertions_.clear();
    for (const Touched &t : touched_) {
      in_[t.slot] = kIn;
      const Entry &now = entry_[t.slot];
      // Back at its old place (the tree's copy may keep the other sign of
      // a zero key, which compares equal and is never returned).
      if (t.was_in && same_place(t.before, now)) continue;
      if (t.was_in) removals_.push_back(t.before);
      insertions_.push_back(now);
    }
    // 2. The tree: the removals that select_many() located, then the
    // others, then the insertions.
    const bool warmed = size() >= kWarmFrom;
    remove_hinted(warmed);
    apply(removals_, false, warmed);
    apply(insertions_, true, warmed);
  }

  /// Removes slot if present. O(log N).
  void erase(std::uint64_t slot) {
    if (!in_[slot]) return;
    remove_entry(entry_[slot]);
    in_[slot] = 0;
  }

  /// The slot of rank r (1 = largest key), 1 <= r <= size(). O(log N).
  std::uint64_t select(std::uint64_t r) const {
    std::uint32_t node = root_;
    for (std::uint32_t level = 0; level < height_; ++level) {
      const Inner &n = inners_[node];
      std::uint32_t i = 0;
      while (r > n.count[i]) r -= n.count[i++];
      node = n.child[i];
    }
    return leaves_[node].tag[r - 1] & 0xffffffffULL;
  }

  /// out[i] = select(ranks[i]) for i = 0 .. n-1, with the cache misses of
  /// the descents overlapped: kGroup of them walk down together, one level
  /// at a time, and each level's nodes are requested before the first of
  /// them is read (as set_many's warm()). Every rank must be in 1 ..
  /// size().
  ///
  /// It also remembers where it found each slot (the leaf, the position and
  /// the path from the root), for the next set_many(): a sampler re-keys
  /// the slots it has just drawn, and their removals then start at the
  /// leaf instead of a descent by key (see set_many). The memory is a cache
  /// only: whatever happens to the tree in between, set_many() uses it
  /// only where it still holds, so results never depend on it.
  void select_many(const std::uint64_t *ranks, std::size_t n,
                   std::uint64_t *out) const {
    // Hints from before a change of the tree's shape, or too many of them
    // (draws without re-keys), are dropped.
    const bool hints = height_ <= kHintLevels && n <= kHintCap;
    if (hints_shape_ != shape() || hints_.size() + n > kHintCap) {
      hints_.clear();
      hints_shape_ = shape();
    }
    if (hints) hints_.resize(hints_.size() + n);
    for (std::size_t g = 0; g < n; g += kGroup) {
      const std::size_t m = std::min(kGroup, n - g);
      std::uint32_t node[kGroup];
      std::uint64_t r[kGroup];
      Hint *h = hints ? &hints_[hints_.size() - n + g] : nullptr;
      for (std::size_t j = 0; j < m; ++j) {
        node[j] = root_;
        r[j] = ranks[g + j];
      }
      for (std::uint32_t level = 0; level < height_; ++level) {
        if (level > 0)  // a select reads the counts (and one child)
          for (std::size_t j = 0; j < m; ++j)
            prefetch(&inners_[node[j]].count[0], sizeof(Inner::count));
        for (std::size_t j = 0; j < m; ++j) {
          const Inner &in = inners_[node[j]];
          std::uint32_t i = 0;
          while (r[j] > in.count[i]) r[j] -= in.count[i++];
          if (h) {
            h[j].node[level] = node[j];
            h[j].child[level] = i;
          }
          node[j] = in.child[i];
        }
      }
      for (std::size_t j = 0; j < m; ++j)
        prefetch(&leaves_[node[j]].tag[r[j] - 1], sizeof(std::uint64_t));
      for (std::size_t j = 0; j < m; ++j) {
        const std::uint64_t tag = leaves_[node[j]].tag[r[j] - 1];
        out[g + j] = tag & 0xffffffffULL;
        if (h) {
          h[j].tag = tag;
          h[j].leaf = node[j];
          h[j].pos = static_cast<std::uint32_t>(r[j] - 1);
        }
      }
    }
  }

  /// The rank (1-based) of a slot in the tree. O(log N).
  std::uint64_t rank_of(std::uint64_t slot) const {
    if (!in_[slot])
      throw InvalidArgument("RankTree::rank_of: slot " + std::to_string(slot) +
                            " is not in the tree");
    const Entry &e = entry_[slot];
    std::uint64_t r = 0;
    std::uint32_t node = root_;
    for (std::uint32_t level = 0; level < height_; ++level) {
      const Inner &n = inners_[node];
      const std::uint32_t i = child_for(n, e);
      for (std::uint32_t j = 0; j < i; ++j) r += n.count[j];
      node = n.child[i];
    }
    return r + position(leaves_[node], e) + 1;
  }

 private:
  static constexpr std::uint8_t kIn = 1;       // in_: the slot is in the tree
  static constexpr std::uint8_t kTouched = 2;  // in_, only within set_many
  // set_many: operations warmed and applied together (8 to 32 were about
  // equally fast at 1e6 slots).
  static constexpr std::size_t kGroup = 16;
  // set_many warms groups from this many entries in the tree on (below,
  // where the tree is a few MB, warming cost more than it saved).
  static constexpr std::uint64_t kWarmFrom = std::uint64_t(1) << 17;
  // select_many's hints: paths of up to kHintLevels inner levels (a deeper
  // tree records none; 1e6 slots take 3), at most kHintCap of them kept.
  static constexpr std::uint32_t kHintLevels = 8;
  static constexpr std::size_t kHintCap = 1u << 16;
  // Capacity from which the node pools ask for huge pages (the leaves then
  // fill more than one 2 MB chunk).
  static constexpr std::uint64_t kHugeFrom = std::uint64_t(1) << 17;

  struct Entry {
    double key;
    std::uint64_t tag;  // tie tag; low 32 bits = slot
  };
  // Arrays have one spare entry so that an insertion always fits before a
  // full node is split. Inner nodes start with what a descent searches
  // (n and the separator keys, the first 9 cache lines), so that warm()
  // can prefetch just that.
  struct Leaf {
    std::uint32_t n = 0;
    double key[kLeafCap + 1];
    std::uint64_t tag[kLeafCap + 1];  // tie tag; low 32 bits = slot
  };
  struct Inner {
    std::uint32_t n = 0;
    double sep_key[kInnerCap + 1];  // separator of child i (i >= 1)
    std::uint64_t sep_tag[kInnerCap + 1];
    std::uint32_t child[kInnerCap + 1];
    std::uint32_t count[kInnerCap + 1];  // entries below each child
  };
  struct Split {
    std::uint32_t right = kNil;  // new right sibling, or kNil
    std::uint32_t right_count = 0;
    double sep_key = 0.0;
    std::uint64_t sep_tag = 0;
  };
  struct Hint {  // select_many: where it found an entry
    std::uint64_t tag;
    std::uint32_t leaf, pos;  // the leaf and the position in it
    std::uint32_t node[kHintLevels], child[kHintLevels];  // the path
  };
  struct Touched {  // set_many: a slot and its entry before the batch
    std::uint64_t slot;
    bool was_in;
    Entry before;
  };

  /// Nodes of one kind, addressed by a 32-bit index, in chunks of 2 MB that
  /// never move (a reference to a node stays valid while others are made),
  /// with a free list. Chunks rather than one heap block per node keep the
  /// nodes on few pages; for a large tree they are advised as transparent
  /// huge pages (where the system offers them), which cuts the TLB misses
  /// of a descent.
  template <class Node>
  class Pool {
   public:
    static constexpr std::size_t kChunkBytes = std::size_t(2) << 20;
    static constexpr std::uint32_t kPerChunk = kChunkBytes / sizeof(Node);

    explicit Pool(bool huge) : huge_(huge) {}
    Node &operator[](std::uint32_t i) {
      return chunks_[i / kPerChunk].get()[i % kPerChunk];
    }
    const Node &operator[](std::uint32_t i) const {
      return chunks_[i / kPerChunk].get()[i % kPerChunk];
    }
    /// A node with n = 0 (other fields unset).
    std::uint32_t make() {
      if (!free_.empty()) {
        const std::uint32_t i = free_.back();
        free_.pop_back();
        (*this)[i].n = 0;
        ++changes_;
        return i;
      }
      if (made_ % kPerChunk == 0) {
        void *p = std::aligned_alloc(kChunkBytes, kChunkBytes);
        if (!p) throw std::bad_alloc();
#if defined(__linux__) && defined(MADV_HUGEPAGE)
        if (huge_) madvise(p, kChunkBytes, MADV_HUGEPAGE);
#endif
        chunks_.emplace_back(static_cast<Node *>(p));
      }
      new (&(*this)[made_]) Node;
      ++changes_;
      return made_++;
    }
    void release(std::uint32_t i) {
      free_.push_back(i);
      ++changes_;
    }
    /// Nodes made or released so far: unchanged, no node has been split,
    /// merged, freed or added, so every path from the root is as it was.
    std::uint64_t changes() const { return changes_; }

   private:
    struct Free {
      void operator()(Node *p) const { std::free(p); }
    };
    std::vector<std::unique_ptr<Node, Free>> chunks_;
    std::vector<std::uint32_t> free_;
    std::uint32_t made_ = 0;  // nodes ever made (the next fresh index)
    std::uint64_t changes_ = 0;
    bool huge_;
  };

  // The order: a comes before b when a.key > b.key, or when the keys are
  // equal and a.tag < b.tag (position() and child_for() search by it).
  //
  // a and b have the same place in the order (a set() from a to b is a
  // no-op).
  static bool same_place(const Entry &a, const Entry &b) {
    return a.key == b.key && a.tag == b.tag;
  }
  // How many of keys[0 .. n-1] (descending) are larger than k. A count
  // without branches: a binary search over the same few cache lines takes
  // a branch that goes either way with equal odds for random keys at every
  // step, and its mispredictions cost more than the compares of the whole
  // node. g++ 12 does not vectorize the plain loop (it compiles to one
  // scalar compare per key), so on x86-64 the count takes two keys per
  // compare (SSE2, in every x86-64 processor) into two running sums, in a
  // fraction of the scalar loop's time. The keys are never NaN, so the
  // compares give the same answer as the scalar `>`.
  static std::uint32_t count_larger(const double *keys, std::uint32_t n,
                                    double k) {
    std::uint32_t j = 0, c = 0;
#if defined(__SSE2__) && defined(__x86_64__)
    const __m128d kk = _mm_set1_pd(k);
    __m128i a = _mm_setzero_si128(), b = _mm_setzero_si128();
    for (; j + 4 <= n; j += 4) {  // a true compare is all ones, i.e. -1
      a = _mm_sub_epi64(
          a, _mm_castpd_si128(_mm_cmpgt_pd(_mm_loadu_pd(keys + j), kk)));
      b = _mm_sub_epi64(
          b, _mm_castpd_si128(_mm_cmpgt_pd(_mm_loadu_pd(keys + j + 2), kk)));
    }
    const __m128i sum = _mm_add_epi64(a, b);
    c = static_cast<std::uint32_t>(
        _mm_cvtsi128_si64(sum) +
        _mm_cvtsi128_si64(_mm_unpackhi_epi64(sum, sum)));
#endif
    for (; j < n; ++j) c += keys[j] > k ? 1u : 0u;
    return c;
  }
  // First position in leaf l whose entry is not before e: past the larger
  // keys, then past the equal keys with smaller tags (a run that is short
  // but where priorities tie).
  static std::uint32_t position(const Leaf &l, const Entry &e) {
    std::uint32_t j = count_larger(l.key, l.n, e.key);
    while (j < l.n && l.key[j] == e.key && l.tag[j] < e.tag) ++j;
    return j;
  }
  // The child whose range holds e: the last i with sep_i <= e, that is,
  // one before the first separator i >= 1 that e is before (past the
  // larger keys, then past the equal keys with tags not above e's).
  static std::uint32_t child_for(const Inner &n, const Entry &e) {
    if (n.n <= 1) return 0;
    std::uint32_t i = 1 + count_larger(n.sep_key + 1, n.n - 1, e.key);
    while (i < n.n && n.sep_key[i] == e.key && !(e.tag < n.sep_tag[i])) ++i;
    return i - 1;
  }

  // Asks the CPU to start loading the cache lines (64 bytes) that hold
  // [p, p + bytes).
  static void prefetch(const void *p, std::size_t bytes) {
    const std::uintptr_t first = reinterpret_cast<std::uintptr_t>(p) >> 6;
    const std::uintptr_t last =
        (reinterpret_cast<std::uintptr_t>(p) + bytes - 1) >> 6;
    for (std::uintptr_t line = first; line <= last; ++line)
      prefetch_line(reinterpret_cast<const char *>(line << 6));
  }
  static void prefetch_line(const char *c) { replay::prefetch(c); }

  // Prefetches what the operations on e[0 .. m-1] (m <= kGroup) will read:
  // they descend together, one level at a time, and the nodes of a level
  // are all requested before the first of them is searched, so their cache
  // misses overlap. Of an inner node that is n and the separator keys
  // (searched; the tags are read only on equal keys) and, once the child is
  // known, its count (which the operation changes); of a leaf, all of it
  // (searched and shifted).
  void warm(const Entry *e, std::size_t m) {
    std::uint32_t node[kGroup];
    for (std::size_t j = 0; j < m; ++j) node[j] = root_;
    for (std::uint32_t level = 0; level < height_; ++level) {
      for (std::size_t j = 0; j < m; ++j)
        prefetch(&inners_[node[j]], offsetof(Inner, sep_tag));
      for (std::size_t j = 0; j < m; ++j) {
        const Inner &n = inners_[node[j]];
        const std::uint32_t i = child_for(n, e[j]);
        prefetch(&n.count[i], sizeof(n.count[i]));
        node[j] = n.child[i];
      }
    }
    for (std::size_t j = 0; j < m; ++j)
      prefetch(&leaves_[node[j]], sizeof(Leaf));
  }

  // set_many: inserts (or removes) the entries ops, kGroup at a time, each
  // group warmed first if warmed.
  void apply(const std::vector<Entry> &ops, bool insert, bool warmed) {
    for (std::size_t g = 0; g < ops.size(); g += kGroup) {
      const std::size_t m = std::min(kGroup, ops.size() - g);
      if (warmed) warm(&ops[g], m);
      for (std::size_t j = g; j < g + m; ++j) {
        if (insert) {
          add_entry(ops[j]);
        } else {
          remove_entry(ops[j]);
        }
      }
    }
  }

  // The count of node changes (Pool::changes): equal, the paths are too.
  std::uint64_t shape() const { return leaves_.changes() + inners_.changes(); }

  // set_many: the removals in removals_ whose entry select_many() found
  // since the last change of shape, from their leaf (remove_at); the
  // others stay in removals_, in order. In groups of kGroup, warmed: the
  // leaf's first line, the entry's lines and the path's counts are
  // requested for the whole group, then the rest of each leaf that the
  // removal shifts.
  void remove_hinted(bool warmed) {
    if (hints_.empty() || hints_shape_ != shape() || removals_.empty()) {
      hints_.clear();
      return;
    }
    // tag -> hint, open addressing over at least twice the hints.
    std::size_t size = 16;
    while (size < 2 * hints_.size()) size *= 2;
    const std::size_t mask = size - 1;
    hint_of_.assign(size, kNil);
    auto bucket = [mask](std::uint64_t tag) {
      return static_cast<std::size_t>(
                 (tag ^ (tag >> 29)) * 0x9e3779b97f4a7c15ULL >> 40) &
             mask;
    };
    for (std::uint32_t i = 0; i < hints_.size(); ++i) {
      std::size_t b = bucket(hints_[i].tag);
      while (hint_of_[b] != kNil && hints_[hint_of_[b]].tag != hints_[i].tag)
        b = (b + 1) & mask;
      if (hint_of_[b] == kNil) hint_of_[b] = i;
    }
    auto find = [&](const Entry &e) -> const Hint * {
      for (std::size_t b = bucket(e.tag);; b = (b + 1) & mask) {
        if (hint_of_[b] == kNil) return nullptr;
        if (hints_[hint_of_[b]].tag == e.tag) return &hints_[hint_of_[b]];
      }
    };
    std::size_t kept = 0;
    for (std::size_t g = 0; g < removals_.size(); g += kGroup) {
      const std::size_t m = std::min(kGroup, removals_.size() - g);
      const Hint *h[kGroup];
      for (std::size_t j = 0; j < m; ++j) {
        h[j] = find(removals_[g + j]);
        if (!h[j] || !warmed) continue;
        const Leaf &l = leaves_[h[j]->leaf];
        prefetch_line(reinterpret_cast<const char *>(&l));
        prefetch_line(reinterpret_cast<const char *>(&l.key[h[j]->pos]));
        prefetch_line(reinterpret_cast<const char *>(&l.tag[h[j]->pos]));
        for (std::uint32_t level = 0; level < height_; ++level)
          prefetch_line(reinterpret_cast<const char *>(
              &inners_[h[j]->node[level]].count[h[j]->child[level]]));
      }
      if (warmed)
        for (std::size_t j = 0; j < m; ++j) {
          if (!h[j]) continue;
          const Leaf &l = leaves_[h[j]->leaf];
          if (h[j]->pos >= l.n) continue;
          const std::size_t shifted = l.n - h[j]->pos;
          prefetch(&l.key[h[j]->pos], shifted * sizeof(double));
          prefetch(&l.tag[h[j]->pos], shifted * sizeof(std::uint64_t));
        }
      for (std::size_t j = 0; j < m; ++j)
        if (!(h[j] && remove_at(*h[j], removals_[g + j])))
          removals_[kept++] = removals_[g + j];
    }
    removals_.resize(kept);
    hints_.clear();
  }

  // Removes e through hint h (from an unchanged shape) as erase() would,
  // when e is in h's leaf and leaving it would keep the leaf more than a
  // quarter full (so that erase() would merge and free nothing): the leaf's
  // entries after it shift down, and the counts on h's path, which is the
  // leaf's, fall by one. Returns false, changing nothing, otherwise.
  bool remove_at(const Hint &h, const Entry &e) {
    Leaf &l = leaves_[h.leaf];
    std::uint32_t pos = h.pos;
    if (!(pos < l.n && l.tag[pos] == e.tag)) {  // moved within the leaf
      pos = position(l, e);
      if (!(pos < l.n && l.tag[pos] == e.tag)) return false;  // or out
    }
    if (height_ > 0 && l.n <= kLeafCap / 4) return false;
    for (std::uint32_t j = pos + 1; j < l.n; ++j) {
      l.key[j - 1] = l.key[j];
      l.tag[j - 1] = l.tag[j];
    }
    --l.n;
    for (std::uint32_t level = 0; level < height_; ++level)
      --inners_[h.node[level]].count[h.child[level]];
    --total_;
    return true;
  }

  // Inserts e (not in the tree); a level is added when the root splits.
  void add_entry(const Entry &e) {
    const Split sp = insert(root_, 0, e);
    if (sp.right != kNil) {
      const std::uint32_t r = inners_.make();
      Inner &n = inners_[r];
      n.n = 2;
      n.child[0] = root_;
      n.count[0] = static_cast<std::uint32_t>(total_ + 1 - sp.right_count);
      n.child[1] = sp.right;
      n.count[1] = sp.right_count;
      n.sep_key[1] = sp.sep_key;
      n.sep_tag[1] = sp.sep_tag;
      root_ = r;
      ++height_;
    }
    ++total_;
  }

  // Removes e (in the tree); a root with one child is replaced by it.
  void remove_entry(const Entry &e) {
    erase(root_, 0, e);
    --total_;
    while (height_ > 0 && inners_[root_].n <= 1) {
      const std::uint32_t old = root_;
      if (inners_[old].n == 1) {
        root_ = inners_[old].child[0];
      } else {
        root_ = leaves_.make();
        height_ = 1;  // becomes 0 below
      }
      inners_.release(old);
      --height_;
    }
  }

  Split insert(std::uint32_t node, std::uint32_t level, const Entry &e) {
    Split out;
    if (level == height_) {
      Leaf &l = leaves_[node];
      const std::uint32_t pos = position(l, e);
      for (std::uint32_t j = l.n; j > pos; --j) {
        l.key[j] = l.key[j - 1];
        l.tag[j] = l.tag[j - 1];
      }
      l.key[pos] = e.key;
      l.tag[pos] = e.tag;
      if (++l.n <= kLeafCap) return out;
      // Split: the upper half moves to a new right leaf.
      const std::uint32_t ri = leaves_.make();
      Leaf &r = leaves_[ri];
      const std::uint32_t keep = l.n / 2;
      r.n = l.n - keep;
      for (std::uint32_t j = 0; j < r.n; ++j) {
        r.key[j] = l.key[keep + j];
        r.tag[j] = l.tag[keep + j];
      }
      l.n = keep;
      out = {ri, r.n, r.key[0], r.tag[0]};
      return out;
    }
    Inner &n = inners_[node];
    const std::uint32_t i = child_for(n, e);
    const Split sp = insert(n.child[i], level + 1, e);
    if (sp.right == kNil) {
      ++n.count[i];
      return out;
    }
    // Child i split: entry i keeps the left part, sp.right goes at i + 1.
    n.count[i] = n.count[i] + 1 - sp.right_count;
    for (std::uint32_t j = n.n; j > i + 1; --j) {
      n.child[j] = n.child[j - 1];
      n.count[j] = n.count[j - 1];
      n.sep_key[j] = n.sep_key[j - 1];
      n.sep_tag[j] = n.sep_tag[j - 1];
    }
    n.child[i + 1] = sp.right;
    n.count[i + 1] = sp.right_count;
    n.sep_key[i + 1] = sp.sep_key;
    n.sep_tag[i + 1] = sp.sep_tag;
    if (++n.n <= kInnerCap) return out;
    const std::uint32_t ri = inners_.make();
    Inner &r = inners_[ri];
    const std::uint32_t keep = n.n / 2;
    r.n = n.n - keep;
    std::uint32_t moved = 0;
    for (std::uint32_t j = 0; j < r.n; ++j) {
      r.child[j] = n.child[keep + j];
      r.count[j] = n.count[keep + j];
      r.sep_key[j] = n.sep_key[keep + j];
      r.sep_tag[j] = n.sep_tag[keep + j];
      moved += r.count[j];
    }
    n.n = keep;
    out = {ri, moved, r.sep_key[0], r.sep_tag[0]};
    return out;
  }

  // Removes e, which is in the subtree; returns true when node is left
  // empty (the caller frees it).
  bool erase(std::uint32_t node, std::uint32_t level, const Entry &e) {
    if (level == height_) {
      Leaf &l = leaves_[node];
      const std::uint32_t pos = position(l, e);
      require(pos < l.n && l.tag[pos] == e.tag, "RankTree: corrupt tree");
      for (std::uint32_t j = pos + 1; j < l.n; ++j) {
        l.key[j - 1] = l.key[j];
        l.tag[j - 1] = l.tag[j];
      }
      return --l.n == 0;
    }
    Inner &n = inners_[node];
    const std::uint32_t i = child_for(n, e);
    const bool empty = erase(n.child[i], level + 1, e);
    --n.count[i];
    if (empty) {
      if (level + 1 == height_) {
        leaves_.release(n.child[i]);
      } else {
        inners_.release(n.child[i]);
      }
      remove_entry(n, i);
    } else if (level + 1 == height_ && n.n > 1 && n.count[i] < kLeafCap / 4) {
      // Merge an underfull leaf with a neighbour when both fit in one.
      const std::uint32_t a = i > 0 ? i - 1 : i;  // left of the pair
      if (n.count[a] + n.count[a + 1] <= kLeafCap) {
        Leaf &la = leaves_[n.child[a]];
        const Leaf &lb = leaves_[n.child[a + 1]];
        for (std::uint32_t j = 0; j < lb.n; ++j) {
          la.key[la.n + j] = lb.key[j];
          la.tag[la.n + j] = lb.tag[j];
        }
        la.n += lb.n;
        n.count[a] += n.count[a + 1];
        leaves_.release(n.child[a + 1]);
        remove_entry(n, a + 1);
      }
    }
    return n.n == 0;
  }

  static void remove_entry(Inner &n, std::uint32_t i) {
    for (std::uint32_t j = i + 1; j < n.n; ++j) {
      n.child[j - 1] = n.child[j];
      n.count[j - 1] = n.count[j];
      n.sep_key[j - 1] = n.sep_key[j];
      n.sep_tag[j - 1] = n.sep_tag[j];
    }
    --n.n;
  }

  std::vector<Entry> entry_;      // capacity: each slot's key and tie tag
  std::vector<std::uint8_t> in_;  // capacity: kIn where a slot is in the tree
  Pool<Leaf> leaves_;
  Pool<Inner> inners_;
  std::uint32_t root_ = kNil;
  std::uint32_t height_ = 0;  // inner levels above the leaves
  std::uint64_t total_ = 0;
  // set_many's work space (kept: batches no larger than an earlier one
  // allocate nothing).
  std::vector<Touched> touched_;
  std::vector<Entry> removals_, insertions_;
  // select_many's hints for the next set_many, taken at shape hints_shape_
  // (a cache: mutable, as select_many is a read of the tree), and set_many's
  // table from an entry's tag to its hint.
  mutable std::vector<Hint> hints_;
  mutable std::uint64_t hints_shape_ = 0;
  std::vector<std::uint32_t> hint_of_;
};

/// C(r) = sum_{j=1..r} j^-alpha for r = 1 .. capacity, and exact draws of a
/// rank from P(r) = r^-alpha / C(N) for any N <= capacity.
///
/// The draw's search starts from the midpoint rule for the sum,
///
///   C(r) ~ c + ((r + 1/2)^(1 - alpha)) / (1 - alpha)    (alpha != 1)
///   C(r) ~ c + ln(r + 1/2)                               (alpha = 1)
///
/// with the constant c fitted at r = capacity; inverted, it gives a rank
/// within about one of the answer (the error of the rule falls as
/// r^(-alpha-1)). From there the search gallops (steps of 1, 2, 4, ...)
/// until it brackets the answer, then bisects the bracket, so the result is
/// the exact one whatever the quality of the start.
class RankCdf {
 public:
  RankCdf(std::uint64_t capacity, double alpha)
      : alpha_(alpha), cdf_(capacity), sq_(capacity) {
    double c = 0.0, s = 0.0;
    for (std::uint64_t r = 1; r <= capacity; ++r) {
      const double w = std::pow(static_cast<double>(r), -alpha);
      c += w;
      s += w * w;
      cdf_[r - 1] = c;
      sq_[r - 1] = s;
    }
    one_minus_alpha_ = 1.0 - alpha;
    log_form_ = std::fabs(one_minus_alpha_) < 1e-9;
    if (capacity > 0)
      offset_ = cdf_[capacity - 1] -
                midpoint_sum(static_cast<double>(capacity) + 0.5);
  }

  double alpha() const { return alpha_; }
  /// C(n) = sum_{r<=n} r^-alpha.
  double total(std::uint64_t n) const { return n == 0 ? 0.0 : cdf_[n - 1]; }
  /// P(r) for the buffer size n.
  double probability(std::uint64_t r, std::uint64_t n) const {
    return std::pow(static_cast<double>(r), -alpha_) / total(n);
  }

  /// The rank (1 .. n) for u in [0, 1): smallest r with C(r) > u * C(n)
  /// (n when rounding leaves none).
  std::uint64_t draw(double u, std::uint64_t n) const {
    const double target = u * total(n);
    return first_above(target, start(target, n), n) + 1;
  }

  /// ranks[i] = draw(u[i], n) for i = 0 .. count-1, with the table's cache
  /// misses overlapped: every search's start is computed and its line of
  /// the table requested before the first search reads it.
  void draw_many(const double *u, std::size_t count, std::uint64_t n,
                 std::uint64_t *ranks) const {
    const double t = total(n);
    for (std::size_t i = 0; i < count; ++i) {
      ranks[i] = start(u[i] * t, n);
      replay::prefetch(&cdf_[ranks[i]]);
    }
    for (std::size_t i = 0; i < count; ++i)
      ranks[i] = first_above(u[i] * t, ranks[i], n) + 1;
  }

  /// Effective sample size divided by n: (sum P)^2 / (n sum P^2) =
  /// C(n)^2 / (n S(n)), S(n) = sum_{r<=n} r^-2alpha. O(1).
  double ess_fraction(std::uint64_t n) const {
    if (n == 0) return 0.0;
    const double c = total(n);
    return c * c / (static_cast<double>(n) * sq_[n - 1]);
  }

 private:
  // The midpoint rule's sum without its constant, at x = r + 1/2.
  double midpoint_sum(double x) const {
    return log_form_ ? std::log(x)
                     : std::pow(x, one_minus_alpha_) / one_minus_alpha_;
  }

  // The index (rank - 1, in 0 .. n-1) where the midpoint rule puts the
  // smallest rank with C(r) > target.
  std::uint64_t start(double target, std::uint64_t n) const {
    const double v = target - offset_;
    const double x = (log_form_ ? std::exp(v)
                                : std::pow(v * one_minus_alpha_,
                                           1.0 / one_minus_alpha_)) -
                     0.5;      // the continuous rank with C(x) = target
    if (!(x > 1.0)) return 0;  // also NaN, from a base below zero
    if (!(x < static_cast<double>(n))) return n - 1;
    return static_cast<std::uint64_t>(std::ceil(x)) - 1;
  }

  // The smallest index i < n with cdf_[i] > target, or n - 1 when there is
  // none, searched from index i: galloping away from it (cdf_ does not
  // decrease, so the test cdf_[j] > target is false up to the answer and
  // true from it) until [lo, hi] brackets the answer, then bisecting.
  std::uint64_t first_above(double target, std::uint64_t i,
                            std::uint64_t n) const {
    std::uint64_t lo, hi;
    if (cdf_[i] > target) {  // the answer is at i or below
      hi = i;
      for (std::uint64_t step = 1;; step *= 2) {
        if (step > hi) {
          lo = 0;
          break;
        }
        if (!(cdf_[hi - step] > target)) {
          lo = hi - step + 1;
          break;
        }
        hi -= step;
      }
    } else {  // above i
      lo = i + 1;
      hi = n - 1;
      for (std::uint64_t step = 1; lo < n - 1; step *= 2) {
        const std::uint64_t probe = std::min(lo + step - 1, n - 1);
        if (cdf_[probe] > target) {
          hi = probe;
          break;
        }
        if (probe == n - 1) {
          lo = n - 1;  // none above: n - 1
          break;
        }
        lo = probe + 1;
      }
      lo = std::min(lo, n - 1);
    }
    while (lo < hi) {
      const std::uint64_t mid = lo + (hi - lo) / 2;
      if (cdf_[mid] > target) {
        hi = mid;
      } else {
        lo = mid + 1;
      }
    }
    return lo;
  }

  double alpha_;
  std::vector<double> cdf_;  // capacity: cdf_[r-1] = C(r)
  std::vector<double> sq_;   // capacity: sq_[r-1] = S(r)
  // The midpoint rule of the draw's start: 1 - alpha, whether alpha is 1
  // (the log form), and the constant c fitted at r = capacity.
  double one_minus_alpha_ = 0.0;
  bool log_form_ = false;
  double offset_ = 0.0;
};

/// Returns the sampler context ctx after checking, before anything is
/// allocated, that its replay capacity fits the rank tree (slots are indexed
/// with 32 bits). `who` names the sampler in the error.
template <class Context>
const Context &rank_context(const char *who, const Context &ctx) {
  if (ctx.setup.capacity >= RankTree::kNil)
    throw InvalidArgument(std::string(who) + ": replay capacity " +
                          std::to_string(ctx.setup.capacity) +
                          " is too large for the rank tree (at most " +
                          std::to_string(RankTree::kNil - 1) + " slots)");
  return ctx;
}

}  // namespace vmfer::sdk::replay
