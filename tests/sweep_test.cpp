// Sweeps end to end in the core: grid axes from text, every point validated before a
// run, rows equal to the scorer's figures of the same configuration run alone, the
// same rows for any number of threads, and shard outputs merged into the unsharded
// output byte for byte.
#include "haptics/sweep.h"

#include <gtest/gtest.h>

#include <cmath>

#include "haptics/check.h"
#include "haptics/report.h"

namespace haptics {
namespace {

using nlohmann::json;

template <class F>
std::string ErrorOf(F f) {
  try {
    f();
  } catch (const ParamError& e) {
    return e.what();
  }
  return "";
}

// 3 × 2 points of 0.8 s: SMNN learning rate and seed, on a Kelvin-Voigt material.
SweepSpec SmallSweep() {
  SweepSpec spec;
  spec.base = DefaultConfigJson();
  SetByPath(spec.base, "environment", R"({"type":"kelvin_voigt","k":3000,"b":5})");
  spec.grid = SweepGrid({ParseGridAxis("estimator.smnn.alpha=[1,2.8,5]"), ParseGridAxis("seed=1..2")});
  spec.duration = 0.8;  // contact is scored from 0.5 s on
  return spec;
}

TEST(ParseGridAxis, ListsAndRanges) {
  const SweepAxis a = ParseGridAxis("estimator.smnn.alpha=[1,2.8,5]");
  EXPECT_EQ(a.path, "estimator.smnn.alpha");
  EXPECT_EQ(a.values, (std::vector<std::string>{"1", "2.8", "5"}));
  EXPECT_EQ(ParseGridAxis("environment.name=[\"gel\",\"steel\"]").values,
            (std::vector<std::string>{"\"gel\"", "\"steel\""}));
  EXPECT_EQ(ParseGridAxis("seed=1..3").values, (std::vector<std::string>{"1", "2", "3"}));
  EXPECT_EQ(ErrorOf([] { ParseGridAxis("seed=3..1"); }), "--grid seed: the range 3..1 is empty");
  EXPECT_EQ(ErrorOf([] { ParseGridAxis("seed=[]"); }), "--grid seed: the list is empty");
  EXPECT_NE(ErrorOf([] { ParseGridAxis("seed=[1,2"); }).find("--grid seed: malformed JSON"), std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseGridAxis("seed={\"a\":1}"); }).find("--grid seed"), std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseGridAxis("estimator.smnn.alpha=[1,1e999]"); }).find("--grid estimator.smnn.alpha"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseGridAxis("seed"); }).find("expected PATH=VALUES"), std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseGridAxis("seed=4"); }).find("neither a JSON list"), std::string::npos);
}

TEST(ValidateSweep, NamesTheFieldAndThePointBeforeAnyRun) {
  SweepSpec spec = SmallSweep();
  EXPECT_EQ(ErrorOf([&] { ValidateSweep(spec); }), "");
  spec.grid = SweepGrid({ParseGridAxis("seed=1..2"), ParseGridAxis("estimator.smnn.alpha=[1,-2]")});
  EXPECT_EQ(ErrorOf([&] { ValidateSweep(spec); }),
            "estimator.smnn.alpha: -2 is out of range: must be a finite number in (0, 1e+06] "
            "(at grid point 1: seed=1, estimator.smnn.alpha=-2)");
  spec.grid = SweepGrid({ParseGridAxis("estimator.smnn.alfa=[1]")});
  EXPECT_NE(ErrorOf([&] { ValidateSweep(spec); }).find("estimator.smnn.alfa: unknown key"), std::string::npos);
  spec.grid = SweepGrid({ParseGridAxis("estimator.smnn.alpha=[\"inf\"]")});
  EXPECT_NE(ErrorOf([&] { ValidateSweep(spec); }).find("estimator.smnn.alpha: expected a number, got string"),
            std::string::npos);
  spec = SmallSweep();
  spec.duration = 0;
  EXPECT_NE(ErrorOf([&] { ValidateSweep(spec); }).find("--duration"), std::string::npos);
  spec.duration = 1e-5;  // below one sample
  EXPECT_NE(ErrorOf([&] { ValidateSweep(spec); }).find("shorter than one sample"), std::string::npos);
}

