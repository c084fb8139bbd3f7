// SMNN (3)-(10), (30): generic properties, parametrized on SmnnParams (the network is
// being tuned elsewhere; nothing here depends on particular default values).
#include "haptics/smnn.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "haptics/check.h"

namespace haptics {
namespace {

struct Case {
  std::string name;
  SmnnParams params;
};

SmnnParams Make(int neurons, bool bias, double offset, double position_scale, double velocity_scale, double alpha,
                double law_dt, double init_weight) {
  SmnnParams p;
  p.neurons = neurons;
  p.input.bias = bias;
  p.input.position_offset = offset;
  p.input.position_scale = position_scale;
  p.input.velocity_scale = velocity_scale;
  p.alpha = alpha;
  p.law_dt = law_dt;
  p.init_weight = init_weight;
  return p;
}

std::vector<Case> Cases() {
  return {
      {"defaults", SmnnParams{}},
      {"no_bias", Make(8, false, 0.0, 1e-3, 0.05, 2.8, 1e-4, 1.0)},
      {"offset_scaled", Make(20, true, 1.2e-3, 5e-4, 0.02, 5.0, 1e-3, 0.8)},
      {"no_bias_offset", Make(5, false, 8e-4, 2e-3, 0.1, 1.0, 5e-4, 1.5)},
      {"one_neuron", Make(1, true, 0.0, 1e-3, 0.05, 2.8, 1e-4, 0.5)},
  };
}

class SmnnTest : public ::testing::TestWithParam<Case> {
 protected:
  const SmnnParams& P() const { return GetParam().params; }
  // Positions and velocities spread over a few input-normalization units.
  double RandomX(std::mt19937_64& rng) const {
    return P().input.position_offset + P().input.position_scale * std::uniform_real_distribution<double>(-2, 2)(rng);
  }
  double RandomV(std::mt19937_64& rng) const {
    return P().input.velocity_scale * std::uniform_real_distribution<double>(-2, 2)(rng);
  }
};

// (30) and its ẋ counterpart equal central differences of NNF, through the input
// normalization (offset and scales), with and without the bias input; ∂²NNF/∂ẋ² (the
// velocity-curvature test's) equals the central difference of ∂NNF/∂ẋ.
TEST_P(SmnnTest, AnalyticStiffnessAndDampingEqualFiniteDifferences) {
  const Smnn net(P());
  std::mt19937_64 rng(3);
  const double hx = 1e-6 * P().input.position_scale, hv = 1e-6 * P().input.velocity_scale;
  double worst = 0.0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const SmnnState s = net.Initial(seed);
    for (int i = 0; i < 50; ++i) {
      const double x = RandomX(rng), v = RandomV(rng);
      const SmnnEval e = net.Evaluate(s, x, v);
      const double kx = (net.Evaluate(s, x + hx, v).force - net.Evaluate(s, x - hx, v).force) / (2 * hx);
      const double kv = (net.Evaluate(s, x, v + hv).force - net.Evaluate(s, x, v - hv).force) / (2 * hv);
      const double kvv = (net.Evaluate(s, x, v + hv).damping - net.Evaluate(s, x, v - hv).damping) / (2 * hv);
      // Scale: Σ|w2| bounds |NNF|, so Σ|w2|/scale bounds the derivatives' size.
      const double sx = s.w2.cwiseAbs().sum() / P().input.position_scale;
      const double sv = s.w2.cwiseAbs().sum() / P().input.velocity_scale;
      const double svv = sv / P().input.velocity_scale;
      worst = std::max({worst, std::abs(kx - e.stiffness) / sx, std::abs(kv - e.damping) / sv,
                        std::abs(kvv - e.damping_curvature) / svv});
      // Measured worst relative residual 2.0e-10 (rounding over h = 1e-6 units and the
      // h² term); tolerance 2e-9, 10x.
      ASSERT_NEAR(e.stiffness, kx, 2e-9 * sx) << "seed " << seed << " x=" << x << " v=" << v;
      ASSERT_NEAR(e.damping, kv, 2e-9 * sv) << "seed " << seed << " x=" << x << " v=" << v;
      ASSERT_NEAR(e.damping_curvature, kvv, 2e-9 * svv) << "seed " << seed << " x=" << x << " v=" << v;
    }
  }
  RecordProperty("worst_relative_fd_residual", FormatNumber(worst));
}

// (9) from (8): NNF = Σ w2_i tanh(Σ_j w1_ij X_j), X the normalized input.
TEST_P(SmnnTest, ForwardPassMatchesTheEquations) {
  const Smnn net(P());
  const SmnnState s = net.Initial(11);
  const double x = P().input.position_offset + 0.7 * P().input.position_scale, v = -0.3 * P().input.velocity_scale;
  const SmnnEval e = net.Evaluate(s, x, v);
  ASSERT_EQ(e.input.size(), P().inputs());
  EXPECT_NEAR(e.input(0), 0.7, 1e-12);
  EXPECT_NEAR(e.input(1), -0.3, 1e-15);
  if (P().input.bias) {
    EXPECT_EQ(e.input(2), 1.0);
  }
  double force = 0.0;
  for (int i = 0; i < P().neurons; ++i) {
    double a = s.w1(i, 0) * 0.7 + s.w1(i, 1) * -0.3;
    if (P().input.bias) a += s.w1(i, 2);
    force += s.w2(i) * std::tanh(a);
  }
  EXPECT_NEAR(e.force, force, 1e-12);  // measured ≤ 1e-15 N; 1e-12 covers 64 neurons of rounding
}

// The sliding condition S·Ṡ < 0 (5): Learn at a fixed point drives |S| down, step by
// step, until the boundary layer σ.
TEST_P(SmnnTest, LearnReducesSlidingVariableAtAFixedPoint) {
  const Smnn net(P());
  std::mt19937_64 rng(17);
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    SmnnState s = net.Initial(seed);
    const double x = RandomX(rng), v = RandomV(rng);
    const double target = net.Evaluate(s, x, v).force + (seed % 2 ? 1.5 : -1.5);
    double S = net.Evaluate(s, x, v).force - target;
    const double S0 = std::abs(S);
    int steps = 0;
    while (std::abs(S) > 10.0 * P().sigma && steps < 2000000) {
      const SmnnEval e = net.Evaluate(s, x, v);
      EXPECT_EQ(net.Learn(s, e, target), S);  // Learn returns S of this instant (3)
      const double next = net.Evaluate(s, x, v).force - target;
      ASSERT_LT(S * (next - S), 0.0) << "S·ΔS ≥ 0 at step " << steps << ", S = " << S;
      ASSERT_LT(std::abs(next), std::abs(S)) << "step " << steps;
      S = next;
      ++steps;
    }
    EXPECT_LE(std::abs(S), 10.0 * P().sigma) << "did not reach the boundary layer in " << steps << " steps";
    EXPECT_LT(std::abs(S), S0);
    EXPECT_EQ(s.updates, steps);
    EXPECT_EQ(s.nonfinite_events, 0);
  }
}

