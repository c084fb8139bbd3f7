// The paper's figures: tables from records, checks from the report's own fields.
#include "haptics/paper_figures.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <fstream>
#include <limits>
#include <string>

#include "haptics/config.h"

namespace haptics {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A complete report with distinct values in every field a check reads.
ReproductionReport MadeUpReport() {
  ReproductionReport r;
  const char* names[] = {"gel", "sponge", "steel"};
  for (int i = 0; i < 3; ++i) {
    RunScore s;
    s.name = names[i];
    s.paper_k = 1000.0 * (i + 1);
    s.peak_force = 10.0 + i;
    s.max_force_err = 0.1 * (i + 1);
    s.max_pos_err = 1e-5 * (i + 1);
    s.residual = {0.02 * (i + 1), 0.01 * (i + 1)};
    s.k.smnn.k_err_p90 = std::array{0.05, 0.08, 0.11}[i];
    s.k.smnn.coverage = std::array{0.95, 0.90, 0.85}[i];
    s.k.smnn.wrong_share = std::array{0.0, 0.005, 0.01}[i];
    s.k.smnn.k_median = 5000.0 + i;
    if (i > 0) {
      for (int b = 0; b < 2 + (i == 1); ++b) {
        BandScore band;
        band.p_lo = 1e-4 * b;
        band.p_hi = 1e-4 * (b + 1);
        band.k.smnn.k_err_p90 = std::array{kNaN, 0.15, 0.20}[b];
        s.bands.push_back(band);
      }
    }
    r.materials.push_back(s);
    MemorizedMaterial m;
    m.name = names[i];
    m.shift = i == 1 ? 4e-3 : 0.0;
    m.p_max = 1e-3 * (i + 1);
    m.curve_max_rel_err = std::array{0.10, 0.15, 0.20}[i];
    m.imitation_rel = 0.04 + 0.01 * i;
    m.bands.push_back({0.0, m.p_max, 6000.0, 6100.0 + i});
    for (int p = 1; p <= 5; ++p) m.curve.push_back({m.p_max * p / 5, 6000.0 + p, 6010.0 + p});
    r.memorization.materials.push_back(m);
  }
  return r;
}

const PaperCheck& Find(const std::vector<PaperCheck>& checks, const std::string& figure, const std::string& key) {
  for (const PaperCheck& c : checks) {
    if (c.figure == figure && c.key == key) return c;
  }
  throw std::runtime_error("no check " + figure + " " + key);
}

TEST(PaperChecks, ValuesAreTheReportsFieldsAndLimitsDecide) {
  const ReproductionReport r = MadeUpReport();
  const auto checks = PaperChecks(r);
  // Online identification targets: ≤ 10 %, ≥ 90 %, ≤ 1 %; boundaries pass.
  EXPECT_EQ(Find(checks, "fig10", "gel.smnn.k_err_p90").value, 0.05);
  EXPECT_TRUE(Find(checks, "fig10", "gel.smnn.k_err_p90").pass);
  EXPECT_TRUE(Find(checks, "fig11", "sponge.smnn.k_err_p90").pass);
  EXPECT_FALSE(Find(checks, "fig9b", "steel.smnn.k_err_p90").pass);  // 0.11 > 0.10
  EXPECT_TRUE(Find(checks, "fig11", "sponge.smnn.coverage").pass);   // 0.90 ≥ 0.90
  EXPECT_FALSE(Find(checks, "fig9b", "steel.smnn.coverage").pass);   // 0.85
  EXPECT_TRUE(Find(checks, "fig9b", "steel.smnn.wrong_share").pass); // 0.01 ≤ 0.01
  // Bands: a band without identified samples (NaN) fails; 0.15 passes, 0.20 fails.
  EXPECT_FALSE(Find(checks, "fig11", "sponge.band0.smnn.k_err_p90").pass);
  EXPECT_TRUE(Find(checks, "fig11", "sponge.band1.smnn.k_err_p90").pass);
  EXPECT_FALSE(Find(checks, "fig11", "sponge.band2.smnn.k_err_p90").pass);
  // Tracking: the limit is 5 % of that run's peak force.
  const PaperCheck& f = Find(checks, "fig7", "steel.max_force_err");
  EXPECT_DOUBLE_EQ(f.limit, 0.05 * 12.0);
  EXPECT_EQ(f.value, 0.1 * 3);
  EXPECT_TRUE(f.pass);
  // Memorization: ±15 % curve, 5 % imitation, the shift shown.
  EXPECT_TRUE(Find(checks, "fig13", "sponge.memorized.curve_max_rel_err").pass);  // 0.15
  EXPECT_FALSE(Find(checks, "fig9b", "steel.memorized.curve_max_rel_err").pass);  // 0.20
  EXPECT_TRUE(Find(checks, "fig12", "gel.imitation_rel").pass);
  EXPECT_EQ(Find(checks, "fig13", "sponge.shift").value, 4e-3);
  EXPECT_EQ(Find(checks, "fig13", "sponge.shift").op, "");
  EXPECT_EQ(Find(checks, "fig11", "sponge.memorized.band0.k_curve").value, 6101.0);
  // Residual: within the scorer's settling time.
  EXPECT_EQ(Find(checks, "fig9a", "steel.convergence_s").value, 0.06);
  EXPECT_EQ(Find(checks, "fig9a", "steel.convergence_s").limit, ScoreOptions{}.settle_after);
  // Every figure has at least one check with a target.
  for (const char* fig : {"fig5", "fig6", "fig7", "fig8", "fig9a", "fig9b", "fig10", "fig11", "fig12", "fig13"}) {
    int targets = 0;
    for (const PaperCheck& c : checks) targets += c.figure == fig && !c.op.empty();
    EXPECT_GT(targets, 0) << fig;
  }
}

TEST(PaperFigureTables, StiffnessTakesIdentifiedContactAfterSettlingAndTheCurve) {
  ReproductionReport r = MadeUpReport();
  ReproductionRecords records;
  for (int m = 0; m < 3; ++m) {
    std::vector<TelemetryRecord> run;
    for (int i = 0; i < 100; ++i) {
      TelemetryRecord rec;
      rec.t = 0.01 * i;
      rec.p = i % 2 ? 1e-4 * (100 - i) : 0.0;  // contact on odd samples, p falling
      rec.k_ok = i % 3 ? 1.0 : 0.0;
      rec.k_nn = 1000.0 + i;
      rec.k_true = 2000.0 + i;
      rec.s = 0.5 * i;
      run.push_back(rec);
    }
    records.online.push_back(run);
    records.ramp.push_back(run);
  }
  const auto tables = PaperFigureTables(r, records);
  ASSERT_EQ(tables.size(), 10u);
  const FigureTable& fig10 = tables[6];
  ASSERT_EQ(fig10.id, "fig10");
  // Expected online samples: i ≥ 50 (t ≥ 0.5), odd (p > 0), i % 3 != 0 (k_ok).
  int online = 0;
  for (int i = 50; i < 100; ++i) online += (i % 2) && (i % 3);
  int got_online = 0, got_curve = 0;
  for (std::size_t row = 0; row < fig10.data[0].size(); ++row) {
    if (row) {
      EXPECT_LE(fig10.data[0][row - 1], fig10.data[0][row]);  // sorted by p
    }
    if (!std::isnan(fig10.data[1][row])) {
      ++got_online;
      const int i = static_cast<int>(fig10.data[1][row] - 1000.0);
      EXPECT_TRUE(i >= 50 && i % 2 && i % 3) << i;
      EXPECT_EQ(fig10.data[2][row], 2000.0 + i);
      EXPECT_TRUE(std::isnan(fig10.data[3][row]));
    } else {
      ++got_curve;
      EXPECT_FALSE(std::isnan(fig10.data[3][row]));
    }
  }
  EXPECT_EQ(got_online, online);
  EXPECT_EQ(got_curve, 5);
  // Fig. 13: the sponge on the network's axis, shifted.
  const FigureTable& fig13 = tables[9];
  ASSERT_EQ(fig13.columns[4], "k_memorized_sponge");
  EXPECT_DOUBLE_EQ(fig13.data[0].back(), 4e-3 + r.memorization.materials[1].p_max);
  EXPECT_EQ(fig13.data[4].back(), 6015.0);
  // Fig. 8: S of gel and sponge on one time base.
  EXPECT_EQ(tables[3].columns, (std::vector<std::string>{"t", "s_gel", "s_sponge"}));
  EXPECT_EQ(tables[3].data[2][7], 3.5);
  // CSV: a missing value is an empty cell.
  const std::string csv = ToCsv(fig10);
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "p,k_online,k_true_online,k_memorized,k_true");
  EXPECT_NE(csv.find(",,"), std::string::npos);
}

