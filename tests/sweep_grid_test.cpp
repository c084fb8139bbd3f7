// The sweep grid: its order against nested loops, shards against the whole grid, and
// the cover check that merging relies on.
#include "haptics/sweep_grid.h"

#include <gtest/gtest.h>

#include <set>

#include "haptics/check.h"

namespace haptics {
namespace {

SweepGrid Grid(std::vector<std::size_t> counts) {
  std::vector<SweepAxis> axes;
  for (std::size_t a = 0; a < counts.size(); ++a) {
    SweepAxis axis{"axis" + std::to_string(a), {}};
    for (std::size_t v = 0; v < counts[a]; ++v) axis.values.push_back(std::to_string(v));
    axes.push_back(axis);
  }
  return SweepGrid(axes);
}

// The message of the ParamError `f` throws ("" when it does not throw).
template <class F>
std::string ErrorOf(F f) {
  try {
    f();
  } catch (const ParamError& e) {
    return e.what();
  }
  return "";
}

TEST(SweepGrid, OrderIsNestedLoopsFirstAxisOutermost) {
  const SweepGrid g = Grid({2, 3, 4});
  ASSERT_EQ(g.size(), 24);
  long long p = 0;
  for (std::size_t i = 0; i < 2; ++i) {
    for (std::size_t j = 0; j < 3; ++j) {
      for (std::size_t k = 0; k < 4; ++k, ++p) {
        EXPECT_EQ(g.ValueIndices(p), (std::vector<std::size_t>{i, j, k})) << p;
        const SweepAssignment a = g.Assignment(p);
        EXPECT_EQ(a[0], (std::pair<std::string, std::string>{"axis0", std::to_string(i)}));
        EXPECT_EQ(a[2].second, std::to_string(k));
      }
    }
  }
}

TEST(SweepGrid, RejectsBadAxes) {
  EXPECT_NE(ErrorOf([] { SweepGrid(std::vector<SweepAxis>{}); }).find("--grid"), std::string::npos);
  EXPECT_NE(ErrorOf([] { SweepGrid(std::vector<SweepAxis>{{"seed", {}}}); }).find("--grid seed: has no values"), std::string::npos);
  EXPECT_NE(ErrorOf([] { SweepGrid(std::vector<SweepAxis>{{"seed", {"1", "1"}}}); }).find("value 1 is given twice"), std::string::npos);
  EXPECT_NE(ErrorOf([] { SweepGrid(std::vector<SweepAxis>{{"seed", {"1"}}, {"seed", {"2"}}}); }).find("--grid seed: the path is given twice"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { SweepGrid(std::vector<SweepAxis>{{"environment", {"1"}}, {"environment.k", {"2"}}}); })
                .find("--grid environment.k: overlaps --grid environment"),
            std::string::npos);
  // environment.kv is another key than environment.k: no overlap.
  EXPECT_EQ(ErrorOf([] { SweepGrid(std::vector<SweepAxis>{{"environment.k", {"1"}}, {"environment.kv", {"2"}}}); }), "");
  // 1000 × 1000 points exceed the cap, without overflowing on the way.
  std::vector<std::string> thousand;
  for (int i = 0; i < 1000; ++i) thousand.push_back(std::to_string(i));
  EXPECT_NE(ErrorOf([&] { SweepGrid(std::vector<SweepAxis>{{"a", thousand}, {"b", thousand}}); }).find("would exceed 100000 points"),
            std::string::npos);
}

TEST(PathsOverlap, AtDotsOnly) {
  EXPECT_TRUE(PathsOverlap("seed", "seed"));
  EXPECT_TRUE(PathsOverlap("environment", "environment.k"));
  EXPECT_TRUE(PathsOverlap("environment.k", "environment"));
  EXPECT_FALSE(PathsOverlap("environment.k", "environment.kv"));
  EXPECT_FALSE(PathsOverlap("seed", "seeds"));
}

TEST(IntegerRange, InclusiveBoundsAndErrors) {
  EXPECT_EQ(IntegerRange("1..4", "--grid seed"), (std::vector<std::string>{"1", "2", "3", "4"}));
  EXPECT_EQ(IntegerRange("-2..0", "x"), (std::vector<std::string>{"-2", "-1", "0"}));
  EXPECT_EQ(IntegerRange("7..7", "x"), (std::vector<std::string>{"7"}));
  EXPECT_EQ(ErrorOf([] { IntegerRange("5..1", "--grid seed"); }), "--grid seed: the range 5..1 is empty");
  EXPECT_NE(ErrorOf([] { IntegerRange("1..x", "--grid seed"); }).find("is not an integer range"), std::string::npos);
  EXPECT_NE(ErrorOf([] { IntegerRange("1.5..3", "x"); }).find("is not an integer range"), std::string::npos);
  EXPECT_NE(ErrorOf([] { IntegerRange("0..100000", "x"); }).find("more than 100000"), std::string::npos);
  EXPECT_EQ(IntegerRange("0..99999", "x").size(), 100000u);
  EXPECT_NE(ErrorOf([] { IntegerRange("-9223372036854775808..9223372036854775807", "x"); }).find("more than"),
            std::string::npos);
}

TEST(Shard, ParseAndMake) {
  const Shard s = ParseShard("2/5", "--shard");
  EXPECT_EQ(s.index, 2);
  EXPECT_EQ(s.count, 5);
  EXPECT_NE(ErrorOf([] { ParseShard("5/5", "--shard"); }).find("shard index 5 must be in [0, 4]"), std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseShard("0/0", "--shard"); }).find("shard count 0"), std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseShard("-1/3", "--shard"); }).find("[0, 2]"), std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseShard("1of3", "--shard"); }).find("is not I/N"), std::string::npos);
  EXPECT_NE(ErrorOf([] { MakeShard(0, 100001, "HAPTICS_SWEEP_SHARDS"); }).find("HAPTICS_SWEEP_SHARDS"),
            std::string::npos);
}

