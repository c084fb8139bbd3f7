// Parameter sweeps: the grid, its order, its shards, and checking that shards cover it.
//
// A grid is the product of its axes, each a configuration path and its values (JSON
// text: this library does not parse it). Points are numbered 0 … size−1 in grid
// order, the first axis varying slowest and the last fastest, as nested loops written
// in the order the axes were given:
//
//   value index of axis a at point p = ⌊p / stride_a⌋ mod count_a,   stride_a = ∏_{b>a} count_b
//
// Shard I of N (0 ≤ I < N) is the contiguous block of points
//
//   [⌊I·size/N⌋, ⌊(I+1)·size/N⌋)
//
// so shards 0 … N−1 hold every point exactly once, in grid order when concatenated;
// with N > size, some shards are empty. Sizes differ by at most one point.
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace haptics {

//! Points a grid may hold (the product of its axes' counts).
inline constexpr long long kMaxSweepPoints = 100000;
//! Shards a grid may be split into.
inline constexpr long long kMaxSweepShards = 100000;

struct SweepAxis {
  std::string path;                 //!< dotted configuration path ("estimator.smnn.alpha")
  std::vector<std::string> values;  //!< JSON text of each value, in order
};

//! One value of every axis: (path, JSON text) in axis order.
using SweepAssignment = std::vector<std::pair<std::string, std::string>>;

class SweepGrid {
 public:
  SweepGrid() = default;
  //! Throws ParamError "--grid PATH" for an empty axis, a duplicate value, a path given
  //! twice or inside another axis' path (environment and environment.k), or a product
  //! of more than kMaxSweepPoints points; "--grid" without axes.
  explicit SweepGrid(std::vector<SweepAxis> axes);

  long long size() const { return size_; }
  const std::vector<SweepAxis>& axes() const { return axes_; }
  //! Each axis' value index at `point` (0 ≤ point < size()).
  std::vector<std::size_t> ValueIndices(long long point) const;
  SweepAssignment Assignment(long long point) const;

 private:
  std::vector<SweepAxis> axes_;
  long long size_ = 0;
};

//! True when `a` and `b` are the same path or one lies inside the other at a dot.
bool PathsOverlap(std::string_view a, std::string_view b);

//! The integers a, a+1, …, b of "a..b" (either may be negative) as JSON text. ParamError
//! at `what` when the text is not such a range, when b < a (empty), or when it holds
//! more than kMaxSweepPoints values.
std::vector<std::string> IntegerRange(std::string_view text, const std::string& what);

struct Shard {
  long long index = 0;  //!< I, 0 ≤ I < count
  long long count = 1;  //!< N
};
//! "I/N"; ParamError at `what` unless 0 ≤ I < N ≤ kMaxSweepShards.
Shard ParseShard(std::string_view text, const std::string& what);
//! Builds a shard from an index and a count given separately (the environment's).
Shard MakeShard(long long index, long long count, const std::string& what);

struct PointRange {
  long long begin = 0, end = 0;  //!< [begin, end)
  long long size() const { return end - begin; }
};
//! The points of `shard` in a grid of `size` points (the header's formula).
PointRange ShardRange(long long size, Shard shard);

//! The points each input (a name and its points) holds, joined. Throws ParamError when
//! a point lies outside [0, size), when a point is in two inputs or twice in one
//! (overlapping shards), or when points are missing (a shard not given), naming the
//! inputs and the points.
void CheckShardCover(const std::vector<std::pair<std::string, std::vector<long long>>>& inputs, long long size);

}  // namespace haptics
