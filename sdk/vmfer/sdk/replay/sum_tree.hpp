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
// leaves hold 0 (sum tree) or +inf (min tree) and are never drawn.
//
// At a million slots the tree takes 16 MB and the lower levels of every
// descent miss the cache. find_many() and set_many() do a batch's
// descents and path updates a level at a time, asking for the next level's
// nodes of the whole group before reading the first of them, so that the
// misses overlap; their results are those of find() and set() one by one.
// MinTree::set_many() does the same for the min tree.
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
// Leaves from which the trees' batched calls work a level at a time (a
// smaller tree, a few MB, mostly sits in the cache: batching cost more than
// it saved at 1e5 slots, and saved 15-30% per draw or change at 1e6 and 2e6;
// bench_samplers, docs/performance.md).
constexpr std::uint64_t kBatchFrom = std::uint64_t(1) << 19;

// node[k] = combine(node[2k], node[2k + 1]) for the inner nodes on the path
// from node k (a leaf) to the root.
template <class Combine>
void recompute_path(std::vector<double> &node, std::uint64_t k,
                    Combine combine) {
  for (k >>= 1; k >= 1; k >>= 1)
    node[k] = combine(node[2 * k], node[2 * k + 1]);
}

// The set_many of SumTree and MinTree: the leaves slots[j] <- values[j] in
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
class SumTree {
 public:
  explicit SumTree(std::uint64_t capacity)
      : capacity_(capacity),
        leaves_(next_power_of_two(capacity < 1 ? 1 : capacity)),
        node_(2 * leaves_, 0.0) {}

  std::uint64_t capacity() const { return capacity_; }

  /// Sets leaf i to value v >= 0 (finite). O(log N).
  void set(std::uint64_t i, double v) {
    set_leaf(leaves_ + i, v);
    detail::recompute_path(node_, leaves_ + i, plus);
  }

  /// set(slots[j], values[j]) for j = 0 .. n-1 in that order, with the
  /// same result: every sum is recomputed from its children, so the tree
  /// ends the same whatever the order of the paths. From 2^19 leaves on,
  /// the leaves are set first and then the inner sums a level at a time
  /// (detail::set_paths).
  void set_many(const std::uint64_t *slots, const double *values,
                std::size_t n) {
    detail::set_paths(
        node_, leaves_, path_, slots, values, n,
        [this](std::uint64_t k, double v) { set_leaf(k, v); }, plus);
  }

  double get(std::uint64_t i) const { return node_[leaves_ + i]; }
  /// sum_i p_i.
  double total() const { return node_[1]; }
  /// sum_i p_i^2 (for the effective sample size (sum p)^2 / sum p^2).
  double sum_squares() const { return squares_ < 0.0 ? 0.0 : squares_; }

  /// The leaf whose prefix interval [sum_{j<i} p_j, sum_{j<=i} p_j) holds u,
  /// for u in [0, total()). A u at or beyond total() (rounding) yields the
  /// last leaf with a non-zero value. Precondition: total() > 0.
  std::uint64_t find(double u) const {
    std::uint64_t k = 1;
    while (k < leaves_) descend(k, u);
    return k - leaves_;
  }

  /// out[j] = find(u[j]) for j = 0 .. n-1. From 2^19 leaves on, the
  /// descents of kGroup draws at a time, a level at a time, each level's
  /// children requested for the whole group before the first is read.
  void find_many(const double *u, std::size_t n, std::uint64_t *out) const {
    if (leaves_ < detail::kBatchFrom) {
      for (std::size_t j = 0; j < n; ++j) out[j] = find(u[j]);
      return;
    }
    for (std::size_t g = 0; g < n; g += kGroup) {
      const std::size_t m = std::min(kGroup, n - g);
      std::uint64_t k[kGroup];
      double rest[kGroup];
      for (std::size_t j = 0; j < m; ++j) {
        k[j] = 1;
        rest[j] = u[g + j];
      }
      for (std::uint64_t width = 1; width < leaves_; width <<= 1) {
        for (std::size_t j = 0; j < m; ++j) prefetch(&node_[2 * k[j]]);
        for (std::size_t j = 0; j < m; ++j) descend(k[j], rest[j]);
      }
      for (std::size_t j = 0; j < m; ++j) out[g + j] = k[j] - leaves_;
    }
  }

  /// Sets every leaf from values (capacity entries) in O(N).
  void assign(const std::vector<double> &values) {
    require(values.size() == capacity_, "SumTree::assign: wrong size");
    std::fill(node_.begin(), node_.end(), 0.0);
    for (std::uint64_t i = 0; i < capacity_; ++i)
      node_[leaves_ + i] = values[i];
    for (std::uint64_t k = leaves_ - 1; k >= 1; --k)
      node_[k] = node_[2 * k] + node_[2 * k + 1];
    resync_squares();
  }

  /// Writes the leaves and the running sum of squares, so that load()
  /// continues bit-identically (the inner sums follow from the leaves).
  void save(StateWriter &w) const {
    w.vector(std::vector<double>(node_.begin() + leaves_,
                                 node_.begin() + leaves_ + capacity_));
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
  static double plus(double a, double b) { return a + b; }
  // Descents of find_many() in flight together.
  static constexpr std::size_t kGroup = 32;

  // Leaf k (a node index) <- v, with the running sum of squares for the
  // effective sample size, resynchronised exactly once per `capacity`
  // changes so drift stays bounded. The inner sums are the caller's.
  void set_leaf(std::uint64_t k, double v) {
    const double old = node_[k];
    node_[k] = v;
    squares_ += v * v - old * old;
    if (++changes_ >= capacity_) resync_squares();
  }

  // One step of a descent from inner node k with u in its interval: to the
  // child whose interval holds u, u made relative to it. Right only when
  // the right subtree can hold mass, which protects against u >= total()
  // after rounding landing on an empty leaf.
  void descend(std::uint64_t &k, double &u) const {
    const double left = node_[2 * k];
    if (u < left || node_[2 * k + 1] <= 0.0) {
      k = 2 * k;
    } else {
      u -= left;
      k = 2 * k + 1;
    }
  }

  void resync_squares() {
    double s = 0.0;
    for (std::uint64_t i = 0; i < capacity_; ++i) {
      const double v = node_[leaves_ + i];
      s += v * v;
    }
    squares_ = s;
    changes_ = 0;
  }

  std::uint64_t capacity_;
  std::uint64_t leaves_;
  std::vector<double> node_;  // 2 * leaves_: node 1 the root
  double squares_ = 0.0;
  std::uint64_t changes_ = 0;
  std::vector<std::uint64_t> path_;  // set_many(): the batch's nodes of a level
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
  /// set(slots[j], values[j]) for j = 0 .. n-1 in that order, batched as
  /// SumTree::set_many; the same result.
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
