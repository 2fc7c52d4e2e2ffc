// vmfer/sdk/replay/sum_tree.hpp -- sum and min segment trees over replay
// slots, for proportional prioritised sampling.
//
// Proportional sampling draws slot i with probability
//
//   P(i) = p_i / sum_j p_j                       (Schaul et al. 2016, Eq. 1)
//
// A sum-tree stores the p_i at the leaves of a complete binary tree whose
// inner nodes hold the sum of their two children. Drawing u ~ U[0, total)
// and descending from the root (go left when u < sum(left), else subtract
// sum(left) and go right) finds the leaf whose prefix-sum interval contains
// u, i.e. a draw from P, in O(log N). Setting a leaf recomputes the sums on
// its path to the root, O(log N). Sums are recomputed from the children
// (never adjusted by a delta), so rounding errors do not accumulate.
//
// Layout: `leaves` = capacity rounded up to a power of two; node 1 is the
// root, node k has children 2k and 2k + 1, leaf i is node leaves + i. Unused
// leaves hold 0 (sum tree) or +inf (min tree) and are never drawn. MinTree
// keeps every node of this tree in one array. SumTree, which every draw of a
// proportional sampler descends, keeps only every third depth, in blocks of
// eight nodes that fill a cache line, and recomputes the depths between with
// the same additions (see the class): the same sums and results, a third of
// the cache lines per descent.
//
// At a million slots the trees take 16 MB (MinTree) and 9 MB (SumTree), and
// the lower levels of every descent miss the cache. find_many() and
// set_many() do a batch's descents and path updates a level at a time,
// asking for the next level's nodes of the whole group before reading the
// first of them, so that the misses overlap; their results are those of
// find() and set() one by one.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "../error.hpp"
#include "../state.hpp"
#include "prefetch.hpp"

namespace vmfer::sdk::replay {

/// Smallest power of two >= n (n >= 1).
inline std::uint64_t next_power_of_two(std::uint64_t n) {
  std::uint64_t p = 1;
  while (p < n) p <<= 1;
  return p;
}

namespace detail {
// Leaves from which MinTree::set_many works a level at a time (a smaller
// tree, a few MB, mostly sits in the cache: batching cost more than it saved
// at 1e5 slots, and saved 15-30% per change at 1e6 and 2e6; bench_samplers,
// docs/performance.md).
constexpr std::uint64_t kBatchFrom = std::uint64_t(1) << 19;

// node[k] = combine(node[2k], node[2k + 1]) for the inner nodes on the path
// from node k (a leaf) to the root.
template <class Combine>
void recompute_path(std::vector<double> &node, std::uint64_t k,
                    Combine combine) {
  for (k >>= 1; k >= 1; k >>= 1)
    node[k] = combine(node[2 * k], node[2 * k + 1]);
}

// MinTree::set_many: the leaves slots[j] <- values[j] in
// order, through set_leaf(node index, value), and the inner nodes on their
// paths, with the same result as one leaf and its path after the other.
// Below kBatchFrom leaves it is that loop. From there the leaves are set
// first and the paths then recomputed a level at a time, each level's
// children requested for the whole batch before the first is read (a node
// on two paths is recomputed twice, to the same value). path grows to n
// once.
template <class SetLeaf, class Combine>
void set_paths(std::vector<double> &node, std::uint64_t leaves,
               std::vector<std::uint64_t> &path, const std::uint64_t *slots,
               const double *values, std::size_t n, SetLeaf &&set_leaf,
               Combine combine) {
  if (leaves < kBatchFrom) {
    for (std::size_t j = 0; j < n; ++j) {
      set_leaf(leaves + slots[j], values[j]);
      recompute_path(node, leaves + slots[j], combine);
    }
    return;
  }
  for (std::size_t j = 0; j < n; ++j) prefetch(&node[leaves + slots[j]]);
  path.resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    set_leaf(leaves + slots[j], values[j]);
    path[j] = (leaves + slots[j]) >> 1;
  }
  for (std::uint64_t width = leaves >> 1; width >= 1; width >>= 1) {
    for (std::size_t j = 0; j < n; ++j) prefetch(&node[2 * path[j]]);
    for (std::size_t j = 0; j < n; ++j) {
      const std::uint64_t k = path[j];
      node[k] = combine(node[2 * k], node[2 * k + 1]);
      path[j] = k >> 1;
    }
  }
}
}  // namespace detail

