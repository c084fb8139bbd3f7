// Four-channel bilateral controller (19)-(20).
#include "haptics/bilateral.h"

#include <gtest/gtest.h>

#include <random>

#include "haptics/check.h"

namespace haptics {
namespace {

TEST(Bilateral, HandComputedReferences) {
  const ControllerParams c;  // Kp 1e4, Kv 200, Kf 1
  // xm = 2 mm, xs = 1 mm, ẋm = 0.05, ẋs = 0.02, F̂m = −3, F̂s = 2.5:
  //   Kp(xs − xm) = −10, Kv(ẋs − ẋm) = −6, −Kf(F̂m + F̂s) = +0.5
  //   ẍm_ref = −16 + 0.5 = −15.5, ẍs_ref = +16 + 0.5 = 16.5
  const AccelerationRefs r = BilateralReferences(c, 2e-3, 0.05, 1e-3, 0.02, -3.0, 2.5);
  EXPECT_NEAR(r.master, -15.5, 1e-12);  // measured residual 0 to 2e-15; 1e-12 is rounding-level
  EXPECT_NEAR(r.slave, 16.5, 1e-12);

  const ControllerParams c2{.kp = 400.0, .kv = 40.0, .kf = 2.0};
  // Kp(xs − xm) = 400·0.01 = 4, Kv(ẋs − ẋm) = 40·(−0.1) = −4, −Kf(1 + 2) = −6
  const AccelerationRefs r2 = BilateralReferences(c2, 0.0, 0.1, 0.01, 0.0, 1.0, 2.0);
  EXPECT_NEAR(r2.master, -6.0, 1e-12);
  EXPECT_NEAR(r2.slave, -6.0, 1e-12);
}

TEST(Bilateral, GoalsMetGivesZeroReferences) {
  // xm = xs, ẋm = ẋs and F̂m = −F̂s (action equals reaction): no correction.
  const AccelerationRefs r = BilateralReferences(ControllerParams{}, 1.3e-3, 0.04, 1.3e-3, 0.04, -7.25, 7.25);
  EXPECT_EQ(r.master, 0.0);
  EXPECT_EQ(r.slave, 0.0);
}

TEST(Bilateral, SumAndDifferenceModes) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> pos(-2e-3, 2e-3), vel(-0.1, 0.1), force(-15.0, 15.0), gain(0.0, 1.0);
  for (int i = 0; i < 1000; ++i) {
    const ControllerParams c{.kp = 2e4 * gain(rng), .kv = 400 * gain(rng), .kf = 3 * gain(rng)};
    const double xm = pos(rng), xs = pos(rng), vm = vel(rng), vs = vel(rng), fm = force(rng), fs = force(rng);
    const AccelerationRefs r = BilateralReferences(c, xm, vm, xs, vs, fm, fs);
    // Measured rounding residuals ≤ 1.4e-14 m/s²; tolerances 10x.
    // Common mode: only the force channel, −2 Kf (F̂m + F̂s).
    EXPECT_NEAR(r.master + r.slave, -2.0 * c.kf * (fm + fs), 1.5e-13);
    // Differential mode: only the position channel, 2 (Kp (xs − xm) + Kv (ẋs − ẋm)).
    EXPECT_NEAR(r.master - r.slave, 2.0 * (c.kp * (xs - xm) + c.kv * (vs - vm)), 1.5e-13);
    // Swapping the roles of master and slave swaps the references.
    const AccelerationRefs swapped = BilateralReferences(c, xs, vs, xm, vm, fs, fm);
    EXPECT_DOUBLE_EQ(swapped.master, r.slave);
    EXPECT_DOUBLE_EQ(swapped.slave, r.master);
  }
}

TEST(Bilateral, RejectsBadGainsNamingThePath) {
  for (auto [field, c] : {std::pair{"controller.kp", ControllerParams{-1.0, 200.0, 1.0}},
                          std::pair{"controller.kv", ControllerParams{1e4, NAN, 1.0}},
                          std::pair{"controller.kf", ControllerParams{1e4, 200.0, 1e9}}}) {
    try {
      c.Validate("controller");
      FAIL() << field;
    } catch (const ParamError& e) {
      EXPECT_EQ(e.path(), field);
    }
  }
  EXPECT_NO_THROW(ControllerParams{}.Validate("controller"));
}

}  // namespace
}  // namespace haptics