TEST(PaperFigureTables, LongRunsAreThinnedToTheRowLimit) {
  ReproductionReport r = MadeUpReport();
  ReproductionRecords records;
  std::vector<TelemetryRecord> run(10 * kFigureMaxRows + 3);
  for (std::size_t i = 0; i < run.size(); ++i) run[i].t = 1e-4 * i;
  for (int m = 0; m < 3; ++m) {
    records.online.push_back(run);
    records.ramp.push_back(run);
  }
  const auto tables = PaperFigureTables(r, records);
  EXPECT_LE(tables[0].data[0].size(), kFigureMaxRows);
  EXPECT_GT(tables[0].data[0].size(), kFigureMaxRows / 2);
  EXPECT_EQ(tables[0].data[0][1], run[11].t);  // every 11th sample
  records.ramp.pop_back();
  EXPECT_THROW(PaperFigureTables(r, records), ParamError);
}

// A short real reproduction: the tables are the runs behind the report.
TEST(PaperFigureTables, AShortReproductionsTablesMatchItsReport) {
  ReproductionRecords records;
  const ReproductionReport report = Reproduce(DefaultConfigJson(), 1.0, {}, 3, &records);
  ASSERT_EQ(records.online.size(), 3u);
  EXPECT_EQ(records.online[0].size(), 10000u);  // 1 s at 0.1 ms
  const auto tables = PaperFigureTables(report, records);
  const nlohmann::json laws = {{"default", 1}};
  const nlohmann::json j = PaperFiguresJson(DefaultConfigJson(), 1.0, 3, report, tables, laws);
  EXPECT_EQ(j["laws"], laws);
  EXPECT_EQ(j["report"]["memorization"]["epochs"], 3);
  EXPECT_EQ(j["tables"]["fig5"]["columns"][0], "t");
  EXPECT_EQ(j["report"]["checks"].size(), PaperChecks(report).size());
  // Fig. 12's last row is the ramp run's record; Fig. 10's memorized points are the report's curve.
  const FigureTable& fig12 = tables[8];
  const std::size_t n = records.ramp[0].size(), stride = (n + kFigureMaxRows - 1) / kFigureMaxRows;
  EXPECT_EQ(fig12.data[1].back(), records.ramp[0][(n - 1) / stride * stride].f_h);
  std::vector<double> curve;
  for (std::size_t row = 0; row < tables[6].data[3].size(); ++row) {
    if (!std::isnan(tables[6].data[3][row])) curve.push_back(tables[6].data[3][row]);
  }
  ASSERT_EQ(curve.size(), report.memorization.materials[0].curve.size());
  EXPECT_EQ(curve.front(), report.memorization.materials[0].curve.front().k_curve);
}