// A row holds what ScoreRun says of the same configuration run on its own.
TEST(RunSweepPoint, FiguresAreTheScorersOfThatConfiguration) {
  const SweepSpec spec = SmallSweep();
  const long long point = 3;  // alpha 2.8, seed 2
  const json config = PointConfig(spec, point);
  EXPECT_EQ(config["estimator"]["smnn"]["alpha"], 2.8);
  EXPECT_EQ(config["seed"], 2);
  const RunOutput run = haptics::Run(LoadExperimentConfig(config), spec.duration);
  const RunScore score = ScoreRun(run.records);
  const SweepRow row = RunSweepPoint(spec, point);
  EXPECT_EQ(row.point, point);
  EXPECT_EQ(row.figures["smnn.coverage"], score.k.smnn.coverage);
  EXPECT_EQ(row.figures["rls.contact"], score.k.rls.contact);
  EXPECT_EQ(row.figures["force_rmse"].is_null(), std::isnan(score.residual.rmse));
  if (!std::isnan(score.residual.rmse)) {
    EXPECT_EQ(row.figures["force_rmse"], score.residual.rmse);
  }
  EXPECT_EQ(row.figures["max_pos_err"], score.max_pos_err);
  EXPECT_EQ(row.figures["max_force_err"], score.max_force_err);
  EXPECT_EQ(row.figures["k_true"], score.k_true);
  EXPECT_TRUE(row.figures["diverged_at_s"].is_null());
  EXPECT_GT(score.k.rls.contact, 0);  // the run touches the material
  // Every row has exactly the named figures.
  std::vector<std::string> names;
  for (const auto& [name, value] : row.figures.items()) names.push_back(name);
  EXPECT_EQ(names, SweepFigureNames());
  for (const char* name : {"smnn.k_err_p50", "smnn.k_err_p90", "smnn.coverage", "smnn.wrong_share",
                           "smnn.t_identify_s", "rls.k_err_p50", "rls.k_err_p90", "rls.coverage", "rls.wrong_share",
                           "rls.t_identify_s", "force_rmse", "max_pos_err", "max_force_err"}) {
    EXPECT_TRUE(row.figures.contains(name)) << name;
  }
}

// A thread's buffers, left by a longer run of another point, give the same row as
// fresh ones.
TEST(RunSweepPoint, ReusedBuffersGiveTheSameRow) {
  SweepSpec longer = SmallSweep();
  longer.duration = 1.2;
  SweepBuffers buffers;
  RunSweepPoint(longer, 0, buffers);
  const SweepSpec spec = SmallSweep();
  EXPECT_EQ(RunSweepPoint(spec, 3, buffers).figures.dump(), RunSweepPoint(spec, 3).figures.dump());
}

TEST(RunSweep, SameRowsInGridOrderForAnyThreadCount) {
  const SweepSpec spec = SmallSweep();
  const std::vector<SweepRow> one = RunSweep(spec, {0, spec.grid.size()}, 1);
  ASSERT_EQ(one.size(), 6u);
  for (std::size_t i = 0; i < one.size(); ++i) EXPECT_EQ(one[i].point, static_cast<long long>(i));
  // Different points give different figures (the seed and alpha matter).
  EXPECT_NE(one[0].figures, one[5].figures);
  for (const int threads : {2, 3, 8}) {
    long long last = -1;
    const std::vector<SweepRow> many = RunSweep(spec, {0, spec.grid.size()}, threads, [&](long long done, long long total) {
      EXPECT_EQ(total, 6);
      EXPECT_GE(done, last);
      last = done;
    });
    EXPECT_EQ(last, 6);
    ASSERT_EQ(many.size(), one.size());
    for (std::size_t i = 0; i < one.size(); ++i) {
      EXPECT_EQ(many[i].point, one[i].point);
      EXPECT_EQ(many[i].figures.dump(), one[i].figures.dump()) << threads << " threads, point " << i;
    }
    EXPECT_EQ(SweepCsv(spec, many), SweepCsv(spec, one));
  }
  std::atomic<bool> cancel{true};
  EXPECT_TRUE(RunSweep(spec, {0, spec.grid.size()}, 2, {}, &cancel).empty());
  EXPECT_TRUE(RunSweep(spec, {0, spec.grid.size()}, 1, {}, &cancel).empty());
}

TEST(SweepCsv, HeaderCellsAndQuoting) {
  SweepSpec spec = SmallSweep();
  spec.grid = SweepGrid({ParseGridAxis(R"(environment=[{"type":"kelvin_voigt","k":3000,"b":5},{"type":"preset","name":"gel"}])"),
                         ParseGridAxis(R"(operator.profile.type=["sinusoid"])")});
  const std::vector<SweepRow> rows = RunSweep(spec, {0, 2}, 2);
  const std::string csv = SweepCsv(spec, rows);
  const std::string header = csv.substr(0, csv.find('\n'));
  EXPECT_EQ(header.rfind("point,grid_size,sweep_id,environment,operator.profile.type,", 0), 0u) << header;
  // Objects are JSON quoted as RFC 4180; strings are themselves.
  EXPECT_NE(csv.find(R"(,"{""b"":5,""k"":3000,""type"":""kelvin_voigt""}",sinusoid,)"), std::string::npos) << csv;
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 3);
}

