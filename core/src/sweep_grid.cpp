#include "haptics/sweep_grid.h"

#include <algorithm>
#include <charconv>
#include <set>

#include "haptics/check.h"

namespace haptics {

namespace {

bool ParseInteger(std::string_view text, long long& out) {
  if (text.empty()) return false;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), out);
  return ec == std::errc() && end == text.data() + text.size();
}

// "3", "3-5", "3-5, 9" for sorted points; at most `limit` runs, then "…".
std::string DescribePoints(const std::vector<long long>& sorted, std::size_t limit = 4) {
  std::string out;
  std::size_t runs = 0;
  for (std::size_t i = 0; i < sorted.size();) {
    std::size_t j = i;
    while (j + 1 < sorted.size() && sorted[j + 1] == sorted[j] + 1) ++j;
    if (runs == limit) return out + ", …";
    if (runs++) out += ", ";
    out += std::to_string(sorted[i]);
    if (j > i) out += "-" + std::to_string(sorted[j]);
    i = j + 1;
  }
  return out;
}

}  // namespace

bool PathsOverlap(std::string_view a, std::string_view b) {
  if (a.size() > b.size()) std::swap(a, b);
  return b.substr(0, a.size()) == a && (b.size() == a.size() || b[a.size()] == '.');
}

SweepGrid::SweepGrid(std::vector<SweepAxis> axes) : axes_(std::move(axes)) {
  if (axes_.empty()) throw ParamError("--grid", "a sweep needs at least one --grid PATH=VALUES");
  size_ = 1;
  for (std::size_t a = 0; a < axes_.size(); ++a) {
    const SweepAxis& axis = axes_[a];
    const std::string what = "--grid " + axis.path;
    if (axis.path.empty()) throw ParamError("--grid", "empty path (expected PATH=VALUES)");
    if (axis.values.empty()) throw ParamError(what, "has no values");
    std::set<std::string_view> seen;
    for (const std::string& v : axis.values) {
      if (!seen.insert(v).second) throw ParamError(what, "value " + v + " is given twice");
    }
    for (std::size_t b = 0; b < a; ++b) {
      if (PathsOverlap(axes_[b].path, axis.path)) {
        throw ParamError(what, axes_[b].path == axis.path ? "the path is given twice"
                                                          : "overlaps --grid " + axes_[b].path);
      }
    }
    const long long count = static_cast<long long>(axis.values.size());
    if (count > kMaxSweepPoints / size_) {
      throw ParamError(what, "the grid would exceed " + std::to_string(kMaxSweepPoints) + " points");
    }
    size_ *= count;
  }
}

std::vector<std::size_t> SweepGrid::ValueIndices(long long point) const {
  std::vector<std::size_t> out(axes_.size());
  for (std::size_t a = axes_.size(); a-- > 0;) {
    const long long count = static_cast<long long>(axes_[a].values.size());
    out[a] = static_cast<std::size_t>(point % count);
    point /= count;
  }
  return out;
}

SweepAssignment SweepGrid::Assignment(long long point) const {
  const std::vector<std::size_t> idx = ValueIndices(point);
  SweepAssignment out;
  for (std::size_t a = 0; a < axes_.size(); ++a) out.emplace_back(axes_[a].path, axes_[a].values[idx[a]]);
  return out;
}

std::vector<std::string> IntegerRange(std::string_view text, const std::string& what) {
  const std::size_t dots = text.find("..");
  long long lo = 0, hi = 0;
  if (dots == std::string_view::npos || !ParseInteger(text.substr(0, dots), lo) ||
      !ParseInteger(text.substr(dots + 2), hi)) {
    throw ParamError(what, "\"" + std::string(text) + "\" is not an integer range a..b");
  }
  if (hi < lo) throw ParamError(what, "the range " + std::string(text) + " is empty");
  // hi − lo may overflow for extreme bounds: compare in two steps.
  if (hi - kMaxSweepPoints >= lo) {
    throw ParamError(what, "the range " + std::string(text) + " holds more than " +
                               std::to_string(kMaxSweepPoints) + " values");
  }
  std::vector<std::string> out;
  for (long long v = lo; v <= hi; ++v) out.push_back(std::to_string(v));
  return out;
}

Shard MakeShard(long long index, long long count, const std::string& what) {
  if (count < 1 || count > kMaxSweepShards) {
    throw ParamError(what, "the shard count " + std::to_string(count) + " must be in [1, " +
                               std::to_string(kMaxSweepShards) + "]");
  }
  if (index < 0 || index >= count) {
    throw ParamError(what, "the shard index " + std::to_string(index) + " must be in [0, " +
                               std::to_string(count - 1) + "]");
  }
  return {index, count};
}

Shard ParseShard(std::string_view text, const std::string& what) {
  const std::size_t slash = text.find('/');
  long long index = 0, count = 0;
  if (slash == std::string_view::npos || !ParseInteger(text.substr(0, slash), index) ||
      !ParseInteger(text.substr(slash + 1), count)) {
    throw ParamError(what, "\"" + std::string(text) + "\" is not I/N (shard I of N, 0 <= I < N)");
  }
  return MakeShard(index, count, what);
}

PointRange ShardRange(long long size, Shard shard) {
  // size ≤ kMaxSweepPoints and count ≤ kMaxSweepShards: the products fit in 64 bits.
  return {shard.index * size / shard.count, (shard.index + 1) * size / shard.count};
}

void CheckShardCover(const std::vector<std::pair<std::string, std::vector<long long>>>& inputs, long long size) {
  std::vector<int> owner(static_cast<std::size_t>(size), -1);
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    const auto& [name, points] = inputs[i];
    for (const long long p : points) {
      if (p < 0 || p >= size) {
        throw ParamError(name, "point " + std::to_string(p) + " is outside the grid of " + std::to_string(size) +
                                   " points");
      }
      int& o = owner[static_cast<std::size_t>(p)];
      if (o >= 0) {
        throw ParamError(name, "point " + std::to_string(p) + " is also in " + inputs[static_cast<std::size_t>(o)].first +
                                   " (overlapping shards)");
      }
      o = static_cast<int>(i);
    }
  }
  std::vector<long long> missing;
  for (long long p = 0; p < size; ++p) {
    if (owner[static_cast<std::size_t>(p)] < 0) missing.push_back(p);
  }
  if (!missing.empty()) {
    throw ParamError("", std::to_string(missing.size()) + " of the grid's " + std::to_string(size) +
                             " points are missing (a shard not given?): points " + DescribePoints(missing));
  }
}

}  // namespace haptics