/// Sum segment tree over `capacity` non-negative values (doubles).
///
/// It is the complete binary sum tree of the file comment, stored in blocks
/// of eight: only every third depth, counted up from the leaves, is kept in
/// memory, and the two depths between are recomputed from it when needed.
/// Below a node the eight nodes three depths down are consecutive and fill
/// one cache line, and the sums of the binary tree in between are the same
/// additions in the same order,
///
///   node(k) = ((c0 + c1) + (c2 + c3)) + ((c4 + c5) + (c6 + c7)),
///
/// so every inner sum, every comparison of a descent and every result is
/// that of the binary tree, bit for bit, while a descent or a path reads one
/// line per three depths instead of one per depth (at 2^20 leaves: 7 lines
/// instead of 20), and the tree takes 8/7 of its leaves' memory instead of
/// twice.
class SumTree {
 public:
  explicit SumTree(std::uint64_t capacity)
      : capacity_(capacity),
        leaves_(next_power_of_two(capacity < 1 ? 1 : capacity)) {
    std::uint32_t depth = 0;  // of the leaves: leaves_ = 2^depth
    while ((std::uint64_t(1) << depth) < leaves_) ++depth;
    top_depth_ = depth % 3;
    std::size_t size = 0;
    for (std::uint32_t d = top_depth_; d <= depth; d += 3) {
      offset_.push_back(size);
      size += std::max<std::size_t>(kBlock, std::size_t(1) << d);
    }
    node_.assign(size, 0.0);
  }

  std::uint64_t capacity() const { return capacity_; }

  /// Sets leaf i to value v >= 0 (finite). O(log N).
  void set(std::uint64_t i, double v) {
    set_leaf(i, v);
    for (std::size_t s = offset_.size() - 1; s > 0; --s) {
      i /= kBlock;
      level(s - 1)[i] = block_sum(level(s) + kBlock * i, 3);
    }
    resum_root();
  }

  /// set(slots[j], values[j]) for j = 0 .. n-1 in that order, with the
  /// same result: every sum is recomputed from its children, so the tree
  /// ends the same whatever the order of the paths. The leaves are set
  /// first and then the stored depths above them one at a time, each
  /// depth's blocks requested for the whole batch before the first is read.
  void set_many(const std::uint64_t *slots, const double *values,
                std::size_t n) {
    const std::size_t leaf_level = offset_.size() - 1;
    for (std::size_t j = 0; j < n; ++j) prefetch(level(leaf_level) + slots[j]);
    path_.resize(n);
    for (std::size_t j = 0; j < n; ++j) {
      set_leaf(slots[j], values[j]);
      path_[j] = slots[j] / kBlock;
    }
    for (std::size_t s = leaf_level; s > 0; --s) {
      const double *below = level(s);
      double *above = level(s - 1);
      for (std::size_t j = 0; j < n; ++j) prefetch(below + kBlock * path_[j]);
      for (std::size_t j = 0; j < n; ++j) {
        above[path_[j]] = block_sum(below + kBlock * path_[j], 3);
        path_[j] /= kBlock;
      }
    }
    resum_root();
  }

  double get(std::uint64_t i) const { return leaf(i); }
  /// sum_i p_i.
  double total() const { return root_; }
  /// sum_i p_i^2 (for the effective sample size (sum p)^2 / sum p^2).
  double sum_squares() const { return squares_ < 0.0 ? 0.0 : squares_; }

  /// The leaf whose prefix interval [sum_{j<i} p_j, sum_{j<=i} p_j) holds u,
  /// for u in [0, total()). A u at or beyond total() (rounding) yields the
  /// last leaf with a non-zero value. Precondition: total() > 0.
  std::uint64_t find(double u) const {
    std::uint64_t k = descend(level(0), top_depth_, u);
    for (std::size_t s = 1; s < offset_.size(); ++s)
      k = kBlock * k + descend(level(s) + kBlock * k, 3, u);
    return k;
  }

  /// out[j] = find(u[j]) for j = 0 .. n-1: the descents of kGroup draws at
  /// a time, a stored depth at a time, each depth's blocks requested for the
  /// whole group before the first is read.
  void find_many(const double *u, std::size_t n, std::uint64_t *out) const {
    for (std::size_t g = 0; g < n; g += kGroup) {
      const std::size_t m = std::min(kGroup, n - g);
      std::uint64_t k[kGroup];
      double rest[kGroup];
      for (std::size_t j = 0; j < m; ++j) {
        rest[j] = u[g + j];
        k[j] = descend(level(0), top_depth_, rest[j]);
      }
      for (std::size_t s = 1; s < offset_.size(); ++s) {
        const double *blocks = level(s);
        for (std::size_t j = 0; j < m; ++j) prefetch(blocks + kBlock * k[j]);
        for (std::size_t j = 0; j < m; ++j)
          k[j] = kBlock * k[j] + descend(blocks + kBlock * k[j], 3, rest[j]);
      }
      for (std::size_t j = 0; j < m; ++j) out[g + j] = k[j];
    }
  }