// Before 0.5 s nothing counts as contact: NaN percentiles and a null t_identify are
// empty cells, in JSON null.
TEST(SweepCsv, NaNAndNullAreEmptyCells) {
  SweepSpec spec = SmallSweep();
  spec.duration = 0.3;
  spec.grid = SweepGrid({ParseGridAxis("seed=[1]")});
  const std::vector<SweepRow> rows = RunSweep(spec, {0, 1}, 1);
  ASSERT_TRUE(std::isnan(rows[0].figures["smnn.k_err_p50"].get<double>()));
  const std::string csv = SweepCsv(spec, rows);
  const auto cells = [](const std::string& line) {
    std::vector<std::string> out(1);
    for (const char c : line) {
      if (c == ',') {
        out.emplace_back();
      } else {
        out.back().push_back(c);
      }
    }
    return out;
  };
  const std::vector<std::string> header = cells(csv.substr(0, csv.find('\n')));
  const std::vector<std::string> row = cells(csv.substr(csv.find('\n') + 1, csv.size() - csv.find('\n') - 2));
  ASSERT_EQ(header.size(), row.size());
  // NaN by construction: no contact sample after the scorer's 0.5 s in a 0.3 s run (the
  // time to identify is not: it counts from the first contact).
  for (const char* name : {"smnn.k_err_p50", "rls.k_err_p90", "smnn.k_err_p90", "diverged_at_s"}) {
    const auto at = std::find(header.begin(), header.end(), name) - header.begin();
    EXPECT_EQ(row[static_cast<std::size_t>(at)], "") << name;
  }
  EXPECT_EQ(row[3], "1");  // the seed
  const json doc = json::parse(SweepJson(spec, rows).dump());
  EXPECT_TRUE(doc["rows"][0]["figures"]["smnn.k_err_p50"].is_null());
}

std::vector<SweepPart> Shards(const SweepSpec& spec, long long n, bool as_json) {
  std::vector<SweepPart> parts;
  for (long long i = 0; i < n; ++i) {
    const Shard shard{i, n};
    const std::vector<SweepRow> rows = RunSweep(spec, ShardRange(spec.grid.size(), shard), 2);
    parts.push_back({"shard-" + std::to_string(i), as_json ? SweepJson(spec, rows, shard).dump() + "\n" : SweepCsv(spec, rows)});
  }
  return parts;
}

TEST(MergeSweepOutputs, ShardsGiveTheUnshardedOutputByteForByte) {
  const SweepSpec spec = SmallSweep();
  const std::vector<SweepRow> all = RunSweep(spec, {0, spec.grid.size()}, 2);
  const std::string csv = SweepCsv(spec, all), js = SweepJson(spec, all).dump() + "\n";
  for (const long long n : {1LL, 2LL, 4LL, 6LL, 9LL}) {
    std::vector<SweepPart> parts = Shards(spec, n, false);
    EXPECT_EQ(MergeSweepOutputs(parts), csv) << n << " shards";
    std::reverse(parts.begin(), parts.end());  // the order of the inputs does not matter
    EXPECT_EQ(MergeSweepOutputs(parts), csv) << n << " shards";
    EXPECT_EQ(MergeSweepOutputs(Shards(spec, n, true)), js) << n << " shards";
  }
}

TEST(MergeSweepOutputs, RejectsOverlapsMissingShardsAndOtherSweeps) {
  const SweepSpec spec = SmallSweep();
  for (const bool as_json : {false, true}) {
    std::vector<SweepPart> parts = Shards(spec, 3, as_json);
    EXPECT_EQ(ErrorOf([&] { MergeSweepOutputs({parts[0], parts[1]}); }),
              "2 of the grid's 6 points are missing (a shard not given?): points 4-5");
    SweepPart again = parts[1];
    again.name = "copy";
    EXPECT_EQ(ErrorOf([&] { MergeSweepOutputs({parts[0], parts[1], again, parts[2]}); }),
              "copy: point 2 is also in shard-1 (overlapping shards)");
    SweepSpec other = spec;
    other.duration = 0.7;
    std::vector<SweepPart> foreign = Shards(other, 3, as_json);
    const std::string error = ErrorOf([&] { MergeSweepOutputs({parts[0], parts[1], foreign[2]}); });
    EXPECT_NE(error.find(as_json ? "shard-2: is a shard of another sweep" : "shard-2:2: is a row of another sweep"),
              std::string::npos)
        << error;
  }
  const std::vector<SweepPart> csv = Shards(spec, 2, false), js = Shards(spec, 2, true);
  EXPECT_NE(ErrorOf([&] { MergeSweepOutputs({csv[0], js[1]}); }).find("all CSV or all JSON"), std::string::npos);
  EXPECT_NE(ErrorOf([&] { MergeSweepOutputs({{"x.csv", "point,grid_size,sweep_id,seed\n1,2\n"}}); }).find("x.csv:2"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { MergeSweepOutputs({{"x.csv", "t,x_m\n"}}); }).find("not a sweep CSV"), std::string::npos);
  EXPECT_NE(ErrorOf([&] { MergeSweepOutputs({{"x.json", "{\"rows\": []}"}}); }).find("sweep"), std::string::npos);
}

}  // namespace
}  // namespace haptics
