// Motor plant: semi-implicit Euler against closed forms, first-order convergence,
// friction sign.
#include "haptics/plant.h"

#include <gtest/gtest.h>

#include <cmath>

#include "haptics/check.h"

namespace haptics {
namespace {

MotorParams Frictionless(int substeps = 1) {
  MotorParams p;
  p.viscous = 0.0;
  p.coulomb = 0.0;
  p.substeps = substeps;
  return p;
}

// Position error against x = F t²/(2M) after `duration` with sample time dt.
double FreeMassError(double dt, int substeps, double duration, double* position = nullptr) {
  const MotorParams p = Frictionless(substeps);
  const double force = 3.0;
  MotorState s;
  const int n = static_cast<int>(std::lround(duration / dt));
  for (int k = 0; k < n; ++k) s = StepMotor(p, s, 0.0, [&](double, double) { return force; }, dt);
  if (position) *position = s.x;
  return s.x - force * duration * duration / (2.0 * p.mass);
}

TEST(Plant, FreeMassUnderConstantForceMatchesClosedForm) {
  const double dt = 1e-4, duration = 0.5, force = 3.0, mass = 0.12;
  double x = 0.0;
  const double error = FreeMassError(dt, 1, duration, &x);
  // Relative to x = F t²/(2M) = 3.125 m the error is first order: semi-implicit
  // Euler gives exactly x_n = F h² n (n+1) / (2M) = F t (t + h)/(2M).
  EXPECT_NEAR(x, force * duration * duration / (2.0 * mass), 1e-3 * x);
  EXPECT_NEAR(error, force * duration * dt / (2.0 * mass), 5e-13);  // measured 5.3e-14 m, 10x
}

TEST(Plant, DriveCurrentActsThroughKt) {
  const MotorParams p = Frictionless(1);
  MotorState s = StepMotor(p, MotorState{}, 0.5, [](double, double) { return 0.0; }, 1e-4);
  EXPECT_DOUBLE_EQ(s.a, 10.83 * 0.5 / 0.12);
  EXPECT_DOUBLE_EQ(s.v, s.a * 1e-4);
}

TEST(Plant, HalvingDtHalvesFreeMassError) {
  const double e1 = FreeMassError(2e-4, 1, 0.4);
  const double e2 = FreeMassError(1e-4, 1, 0.4);
  const double e4 = FreeMassError(5e-5, 1, 0.4);
  EXPECT_GT(e1, 0.0);
  // First order: the ratio is 2 up to rounding (measured |r − 2| ≤ 3.1e-9); tolerance 3e-8.
  EXPECT_NEAR(e1 / e2, 2.0, 3e-8);
  EXPECT_NEAR(e2 / e4, 2.0, 3e-8);
}

TEST(Plant, DoublingSubstepsHalvesFreeMassError) {
  const double e1 = FreeMassError(1e-4, 2, 0.4);
  const double e2 = FreeMassError(1e-4, 4, 0.4);
  EXPECT_NEAR(e1 / e2, 2.0, 3e-8);  // measured |r − 2| = 2.8e-10
  // Sub-steps are equivalent to a finer sample time with the force re-evaluated.
  EXPECT_NEAR(FreeMassError(1e-4, 4, 0.4), FreeMassError(2.5e-5, 1, 0.4), 1e-12);
}

// Mass on a spring from rest at x0: x = x0 cos(ω t). Doubling the sub-steps shrinks
// the error about twofold (first-order global error of symplectic Euler).
double SpringError(int substeps) {
  const MotorParams p = Frictionless(substeps);
  const double k = 6000.0, x0 = 1e-3, omega = std::sqrt(k / p.mass), T = 1e-4;
  MotorState s;
  s.x = x0;
  double worst = 0.0;
  for (int n = 1; n <= 2000; ++n) {
    s = StepMotor(p, s, 0.0, [&](double x, double) { return -k * x; }, T);
    worst = std::max(worst, std::abs(s.x - x0 * std::cos(omega * n * T)));
  }
  return worst;
}

TEST(Plant, SpringMassErrorShrinksFirstOrder) {
  const double e1 = SpringError(1), e2 = SpringError(2), e4 = SpringError(4), e8 = SpringError(8);
  EXPECT_LT(e8, 1.5e-5);  // measured 1.4e-6 m (0.14 % of x0 over 0.2 s); 10x
  // Measured ratios 2.02, 2.04, 2.08 (first order); accept [1.7, 2.3].
  for (double r : {e1 / e2, e2 / e4, e4 / e8}) {
    EXPECT_GT(r, 1.7);
    EXPECT_LT(r, 2.3);
  }
}

TEST(Plant, FrictionOpposesMotion) {
  MotorParams p;  // D = 0.5, Fc = 0.05, v_c = 1e-3
  p.substeps = 1;
  for (const double v : {-0.1, -1e-3, -1e-5, 1e-5, 1e-3, 0.1}) {
    const MotorState s = StepMotor(p, MotorState{0.0, v, 0.0}, 0.0, [](double, double) { return 0.0; }, 1e-6);
    EXPECT_LT(s.a * v, 0.0) << "v = " << v;
    EXPECT_DOUBLE_EQ(s.a, -FrictionForce(0.5, 0.05, 1e-3, v) / p.mass);
    EXPECT_LT(std::abs(s.v), std::abs(v));  // decelerates, does not reverse in one tiny step
  }
  EXPECT_EQ(FrictionForce(0.5, 0.05, 1e-3, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(FrictionForce(0.5, 0.05, 1e-3, 0.2), -FrictionForce(0.5, 0.05, 1e-3, -0.2));
  // Well beyond v_c the Coulomb term approaches the full Fc (within 2 % at 100 v_c),
  // the viscous term is exactly D ẋ, and friction grows with speed.
  EXPECT_NEAR(FrictionForce(0.0, 0.05, 1e-3, 0.1), 0.05, 0.02 * 0.05);
  EXPECT_DOUBLE_EQ(FrictionForce(0.5, 0.0, 1e-3, 0.1), 0.05);
  for (double v = 1e-5; v < 1.0; v *= 1.5) {
    EXPECT_GT(FrictionForce(0.5, 0.05, 1e-3, 1.5 * v), FrictionForce(0.5, 0.05, 1e-3, v));
    EXPECT_LE(FrictionForce(0.0, 0.05, 1e-3, v), 0.05);
  }
}

TEST(Plant, ExternalForceEvaluatedEverySubstep) {
  MotorParams p = Frictionless(5);
  int calls = 0;
  StepMotor(p, MotorState{}, 0.0, [&](double, double) { ++calls; return 0.0; }, 1e-4);
  EXPECT_EQ(calls, 5);
}

TEST(Plant, RejectsBadParamsNamingThePath) {
  MotorParams p;
  p.substeps = 0;
  try {
    p.Validate("plant");
    FAIL();
  } catch (const ParamError& e) {
    EXPECT_EQ(e.path(), "plant.substeps");
  }
  p = MotorParams{};
  p.mass = -0.1;
  try {
    p.Validate("plant");
    FAIL();
  } catch (const ParamError& e) {
    EXPECT_EQ(e.path(), "plant.mass");
  }
  p = MotorParams{};
  p.coulomb_velocity = 0.0;
  EXPECT_THROW(p.Validate("plant"), ParamError);
  EXPECT_NO_THROW(MotorParams{}.Validate("plant"));
}

}  // namespace
}  // namespace haptics

namespace haptics {
namespace {

// (23)-(26) against the plant's own equation of motion: for a motor with ΔM ≠ 0 and
// ΔKt ≠ 0, Mn ẍ = Ktn I − F_dis holds with ẍ from one integration sub-step.
TEST(TotalDisturbance, ClosesTheNominalModel) {
  MotorParams p;
  p.mass = 0.15;
  p.kt = 10.0;
  p.substeps = 1;
  const double current = 0.4, resisting = 1.5;
  const MotorState s0{1e-3, 0.02, 0.0};
  const MotorState s1 = StepMotor(p, s0, current, [&](double, double) { return -resisting; }, 1e-4);
  const double f_dis = TotalDisturbance(p, resisting, s0.v, s1.a, current);
  // Exact algebra on doubles: measured residual 0 to 4e-16 N; tolerance 1e-13 N.
  EXPECT_NEAR(p.mass_nominal * s1.a, p.kt_nominal * current - f_dis, 1e-13);
}

}  // namespace
}  // namespace haptics