  /// Sets every leaf from values (capacity entries) in O(N).
  void assign(const std::vector<double> &values) {
    require(values.size() == capacity_, "SumTree::assign: wrong size");
    std::fill(node_.begin(), node_.end(), 0.0);
    double *leaves = level(offset_.size() - 1);
    for (std::uint64_t i = 0; i < capacity_; ++i) leaves[i] = values[i];
    for (std::size_t s = offset_.size() - 1; s > 0; --s) {
      const std::size_t count = std::size_t(1) << (top_depth_ + 3 * (s - 1));
      for (std::size_t i = 0; i < count; ++i)
        level(s - 1)[i] = block_sum(level(s) + kBlock * i, 3);
    }
    resum_root();
    resync_squares();
  }

  /// Writes the leaves and the running sum of squares, so that load()
  /// continues bit-identically (the inner sums follow from the leaves).
  void save(StateWriter &w) const {
    const double *leaves = level(offset_.size() - 1);
    w.vector(std::vector<double>(leaves, leaves + capacity_));
    w.value(squares_);
    w.value(changes_);
  }
  /// Reads what save() wrote. Throws IoError, leaving the tree unchanged,
  /// for another capacity or a leaf that is negative or not finite.
  void load(StateReader &r) {
    std::vector<double> leaves;
    r.vector(leaves, static_cast<std::int64_t>(capacity_));
    const double squares = r.value<double>();
    const std::uint64_t changes = r.value<std::uint64_t>();
    for (std::uint64_t i = 0; i < leaves.size(); ++i)
      if (!(leaves[i] >= 0.0 && leaves[i] < kInfinity))
        throw IoError("SumTree: state holds a bad value at leaf " +
                      std::to_string(i));
    if (!(squares >= -kInfinity && squares < kInfinity))
      throw IoError("SumTree: state holds a bad sum of squares");
    assign(leaves);
    squares_ = squares;
    changes_ = changes;
  }

 private:
  static constexpr double kInfinity = std::numeric_limits<double>::infinity();
  // Nodes per block: three depths of the binary tree, one 64-byte line.
  static constexpr std::size_t kBlock = 8;
  // Descents of find_many() in flight together.
  static constexpr std::size_t kGroup = 32;

  // A block's first node is on a line boundary.
  struct alignas(64) Line {
    double node[kBlock];
  };
  // The stored depths as one array of doubles on whole lines (std::vector
  // aligns an over-aligned type since C++17).
  class Nodes {
   public:
    void assign(std::size_t n, double v) {
      lines_.assign((n + kBlock - 1) / kBlock, Line{});
      size_ = n;
      std::fill(data(), data() + size_, v);
    }
    double *data() { return lines_.empty() ? nullptr : lines_[0].node; }
    const double *data() const {
      return lines_.empty() ? nullptr : lines_[0].node;
    }
    double *begin() { return data(); }
    double *end() { return data() + size_; }

   private:
    std::vector<Line> lines_;
    std::size_t size_ = 0;
  };

  // Stored depth s (0 = the top, top_depth_; the last = the leaves).
  double *level(std::size_t s) { return node_.data() + offset_[s]; }
  const double *level(std::size_t s) const { return node_.data() + offset_[s]; }
  double leaf(std::uint64_t i) const { return level(offset_.size() - 1)[i]; }

  // The binary tree's sum of the 2^t nodes v (t <= 3, the last depth of a
  // subtree of t depths below its root), pair by pair up to the root.
  static double block_sum(const double *v, std::uint32_t t) {
    switch (t) {
      case 0:
        return v[0];
      case 1:
        return v[0] + v[1];
      case 2:
        return (v[0] + v[1]) + (v[2] + v[3]);
      default:
        return ((v[0] + v[1]) + (v[2] + v[3])) +
               ((v[4] + v[5]) + (v[6] + v[7]));
    }
  }

  // t steps of a descent (t <= 3) from a node whose 2^t nodes t depths down
  // are v, with u in the node's interval: returns which of v holds u, and
  // makes u relative to it. At each depth the step of the binary tree: to
  // the right child only when u is not below the left child's sum and the
  // right subtree can hold mass, which protects against u >= total() after
  // rounding landing on an empty leaf.
  static std::uint32_t descend(const double *v, std::uint32_t t, double &u) {
    std::uint32_t k = 0;
    if (t == 3) {
      const double pair[4] = {v[0] + v[1], v[2] + v[3], v[4] + v[5],
                              v[6] + v[7]};
      k = step(pair[0] + pair[1], pair[2] + pair[3], u);
      k = 2 * k + step(pair[2 * k], pair[2 * k + 1], u);
    } else if (t == 2) {
      k = step(v[0] + v[1], v[2] + v[3], u);
    } else if (t == 0) {
      return 0;
    }
    return 2 * k + step(v[2 * k], v[2 * k + 1], u);
  }
  //
  // Without a branch: the direction is even odds at every depth, and a
  // mispredicted branch per depth cost more than the descent's loads from
  // the cache (bench/samplers). u - left * 0 is u, so the arithmetic is the
  // binary tree's.
  static std::uint32_t step(double left, double right, double &u) {
    const std::uint32_t r = std::uint32_t(!(u < left)) & !(right <= 0.0);
    u -= left * double(r);
    return r;
  }

