// The pointwise scorer against figures computed by hand on synthetic runs.
#include "haptics/score.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "haptics/report.h"

namespace haptics {
namespace {

constexpr double kT = 1e-3;

// A run of `n` samples from t = 0: in contact (p = 1 mm, k_true = 1000) from t = 0.5 s,
// with the SMNN publishing k_true·(1 + err(i)) and the flag ok(i).
template <class Err, class Ok>
std::vector<TelemetryRecord> Synthetic(int n, Err err, Ok ok) {
  std::vector<TelemetryRecord> records(n);
  for (int i = 0; i < n; ++i) {
    TelemetryRecord& r = records[i];
    r.t = i * kT;
    if (r.t >= 0.5) {
      r.p = 1e-3;
      r.k_true = 1000.0;
      r.k_nn = 1000.0 * (1.0 + err(i));
      r.k_ok = ok(i) ? 1.0 : 0.0;
    }
  }
  return records;
}

TEST(Quantile, NearestRankByHand) {
  EXPECT_TRUE(std::isnan(Quantile({}, 0.9)));
  EXPECT_EQ(Quantile({3.0}, 0.9), 3.0);
  // Ten values 1..10: the 0.9 quantile is the 9th, the median (nearest rank) the 5th.
  const std::vector<double> v{10, 9, 8, 7, 6, 5, 4, 3, 2, 1};
  EXPECT_EQ(Quantile(v, 0.9), 9.0);
  EXPECT_EQ(Quantile(v, 0.5), 5.0);
  EXPECT_EQ(Quantile(v, 1.0), 10.0);
  EXPECT_EQ(Quantile(v, 0.0), 1.0);
}

// 1000 contact samples (t 0.5 .. 1.5 s): errors i/1000·0.5 (0 .. 50 %), the first 200
// not identified. Identified errors are 0.1 .. 0.4995: p50 = the 400th of 800, p90 the
// 720th; wrong (> 25 %) are those above 0.25.
TEST(ScoreRun, PointwiseFiguresByHand) {
  const int n = 1500;
  const auto records = Synthetic(
      n, [](int i) { return i >= 500 ? 0.5 * (i - 500) / 1000.0 : 0.0; }, [](int i) { return i >= 700; });
  const RunScore s = ScoreRun(records);
  EXPECT_EQ(s.k.smnn.contact, 1000);
  EXPECT_EQ(s.k.smnn.identified, 800);
  EXPECT_DOUBLE_EQ(s.k.smnn.coverage, 0.8);
  // Identified sample j (0-based) has error 0.1 + 0.0005 j.
  EXPECT_NEAR(s.k.smnn.k_err_p50, 0.1 + 0.0005 * 399, 1e-12);
  EXPECT_NEAR(s.k.smnn.k_err_p90, 0.1 + 0.0005 * 719, 1e-12);
  // err > 0.25 ⇔ j > 300: 499 of 800.
  EXPECT_DOUBLE_EQ(s.k.smnn.wrong_share, 499.0 / 800.0);
  // Never settles within ±10 % (the last identified sample is the worst).
  EXPECT_TRUE(std::isinf(s.k.smnn.t_identify_s));
  EXPECT_DOUBLE_EQ(s.first_contact, 0.5);
  EXPECT_DOUBLE_EQ(s.k_true, 1000.0);
}

// A halved published k is 50 % wrong on every identified sample: the scorer sees it.
TEST(ScoreRun, HalvedStiffnessIsWrongEverywhere) {
  const auto records = Synthetic(1500, [](int) { return -0.5; }, [](int) { return true; });
  const RunScore s = ScoreRun(records);
  EXPECT_DOUBLE_EQ(s.k.smnn.k_err_p50, 0.5);
  EXPECT_DOUBLE_EQ(s.k.smnn.wrong_share, 1.0);
}

// t_identify: first contact at 0.5 s; 20 % off until 0.8 s, then within 2 %.
TEST(ScoreRun, TimeToIdentifyByHand) {
  const auto records = Synthetic(
      1500, [](int i) { return i < 800 ? 0.2 : 0.02; }, [](int) { return true; });
  EXPECT_NEAR(ScoreRun(records).k.smnn.t_identify_s, 0.3, 1e-12);
}

// Contact is every sample with p > 0 from 0.5 s on, re-contacts included: a sample
// right after a re-contact counts.
TEST(ScoreRun, ContactIncludesReContacts) {
  auto records = Synthetic(1500, [](int) { return 0.0; }, [](int) { return true; });
  for (int i = 900; i < 950; ++i) records[i].p = 0.0;  // a release and re-contact
  const RunScore s = ScoreRun(records);
  EXPECT_EQ(s.k.smnn.contact, 950);
  EXPECT_EQ(s.k.smnn.identified, 950);
}

// Bands split contact by penetration; each scores its own samples.
TEST(ScoreRun, BandsScoreTheirOwnSamples) {
  auto records = Synthetic(1500, [](int i) { return i < 1000 ? 0.0 : 0.3; }, [](int) { return true; });
  for (int i = 1000; i < 1500; ++i) records[i].p = 3e-3;  // deeper, and 30 % off
  const RunScore s = ScoreRun(records, BandSpec{{2e-3}, false});
  ASSERT_EQ(s.bands.size(), 2u);
  EXPECT_EQ(s.bands[0].k.smnn.contact, 500);
  EXPECT_DOUBLE_EQ(s.bands[0].k.smnn.wrong_share, 0.0);
  EXPECT_EQ(s.bands[1].k.smnn.contact, 500);
  EXPECT_DOUBLE_EQ(s.bands[1].k.smnn.wrong_share, 1.0);
  EXPECT_DOUBLE_EQ(s.bands[1].p_lo, 2e-3);
}

// A band's time to identify counts its own samples: shallow (0.5-1 s) 20 % off until
// 0.7 s, deep (1-1.5 s) 30 % off until 1.3 s; within 2 % otherwise. From first contact
// at 0.5 s: 0.2 s and 0.8 s, and the whole run 0.8 s.
TEST(ScoreRun, BandsHaveTheirOwnTimeToIdentify) {
  auto records = Synthetic(
      1500, [](int i) { return i < 700 ? 0.2 : i >= 1000 && i < 1300 ? 0.3 : 0.02; }, [](int) { return true; });
  for (int i = 1000; i < 1500; ++i) records[i].p = 3e-3;
  const RunScore s = ScoreRun(records, BandSpec{{2e-3}, false});
  ASSERT_EQ(s.bands.size(), 2u);
  EXPECT_NEAR(s.bands[0].k.smnn.t_identify_s, 0.2, 1e-12);
  EXPECT_NEAR(s.bands[1].k.smnn.t_identify_s, 0.8, 1e-12);
  EXPECT_NEAR(s.k.smnn.t_identify_s, 0.8, 1e-12);
}

// Contact samples before settle_after (0.5 s) are not scored, but the time to identify
// counts them, from the first contact: here 20 % off from 0.3 s, within 2 % from 0.5 s.
TEST(ScoreRun, ContactBeforeSettleCountsOnlyForTimeToIdentify) {
  auto records = Synthetic(1500, [](int) { return 0.02; }, [](int) { return true; });
  for (int i = 300; i < 500; ++i) {
    records[i].p = 1e-3;
    records[i].k_true = 1000.0;
    records[i].k_nn = 1200.0;
    records[i].k_ok = 1.0;
  }
  const RunScore s = ScoreRun(records);
  EXPECT_DOUBLE_EQ(s.first_contact, 0.3);
  EXPECT_EQ(s.k.smnn.contact, 1000);
  EXPECT_DOUBLE_EQ(s.k.smnn.wrong_share, 0.0);
  EXPECT_NEAR(s.k.smnn.k_err_p90, 0.02, 1e-12);
  EXPECT_NEAR(s.k.smnn.t_identify_s, 0.2, 1e-12);
  EXPECT_EQ(s.bands[0].k.smnn.t_identify_s, s.k.smnn.t_identify_s);
}

// One band is all contact: its figures are the whole run's and those of the first band
// of a split whose second band is empty (the general path).
TEST(ScoreRun, OneBandIsAllContact) {
  const auto records = Synthetic(1500, [](int i) { return 0.001 * (i % 300); }, [](int i) { return i % 4 != 0; });
  const RunScore one = ScoreRun(records);
  const RunScore split = ScoreRun(records, BandSpec{{1.0}, false});  // every p is below 1 m
  ASSERT_EQ(one.bands.size(), 1u);
  ASSERT_EQ(split.bands.size(), 2u);
  EXPECT_EQ(split.bands[1].k.smnn.contact, 0);
  for (Estimator e : kEstimators) {
    EXPECT_EQ(ToJson(one.bands[0].k[e]).dump(), ToJson(split.bands[0].k[e]).dump()) << EstimatorName(e);
    EXPECT_EQ(one.bands[0].k[e].t_identify_s, one.k[e].t_identify_s) << EstimatorName(e);
  }
  EXPECT_EQ(one.bands[0].k.smnn.k_err_p90, one.k.smnn.k_err_p90);
  EXPECT_GT(one.k.smnn.t_identify_s, 0.0);
  EXPECT_EQ(one.bands[0].k_true, one.k_true);
  EXPECT_EQ(one.bands[0].p_hi, 1e-3);
}

// A scorer Reset after another, longer run (other bands, other errors) scores a run
// exactly as a fresh one does.
TEST(ScoreRun, ReusedBuffersScoreLikeFreshOnes) {
  auto longer = Synthetic(3000, [](int i) { return 0.001 * (i % 400); }, [](int i) { return i % 3 != 0; });
  for (int i = 0; i < 3000; ++i) longer[i].p = longer[i].t >= 0.5 ? 1e-3 + 1e-6 * (i % 700) : 0.0;
  auto shorter = Synthetic(1500, [](int i) { return i < 1000 ? 0.05 : 0.3; }, [](int i) { return i >= 600; });
  for (int i = 0; i < 1500; ++i) {
    if (i >= 1000) shorter[i].p = 3e-3;
    if (i >= 900 && i < 950) shorter[i].p = 0.0;  // a release where the longer run was in contact
    shorter[i].k_true *= 1.0 + i / 1500.0;  // a stiffening material, errors unchanged
    shorter[i].k_nn *= 1.0 + i / 1500.0;
  }
  RunScorer scorer;
  for (const TelemetryRecord& r : longer) scorer.Add(r);
  EXPECT_EQ(ToJson(scorer.Finish(BandSpec{{}, true})).dump(), ToJson(ScoreRun(longer, BandSpec{{}, true})).dump());
  const RunScore fresh = ScoreRun(shorter, BandSpec{{2e-3}, false});
  scorer.Reset();
  for (const TelemetryRecord& r : shorter) scorer.Add(r);
  const RunScore reused = scorer.Finish(BandSpec{{2e-3}, false});
  EXPECT_EQ(ToJson(reused).dump(), ToJson(fresh).dump());
  ASSERT_EQ(reused.bands.size(), 2u);
  EXPECT_EQ(reused.k.smnn.contact, 950);
  EXPECT_EQ(reused.bands[1].k.smnn.contact, 500);
  EXPECT_NEAR(reused.bands[1].k.smnn.k_err_p50, 0.3, 1e-12);
  // Median true stiffness: contact is samples 500..899 and 950..1499, band 0 those up
  // to 999, band 1 the rest (even counts: the mean of the two middle samples).
  EXPECT_NEAR(reused.k_true, 1000.0 * (1.0 + 1024.5 / 1500.0), 1e-9);
  EXPECT_NEAR(reused.bands[0].k_true, 1000.0 * (1.0 + 724.5 / 1500.0), 1e-9);
  EXPECT_NEAR(reused.bands[1].k_true, 1000.0 * (1.0 + 1249.5 / 1500.0), 1e-9);
}

}  // namespace
}  // namespace haptics