// ΔNNF of one Learn step, from (6)-(9): with a_i = W1_i·X, (6) gives Δa_i = −η w2_i
// (the 1/XᵀX cancels XᵀX), (7) gives Δw2_i = −η τ_i/(T_HᵀT_H), so to first order
//   ΔNNF = Σ Δw2_i τ_i + Σ w2_i f'(a_i) Δa_i = −η (1 + Σ w2_i² f'(a_i)),
// η = α·law_dt·sign(S), sign(S) = S/(|S| + σ) (10), f' = 1 − τ².
TEST_P(SmnnTest, OneLearnStepChangesNnfAsDerived) {
  if (P().weight_bound > 0.0) GTEST_SKIP() << "projection changes the step";
  std::mt19937_64 rng(23);
  for (std::uint64_t seed : {4u, 5u, 6u, 7u}) {
    const double x = RandomX(rng), v = RandomV(rng);
    const double offset = seed % 2 ? 0.8 : -0.3;
    double residual[2];
    for (int halving = 0; halving < 2; ++halving) {
      // A first-order statement in η: take η small (law_dt 1 µs, then 0.5 µs) so the
      // remainder is small against ΔNNF for every structure, even one neuron with a
      // small T_HᵀT_H (where Δw2 = −η/τ is large).
      SmnnParams p = P();
      p.law_dt = halving ? 5e-7 : 1e-6;
      const Smnn net(p);
      SmnnState s = net.Initial(seed);
      const SmnnEval e = net.Evaluate(s, x, v);
      const double target = e.force + offset;
      const double S = e.force - target;
      const double eta = p.alpha * p.law_dt * S / (std::abs(S) + p.sigma);
      double gain = 1.0;
      for (int i = 0; i < p.neurons; ++i) gain += s.w2(i) * s.w2(i) * (1.0 - e.hidden(i) * e.hidden(i));
      const double predicted = -eta * gain;
      net.Learn(s, e, target);
      const double actual = net.Evaluate(s, x, v).force - e.force;
      residual[halving] = std::abs(actual - predicted);
      // Second-order remainder: measured ≤ 8.6e-4 of |ΔNNF| (one neuron); tolerance 1 %.
      EXPECT_NEAR(actual, predicted, 1e-2 * std::abs(predicted)) << "seed " << seed << " law_dt " << p.law_dt;
    }
    // The remainder is second order: halving η quarters it (measured ratio ≈ 4.0).
    EXPECT_GT(residual[0] / residual[1], 3.0) << "seed " << seed;
    EXPECT_LT(residual[0] / residual[1], 5.0) << "seed " << seed;
  }
}

void ExpectUnchanged(const SmnnState& before, const SmnnState& after) {
  EXPECT_EQ(before.w1, after.w1);
  EXPECT_EQ(before.w2, after.w2);
  EXPECT_EQ(before.updates, after.updates);
}

TEST_P(SmnnTest, NonFiniteTargetsAndUpdatesAreRejected) {
  const Smnn net(P());
  SmnnState s = net.Initial(9);
  const double x = P().input.position_offset + 0.5 * P().input.position_scale;
  const SmnnEval e = net.Evaluate(s, x, 0.0);
  long long events = 0;
  for (const double target : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                              -std::numeric_limits<double>::infinity()}) {
    const SmnnState before = s;
    net.Learn(s, e, target);
    ExpectUnchanged(before, s);
    EXPECT_EQ(s.nonfinite_events, ++events) << target;
  }
  // A non-finite input (a broken sensor): the forward pass saturates, but (6) would
  // write 0·∞ = NaN into W1. The update must be rejected.
  const SmnnEval broken = net.Evaluate(s, std::numeric_limits<double>::infinity(), 0.0);
  const SmnnState before = s;
  net.Learn(s, broken, 1.0);
  ExpectUnchanged(before, s);
  EXPECT_EQ(s.nonfinite_events, ++events);
  // A good update afterwards still works and counts.
  net.Learn(s, e, e.force + 1.0);
  EXPECT_EQ(s.updates, before.updates + 1);
  EXPECT_TRUE(s.w1.allFinite() && s.w2.allFinite());
}

TEST_P(SmnnTest, SeedsDetermineTheInitialWeights) {
  const Smnn net(P());
  const SmnnState a = net.Initial(42), b = net.Initial(42), c = net.Initial(43);
  ASSERT_EQ(a.w1.rows(), P().neurons);
  ASSERT_EQ(a.w1.cols(), P().inputs());
  ASSERT_EQ(a.w2.size(), P().neurons);
  EXPECT_EQ(a.w1, b.w1);
  EXPECT_EQ(a.w2, b.w2);
  EXPECT_NE(a.w1, c.w1);
  EXPECT_NE(a.w2, c.w2);
  EXPECT_LE(a.w1.cwiseAbs().maxCoeff(), P().init_weight);
  EXPECT_LE(a.w2.cwiseAbs().maxCoeff(), P().init_weight);
  EXPECT_EQ(a.updates, 0);
  EXPECT_EQ(a.nonfinite_events, 0);
  // Learning from identical states is identical too.
  SmnnState la = a, lb = b;
  for (int i = 0; i < 100; ++i) {
    const double x = P().input.position_offset + 1e-5 * i, v = 0.001 * i;
    net.Learn(la, net.Evaluate(la, x, v), 2.0);
    net.Learn(lb, net.Evaluate(lb, x, v), 2.0);
  }
  EXPECT_EQ(la.w1, lb.w1);
  EXPECT_EQ(la.w2, lb.w2);
}