  // The root from the top stored depth.
  void resum_root() { root_ = block_sum(level(0), top_depth_); }

  // Leaf i <- v, with the running sum of squares for the effective sample
  // size, resynchronised exactly once per `capacity` changes so drift stays
  // bounded. The sums above are the caller's.
  void set_leaf(std::uint64_t i, double v) {
    double &x = level(offset_.size() - 1)[i];
    const double old = x;
    x = v;
    squares_ += v * v - old * old;
    if (++changes_ >= capacity_) resync_squares();
  }

  void resync_squares() {
    double s = 0.0;
    for (std::uint64_t i = 0; i < capacity_; ++i) s += leaf(i) * leaf(i);
    squares_ = s;
    changes_ = 0;
  }

  std::uint64_t capacity_;
  std::uint64_t leaves_;
  std::uint32_t top_depth_ = 0;      // depth of the top stored level (0-2)
  std::vector<std::size_t> offset_;  // node_ index of each stored depth
  Nodes node_;
  double root_ = 0.0;  // total(): the sum of the top stored depth
  double squares_ = 0.0;
  std::uint64_t changes_ = 0;
  std::vector<std::uint64_t>
      path_;  // set_many(): the batch's blocks of a depth
};

/// Min segment tree over `capacity` values; empty leaves are +inf. Gives the
/// smallest priority in the buffer, which fixes PER's largest importance
/// weight max_j w_j = (N * p_min / sum p)^-beta.
class MinTree {
 public:
  explicit MinTree(std::uint64_t capacity)
      : capacity_(capacity),
        leaves_(next_power_of_two(capacity < 1 ? 1 : capacity)),
        node_(2 * leaves_, kEmpty) {}

  static constexpr double kEmpty = std::numeric_limits<double>::infinity();

  void set(std::uint64_t i, double v) {
    node_[leaves_ + i] = v;
    detail::recompute_path(node_, leaves_ + i, smaller);
  }
  /// set(slots[j], values[j]) for j = 0 .. n-1 in that order, from
  /// kBatchFrom leaves a level at a time (detail::set_paths); the same
  /// result.
  void set_many(const std::uint64_t *slots, const double *values,
                std::size_t n) {
    detail::set_paths(
        node_, leaves_, path_, slots, values, n,
        [this](std::uint64_t k, double v) { node_[k] = v; }, smaller);
  }
  double get(std::uint64_t i) const { return node_[leaves_ + i]; }
  /// min_i p_i over set leaves; +inf when none is set.
  double min() const { return node_[1]; }

  /// Sets every leaf from values (capacity entries; kEmpty for unused).
  void assign(const std::vector<double> &values) {
    require(values.size() == capacity_, "MinTree::assign: wrong size");
    std::fill(node_.begin(), node_.end(), kEmpty);
    for (std::uint64_t i = 0; i < capacity_; ++i)
      node_[leaves_ + i] = values[i];
    for (std::uint64_t k = leaves_ - 1; k >= 1; --k)
      node_[k] = smaller(node_[2 * k], node_[2 * k + 1]);
  }

  /// Writes the leaves (the inner minima follow from them).
  void save(StateWriter &w) const {
    w.vector(std::vector<double>(node_.begin() + leaves_,
                                 node_.begin() + leaves_ + capacity_));
  }
  /// Reads what save() wrote. Throws IoError, leaving the tree unchanged,
  /// for another capacity or a NaN leaf.
  void load(StateReader &r) {
    std::vector<double> leaves;
    r.vector(leaves, static_cast<std::int64_t>(capacity_));
    for (std::uint64_t i = 0; i < leaves.size(); ++i)
      if (leaves[i] != leaves[i])
        throw IoError("MinTree: state holds NaN at leaf " + std::to_string(i));
    assign(leaves);
  }

 private:
  static double smaller(double a, double b) { return a < b ? a : b; }

  std::uint64_t capacity_;
  std::uint64_t leaves_;
  std::vector<double> node_;
  std::vector<std::uint64_t> path_;  // set_many(): the batch's nodes of a level
};

}  // namespace vmfer::sdk::replay