// The scoreboard under both laws: with the default configuration, the default law's is
// the reproduction's own and the paper's that of config/paper-exact.json (compiled in
// as the file says); the baselines, passive, are the same under both.
TEST(LawScoreboards, TheDefaultAndThePaperExactConfigurationsScoreboards) {
  std::ifstream in(std::string(HAPTICS_SOURCE_DIR) + "/config/paper-exact.json");
  EXPECT_EQ(PaperExactConfigJson(), nlohmann::json::parse(in));
  const nlohmann::json effective = ToJson(LoadExperimentConfig(DefaultConfigJson()));
  const nlohmann::json laws = LawScoreboards(effective, 1.0);
  const auto materials = [](const ReproductionReport& r) {
    nlohmann::json out = nlohmann::json::array();
    for (const RunScore& s : r.materials) out.push_back(ToJson(s));
    return out;
  };
  EXPECT_EQ(laws["default"]["materials"].dump(), materials(ReproduceOnline(DefaultConfigJson(), 1.0)).dump());
  EXPECT_EQ(laws["paper"]["materials"].dump(), materials(ReproduceOnline(PaperExactConfigJson(), 1.0)).dump());
  EXPECT_EQ(laws["default"]["smnn"], effective["estimator"]["smnn"]);
  EXPECT_EQ(laws["paper"]["smnn"]["metric"], "euclidean");
  EXPECT_EQ(laws["paper"]["smnn"]["law_dt"], 1e-4);
  ASSERT_EQ(laws["paper"]["materials"].size(), 3u);
  for (int i = 0; i < 3; ++i) {
    const nlohmann::json& d = laws["default"]["materials"][i];
    const nlohmann::json& p = laws["paper"]["materials"][i];
    EXPECT_EQ(d["name"], p["name"]);
    EXPECT_NE(d["smnn"], p["smnn"]) << d["name"];
    EXPECT_EQ(d["rls"], p["rls"]) << d["name"];
    EXPECT_EQ(d["hc"], p["hc"]) << d["name"];
  }
  // A custom configuration keeps its other settings under each law.
  nlohmann::json seeded = effective;
  seeded["seed"] = 7;
  nlohmann::json paper_seeded = PaperExactConfigJson();
  paper_seeded["seed"] = 7;
  EXPECT_EQ(LawScoreboards(seeded, 1.0)["paper"]["materials"].dump(),
            materials(ReproduceOnline(paper_seeded, 1.0)).dump());
}

}  // namespace
}  // namespace haptics