TEST_P(SmnnTest, WeightBoundProjectionHolds) {
  SmnnParams p = P();
  p.init_weight = 1.0;
  p.weight_bound = 0.6;  // below the initial weights, so the projection must act
  p.alpha = 50.0;
  const Smnn net(p);
  SmnnState s = net.Initial(5);
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> force(-20.0, 20.0);
  for (int i = 0; i < 2000; ++i) {
    const SmnnEval e = net.Evaluate(s, RandomX(rng), RandomV(rng));
    net.Learn(s, e, force(rng));
    for (int r = 0; r < p.neurons; ++r) ASSERT_LE(s.w1.row(r).norm(), p.weight_bound * (1 + 1e-12)) << i;
    ASSERT_LE(s.w2.cwiseAbs().maxCoeff(), p.weight_bound) << i;
  }
  EXPECT_EQ(s.updates, 2000);
}

INSTANTIATE_TEST_SUITE_P(Params, SmnnTest, ::testing::ValuesIn(Cases()),
                         [](const auto& info) { return info.param.name; });

TEST(Smnn, ValidationNamesThePath) {
  auto expect = [](const SmnnParams& p, const std::string& path) {
    try {
      Smnn net(p);
      ADD_FAILURE() << "accepted, expected an error at " << path;
    } catch (const ParamError& e) {
      EXPECT_EQ(e.path(), path) << e.what();
    }
  };
  SmnnParams p;
  p.neurons = 0;
  expect(p, "estimator.smnn.neurons");
  p = {};
  p.neurons = kMaxNeurons + 1;
  expect(p, "estimator.smnn.neurons");
  p = {};
  p.alpha = -1.0;
  expect(p, "estimator.smnn.alpha");
  p = {};
  p.sigma = NAN;
  expect(p, "estimator.smnn.sigma");
  p = {};
  p.law_dt = 0.0;
  expect(p, "estimator.smnn.law_dt");
  p = {};
  p.input.position_scale = 0.0;
  expect(p, "estimator.smnn.input.position_scale");
  EXPECT_NO_THROW(Smnn(SmnnParams{}));
}

}  // namespace
}  // namespace haptics

// ---- The identifying extensions: contact latches, information metric (7'), (6'). ----

