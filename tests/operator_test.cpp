// Operator profiles and hand impedance.
#include "haptics/operator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "haptics/check.h"

namespace haptics {
namespace {

constexpr double kPi = std::numbers::pi;

double F(const Profile& p, double t, double live = 0.0) { return ProfileForce(p, OperatorState{live}, t); }

TEST(Operator, PaperSinusoidDefault) {
  const Profile p = SinusoidProfile{};
  EXPECT_NEAR(F(p, 0.0), 0.0, 1e-14);                 // 6.5 sin(−π/2) + 6.5
  EXPECT_NEAR(F(p, kPi / 4.725), 13.0, 1e-14);        // sin(π/2) = 1
  EXPECT_NEAR(F(p, 2.0 * kPi / 4.725), 0.0, 1e-13);   // one period later
  EXPECT_NEAR(F(p, 0.5 * kPi / 4.725), 6.5, 1e-14);   // quarter period: the offset
  EXPECT_EQ(ProfileName(p), "sinusoid");
}

TEST(Operator, RampSaturates) {
  const Profile p = RampProfile{.rate = 5.0, .max = 13.0};
  EXPECT_EQ(F(p, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(F(p, 1.0), 5.0);
  EXPECT_DOUBLE_EQ(F(p, 2.6), 13.0);
  EXPECT_EQ(F(p, 10.0), 13.0);
  EXPECT_EQ(F(p, 1e5), 13.0);
  EXPECT_EQ(ProfileName(p), "ramp");
}

TEST(Operator, Step) {
  const Profile p = StepProfile{.level = 4.0, .at = 0.25};
  EXPECT_EQ(F(p, 0.0), 0.0);
  EXPECT_EQ(F(p, 0.2499), 0.0);
  EXPECT_EQ(F(p, 0.25), 4.0);
  EXPECT_EQ(F(p, 3.0), 4.0);
  EXPECT_EQ(ProfileName(p), "step");
}

TEST(Operator, ChirpSweepsAndStaysPhaseContinuous) {
  const ChirpProfile c{.amplitude = 3.0, .offset = 5.0, .f0 = 0.5, .f1 = 5.0, .duration = 10.0};
  const Profile p = c;
  // Inside the sweep: the closed form of a linear chirp.
  for (double t : {0.0, 1.3, 7.7}) {
    const double phase = 2.0 * kPi * (0.5 * t + 4.5 * t * t / 20.0);
    EXPECT_NEAR(F(p, t), 5.0 + 3.0 * std::sin(phase), 1e-11) << t;
  }
  // After it: f1 from the sweep's end phase, 2π D (f0 + f1)/2.
  for (double t : {10.5, 12.0}) {
    const double phase = 2.0 * kPi * (10.0 * 2.75 + 5.0 * (t - 10.0));
    EXPECT_NEAR(F(p, t), 5.0 + 3.0 * std::sin(phase), 1e-10) << t;
  }
  // Phase continuity at D: value and slope agree from both sides.
  const double h = 1e-6;
  // A phase jump would show as a step; measured |Δ| = 1.9e-4 N (the slope over 2h); 10x.
  EXPECT_NEAR(F(p, 10.0 - h), F(p, 10.0 + h), 2e-3);
  const double left = (F(p, 10.0) - F(p, 10.0 - h)) / h;
  const double right = (F(p, 10.0 + h) - F(p, 10.0)) / h;
  // Slope ≈ 94 N/s; measured |left − right| = 4.2e-6 N/s (O(h f'')); tolerance 10x.
  EXPECT_NEAR(left, right, 4e-5);
  // And at t = 0 the instantaneous frequency is f0: slope = 2π f0 A cos(0).
  EXPECT_NEAR((F(p, h) - F(p, -0.0)) / h, 2.0 * kPi * 0.5 * 3.0, 4e-5);  // measured 4.2e-6
  EXPECT_EQ(ProfileName(p), "chirp");
}

TEST(Operator, TableInterpolatesAndHoldsEnds) {
  const Profile p = TableProfile{.points = {{0.5, 1.0}, {1.0, 3.0}, {3.0, -1.0}}};
  EXPECT_EQ(F(p, 0.0), 1.0);  // held before the first point
  EXPECT_EQ(F(p, 0.5), 1.0);
  EXPECT_DOUBLE_EQ(F(p, 0.75), 2.0);
  EXPECT_DOUBLE_EQ(F(p, 1.0), 3.0);
  EXPECT_DOUBLE_EQ(F(p, 2.0), 1.0);
  EXPECT_DOUBLE_EQ(F(p, 2.5), 0.0);
  EXPECT_EQ(F(p, 3.0), -1.0);
  EXPECT_EQ(F(p, 100.0), -1.0);  // held after the last
  const Profile single = TableProfile{.points = {{1.0, 2.0}}};
  EXPECT_EQ(F(single, 0.0), 2.0);
  EXPECT_EQ(F(single, 5.0), 2.0);
  EXPECT_EQ(ProfileName(p), "table");
}

TEST(Operator, LiveReturnsTheLatestValue) {
  const Profile p = LiveProfile{.initial = 1.0};
  EXPECT_EQ(F(p, 0.0, 2.5), 2.5);
  EXPECT_EQ(F(p, 9.0, -4.0), -4.0);
  EXPECT_EQ(ProfileName(p), "live");
}

TEST(Operator, HandImpedance) {
  OperatorParams op{.profile = StepProfile{.level = 5.0, .at = 0.0}, .hand = {.damping = 10.0, .stiffness = 200.0}};
  // Fh = 5 − 10·0.03 − 200·0.002 = 5 − 0.3 − 0.4 = 4.3
  EXPECT_NEAR(OperatorForce(op, OperatorState{}, 1.0, 0.002, 0.03), 4.3, 1e-14);
  op.hand = {};
  op.hand.damping = 0.0;
  EXPECT_EQ(OperatorForce(op, OperatorState{}, 1.0, 0.002, 0.03), 5.0);
  EXPECT_EQ(OperatorParams{}.hand.damping, 10.0);  // the documented default grip
}

void ExpectRejected(const OperatorParams& op, const std::string& path) {
  try {
    op.Validate("operator");
    ADD_FAILURE() << "accepted, expected an error at " << path;
  } catch (const ParamError& e) {
    EXPECT_EQ(e.path(), path) << e.what();
  }
}

// A default-constructed T changed by `edit`.
template <class T, class Edit>
T With(Edit edit) {
  T t{};
  edit(t);
  return t;
}

OperatorParams WithProfile(Profile p) {
  OperatorParams op;
  op.profile = std::move(p);
  return op;
}

TEST(Operator, ValidationNamesThePath) {
  ExpectRejected(WithProfile(With<SinusoidProfile>([](auto& p) { p.omega = -1.0; })), "operator.profile.omega");
  ExpectRejected(WithProfile(With<SinusoidProfile>([](auto& p) { p.amplitude = NAN; })), "operator.profile.amplitude");
  ExpectRejected(WithProfile(With<RampProfile>([](auto& p) { p.rate = -1.0; })), "operator.profile.rate");
  ExpectRejected(WithProfile(With<StepProfile>([](auto& p) { p.at = -0.1; })), "operator.profile.at");
  ExpectRejected(WithProfile(With<ChirpProfile>([](auto& p) { p.duration = 0.0; })), "operator.profile.duration");
  ExpectRejected(WithProfile(With<ChirpProfile>([](auto& p) { p.f1 = INFINITY; })), "operator.profile.f1");
  ExpectRejected(WithProfile(TableProfile{.points = {}}), "operator.profile.points.length");
  ExpectRejected(WithProfile(TableProfile{.points = {{0.0, 1.0}, {0.0, 2.0}}}), "operator.profile.points[1][0]");
  ExpectRejected(WithProfile(TableProfile{.points = {{0.0, 1.0}, {1.0, 2e3}}}), "operator.profile.points[1][1]");
  ExpectRejected(WithProfile(LiveProfile{.initial = 1e4}), "operator.profile.initial");
  ExpectRejected(With<OperatorParams>([](auto& p) { p.hand.damping = -1.0; }), "operator.hand.damping");
  ExpectRejected(With<OperatorParams>([](auto& p) { p.hand.stiffness = NAN; }), "operator.hand.stiffness");
  EXPECT_NO_THROW(OperatorParams{}.Validate("operator"));
}

}  // namespace
}  // namespace haptics
