// recency.hpp -- the stored replay slots in the order they were written, so
// that the r-th most recent one is found in O(log N) whatever order the
// slots arrive in.
//
// Every write of a slot appends it at the next position of a timeline and
// retires the position it held before. A Fenwick tree over the positions
// counts the live ones, so "the live position with rank j" is a descent of
// the tree. When the timeline is full (twice the capacity), the live
// positions are packed to its front. In the host's ring order the oldest
// slot is always the one rewritten, so live positions stay contiguous, but
// nothing here relies on that.
#pragma once

#include <algorithm>
#include <cstdint>
#include <limits>
#include <vector>

class Recency {
 public:
  explicit Recency(std::uint64_t capacity)
      : where_(capacity, kNone), tree_(2 * capacity + 1, 0) {
    top_ = 1;
    while (top_ * 2 <= 2 * capacity) top_ *= 2;
  }

  /// Number of stored slots (N).
  std::uint64_t size() const { return live_; }

  /// Slot (< capacity) now holds the newest transition.
  void write(std::uint64_t slot) {
    if (where_[slot] != kNone) {
      add(where_[slot], -1);
      where_[slot] = kNone;
      --live_;
    }
    if (order_.size() == tree_.size() - 1) assign(oldest_first());
    where_[slot] = order_.size();
    order_.push_back(slot);
    add(where_[slot], +1);
    ++live_;
  }

  /// The r-th most recent slot: r = 0 is the newest, r < size().
  std::uint64_t newest(std::uint64_t r) const {
    // Find the live position with rank j = size() - r (1-based, oldest
    // first): the largest prefix whose count is below j, plus one.
    std::uint64_t j = live_ - r, pos = 0;
    for (std::uint64_t step = top_; step > 0; step /= 2)
      if (pos + step < tree_.size() && tree_[pos + step] < j) {
        pos += step;
        j -= tree_[pos];
      }
    return order_[pos];  // position pos + 1 in the tree's 1-based indexing
  }

  /// The stored slots, oldest first (what save() writes).
  std::vector<std::uint64_t> oldest_first() const {
    std::vector<std::uint64_t> out;
    out.reserve(live_);
    for (std::uint64_t p = 0; p < order_.size(); ++p)
      if (where_[order_[p]] == p) out.push_back(order_[p]);
    return out;
  }

  /// Replaces the contents by `slots`, oldest first: distinct slots below
  /// the capacity (checked by the caller).
  void assign(const std::vector<std::uint64_t> &slots) {
    std::fill(where_.begin(), where_.end(), kNone);
    order_ = slots;
    live_ = slots.size();
    // Linear Fenwick construction: every node adds itself to its parent.
    std::fill(tree_.begin(), tree_.end(), 0);
    for (std::uint64_t p = 0; p < slots.size(); ++p) {
      where_[slots[p]] = p;
      tree_[p + 1] = 1;
    }
    for (std::uint64_t i = 1; i < tree_.size(); ++i) {
      const std::uint64_t parent = i + (i & (~i + 1));
      if (parent < tree_.size()) tree_[parent] += tree_[i];
    }
  }

 private:
  static constexpr std::uint64_t kNone =
      std::numeric_limits<std::uint64_t>::max();

  void add(std::uint64_t position, std::int64_t delta) {
    for (std::uint64_t i = position + 1; i < tree_.size(); i += i & (~i + 1))
      tree_[i] += static_cast<std::uint64_t>(delta);
  }

  std::vector<std::uint64_t> order_;  // the slot written at each position
  std::vector<std::uint64_t> where_;  // capacity: a slot's live position
  std::vector<std::uint64_t> tree_;   // Fenwick tree of live positions
  std::uint64_t top_ = 1;             // largest power of two <= 2 capacity
  std::uint64_t live_ = 0;
};