namespace haptics {
namespace {

// Feeds targets below, then above, the latch forces; returns the latched state.
SmnnState Latched(const Smnn& net, double origin, double extent) {
  SmnnState s = net.Initial(7);
  net.Learn(s, net.Evaluate(s, origin - 1e-4, 0.0), 0.0);  // free space: nothing latches
  EXPECT_FALSE(s.origin_latched);
  net.Learn(s, net.Evaluate(s, origin, 0.0), 2.0 * net.params().input.origin_force);
  net.Learn(s, net.Evaluate(s, origin + extent, 0.0), 2.0 * net.params().input.scale_force);
  return s;
}

// A latched network whose confidence statistics read settled: no learning activity, no
// residual, one update, a 10 N peak, and a contact moving at `motion` units per second.
SmnnState Settled(const Smnn& net, double motion) {
  SmnnState s = Latched(net, 1e-3, 2e-4);
  s.activity = 0.0;
  s.residual_var = 0.0;
  s.residual = 0.0;
  s.updates = 1;
  s.target_peak = 10.0;
  s.motion = motion;
  return s;
}

TEST(SmnnIdentifying, LatchesOriginAndScaleWithoutLearning) {
  const Smnn net(IdentifyingSmnnParams());
  const SmnnState initial = net.Initial(7);
  const SmnnState s = Latched(net, 1.1e-3, 2e-4);
  ASSERT_TRUE(s.origin_latched && s.scale_latched);
  EXPECT_EQ(s.origin, 1.1e-3);
  EXPECT_DOUBLE_EQ(s.scale, IdentifyingSmnnParams().input.scale_factor * 2e-4);
  // The latching samples are not learned.
  EXPECT_EQ(s.w1, initial.w1);
  EXPECT_EQ(s.w2, initial.w2);
  EXPECT_EQ(s.updates, 0);
  // The input is now contact-relative: x = origin + scale maps to 1.
  EXPECT_DOUBLE_EQ(net.Evaluate(s, s.origin + s.scale, 0.0).input(0), 1.0);
}

TEST(SmnnIdentifying, StiffnessEqualsFiniteDifferenceInLatchedCoordinates) {
  const Smnn net(IdentifyingSmnnParams());
  const SmnnState s = Latched(net, 1e-3, 1.5e-4);
  const double h = 1e-6 * s.scale;
  double worst = 0.0;
  for (int i = 0; i <= 20; ++i) {
    const double x = s.origin + s.scale * (-0.5 + 0.1 * i);
    const double fd = (net.Evaluate(s, x + h, 0.0).force - net.Evaluate(s, x - h, 0.0).force) / (2 * h);
    const double k = net.Evaluate(s, x, 0.0).stiffness;
    worst = std::max(worst, std::abs(k - fd) / (s.w2.cwiseAbs().sum() / s.scale));
  }
  // Measured worst relative residual 4.2e-11; tolerance 5e-10, about 10x.
  EXPECT_LT(worst, 5e-10);
}

// (7') moves NNF at the current input by exactly −α·law_dt·sign(S)·q/(q + c(1 − |sign(S)|)),
// q = T_HᵀPT_H: T_Hᵀ Δw2 = −step·q/(q + c(1 − |sign S|)). With c = 0 that is the paper's
// −α·law_dt·sign(S); with W1 fixed there is no second-order term. Targets far from the
// map (|S| ≫ σ) and inside the boundary layer both occur.
TEST(SmnnIdentifying, InformationMetricStepIsExact) {
  for (const double damping : {0.0, IdentifyingSmnnParams().boundary_damping}) {
    SmnnParams p = IdentifyingSmnnParams();
    p.dead_zone = 0.0;  // the law itself (the dead zone has its own test)
    p.boundary_damping = damping;
    const Smnn net(p);
    SmnnState s = Latched(net, 1e-3, 2e-4);
    std::mt19937_64 rng(11);
    double worst = 0.0, inside = 0.0;
    for (int i = 0; i < 400; ++i) {
      const double x = s.origin + s.scale * std::uniform_real_distribution<double>(0.01, 1.0)(rng);
      const double v = std::uniform_real_distribution<double>(-0.01, 0.01)(rng);
      const SmnnEval before = net.Evaluate(s, x, v);
      // Half the targets within 2σ of the map, half up to 10 N away; a target that would
      // end the contact (≤ 0.1 N) is replaced by one in contact, 6000 N/m from the origin.
      const double offset = std::uniform_real_distribution<double>(-1.0, 1.0)(rng) * (i % 2 ? 2 * p.sigma : 10.0);
      double target = before.force - offset;
      if (target <= 0.1) target = 0.1 + 6000.0 * (x - s.origin);
      const double q = before.hidden.dot(s.metric * before.hidden);
      const double S = net.Learn(s, before, target);
      const double sign = S / (std::abs(S) + p.sigma);
      const double expected = -p.alpha * p.law_dt * sign * q / (q + damping * (1.0 - std::abs(sign)));
      if (std::abs(S) < p.sigma) inside += 1.0;
      worst = std::max(worst, std::abs(net.Evaluate(s, x, v).force - before.force - expected));
    }
    // Measured worst residual 1.7e-15 N (c = 0) and 1.4e-15 N (c = 0.1), rounding (4.7e-16 N
    // over the former 200 in-contact targets alone); tolerance 5e-15 N, about 3x.
    EXPECT_LT(worst, 5e-15) << "boundary_damping " << damping;
    EXPECT_GT(inside, 50.0);
    EXPECT_EQ(s.updates, 400);
  }
}

// Inside the boundary layer the damped step is smaller than the paper's wherever the
// metric pins the map (q < c), and equal to it outside (|sign S| → 1): the averaging
// never slows the reaching law.
TEST(SmnnIdentifying, BoundaryDampingActsInsideTheLayerOnly) {
  SmnnParams p = IdentifyingSmnnParams();
  p.dead_zone = 0.0;
  ASSERT_GT(p.boundary_damping, 0.0);
  SmnnParams paper = p;
  paper.boundary_damping = 0.0;
  const Smnn damped(p), plain(paper);
  SmnnState a = Latched(damped, 1e-3, 2e-4), b = Latched(plain, 1e-3, 2e-4);
  // Pin the map at one point: many samples there make q small.
  const double x = a.origin + 0.5 * a.scale;
  for (int i = 0; i < 2000; ++i) {
    const SmnnEval ea = damped.Evaluate(a, x, 0.0), eb = plain.Evaluate(b, x, 0.0);
    damped.Learn(a, ea, 2.0);
    plain.Learn(b, eb, 2.0);
  }
  const SmnnEval ea = damped.Evaluate(a, x, 0.0);
  const double q = ea.hidden.dot(a.metric * ea.hidden);
  ASSERT_LT(q, p.boundary_damping);
  for (const double offset : {0.3 * p.sigma, 1000.0 * p.sigma}) {
    SmnnState a1 = a, a0 = a;
    const SmnnEval e = damped.Evaluate(a, x, 0.0);
    damped.Learn(a1, e, e.force - offset);
    plain.Learn(a0, e, e.force - offset);
    const double moved_damped = damped.Evaluate(a1, x, 0.0).force - e.force;
    const double moved_plain = plain.Evaluate(a0, x, 0.0).force - e.force;
    const double sign = offset / (offset + p.sigma);
    EXPECT_NEAR(moved_damped / moved_plain, q / (q + p.boundary_damping * (1.0 - sign)), 1e-9) << offset;
  }
}

// Inside the dead zone (|S| < dead_zone × peak target) nothing learns; outside it the
// law steps as usual.
TEST(SmnnIdentifying, DeadZoneStopsLearningOnlyInsideIt) {
  const SmnnParams p = IdentifyingSmnnParams();
  ASSERT_GT(p.dead_zone, 0.0);
  const Smnn net(p);
  SmnnState s = Latched(net, 1e-3, 2e-4);
  const double x = s.origin + 0.5 * s.scale;
  const SmnnEval e = net.Evaluate(s, x, 0.0);
  // One sample sets the peak target to 10 N; then targets 0.5·dead zone and 2·dead
  // zone away from NNF.
  net.Learn(s, e, 10.0);
  const SmnnState before = s;
  const SmnnEval e1 = net.Evaluate(s, x, 0.0);
  const double zone = p.dead_zone * s.target_peak;
  net.Learn(s, e1, e1.force + 0.5 * zone);
  EXPECT_EQ(s.w2, before.w2);
  EXPECT_EQ(s.updates, before.updates);
  net.Learn(s, e1, e1.force + 2.0 * zone);
  EXPECT_NE(s.w2, before.w2);
  EXPECT_EQ(s.updates, before.updates + 1);
}

// The published stiffness holds its last identified value outside contact and while
// the confidence is low, and is flagged.
TEST(SmnnIdentifying, UnidentifiedStiffnessHoldsTheLastIdentifiedValue) {
  const Smnn net(IdentifyingSmnnParams());
  SmnnState s = Latched(net, 1e-3, 2e-4);
  s.k_held = 1234.0;
  s.activity = 1e9;  // learning is moving k far: not identified
  const SmnnEval e = net.Evaluate(s, s.origin + 0.5 * s.scale, 0.0);
  StiffnessEstimate k = net.Identify(s, e, /*in_contact=*/true);
  EXPECT_FALSE(k.ok);
  EXPECT_EQ(k.k, 1234.0);
  s.activity = 0.0;
  s.residual_var = 0.0;
  s.residual = 0.0;
  s.target_peak = 10.0;
  s.updates = 1;
  s.motion = 1.0;  // a contact that has been moving (1 unit/s)
  k = net.Identify(s, e, /*in_contact=*/false);
  EXPECT_FALSE(k.ok);
  EXPECT_EQ(k.k, 1234.0);
  k = net.Identify(s, e, /*in_contact=*/true);
  ASSERT_GT(e.stiffness, 0.0);
  EXPECT_TRUE(k.ok);
  EXPECT_EQ(k.k, e.stiffness);
  EXPECT_EQ(s.k_held, e.stiffness);
}

// A contact that stops moving carries no information about ∂f/∂x: the recent mean
// |ẋ|/scale falls below confidence.motion_min and k is no longer identified; it holds
// the last identified value; motion identifies it again.
TEST(SmnnIdentifying, AStillContactIsNotIdentifiedAndHoldsItsValue) {
  const Smnn net(IdentifyingSmnnParams());
  const SmnnConfidence& c = net.params().confidence;
  ASSERT_GT(c.motion_min, 0.0);
  SmnnState s = Settled(net, 100.0 * c.motion_min);
  const SmnnEval still = net.Evaluate(s, s.origin + 0.5 * s.scale, 0.0);
  ASSERT_GT(still.stiffness, 0.0);
  ASSERT_TRUE(net.Identify(s, still, true).ok);
  // The mean decays by (1 − 1/motion_samples) per still sample: from 100 × the bound to
  // below it after ln(100)·motion_samples samples.
  const int expected = static_cast<int>(std::ceil(std::log(100.0) / -std::log1p(-1.0 / c.motion_samples)));
  int withheld_at = -1;
  for (int i = 1; i <= 2 * expected && withheld_at < 0; ++i) {
    const StiffnessEstimate k = net.Identify(s, still, true);
    if (!k.ok) {
      withheld_at = i;
      EXPECT_EQ(k.k, still.stiffness);  // held
    }
  }
  EXPECT_NEAR(withheld_at, expected, 1);
  s.k_held = 1234.0;
  EXPECT_EQ(net.Identify(s, still, true).k, 1234.0);
  // Moving at 10 × the bound (in units of the scale per second) for one averaging length.
  const SmnnEval moving = net.Evaluate(s, s.origin + 0.5 * s.scale, 10.0 * c.motion_min * s.scale);
  StiffnessEstimate k;
  for (int i = 0; i < static_cast<int>(c.motion_samples); ++i) k = net.Identify(s, moving, true);
  EXPECT_TRUE(k.ok);
  EXPECT_EQ(k.k, moving.stiffness);
}

// The slope test: along a path at constant velocity, F̂s rising with the slope the map
// has is identified; rising at 1.5 × that slope it is not (the map's slope is off by a
// third of the data's), and k holds its last identified value; within the tolerance
// (1.1 ×) it is; a still point (no spread in x) says nothing and does not veto; leaving
// contact clears the path.
TEST(SmnnIdentifying, TheDataSlopeAlongThePathVetoesAMapThatDisagrees) {
  const Smnn net(IdentifyingSmnnParams());
  const SmnnConfidence& c = net.params().confidence;
  ASSERT_GT(c.slope_samples, 0.0);
  const double T = 1e-4;
  // F̂s rising at slope_ratio × the map's slope, ± noise [N] alternating per sample.
  auto run = [&](double slope_ratio, double noise = 0.0) {
    SmnnState s = Settled(net, 1.0);
    const double x0 = s.origin + 0.5 * s.scale, v = 0.5 * s.scale;  // 0.5 units/s
    const double k_map = net.Evaluate(s, x0, v).stiffness;
    EXPECT_GT(k_map, 0.0);
    StiffnessEstimate k;
    for (int i = 0; i < 3 * static_cast<int>(c.slope_samples); ++i) {
      const double x = x0 + v * T * i;
      const SmnnEval e = net.Evaluate(s, x, v);
      s.target = 5.0 + slope_ratio * k_map * (x - x0) + (i % 2 ? noise : -noise);
      k = net.Identify(s, e, true);
    }
    if (noise == 0.0) {
      EXPECT_NEAR(s.path.xf / s.path.xx / k_map, slope_ratio, 1e-6);
    }
    return std::pair{k, s};
  };
  auto [agrees, s1] = run(1.0);
  EXPECT_TRUE(agrees.ok);
  auto [within, s2] = run(1.1);
  EXPECT_TRUE(within.ok);
  auto [disagrees, s3] = run(1.5);
  EXPECT_FALSE(disagrees.ok);
  EXPECT_EQ(disagrees.k, s3.k_held);
  EXPECT_NE(disagrees.k, 0.0);  // held from the first samples, before the path was known
  auto [low, s4] = run(0.6);
  EXPECT_FALSE(low.ok);
  // The tolerance is a share of the smaller slope: the map 1/0.82 = 1.22 × the data's
  // slope differs by 0.18 k, more than 0.2 × the data's 0.82 k (a share of the map's own
  // k, 0.2 k, would let it pass); at 1/0.85 = 1.18 × it is within.
  EXPECT_FALSE(run(0.82).first.ok);
  EXPECT_TRUE(run(0.85).first.ok);
  // Noisy (±0.05 N about a slope 1.5 × the map's, far more than the path's rise over
  // the window): the data's slope is not known to 10 %, and it does not veto.
  EXPECT_TRUE(run(1.5, 0.05).first.ok);
  // Still (v = 0, x constant, the target moving): the data has no slope to offer.
  SmnnState s = s1;
  s.motion = 1.0;
  const SmnnEval still = net.Evaluate(s, s.origin + 0.5 * s.scale, 0.0);
  s.path = PathMoments{};
  for (int i = 0; i < 3 * static_cast<int>(c.slope_samples); ++i) {
    s.target = 5.0 + 0.01 * i;
    EXPECT_TRUE(net.Identify(s, still, true).ok);
  }
  // A non-finite target leaves the test silent (no veto), and leaving contact clears it.
  s.target = std::numeric_limits<double>::quiet_NaN();
  net.Identify(s, still, true);
  EXPECT_TRUE(std::isnan(s.path.f));
  net.Identify(s, still, false);
  EXPECT_EQ(s.path.weight, 0.0);
  EXPECT_EQ(s.path.f, 0.0);
}

// The map must fit the present force: |S| above fit_ratio × the peak force withholds k,
// at the bound it does not; so does a force below onset_ratio × the peak, or a map whose
// elastic force pulls; and a negative stiffness is never identified.
TEST(SmnnIdentifying, IdentifiedOnlyWhereTheMapFitsAndTheStiffnessIsPositive) {
  const Smnn net(IdentifyingSmnnParams());
  SmnnState s = Latched(net, 1e-3, 2e-4);
  s.activity = 0.0;
  s.residual_var = 0.0;
  s.updates = 1;
  s.target_peak = 10.0;
  s.motion = 1.0;  // a contact that has been moving (1 unit/s)
  const SmnnEval e = net.Evaluate(s, s.origin + 0.5 * s.scale, 0.0);
  ASSERT_GT(e.stiffness, 0.0);
  const double bound = net.params().confidence.fit_ratio * s.target_peak;
  ASSERT_GT(bound, 0.0);
  s.residual = -bound;
  EXPECT_TRUE(net.Identify(s, e, true).ok);
  s.residual = 1.01 * bound;
  EXPECT_FALSE(net.Identify(s, e, true).ok);
  s.residual = 0.0;
  // Nor in the first onset_ratio of the force range.
  const double onset = net.params().confidence.onset_ratio * s.target_peak;
  ASSERT_GT(onset, 0.0);
  s.target = onset;
  EXPECT_TRUE(net.Identify(s, e, true).ok);
  s.target = 0.99 * onset;
  EXPECT_FALSE(net.Identify(s, e, true).ok);
  s.target = 2.0 * onset;
  // Nor where the map's elastic force, NNF − ∂NNF/∂ẋ·ẋ, pulls.
  const double velocity = 1e-3;  // [m/s]
  SmnnEval fast = net.Evaluate(s, s.origin + 0.5 * s.scale, velocity);
  ASSERT_GT(fast.stiffness, 0.0);
  ASSERT_NE(fast.damping, 0.0);
  const double viscous = fast.damping * velocity;  // [N]
  fast.force = viscous + 1e-9 * std::abs(viscous);
  EXPECT_TRUE(net.Identify(s, fast, true).ok);
  fast.force = viscous - 1e-3 * std::abs(viscous);
  EXPECT_FALSE(net.Identify(s, fast, true).ok);
  ASSERT_TRUE(net.Identify(s, e, true).ok);
  SmnnEval negative = e;
  negative.stiffness = -e.stiffness;
  EXPECT_FALSE(net.Identify(s, negative, true).ok);
  EXPECT_EQ(net.Identify(s, negative, true).k, e.stiffness);  // the last identified value
}

// A penetration beyond range_max units: nothing is learned until the next press begins
// (the penetration back within its shallowest 1/range_max, rising again, or a new
// contact onset); then the origin stays, the unit re-latches so that that press's
// deepest penetration is range_max/2 units, and the network restarts.
TEST(SmnnIdentifying, PenetrationBeyondTheRangeRelatchesTheUnitAtTheNextPress) {
  const Smnn net(IdentifyingSmnnParams());
  const double range = net.params().input.range_max;
  ASSERT_GT(range, 0.0);
  SmnnState s = Latched(net, 1e-3, 2e-4);
  const double origin = s.origin, scale = s.scale;
  const double v = 0.01;  // [m/s] pressing; −v releasing
  for (int i = 0; i < 50; ++i) net.Learn(s, net.Evaluate(s, origin + 0.5 * scale, v), 3.0);
  ASSERT_GT(s.updates, 0);
  const SmnnState before = s;
  net.Learn(s, net.Evaluate(s, origin + 0.99 * range * scale, v), 5.0);  // inside: learned
  EXPECT_EQ(s.updates, before.updates + 1);
  const SmnnState inside = s;
  const double deep = origin + 1.5 * range * scale, deeper = origin + 1.6 * range * scale;
  net.Learn(s, net.Evaluate(s, deep, v), 8.0);
  net.Learn(s, net.Evaluate(s, deeper, v), 9.0);
  net.Learn(s, net.Evaluate(s, deep, -v), 8.0);
  // The release, even back within range: not learned, no restart yet.
  const double shallow = origin + (deeper - origin) / range;
  net.Learn(s, net.Evaluate(s, origin + 0.5 * range * scale, -v), 4.0);
  net.Learn(s, net.Evaluate(s, shallow, -v), 2.0);
  EXPECT_EQ(s.restarts, before.restarts);
  EXPECT_EQ(s.updates, inside.updates);
  EXPECT_EQ(s.w2, inside.w2);
  EXPECT_DOUBLE_EQ(s.range_exceeded, deeper - origin);
  // Rising again in the shallowest part: the next press, learned from its start.
  net.Learn(s, net.Evaluate(s, shallow, v), 2.0);
  EXPECT_EQ(s.restarts, before.restarts + 1);
  EXPECT_EQ(s.origin, origin);
  EXPECT_TRUE(s.origin_latched && s.scale_latched);
  EXPECT_EQ(s.range_exceeded, 0.0);
  EXPECT_DOUBLE_EQ(s.scale, 2.0 * (deeper - origin) / range);
  EXPECT_EQ(s.updates, inside.updates + 1);
  EXPECT_DOUBLE_EQ(net.Evaluate(s, deeper, 0.0).input(0), range / 2.0);
}

// The same when the press ends in a release out of contact: the restart comes with the
// next contact's onset, at the latched origin.
TEST(SmnnIdentifying, PenetrationBeyondTheRangeRestartsAtTheNextOnset) {
  const Smnn net(IdentifyingSmnnParams());
  const double range = net.params().input.range_max;
  SmnnState s = Latched(net, 1e-3, 2e-4);
  const double origin = s.origin, scale = s.scale;
  for (int i = 0; i < 50; ++i) net.Learn(s, net.Evaluate(s, origin + 0.5 * scale, 0.01), 3.0);
  const double deep = origin + 1.5 * range * scale;
  net.Learn(s, net.Evaluate(s, deep, 0.01), 8.0);
  net.Learn(s, net.Evaluate(s, deep, -0.01), 7.0);
  net.Learn(s, net.Evaluate(s, origin - 1e-5, -0.01), 0.0);  // released
  EXPECT_EQ(s.restarts, 0);
  net.Learn(s, net.Evaluate(s, origin + 1e-6, -0.001), 2.0 * net.params().input.origin_force);  // onset
  EXPECT_EQ(s.restarts, 1);
  EXPECT_EQ(s.origin, origin);
  EXPECT_DOUBLE_EQ(s.scale, 2.0 * (deep - origin) / range);
}

// An onset far from the origin while the range guard waits (a heavily damped soft
// material: b·ẋ carries the 1 N that latched the unit at a fraction of the depth the press
// then reaches, and the material does not release between presses, so the next onset lies
// deeper than the first): the range guard's restart, not the moved-surface one. The
// moved-surface restart forgot the depth and re-latched the unit at the next 1 N, again
// too small, and so on for every press (kv k = 1e3, b = 100: nothing identified in 10 s).
// A surface that did move is caught at the press after, by the moved-surface test.
TEST(SmnnIdentifying, PenetrationBeyondTheRangeOutranksAMovedSurfaceAtTheNextOnset) {
  const Smnn net(IdentifyingSmnnParams());
  const SmnnParams& p = net.params();
  const double range = p.input.range_max;
  ASSERT_GT(p.input.onset_tolerance, 0.0);
  SmnnState s = Latched(net, 1e-3, 2e-4);
  const double origin = s.origin, scale = s.scale;
  for (int i = 0; i < 50; ++i) net.Learn(s, net.Evaluate(s, origin + 0.5 * scale, 0.01), 3.0);
  const double deep = origin + 1.5 * range * scale;
  net.Learn(s, net.Evaluate(s, deep, 0.01), 8.0);
  net.Learn(s, net.Evaluate(s, deep, -0.01), 0.0);  // released, still deep in the material
  const double far = origin + 2.0 * p.input.onset_tolerance * scale;
  ASSERT_GT(far - origin, p.input.onset_tolerance * scale);
  net.Learn(s, net.Evaluate(s, far, 0.01), 2.0 * p.input.origin_force);  // onset
  EXPECT_EQ(s.restarts, 1);
  EXPECT_EQ(s.origin, origin);
  EXPECT_TRUE(s.origin_latched && s.scale_latched);
  EXPECT_DOUBLE_EQ(s.scale, 2.0 * (deep - origin) / range);
  // Without a press beyond the range the same onset is a moved surface: all latches go.
  SmnnState moved = Latched(net, 1e-3, 2e-4);
  for (int i = 0; i < 50; ++i) net.Learn(moved, net.Evaluate(moved, origin + 0.5 * scale, 0.01), 3.0);
  net.Learn(moved, net.Evaluate(moved, origin - 1e-5, -0.01), 0.0);
  net.Learn(moved, net.Evaluate(moved, far, 0.01), 2.0 * p.input.origin_force);
  EXPECT_EQ(moved.restarts, 1);
  EXPECT_FALSE(moved.scale_latched);
}

// A first press that turns back below scale_force (its force down from its peak, the slave
// moving out) latches the unit from its depth, × peak_scale_factor: a light touch is
// learned too. That unit is provisional. A later press that leaves its range with the
// force above scale_force re-latches it the regular way, scale_factor × that penetration,
// and restarts, the origin kept: the turn may have been the bounce of a first impact with
// the press still to come (the sponge at 1 rad/s). A press that stays in range keeps it.
TEST(SmnnIdentifying, ALightTouchLatchesAProvisionalUnit) {
  const Smnn net(IdentifyingSmnnParams());
  const InputScaling& in = net.params().input;
  ASSERT_GT(in.peak_scale_factor, 0.0);
  ASSERT_GT(in.range_max, 0.0);
  SmnnState s = net.Initial(7);
  const double origin = 1e-3, touch = 2e-4;
  net.Learn(s, net.Evaluate(s, origin - 1e-4, 0.0), 0.0);                    // free space
  net.Learn(s, net.Evaluate(s, origin, 0.01), 2.0 * in.origin_force);       // onset: the origin
  net.Learn(s, net.Evaluate(s, origin + touch, 0.01), 0.5 * in.scale_force);  // pressing
  ASSERT_TRUE(s.origin_latched);
  ASSERT_FALSE(s.scale_latched);
  net.Learn(s, net.Evaluate(s, origin + touch, -0.01), 0.45 * in.scale_force);  // turned back
  ASSERT_TRUE(s.scale_latched);
  const double unit = s.scale;
  EXPECT_DOUBLE_EQ(unit, in.peak_scale_factor * touch);
  const SmnnState touched = s;

  // In range, above scale_force: the unit stays.
  net.Learn(s, net.Evaluate(s, origin + 0.9 * in.range_max * unit, 0.01), 2.0 * in.scale_force);
  EXPECT_EQ(s.restarts, touched.restarts);
  EXPECT_EQ(s.scale, unit);

  // Out of range below scale_force: learning waits; above it, the regular unit.
  s = touched;
  net.Learn(s, net.Evaluate(s, origin + 1.5 * in.range_max * unit, 0.01), 0.8 * in.scale_force);
  EXPECT_EQ(s.restarts, touched.restarts);
  EXPECT_GT(s.range_exceeded, 0.0);
  const double pressed = 2.0 * in.range_max * unit;
  net.Learn(s, net.Evaluate(s, origin + pressed, 0.01), 1.2 * in.scale_force);
  EXPECT_EQ(s.restarts, touched.restarts + 1);
  EXPECT_EQ(s.origin, origin);
  EXPECT_TRUE(s.origin_latched && s.scale_latched);
  EXPECT_NEAR(s.scale, in.scale_factor * pressed, 1e-15);
  EXPECT_EQ(s.range_exceeded, 0.0);
  // The regular unit is final: a press beyond its range waits for the next press.
  const SmnnState regular = s;
  net.Learn(s, net.Evaluate(s, origin + 1.5 * in.range_max * regular.scale, 0.01), 5.0 * in.scale_force);
  EXPECT_EQ(s.restarts, regular.restarts);
  EXPECT_GT(s.range_exceeded, 0.0);
}

// Without origin latching (origin_force 0: x is measured from position_offset) the range
// guard works the same: the next press, rising again in the shallowest part, restarts.
TEST(SmnnIdentifying, PenetrationBeyondTheRangeRestartsWithoutOriginLatching) {
  SmnnParams p = IdentifyingSmnnParams();
  p.input.origin_force = 0.0;
  const Smnn net(p);
  const double range = p.input.range_max;
  SmnnState s = net.Initial(7);
  net.Learn(s, net.Evaluate(s, 2e-4, 0.01), 2.0 * p.input.scale_force);  // latches the unit
  ASSERT_TRUE(s.scale_latched);
  ASSERT_FALSE(s.origin_latched);
  const double scale = s.scale, deep = 1.5 * range * scale;
  net.Learn(s, net.Evaluate(s, deep, 0.01), 8.0);
  net.Learn(s, net.Evaluate(s, deep, -0.01), 8.0);
  EXPECT_EQ(s.restarts, 0);
  const long long updates = s.updates;
  net.Learn(s, net.Evaluate(s, 0.2 * deep, 0.01), 2.0);
  EXPECT_EQ(s.restarts, 1);
  EXPECT_FALSE(s.origin_latched);
  EXPECT_DOUBLE_EQ(s.scale, 2.0 * deep / range);
  EXPECT_EQ(s.updates, updates + 1);  // and learned from there on
}

// A force above scale_force at or before the latched origin: the origin latched too
// deep, so the network restarts and the origin waits for the next contact onset; a
// force below scale_force there (the approach of a new press) keeps the latches.
TEST(SmnnIdentifying, ForceBeforeTheOriginRestarts) {
  const Smnn net(IdentifyingSmnnParams());
  SmnnState s = Latched(net, 1.03e-3, 2e-4);
  const double origin = s.origin;
  for (int i = 0; i < 50; ++i) net.Learn(s, net.Evaluate(s, origin + 0.5 * s.scale, 0.0), 3.0);
  const SmnnState before = s;
  const double force = net.params().input.scale_force;
  net.Learn(s, net.Evaluate(s, origin - 1e-5, 0.0), 0.5 * force);
  EXPECT_EQ(s.restarts, before.restarts);
  EXPECT_TRUE(s.origin_latched && s.scale_latched);
  net.Learn(s, net.Evaluate(s, origin, 0.0), 1.5 * force);  // at the origin: no penetration
  EXPECT_EQ(s.restarts, before.restarts + 1);
  EXPECT_FALSE(s.origin_latched);
  EXPECT_FALSE(s.scale_latched);
  EXPECT_EQ(s.w2, net.Initial(7).w2);
  // Still pressing: nothing latches until a release and a new onset.
  net.Learn(s, net.Evaluate(s, origin - 2e-5, 0.0), 1.2 * force);
  EXPECT_FALSE(s.origin_latched);
  net.Learn(s, net.Evaluate(s, origin - 4e-5, 0.0), 0.0);
  net.Learn(s, net.Evaluate(s, origin - 3e-5, 0.0), 2.0 * net.params().input.origin_force);
  EXPECT_TRUE(s.origin_latched);
  EXPECT_EQ(s.origin, origin - 3e-5);
}

// k_sd² = σ_S²·gᵀPg + (recent net Δk)²; gᵀPg equals the quadratic form computed
// independently with Eigen from ∂τ/∂x by finite differences.
TEST(SmnnIdentifying, StiffnessVarianceIsTheMetricQuadraticForm) {
  const Smnn net(IdentifyingSmnnParams());
  SmnnState s = Latched(net, 1e-3, 2e-4);
  std::mt19937_64 rng(3);
  for (int i = 0; i < 300; ++i) {  // some learning so that P is not a multiple of I
    const double x = s.origin + s.scale * std::uniform_real_distribution<double>(0.0, 1.0)(rng);
    net.Learn(s, net.Evaluate(s, x, 0.0), 0.1 + 6000.0 * (x - s.origin));
  }
  const double x = s.origin + 0.3 * s.scale, h = 1e-7 * s.scale;
  const SmnnEval e = net.Evaluate(s, x, 0.0);
  const SmnnEval up = net.Evaluate(s, x + h, 0.0), down = net.Evaluate(s, x - h, 0.0);
  const int n = net.params().neurons;
  Eigen::VectorXd g(n);
  for (int i = 0; i < n; ++i) g(i) = (up.hidden(i) - down.hidden(i)) / (2 * h);
  Eigen::MatrixXd P(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) P(i, j) = s.metric(i, j);
  }
  const double expected = g.dot(P * g);
  // Central differences of tanh features: measured relative residual ~1e-9; bound 1e-6.
  EXPECT_NEAR(e.stiffness_var, expected, 1e-6 * expected);
  s.activity = 0.0;
  s.residual_var = 4e-4;
  EXPECT_NEAR(net.Identify(s, e, true).sd, std::sqrt(4e-4 * e.stiffness_var), 1e-12);
}

// Forgetting without excitation would wind P up; the trace bound stops it.
TEST(SmnnIdentifying, MetricTraceStaysBoundedWithoutExcitation) {
  const SmnnParams p = IdentifyingSmnnParams();
  const Smnn net(p);
  SmnnState s = Latched(net, 1e-3, 2e-4);
  const SmnnEval e = net.Evaluate(s, s.origin + 0.5 * s.scale, 0.0);
  for (int i = 0; i < 100000; ++i) net.Learn(s, net.Evaluate(s, e.x, 0.0), 3.0);
  const double bound = p.metric_trace_max * p.neurons * p.metric_init;
  EXPECT_TRUE(s.metric.allFinite());
  EXPECT_LE(s.metric.trace(), bound / p.forgetting);
  // P stays symmetric to rounding.
  EXPECT_LT((s.metric - s.metric.transpose()).cwiseAbs().maxCoeff(), 1e-9 * s.metric.cwiseAbs().maxCoeff());
}

// (6') to first order: ΔNNF = −step (1 + Σ w2_i² f'(a_i)²) (W2 part plus the hidden
// rows weighted by their slope). A small law_dt keeps the second-order term small.
TEST(SmnnIdentifying, HiddenSlopeStepMatchesFirstOrder) {
  SmnnParams p = MemorizationSmnnParams();
  p.law_dt = 1e-7;
  const Smnn net(p);
  SmnnState s = net.Initial(5);
  const SmnnEval before = net.Evaluate(s, 1.3e-3, 0.02);
  const double S = net.Learn(s, before, before.force + 1.0);
  const double step = p.alpha * p.law_dt * S / (std::abs(S) + p.sigma);
  const Eigen::ArrayXd slope = 1.0 - before.hidden.array().square();
  const double gain = 1.0 + (net.Initial(5).w2.array().square() * slope.square()).sum();
  const double change = net.Evaluate(s, 1.3e-3, 0.02).force - before.force;
  // Measured relative residual 1.4e-8 (second order in the step); tolerance 1.5e-7.
  EXPECT_NEAR(change, -step * gain, 1.5e-7 * std::abs(step * gain));
}

}  // namespace
}  // namespace haptics

namespace haptics {
namespace {

// (11): t_f ≤ |S(0)| / (α − B_Ḟ − n B_A B_W1 B_W2 B_ẋ), infinite when α is too small.
TEST(SmnnConvergenceBound, MatchesEquation11) {
  EXPECT_DOUBLE_EQ(ConvergenceTimeBound(2.0, 2.8, 0.5, 12, 1.0, 0.1, 0.1, 0.5), 2.0 / (2.8 - 0.5 - 12 * 0.005));
  EXPECT_EQ(ConvergenceTimeBound(2.0, 2.8, 3.0, 12, 1.0, 1.0, 1.0, 1.0), std::numeric_limits<double>::infinity());
}

}  // namespace
}  // namespace haptics
