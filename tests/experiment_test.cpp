// The full haptic loop: determinism, reset, bilateral transparency in settled contact,
// RFOB tracking, environment swap, live operator force.
#include "haptics/experiment.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <numbers>
#include <vector>

#include "haptics/check.h"
#include "haptics/config.h"
#include "haptics/memorize.h"
#include "haptics/score.h"
#include "haptics/smnn.h"

namespace haptics {
namespace {

ExperimentConfig Defaults() { return LoadExperimentConfig(nlohmann::json::object()); }

// The paper's sinusoid (the default operator profile) at another frequency [rad/s].
nlohmann::json PaperSinusoidAt(double omega) {
  nlohmann::json profile = DefaultConfigJson()["operator"]["profile"];
  profile["omega"] = omega;
  return profile;
}

// 10 s of the default experiment with `overrides` at `seed`, scored pointwise (score.h);
// prints the SMNN's figures. Returns them and the network's restart count.
struct ScoredRun {
  RunScore score;
  long long restarts = 0;
};
ScoredRun RunAndScore(nlohmann::json overrides, int seed) {
  overrides["seed"] = seed;
  Experiment e(LoadExperimentConfig(overrides));
  std::vector<TelemetryRecord> records;
  records.reserve(100000);
  for (int i = 0; i < 100000; ++i) records.push_back(e.Step());
  const RunScore s = ScoreRun(records, {}, ScoreOptions{});
  std::printf("seed %d: p90 %.1f %%, coverage %.1f %%, wrong %.2f %%\n", seed, 100.0 * s.k.smnn.k_err_p90,
              100.0 * s.k.smnn.coverage, 100.0 * s.k.smnn.wrong_share);
  return {s, e.state().smnn.restarts};
}

// After a change of environment: the next contact (the first p > 0 after a sample out
// of contact; 0 if none) and the first identified sample from it (records.size() if none).
struct Reidentification {
  std::size_t contact = 0, identified = 0;
};
Reidentification NextContactAndIdentified(const std::vector<TelemetryRecord>& records) {
  Reidentification r;
  for (std::size_t i = 1; i < records.size() && !r.contact; ++i) {
    if (records[i].p > 0.0 && records[i - 1].p <= 0.0) r.contact = i;
  }
  r.identified = r.contact;
  while (r.identified < records.size() && records[r.identified].k_ok == 0.0) ++r.identified;
  return r;
}

std::vector<TelemetryValues> RunSteps(Experiment& e, int steps) {
  std::vector<TelemetryValues> out;
  out.reserve(steps);
  for (int i = 0; i < steps; ++i) out.push_back(ToValues(e.Step()));
  return out;
}

void ExpectBitwiseEqual(const std::vector<TelemetryValues>& a, const std::vector<TelemetryValues>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (std::size_t f = 0; f < kTelemetryFields.size(); ++f) {
      ASSERT_EQ(std::memcmp(&a[i][f], &b[i][f], sizeof(double)), 0)
          << "step " << i << " field " << kTelemetryFields[f] << ": " << a[i][f] << " vs " << b[i][f];
    }
  }
}

TEST(Experiment, TwoRunsAreBitwiseEqual) {
  Experiment a(Defaults()), b(Defaults());
  const auto ra = RunSteps(a, 5000), rb = RunSteps(b, 5000);
  ExpectBitwiseEqual(ra, rb);
  EXPECT_EQ(a.state().smnn.w1, b.state().smnn.w1);
  EXPECT_GT(ra.back()[TelemetryFieldIndex("x_m")], 0.0);  // it moved
}

TEST(Experiment, ResetReproducesTheRun) {
  Experiment e(Defaults());
  const auto first = RunSteps(e, 5000);
  e.Reset();
  EXPECT_EQ(e.time(), 0.0);
  EXPECT_EQ(e.state().step, 0);
  ExpectBitwiseEqual(first, RunSteps(e, 5000));
}

TEST(Experiment, SeedChangesOnlyTheNetwork) {
  ExperimentConfig c2 = Defaults();
  c2.seed = 2;
  Experiment a(Defaults()), b(c2);
  const auto ra = RunSteps(a, 200), rb = RunSteps(b, 200);
  const int f_nn = TelemetryFieldIndex("f_nn"), x_s = TelemetryFieldIndex("x_s");
  EXPECT_NE(ra[0][f_nn], rb[0][f_nn]);
  // The estimator runs beside the loop: the plant does not depend on the seed.
  for (std::size_t i = 0; i < ra.size(); ++i) EXPECT_EQ(ra[i][x_s], rb[i][x_s]);
}

TEST(Experiment, TimeAndTelemetryTime) {
  Experiment e(Defaults());
  const TelemetryRecord r0 = e.Step();
  EXPECT_EQ(r0.t, 0.0);
  EXPECT_EQ(r0.f_h, 0.0);  // the paper's sinusoid starts at 0 N
  for (int i = 0; i < 9; ++i) e.Step();
  EXPECT_DOUBLE_EQ(e.time(), 10 * 1e-4);
  EXPECT_DOUBLE_EQ(e.state().last.t, 9 * 1e-4);
}

// Table I gains, the paper's sinusoid, the gel: in settled contact (t ≥ 0.5 s, 0.1 s
// into a contact) the slave follows the master and the forces balance.
TEST(Experiment, TransparentInSettledContactWithDefaultGel) {
  Experiment e(Defaults());
  double contact_start = -1.0, max_dx = 0.0, max_df = 0.0, max_rfob_s = 0.0, max_rfob_m = 0.0, peak = 0.0;
  long long settled = 0;
  for (int i = 0; i < 30000; ++i) {  // 3 s: two pushes of the 1.33 s sinusoid
    const TelemetryRecord& r = e.Step();
    if (r.p <= 0.0) {
      contact_start = -1.0;
      continue;
    }
    if (contact_start < 0.0) contact_start = r.t;
    if (r.t < 0.5 || r.t - contact_start < 0.1) continue;
    ++settled;
    peak = std::max(peak, r.f_e);
    max_dx = std::max(max_dx, std::abs(r.x_m - r.x_s));
    max_df = std::max(max_df, std::abs(r.f_h - r.f_e));
    max_rfob_s = std::max(max_rfob_s, std::abs(r.fhat_s - r.f_e));
    max_rfob_m = std::max(max_rfob_m, std::abs(r.fhat_m + r.f_h));
  }
  ASSERT_GT(settled, 5000);
  EXPECT_GT(peak, 5.0);  // really pressed
  // The bounds: 0.1 mm and 0.1 N (measured: 2.3e-5 m and 0.033 N).
  EXPECT_LT(max_dx, 1e-4);
  EXPECT_LT(max_df, 0.1);
  // RFOBs: slave ≈ +Fe, master ≈ −Fh. Measured worst 0.026 N and 0.027 N (the
  // filter's lag on a changing force); tolerances 10x.
  EXPECT_LT(max_rfob_s, 0.26);
  EXPECT_LT(max_rfob_m, 0.27);
}

// A held force (a step's plateau) carries no information about the stiffness: once the
// contact has stopped moving, k_nn is not identified and holds one value. Before the
// motion condition, six of these ten gel seeds claimed the plateau, five of them with
// 2.1-2.6 × k_true.
TEST(Experiment, AHeldForceIsNotIdentifiedAndTheStiffnessHolds) {
  for (int seed = 1; seed <= 10; ++seed) {
    const nlohmann::json step = {{"type", "step"}, {"level", 8.0}, {"at", 0.2}};
    Experiment e(LoadExperimentConfig({{"seed", seed}, {"operator", {{"profile", step}}}}));
    double held = std::nan("");
    long long still = 0, claimed = 0, changed = 0;
    for (int i = 0; i < 30000; ++i) {  // 3 s
      const TelemetryRecord& r = e.Step();
      if (r.t < 1.5) continue;  // the step at 0.2 s has settled by then
      ASSERT_GT(r.p, 0.0) << "seed " << seed << " t " << r.t;  // in contact, pressed
      ASSERT_LT(std::abs(r.v_s), 1e-6) << "seed " << seed << " t " << r.t;  // and still
      ++still;
      claimed += r.k_ok != 0.0;
      if (std::isnan(held)) held = r.k_nn;
      changed += r.k_nn != held;
    }
    EXPECT_EQ(still, 15000);
    EXPECT_EQ(claimed, 0) << "seed " << seed;
    EXPECT_EQ(changed, 0) << "seed " << seed;
  }
}

// The impact of a step settles into the plateau over about half a second. The motion
// test averages |ẋ|/scale over 20 ms: over 50 ms the average still carried the impact
// when the settling map's k_sd fell below its bound, and gel seeds 3, 5 and 6 claimed
// 0.2-0.5 % of their contact at t 0.70-0.73 s, at 1.4-2.4 × k_true, all of it wrong.
// The other cases are the README's outside the matrix (other levels, materials, a heavier
// plant, a table of holds): none claims a wrong stiffness in 10 s.
TEST(Experiment, TheSettlingAfterAStepIsNotClaimed) {
  auto step = [](double level, double at) { return nlohmann::json{{"type", "step"}, {"level", level}, {"at", at}}; };
  const nlohmann::json gel = {{"type", "preset"}, {"name", "gel"}};
  const nlohmann::json cases[] = {
      {{"operator", {{"profile", step(8.0, 0.2)}}}},
      {{"operator", {{"profile", step(13.0, 0.2)}}}},
      {{"operator", {{"profile", step(3.0, 0.5)}}}},
      {{"environment", {{"type", "preset"}, {"name", "sponge"}}}, {"operator", {{"profile", step(10.0, 0.3)}}}},
      {{"environment", {{"type", "preset"}, {"name", "steel"}}}, {"operator", {{"profile", step(13.0, 0.2)}}}},
      {{"environment", {{"type", "kelvin_voigt"}, {"k", 1000.0}, {"b", 0.0}}}, {"operator", {{"profile", step(8.0, 0.2)}}}},
      {{"environment", gel}, {"plant", {{"mass", 0.15}}}, {"operator", {{"profile", step(8.0, 0.2)}}}},
      {{"environment", gel},
       {"operator",
        {{"profile",
          {{"type", "table"}, {"points", {{0, 0}, {1, 8}, {3, 8}, {4, 2}, {6, 2}, {7, 12}, {10, 12}}}}}}}},
  };
  for (const nlohmann::json& c : cases) {
    for (int seed = 1; seed <= 10; ++seed) {
      nlohmann::json j = c;
      j["seed"] = seed;
      Experiment e(LoadExperimentConfig(j));
      long long claimed = 0, wrong = 0;
      for (int i = 0; i < 100000; ++i) {  // 10 s
        const TelemetryRecord& r = e.Step();
        if (r.t < 0.5 || r.k_ok == 0.0 || r.p <= 0.0) continue;  // the scorer's contact (issue 7)
        ++claimed;
        wrong += std::abs(r.k_nn / r.k_true - 1.0) > 0.25;
      }
      EXPECT_EQ(wrong, 0) << c.dump() << " seed " << seed << ": " << claimed << " claims";
    }
  }
}

// A press far deeper than the one that latched the unit (a softening material: 20 kN/m
// at contact falling to 5 kN/m at 0.8 mm, so the 13 N press goes 28 times deeper than the
// 1 N one) leaves the neurons' range; the network restarts with a fitted unit at the
// next press. When it restarted at once, at the deepest point, 4 of these 10 seeds
// diverged (|f_nn| past 100 N, nothing identified, or 94-100 % of the claims wrong).
// Measured: p90 8.4-12.3 %, coverage 76.1-79.4 %, wrong at most 0.17 % (before the slope
// test: 9.1-14.2 %, 78.3-80.9 %, 0.52 %).
TEST(Experiment, APressBeyondTheNetworksRangeIsLearnedFromTheNextPress) {
  const nlohmann::json softening = {{"type", "piecewise"},
                                    {"points", {{0.0, 20000.0}, {0.0008, 5000.0}}},
                                    {"damping", 10.0},
                                    {"surface", 0.001}};
  for (int seed = 1; seed <= 10; ++seed) {
    const ScoredRun run = RunAndScore({{"environment", softening}}, seed);
    const RunScore& s = run.score;
    EXPECT_GE(run.restarts, 1) << "seed " << seed;  // the unit did re-latch
    EXPECT_LE(s.k.smnn.k_err_p90, 0.15) << "seed " << seed;
    EXPECT_GE(s.k.smnn.coverage, 0.70) << "seed " << seed;
    EXPECT_LE(s.k.smnn.wrong_share, 0.01) << "seed " << seed;
  }
}

// Steel on the paper's input: the network's smooth map cannot follow the stiffness jump
// at 0.05 mm (62 → 120 kN/m); its wrong claims lie below the jump, a median 27 % low
// (tests/fidelity/compare_runs.py, README "The slope test"); the slope test withholds
// them (the data's own slope there is right). Measured
// (seeds 1-10): wrong share at most 0.38 %, p90 at most 14.3 %, coverage at least
// 60.4 % (without the slope test: 6.4 %, 20.8 %, 69.8 %); bounded at 1 %, 18 % and 55 %.
TEST(Experiment, SteelsStiffnessJumpIsWithheldNotClaimedWrong) {
  for (int seed = 1; seed <= 10; ++seed) {
    const RunScore s = RunAndScore({{"environment", {{"name", "steel"}}}}, seed).score;
    EXPECT_LE(s.k.smnn.wrong_share, 0.01) << "seed " << seed;
    EXPECT_LE(s.k.smnn.k_err_p90, 0.18) << "seed " << seed;
    EXPECT_GE(s.k.smnn.coverage, 0.55) << "seed " << seed;
  }
}

// A softening material (4341 N/m to 0.64 mm, falling to 1302 N/m at 1.91 mm and beyond)
// pressed 5 mm at 11.87 rad/s (case 56 of `tests/fidelity/random_cases.py --seed 14`):
// every cycle follows the same ellipse in (x, ẋ), where ẋ² is a function of x, and the
// map carried part of the softening in a term even in ẋ. It then matched the data's slope
// along the path (the slope test silent) while claiming 1.3-1.4 × k_true over the deep
// half; the velocity-curvature test (Smnn::SlopeAgrees) withholds those claims. Measured
// (seeds 1-10): wrong share at most 2.5 % (3.6 % with the slope tolerance a share of the
// map's k; without the test 15.7 % on seed 1 and 36.7 % on seed 10); bounded at 5 %.
// Coverage is low (9-53 %): most of the press lies beyond
// the input range the unit latched at 1 N gives the neurons.
TEST(Experiment, AVelocityTermThatFakesTheSofteningIsNotClaimed) {
  const nlohmann::json softening = {
      {"type", "piecewise"}, {"points", {{0.0, 4341.0}, {0.000637, 4341.0}, {0.001912, 1302.0}}}, {"surface", 0.001}};
  const nlohmann::json fast = {{"type", "sinusoid"}, {"amplitude", 4.7}, {"omega", 11.87},
                               {"phase", -std::numbers::pi / 2}, {"offset", 4.7}};
  for (int seed = 1; seed <= 10; ++seed) {
    const RunScore s = RunAndScore({{"environment", softening}, {"operator", {{"profile", fast}}}}, seed).score;
    EXPECT_LE(s.k.smnn.wrong_share, 0.05) << "seed " << seed;
  }
}

// A heavily damped soft material (Kelvin-Voigt 1 kN/m, 100 N·s/m, the paper's input):
// b·ẋ carries the 1 N that latches the unit at a tenth of a millimetre, the 13 N press
// then goes 12 mm deep, out of the neurons' range, and the material never releases, so
// every later onset lies about a millimetre deeper than the first. The range guard's
// restart at the next press fits the unit to that depth; when the moved-surface restart
// preempted it, the unit re-latched too small at every press and nothing was identified
// in 10 s (coverage 0 on every seed). Measured: p90 4.6-12.8 %, coverage 64-74 %, wrong
// at most 0.86 % (seeds 1-10); bounded at 20 %, 60 % and 2 %.
TEST(Experiment, AHeavilyDampedSoftMaterialIsIdentifiedAfterItsFirstPress) {
  const nlohmann::json damped = {{"type", "kelvin_voigt"}, {"k", 1000.0}, {"b", 100.0}, {"surface", 0.001}};
  for (int seed = 1; seed <= 10; ++seed) {
    const RunScore s = RunAndScore({{"environment", damped}}, seed).score;
    EXPECT_LE(s.k.smnn.k_err_p90, 0.20) << "seed " << seed;
    EXPECT_GE(s.k.smnn.coverage, 0.60) << "seed " << seed;
    EXPECT_LE(s.k.smnn.wrong_share, 0.02) << "seed " << seed;
  }
}

// The sponge at 1 rad/s: the slave meets the surface with some speed and bounces, its
// force falling back from 0.5 N with the slave moving out, which reads as a light touch
// turning back and latches a 0.1 mm unit; the press then goes on to 1.6 mm, 16 units. With
// that unit kept, the whole first press (6 s) was out of range and unlearned (coverage
// 29.4 % on the worst seed); re-latched the regular way once the force passes scale_force
// out of range, it is learned from 0.6 s. Measured: coverage 82.3-88.8 %, p90 4.9-11.5 %,
// wrong 0.00 % (seed 5's 1.97 % before the slope test: the shallowest 0.16 mm of the first
// release, 1.25-1.30 × k_true); bounded at 75 %, 20 % and 1 %.
TEST(Experiment, ASlowPressAfterABounceIsLearnedFromItsFirstPress) {
  const nlohmann::json sponge = {{"type", "preset"}, {"name", "sponge"}, {"surface", 0.001}};
  const nlohmann::json slow = PaperSinusoidAt(1.0);
  for (int seed = 1; seed <= 10; ++seed) {
    const RunScore s = RunAndScore({{"environment", sponge}, {"operator", {{"profile", slow}}}}, seed).score;
    EXPECT_GE(s.k.smnn.coverage, 0.75) << "seed " << seed;
    EXPECT_LE(s.k.smnn.k_err_p90, 0.20) << "seed " << seed;
    EXPECT_LE(s.k.smnn.wrong_share, 0.01) << "seed " << seed;
  }
}

// A fast press (the gel at 20 rad/s): on the release the map lets its velocity term
// carry more than all of the force, and its slope there is half the gel's; the
// elastic-force condition of Smnn::Identify withholds those claims. Seeds 1-10: wrong
// share at most 1.04 % and p90 at most 14.6 % measured (1.88 % and 16.2 % before the slope
// test; without the condition 5.89 % on seed 2), bounded at 2.5 % and 20 %.
TEST(Experiment, AFastReleaseIsNotClaimedWhereTheMapsElasticForcePulls) {
  const nlohmann::json gel = {{"type", "preset"}, {"name", "gel"}, {"surface", 0.001}};
  const nlohmann::json fast = PaperSinusoidAt(20.0);
  for (int seed = 1; seed <= 10; ++seed) {
    const RunScore s = RunAndScore({{"environment", gel}, {"operator", {{"profile", fast}}}}, seed).score;
    EXPECT_LE(s.k.smnn.wrong_share, 0.025) << "seed " << seed;
    EXPECT_LE(s.k.smnn.k_err_p90, 0.20) << "seed " << seed;
  }
}

TEST(Experiment, SetEnvironmentChangesTheTruth) {
  Experiment e(Defaults());
  // Press into the gel until there is contact.
  int i = 0;
  while (e.Step().p < 2e-4 && i < 20000) ++i;
  ASSERT_LT(i, 20000) << "never pressed 0.2 mm into the gel";
  EXPECT_DOUBLE_EQ(e.state().last.k_true, 6000.0 + 3e4 * e.state().last.v_s);  // gel: k + λ ṗ at n = 1
  e.SetEnvironment(MakePreset("sponge", kDefaultSurface));
  for (int k = 0; k < 50; ++k) {
    const TelemetryRecord& r = e.Step();
    if (r.p > 0.0) {
      EXPECT_NEAR(r.k_true, 2000.0 + 8e6 * r.p, 1e-8);  // sponge's k(p)
      EXPECT_NEAR(r.f_e, 2000.0 * r.p + 4e6 * r.p * r.p + 20.0 * r.v_s, 1e-12);
    }
  }
  e.SetEnvironment(nullptr);  // ignored
  EXPECT_NO_THROW(e.Step());
}

// Changing the material of a running experiment (gel → steel → sponge → a memorized
// network, as PATCH and "Load as environment" do): the estimator re-identifies by
// itself: k_ok comes back after the next contact, and each material's pointwise figures
// over its segment stay within bounds set above the measured figures (k_ok back after
// 0.36 / 1.10 / 0.12 / 0.59 s; wrong share 0.00 / 0.23 / 0.00 / 0.00 %; coverage 89 / 61 /
// 94 / 80 % for gel / steel / sponge / network). The network misses the 0.5 s,
// steel its 0.5 s and coverage: the slope test withholds the map's first claims on
// steel, wrong across its stiffness jump at 0.05 mm (without it: back after 0.42 s,
// wrong share 5.5 %). (Before the origin check of a fast impact, steel's wrong share here
// was 46 %.)
TEST(Experiment, ReIdentifiesAfterEachEnvironmentChange) {
  // The memorized network: a gel-like map learned offline from synthetic samples.
  Dataset data;
  for (int i = 0; i <= 400; ++i) {
    const double p = 2.2e-3 * i / 400.0;
    for (double v : {-0.02, 0.0, 0.02}) {
      data.x.push_back(kDefaultSurface + p);
      data.v.push_back(v);
      data.force.push_back(6000.0 * p + 3e4 * p * v);
    }
  }
  TrainOptions train;
  train.epochs = 200;
  const auto model = std::make_shared<const SmnnModel>(Memorize(MemorizationSmnnParams(), {data}, train).model);

  struct Segment {
    const char* name;
    EnvironmentPtr env;
  };
  const Segment segments[] = {{"gel", MakePreset("gel", kDefaultSurface)},
                              {"steel", MakePreset("steel", kDefaultSurface)},
                              {"sponge", MakePreset("sponge", kDefaultSurface)},
                              {"network", MakeNetworkEnvironment(model, 0.0, kDefaultSurface)}};
  Experiment e(Defaults());
  const int steps = 60000;  // 6 s per material
  for (const Segment& seg : segments) {
    e.SetEnvironment(seg.env);
    std::vector<TelemetryRecord> records;
    for (int i = 0; i < steps; ++i) records.push_back(e.Step());
    const Reidentification r = NextContactAndIdentified(records);
    ASSERT_GT(r.contact, 0u) << seg.name;
    ASSERT_LT(r.identified, records.size()) << seg.name << ": never identified again";
    const double t_contact = records[r.contact].t, t_ok = records[r.identified].t;
    ScoreOptions o;
    o.settle_after = t_contact;
    const RunScore s = ScoreRun(records, {}, o);
    std::printf("%-8s k_ok back %.3f s after the next contact; p50 %.1f%% p90 %.1f%% coverage %.1f%% wrong %.2f%%\n",
                seg.name, t_ok - t_contact, 100 * s.k.smnn.k_err_p50, 100 * s.k.smnn.k_err_p90,
                100 * s.k.smnn.coverage, 100 * s.k.smnn.wrong_share);
    EXPECT_LE(t_ok - t_contact, seg.env == segments[1].env ? 1.5 : 1.0) << seg.name;
    EXPECT_GE(s.k.smnn.coverage, 0.55) << seg.name;
    EXPECT_LE(s.k.smnn.wrong_share, 0.02) << seg.name;
  }
}

// Where in the operator's cycle the change falls decides how soon the next material is
// identified: a change at a release makes the first press a whole new one (with the fixed
// velocity unit the flag came back only as that press returned over depths already
// learned, about one period, 1.33 s, of the paper's sinusoid); a change mid-press lets
// that partial press teach the network first. Steel's segment is lengthened by 0-1.3 s
// (every 0.1 s) to move the change to the sponge through one period. Measured: 0.13 s at
// 0, 0.57-0.58 s from 0.1 to 1.2 s, 0.63 s at 1.3 s (fixed velocity unit: 0.15, 0.57-0.60,
// 1.26 s; neither change: 0.21, 0.61-0.63, 1.06 s). The bound is one period plus a margin;
// the dashboard test uses the same.
TEST(Experiment, ReIdentifiesWhereverTheChangeFallsInTheCycle) {
  double worst = 0.0;
  for (int offset = 0; offset < 14; ++offset) {
    Experiment e(Defaults());
    e.SetEnvironment(MakePreset("gel", kDefaultSurface));
    for (int i = 0; i < 60000; ++i) e.Step();
    e.SetEnvironment(MakePreset("steel", kDefaultSurface));
    for (int i = 0; i < 60000 + 1000 * offset; ++i) e.Step();
    e.SetEnvironment(MakePreset("sponge", kDefaultSurface));
    std::vector<TelemetryRecord> records;
    for (int i = 0; i < 40000; ++i) records.push_back(e.Step());
    const Reidentification r = NextContactAndIdentified(records);
    ASSERT_GT(r.contact, 0u) << offset;
    ASSERT_LT(r.identified, records.size()) << "offset " << offset << ": never identified again";
    const double reid = records[r.identified].t - records[r.contact].t;
    std::printf("sponge after steel + %.1f s: k_ok back %.3f s after the next contact\n", 0.1 * offset, reid);
    worst = std::max(worst, reid);
  }
  EXPECT_LE(worst, 1.5);
}

// The same for the change from gel to steel, gel's segment lengthened by 0-1.3 s, steel
// scored over the next 7 s. Measured: re-id 0.38-1.68 s, p90 10.5-12.9 %, coverage
// 51.6-69.9 %, wrong 0.06-0.37 % (without the slope test: 0.27-1.43 s, 19.7-27.7 %,
// 60.8-84.5 %, 4.3-11.0 %); the bounds sit just outside those.
TEST(Experiment, ReIdentifiesSteelWhereverTheChangeFallsInTheCycle) {
  double worst = 0.0;
  for (int offset = 0; offset < 14; ++offset) {
    Experiment e(Defaults());
    for (int i = 0; i < 60000 + 1000 * offset; ++i) e.Step();
    e.SetEnvironment(MakePreset("steel", kDefaultSurface));
    std::vector<TelemetryRecord> records;
    for (int i = 0; i < 70000; ++i) records.push_back(e.Step());
    const Reidentification r = NextContactAndIdentified(records);
    ASSERT_GT(r.contact, 0u) << offset;
    ASSERT_LT(r.identified, records.size()) << "offset " << offset << ": never identified again";
    const double reid = records[r.identified].t - records[r.contact].t;
    ScoreOptions o;
    o.settle_after = records[r.contact].t;
    const RunScore s = ScoreRun(records, {}, o);
    std::printf("steel after gel + %.1f s: k_ok back %.3f s after the next contact; p90 %.1f%% coverage %.1f%% "
                "wrong %.2f%%\n",
                0.1 * offset, reid, 100 * s.k.smnn.k_err_p90, 100 * s.k.smnn.coverage, 100 * s.k.smnn.wrong_share);
    worst = std::max(worst, reid);
    EXPECT_LE(s.k.smnn.k_err_p90, 0.16) << offset;
    EXPECT_GE(s.k.smnn.coverage, 0.48) << offset;
    EXPECT_LE(s.k.smnn.wrong_share, 0.01) << offset;
  }
  EXPECT_LE(worst, 2.0);
}

// With input.match_observer (the default) the SMNN's position input is the slave position
// through the RFOB's own recursion, x_f[k+1] = x_f[k] + (1 − e^{−g_ob T})(x[k] − x_f[k]),
// the lag its target F̂s carries; without it, the raw position. Checked against an
// independent recursion and against the network evaluated on each, bit for bit.
TEST(Experiment, SmnnPositionInputCarriesTheObserversLag) {
  for (const bool matched : {true, false}) {
    ExperimentConfig c = Defaults();
    ASSERT_TRUE(c.estimator.smnn.input.match_observer);
    c.estimator.smnn.input.match_observer = matched;
    Experiment e(c);
    const Smnn network(c.estimator.smnn);
    const double blend = -std::expm1(-c.observer.gob * c.sample_time);
    double xf = 0.0, max_lag = 0.0;
    for (int i = 0; i < 20000; ++i) {
      const ExperimentState before = e.state();
      ASSERT_EQ(before.smnn_x, xf) << "step " << i;
      const double x_in = matched ? xf : before.slave.x;
      const double f_nn = network.Evaluate(before.smnn, x_in, before.slave.v).force;
      const TelemetryRecord& r = e.Step();
      ASSERT_EQ(r.f_nn, f_nn) << "step " << i << (matched ? " (matched)" : " (raw)");
      max_lag = std::max(max_lag, std::abs(before.slave.x - xf));
      xf += blend * (before.slave.x - xf);
    }
    EXPECT_GT(max_lag, 1e-6) << "the filter lags a press by micrometres";
  }
}

TEST(Experiment, LiveProfileFollowsSetLiveForce) {
  ExperimentConfig c = Defaults();
  c.operator_input.profile = LiveProfile{.initial = 1.5};
  Experiment e(c);
  EXPECT_EQ(e.Step().f_h, 1.5);  // at rest: no hand damping force yet
  e.SetLiveForce(4.0);
  const TelemetryRecord& r = e.Step();
  EXPECT_DOUBLE_EQ(r.f_h, 4.0 - c.operator_input.hand.damping * r.v_m - c.operator_input.hand.stiffness * r.x_m);
  e.SetLiveForce(-2.0);
  const TelemetryRecord& r2 = e.Step();
  EXPECT_DOUBLE_EQ(r2.f_h, -2.0 - c.operator_input.hand.damping * r2.v_m - c.operator_input.hand.stiffness * r2.x_m);
  e.Reset();  // back to the profile's initial value
  EXPECT_EQ(e.Step().f_h, 1.5);
}

TEST(Experiment, SetOperatorValidatesAndApplies) {
  Experiment e(Defaults());
  OperatorParams op;
  op.profile = StepProfile{.level = 3.0, .at = 0.0};
  op.hand.damping = 0.0;
  e.SetOperator(op);
  EXPECT_EQ(e.Step().f_h, 3.0);
  op.hand.damping = -1.0;
  EXPECT_THROW(e.SetOperator(op), ParamError);
  EXPECT_EQ(e.Step().f_h, 3.0);  // unchanged after the rejected call
}

TEST(Experiment, RejectsInvalidConfig) {
  ExperimentConfig c = Defaults();
  c.environment = nullptr;
  EXPECT_THROW(Experiment{c}, ParamError);
  c = Defaults();
  c.controller.kp = -1;
  try {
    Experiment rejected(c);
    FAIL();
  } catch (const ParamError& error) {
    EXPECT_EQ(error.path(), "controller.kp");
  }
}

}  // namespace
}  // namespace haptics

namespace haptics {
namespace {

// An unstable configuration (force gain 1000 (m/s²)/N on steel) diverges: the fault
// is caught at the step where the state would go non-finite, the last good record is
// kept, stepping stops, and Reset() clears it.
TEST(ExperimentFault, DivergenceStopsAtTheLastGoodState) {
  nlohmann::json j = DefaultConfigJson();
  j["controller"]["kf"] = 1000;
  j["environment"] = {{"type", "preset"}, {"name", "steel"}};
  Experiment e(LoadExperimentConfig(j));
  long long steps = 0;
  while (!e.faulted() && steps < 100000) {
    e.Step();
    ++steps;
  }
  ASSERT_TRUE(e.faulted()) << "expected this configuration to diverge";
  const TelemetryRecord last = e.state().last;
  for (double v : ToValues(last)) EXPECT_TRUE(std::isfinite(v));
  const long long at = e.state().step;
  e.Step();
  EXPECT_EQ(e.state().step, at);
  EXPECT_EQ(ToValues(e.Step()), ToValues(last));
  e.Reset();
  EXPECT_FALSE(e.faulted());
  EXPECT_EQ(e.state().step, 0);
}

}  // namespace
}  // namespace haptics