// Shards 0/N … N−1/N: every point of the grid exactly once, contiguous and in order,
// sizes within one point of each other — for N below, at and above the grid's size.
TEST(ShardRange, UnionIsTheGridExactlyOnce) {
  for (const long long size : {1LL, 6LL, 7LL, 24LL, 1000LL}) {
    for (const long long n : {1LL, 2LL, 3LL, 4LL, 5LL, 7LL, 24LL, 25LL, 100LL}) {
      std::vector<int> seen(static_cast<std::size_t>(size), 0);
      long long expected_begin = 0, smallest = size, largest = 0;
      for (long long i = 0; i < n; ++i) {
        const PointRange r = ShardRange(size, {i, n});
        EXPECT_EQ(r.begin, expected_begin) << size << " " << i << "/" << n;
        EXPECT_LE(r.begin, r.end);
        for (long long p = r.begin; p < r.end; ++p) ++seen[static_cast<std::size_t>(p)];
        expected_begin = r.end;
        smallest = std::min(smallest, r.size());
        largest = std::max(largest, r.size());
      }
      EXPECT_EQ(expected_begin, size);
      for (long long p = 0; p < size; ++p) EXPECT_EQ(seen[static_cast<std::size_t>(p)], 1) << size << " " << n << " " << p;
      EXPECT_LE(largest - smallest, 1) << size << " " << n;
      if (n > size) {
        EXPECT_EQ(smallest, 0);
      }
    }
  }
}

TEST(CheckShardCover, NamesOverlapsAndMissingPoints) {
  EXPECT_EQ(ErrorOf([] { CheckShardCover({{"a.csv", {0, 1, 2}}, {"b.csv", {3, 4}}}, 5); }), "");
  EXPECT_EQ(ErrorOf([] { CheckShardCover({{"a.csv", {0, 1, 2}}, {"b.csv", {2, 3, 4}}}, 5); }),
            "b.csv: point 2 is also in a.csv (overlapping shards)");
  EXPECT_EQ(ErrorOf([] { CheckShardCover({{"a.csv", {0, 1, 1}}}, 2); }),
            "a.csv: point 1 is also in a.csv (overlapping shards)");
  EXPECT_EQ(ErrorOf([] { CheckShardCover({{"a.csv", {0, 1}}, {"c.csv", {5}}}, 6); }),
            "3 of the grid's 6 points are missing (a shard not given?): points 2-4");
  EXPECT_EQ(ErrorOf([] { CheckShardCover({{"a.csv", {0, 9}}}, 6); }), "a.csv: point 9 is outside the grid of 6 points");
  EXPECT_NE(ErrorOf([] { CheckShardCover({{"a.csv", {1, 3, 5, 7, 9}}}, 11); }).find("points 0, 2, 4, 6, …"),
            std::string::npos);
}

}  // namespace
}  // namespace haptics
