// DOB (27) and RFOB (28): exact first-order step response, friction removal, and the
// RFOB returning a known spring's force.
#include "haptics/observer.h"

#include <gtest/gtest.h>

#include <cmath>

#include "haptics/check.h"
#include "haptics/plant.h"

namespace haptics {
namespace {

constexpr double kT = 1e-4;  // sample time [s]

ObserverParams Dob(double cutoff = 1200.0) {
  ObserverParams p;  // no friction modelled: a DOB
  p.cutoff = cutoff;
  p.mass_nominal = 0.12;
  p.kt_nominal = 10.83;
  return p;
}

// A motor at rest (ẋ = ẍ = 0) with a known current: the nominal plant gives
// F_dis = Ktn I − Mn ẍ = Ktn I, a constant disturbance switched on at k = 0. The
// estimate must be the exact ZOH step response of gd/(s + gd).
TEST(Observer, DobStepResponseIsFirstOrderLowPassAtRest) {
  for (const double gd : {300.0, 1200.0, 5000.0}) {
    const Observer dob(Dob(gd), kT);
    const double current = 0.37;
    const double disturbance = 10.83 * current;  // Ktn I − Mn·0
    ObserverState s = dob.Initial(0.0);
    double worst = 0.0;
    for (int k = 0; k <= 2000; ++k) {
      const double expected = disturbance * (1.0 - std::exp(-gd * k * kT));
      worst = std::max(worst, std::abs(dob.Estimate(s, 0.0) - expected));
      dob.Update(s, current, 0.0);
    }
    // Measured residual (rounding): 1.4e-14 N at gd = 300, 3.6e-15 at 1200, 9e-16 at
    // 5000; tolerance 10x the worst.
    EXPECT_LT(worst, 1.5e-13) << "gd = " << gd;
  }
}

// The same at a constant velocity (ẍ = 0): the g Mn ẋ terms must cancel exactly.
TEST(Observer, DobStepResponseAtConstantVelocity) {
  const double gd = 1200.0;
  const Observer dob(Dob(gd), kT);
  const double v = 0.03, current = -0.2, disturbance = 10.83 * current;
  ObserverState s = dob.Initial(v);
  EXPECT_EQ(dob.Estimate(s, v), 0.0);
  double worst = 0.0;
  for (int k = 0; k <= 1000; ++k) {
    worst = std::max(worst, std::abs(dob.Estimate(s, v) - disturbance * (1.0 - std::exp(-gd * k * kT))));
    dob.Update(s, current, v);
  }
  // Measured 1.8e-15 N; tolerance 10x.
  EXPECT_LT(worst, 2e-14);
}

// One time constant 1/gd reaches 1 − 1/e of the step (an independent reading of gd).
TEST(Observer, DobTimeConstantIsOneOverGd) {
  const double gd = 1000.0;  // 1/gd = 1 ms = 10 samples
  const Observer dob(Dob(gd), kT);
  ObserverState s = dob.Initial(0.0);
  for (int k = 0; k < 10; ++k) dob.Update(s, 1.0, 0.0);
  EXPECT_NEAR(dob.Estimate(s, 0.0) / 10.83, 1.0 - std::exp(-1.0), 1e-14);  // measured 1e-16
}

// A motor sliding at constant velocity with no external force: Ktn I equals the
// friction FrictionForce(ẋ) = D ẋ + Fc ẋ/(|ẋ| + v_c) of plant.h. The DOB sees that friction as a disturbance; the
// RFOB, which models it, must report zero reaction.
TEST(Observer, RfobRemovesModelledFriction) {
  ObserverParams rp = Dob();
  rp.viscous = 0.5;
  rp.coulomb = 0.05;
  rp.coulomb_velocity = 1e-3;
  const Observer dob(Dob(), kT), rfob(rp, kT);
  for (const double v : {-0.05, -2e-4, 3e-4, 0.02}) {
    const double friction = FrictionForce(0.5, 0.05, 1e-3, v);
    const double current = friction / 10.83;
    ObserverState sd = dob.Initial(v), sr = rfob.Initial(v);
    for (int k = 0; k < 400; ++k) {  // 400 samples = 48 time constants
      dob.Update(sd, current, v);
      rfob.Update(sr, current, v);
    }
    // Measured residuals ≤ 3.4e-15 N; tolerance 10x.
    EXPECT_NEAR(rfob.Estimate(sr, v), 0.0, 3.5e-14) << "v = " << v;
    EXPECT_NEAR(dob.Estimate(sd, v), friction, 3.5e-14) << "v = " << v;
  }
}

// An RFOB with friction modelled and a reaction R: step response rises to R, not to
// Ktn I (friction removed from the step too).
TEST(Observer, RfobStepResponseExcludesFriction) {
  ObserverParams rp = Dob();
  rp.viscous = 2.0;
  rp.coulomb = 0.3;
  const Observer rfob(rp, kT);
  const double v = 0.01, reaction = 4.0;
  const double friction = FrictionForce(2.0, 0.3, 1e-3, v);
  const double current = (reaction + friction) / 10.83;
  ObserverState s = rfob.Initial(v);
  for (int k = 0; k <= 500; ++k) {
    // Measured residual ≤ 1.8e-15 N; tolerance 10x.
    EXPECT_NEAR(rfob.Estimate(s, v), reaction * (1.0 - std::exp(-1200.0 * k * kT)), 2e-14) << k;
    rfob.Update(s, current, v);
  }
}

// A motor pushing against a spring Fe = k x (surface at 0). The RFOB estimates the
// reaction against +x, so it must return +k x once the filter settles. The plant is
// heavily damped so it settles; the RFOB models the same friction.
struct SpringRig {
  MotorParams plant{.mass = 0.12, .mass_nominal = 0.12, .kt = 10.83, .kt_nominal = 10.83,
                    .viscous = 40.0, .coulomb = 0.05, .coulomb_velocity = 1e-3, .substeps = 4};
  double k = 6000.0;
  Observer rfob{ObserverParams{.cutoff = 1200.0, .mass_nominal = 0.12, .kt_nominal = 10.83, .viscous = 40.0,
                               .coulomb = 0.05, .coulomb_velocity = 1e-3},
                kT};
};

TEST(Observer, RfobReturnsSpringForceHeldStill) {
  SpringRig rig;
  MotorState m;
  ObserverState s = rig.rfob.Initial(0.0);
  const double current = 0.6;  // settles at x = Kt I / k ≈ 1.08 mm
  for (int k = 0; k < 20000; ++k) {  // 2 s: many mechanical and filter time constants
    rig.rfob.Update(s, current, m.v);
    m = StepMotor(rig.plant, m, current, [&](double x, double) { return -rig.k * x; }, kT);
  }
  // Measured |x − Kt I/k| = 5e-17 m and |F̂ − k x| = 2.7e-15 N at rest; tolerances 10x.
  EXPECT_NEAR(m.x, 10.83 * current / rig.k, 5e-16);
  EXPECT_NEAR(rig.rfob.Estimate(s, m.v), rig.k * m.x, 3e-14);
}

TEST(Observer, RfobTracksSpringForceQuasiStatically) {
  SpringRig rig;
  MotorState m;
  ObserverState s = rig.rfob.Initial(0.0);
  double worst = 0.0, peak = 0.0;
  for (int k = 0; k < 40000; ++k) {  // 4 s of a 0.5 Hz raised-cosine current
    const double t = k * kT;
    const double current = 0.3 * (1.0 - std::cos(2.0 * M_PI * 0.5 * t));
    const double fhat = rig.rfob.Estimate(s, m.v);
    if (t > 0.5) {
      worst = std::max(worst, std::abs(fhat - rig.k * m.x));
      peak = std::max(peak, rig.k * m.x);
    }
    rig.rfob.Update(s, current, m.v);
    m = StepMotor(rig.plant, m, current, [&](double x, double) { return -rig.k * x; }, kT);
  }
  EXPECT_GT(peak, 6.0);  // the spring was really loaded (≈ 6.5 N)
  // Measured worst 8.6e-3 N (filter lag 1/gob and one sample of delay on a ≈ 10 N/s
  // force, plus inertia); tolerance 0.09 N, 10x above.
  EXPECT_LT(worst, 0.09);
}

TEST(Observer, RejectsBadParamsNamingThePath) {
  ObserverParams p = Dob();
  p.cutoff = -1.0;
  try {
    Observer o(p, kT, "observer");
    FAIL() << "accepted cutoff = -1";
  } catch (const ParamError& e) {
    EXPECT_EQ(e.path(), "observer.cutoff");
  }
  p = Dob();
  p.coulomb = NAN;
  try {
    Observer o(p, kT, "rfob");
    FAIL() << "accepted coulomb = NaN";
  } catch (const ParamError& e) {
    EXPECT_EQ(e.path(), "rfob.coulomb");
  }
  try {
    Observer o(Dob(), 0.0);
    FAIL() << "accepted sample_time = 0";
  } catch (const ParamError& e) {
    EXPECT_EQ(e.path(), "sample_time");
  }
}

}  // namespace
}  // namespace haptics
