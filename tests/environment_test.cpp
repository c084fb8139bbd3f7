// Environments: seeded randomized invariants (finite, never pulls, stiffness equals a
// central finite difference of the force), preset closed forms, layering, validation.
#include "haptics/environment.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "haptics/check.h"

namespace haptics {
namespace {

// An environment with the positions x where its force has a kink (contact surfaces,
// stiffness knots), so finite differences can stay away from them.
struct Sample {
  EnvironmentPtr env;
  std::vector<double> kinks;
  std::string what;
};

class RandomEnvironments {
 public:
  explicit RandomEnvironments(std::uint64_t seed) : rng_(seed) {}

  double U(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }
  int I(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng_); }

  Sample KelvinVoigt() {
    const double s = U(-1e-3, 2e-3);
    const KelvinVoigtParams p{.k = U(0.0, 2e5), .b = U(0.0, 100.0)};
    return {MakeKelvinVoigt(p, s), {s}, "kelvin_voigt k=" + FormatNumber(p.k) + " b=" + FormatNumber(p.b)};
  }
  Sample HuntCrossley() {
    const double s = U(-1e-3, 2e-3);
    const double n = I(0, 3) == 0 ? 1.0 : U(1.0, 3.0);
    // k in N/mⁿ: scale so that 1 mm gives forces of order 1-100 N.
    const HuntCrossleyParams p{.k = U(1e3, 1e5) * std::pow(1e3, n - 1.0), .lambda = U(0.0, 1e5), .n = n};
    return {MakeHuntCrossley(p, s), {s},
            "hunt_crossley k=" + FormatNumber(p.k) + " lambda=" + FormatNumber(p.lambda) + " n=" + FormatNumber(n)};
  }
  Sample Piecewise() {
    const double s = U(-1e-3, 2e-3);
    PiecewiseParams p;
    double pen = I(0, 1) ? 0.0 : U(0.0, 5e-4);
    const int count = I(1, 5);
    for (int i = 0; i < count; ++i) {
      p.points.emplace_back(pen, U(0.0, 2e5));
      // Sometimes a jump: a second point at the same penetration.
      if (i + 1 < count && I(0, 3) == 0) {
        p.points.emplace_back(pen, U(0.0, 2e5));
        ++i;
      }
      pen += U(1e-5, 1e-3);
    }
    p.damping = U(0.0, 50.0);
    std::vector<double> kinks{s};
    for (const auto& [q, k] : p.points) kinks.push_back(s + q);
    return {MakePiecewise(p, s), kinks, "piecewise with " + std::to_string(p.points.size()) + " points"};
  }
  Sample Preset() {
    const double s = U(-1e-3, 2e-3);
    const std::string name = PresetNames()[I(0, 2)];
    std::vector<double> kinks{s};
    if (name == "steel") kinks.push_back(s + 5e-5);
    if (name == "sponge") kinks.push_back(s + 5e-3);
    return {MakePreset(name, s), kinks, "preset " + name};
  }
  Sample Layered() {
    std::vector<EnvironmentPtr> layers;
    std::vector<double> kinks;
    const int count = I(1, 3);
    for (int i = 0; i < count; ++i) {
      Sample layer = I(0, 2) == 0 ? KelvinVoigt() : (I(0, 1) ? HuntCrossley() : Piecewise());
      layers.push_back(layer.env);
      kinks.insert(kinks.end(), layer.kinks.begin(), layer.kinks.end());
    }
    return {MakeLayered(layers), kinks, "layered of " + std::to_string(count)};
  }
  Sample Any(int type) {
    switch (type) {
      case 0: return KelvinVoigt();
      case 1: return HuntCrossley();
      case 2: return Piecewise();
      case 3: return Preset();
      default: return Layered();
    }
  }

 private:
  std::mt19937_64 rng_;
};

constexpr int kTypes = 5;

// Invariants over many random environments and states, for every type.
TEST(Environment, RandomizedForceIsFiniteNonNegativeAndStiffnessIsTheDerivative) {
  RandomEnvironments gen(20240611);
  const double h = 1e-9;          // central-difference step in x [m]
  const double keep_away = 1e-6;  // skip samples this close to a kink [m]
  double worst = 0.0;
  int checked[kTypes] = {}, in_contact[kTypes] = {};
  for (int trial = 0; trial < 4000; ++trial) {
    const int type = trial % kTypes;
    const Sample sample = gen.Any(type);
    for (int j = 0; j < 25; ++j) {
      const double x = sample.env->surface() + gen.U(-5e-4, 3e-3);
      const double v = gen.U(-0.2, 0.2);
      const Contact c = sample.env->Evaluate(x, v);
      ASSERT_TRUE(std::isfinite(c.force) && std::isfinite(c.stiffness)) << sample.what << " x=" << x << " v=" << v;
      ASSERT_GE(c.force, 0.0) << sample.what;
      if (c.force == 0.0) {
        EXPECT_EQ(c.stiffness, 0.0) << sample.what << ": no stiffness without force";
        continue;
      }
      ++in_contact[type];
      const bool near_kink = std::any_of(sample.kinks.begin(), sample.kinks.end(),
                                         [&](double k) { return std::abs(x - k) < keep_away; });
      const double plus = sample.env->Evaluate(x + h, v).force, minus = sample.env->Evaluate(x - h, v).force;
      if (near_kink || plus == 0.0 || minus == 0.0) continue;  // a kink or the clamp is inside the stencil
      const double fd = (plus - minus) / (2.0 * h);
      // Scale: the stiffness itself, or the force over 1 mm (rounding of F/h).
      const double scale = std::abs(c.stiffness) + c.force / 1e-3 + 1.0;
      const double rel = std::abs(fd - c.stiffness) / scale;
      worst = std::max(worst, rel);
      // Measured worst relative residual 4.0e-8 (rounding of F over h = 1 nm, and the
      // h² term of Hunt-Crossley near its surface); tolerance 4e-7, 10x.
      ASSERT_LT(rel, 4e-7) << sample.what << " x=" << x << " v=" << v << " k=" << c.stiffness << " fd=" << fd;
      ++checked[type];
    }
  }
  for (int type = 0; type < kTypes; ++type) {
    EXPECT_GT(checked[type], 5000) << "type " << type << " was barely exercised";
    EXPECT_GT(in_contact[type], checked[type]);
  }
  RecordProperty("worst_relative_fd_residual", FormatNumber(worst));
}

// Out of contact (p ≤ 0) every environment is exactly zero.
TEST(Environment, RandomizedZeroOutOfContact) {
  RandomEnvironments gen(99);
  for (int trial = 0; trial < 1000; ++trial) {
    const Sample sample = gen.Any(trial % kTypes);
    for (int j = 0; j < 10; ++j) {
      const double x = sample.env->surface() - gen.U(0.0, 5e-3);
      const Contact c = sample.env->Evaluate(x, gen.U(-1.0, 1.0));
      EXPECT_EQ(c.force, 0.0) << sample.what;
      EXPECT_EQ(c.stiffness, 0.0) << sample.what;
    }
  }
}

TEST(Environment, KelvinVoigtClosedFormAndClamp) {
  const EnvironmentPtr e = MakeKelvinVoigt({.k = 5000.0, .b = 20.0}, 1e-3);
  EXPECT_EQ(e->surface(), 1e-3);
  const Contact c = e->Evaluate(1.4e-3, 0.01);  // 5000·0.4e-3 + 20·0.01 = 2.2
  EXPECT_NEAR(c.force, 2.2, 1e-14);
  EXPECT_EQ(c.stiffness, 5000.0);
  // Pulling out fast: k p + b v < 0, clamped, and then no stiffness.
  const Contact pulled = e->Evaluate(1.1e-3, -0.1);  // 0.5 − 2 < 0
  EXPECT_EQ(pulled.force, 0.0);
  EXPECT_EQ(pulled.stiffness, 0.0);
}

TEST(Environment, HuntCrossleyClosedForm) {
  const EnvironmentPtr e = MakeHuntCrossley({.k = 2e5, .lambda = 1e4, .n = 1.5}, 0.0);
  const double p = 1e-3, v = 0.02;
  const Contact c = e->Evaluate(p, v);
  EXPECT_NEAR(c.force, std::pow(p, 1.5) * (2e5 + 1e4 * v), 1e-12);
  EXPECT_NEAR(c.stiffness, 1.5 * std::sqrt(p) * (2e5 + 1e4 * v), 2e-11);  // measured 1.8e-12
}

TEST(Environment, GelPreset) {
  const EnvironmentPtr gel = MakePreset("gel", kDefaultSurface);
  EXPECT_EQ(gel->surface(), 1e-3);
  for (const double p : {1e-5, 3e-4, 1.2e-3}) {
    EXPECT_NEAR(gel->Evaluate(1e-3 + p, 0.0).force, 6000.0 * p, 1e-12);
    EXPECT_NEAR(gel->Evaluate(1e-3 + p, 0.0).stiffness, 6000.0, 1e-9);
    // Viscous: F = k p + λ p ṗ, λ = 3e4; no jump at contact (F → 0 as p → 0 at any ṗ).
    EXPECT_NEAR(gel->Evaluate(1e-3 + p, 0.05).force, 6000.0 * p + 3e4 * p * 0.05, 1e-12);
  }
  const double tiny = (1e-3 + 1e-9) - 1e-3;  // the penetration the environment computes
  EXPECT_NEAR(gel->Evaluate(1e-3 + 1e-9, 0.1).force, 6000.0 * tiny + 3e4 * tiny * 0.1, 1e-20);
  EXPECT_EQ(PaperStiffness("gel"), 6000.0);
}

TEST(Environment, SpongePreset) {
  const EnvironmentPtr sponge = MakePreset("sponge", 0.0);
  for (const double p : {1e-4, 7.5e-4, 1.6e-3, 4e-3}) {
    const Contact c = sponge->Evaluate(p, 0.0);
    // k(p) = 2000 + 8e6 p  ⇒  F = 2000 p + 4e6 p²
    EXPECT_NEAR(c.stiffness, 2000.0 + 8e6 * p, 1e-8) << p;
    EXPECT_NEAR(c.force, 2000.0 * p + 4e6 * p * p, 1e-12) << p;
    EXPECT_NEAR(sponge->Evaluate(p, 0.01).force, 2000.0 * p + 4e6 * p * p + 20.0 * 0.01, 1e-12) << p;
  }
  // The paper's 8000 N/m is the stiffness at 0.75 mm.
  EXPECT_NEAR(sponge->Evaluate(7.5e-4, 0.0).stiffness, PaperStiffness("sponge"), 1e-8);
}

TEST(Environment, SteelPresetHasAStiffnessJumpWithContinuousForce) {
  const EnvironmentPtr steel = MakePreset("steel", 0.0);
  const double knee = 5e-5;  // 0.05 mm
  for (const double p : {1e-6, 2e-5, 4.9e-5}) {
    EXPECT_EQ(steel->Evaluate(p, 0.0).stiffness, 62000.0) << p;
    EXPECT_NEAR(steel->Evaluate(p, 0.0).force, 62000.0 * p, 1e-12) << p;
  }
  for (const double p : {5.1e-5, 1e-4, 1e-3}) {
    EXPECT_EQ(steel->Evaluate(p, 0.0).stiffness, 120000.0) << p;
    EXPECT_NEAR(steel->Evaluate(p, 0.0).force, 62000.0 * knee + 120000.0 * (p - knee), 1e-12) << p;
  }
  // Continuity across the knee: the force changes by at most k_max·2ε (a jump in
  // force would be ≥ 1e-7 · 1e5 larger; measured 1.82e-7 N = (62000 + 120000)·ε).
  const double eps = 1e-12;
  EXPECT_NEAR(steel->Evaluate(knee - eps, 0.0).force, steel->Evaluate(knee + eps, 0.0).force, 120000.0 * 2 * eps * 1.01);
  EXPECT_EQ(PaperStiffness("steel"), 62000.0);
  EXPECT_EQ(PaperStiffness("glass"), 0.0);
  EXPECT_EQ(PresetNames(), (std::vector<std::string>{"gel", "sponge", "steel"}));
}

TEST(Environment, PiecewiseIntegratesTheStiffnessTable) {
  // k: 1000 at 0, rising to 3000 at 1 mm, then jumping to 5000 and held.
  const EnvironmentPtr e =
      MakePiecewise({.points = {{0.0, 1000.0}, {1e-3, 3000.0}, {1e-3, 5000.0}}, .damping = 0.0}, 0.0);
  // F(0.5 mm) = ∫ (1000 + 2e6 q) dq = 1000·5e-4 + 1e6·(5e-4)² = 0.75
  EXPECT_NEAR(e->Evaluate(5e-4, 0.0).force, 0.75, 1e-14);
  EXPECT_NEAR(e->Evaluate(5e-4, 0.0).stiffness, 2000.0, 1e-9);
  // F(1 mm) = 1 + 1 = 2; beyond: 2 + 5000 (p − 1 mm)
  EXPECT_NEAR(e->Evaluate(1.5e-3, 0.0).force, 2.0 + 5000.0 * 5e-4, 1e-14);
  EXPECT_EQ(e->Evaluate(1.5e-3, 0.0).stiffness, 5000.0);
  // A first knot above zero: k held constant below it.
  const EnvironmentPtr late = MakePiecewise({.points = {{2e-4, 4000.0}}, .damping = 0.0}, 0.0);
  EXPECT_NEAR(late->Evaluate(1e-4, 0.0).force, 0.4, 1e-15);
  EXPECT_NEAR(late->Evaluate(3e-4, 0.0).force, 1.2, 1e-15);
}

TEST(Environment, LayeredSumsItsLayers) {
  const EnvironmentPtr a = MakeKelvinVoigt({.k = 1000.0, .b = 0.0}, 1e-3);
  const EnvironmentPtr b = MakeKelvinVoigt({.k = 5000.0, .b = 10.0}, 1.5e-3);
  const EnvironmentPtr layered = MakeLayered({b, a});
  EXPECT_EQ(layered->surface(), 1e-3);  // the lowest surface
  // Only the first layer: F = 1000·0.2e-3, k = 1000.
  EXPECT_NEAR(layered->Evaluate(1.2e-3, 0.0).force, 0.2, 1e-15);
  EXPECT_EQ(layered->Evaluate(1.2e-3, 0.0).stiffness, 1000.0);
  // Both: F = 1000·1e-3 + 5000·0.5e-3 + 10·0.01 = 3.6, k = 6000.
  EXPECT_NEAR(layered->Evaluate(2e-3, 0.01).force, 3.6, 1e-14);
  EXPECT_EQ(layered->Evaluate(2e-3, 0.01).stiffness, 6000.0);
  // And in general the sum of the separate evaluations.
  RandomEnvironments gen(5);
  for (int i = 0; i < 200; ++i) {
    const double x = gen.U(0.0, 3e-3), v = gen.U(-0.05, 0.05);
    EXPECT_DOUBLE_EQ(layered->Evaluate(x, v).force, a->Evaluate(x, v).force + b->Evaluate(x, v).force);
  }
}

template <class Make>
void ExpectRejected(Make make, const std::string& path) {
  try {
    make();
    ADD_FAILURE() << "accepted, expected an error at " << path;
  } catch (const ParamError& e) {
    EXPECT_EQ(e.path(), path) << e.what();
  }
}

TEST(Environment, BadParamsRejectedNamingThePath) {
  ExpectRejected([] { MakeKelvinVoigt({.k = -1.0, .b = 0.0}, 0.0); }, "environment.k");
  ExpectRejected([] { MakeKelvinVoigt({.k = 1.0, .b = NAN}, 0.0, "env"); }, "env.b");
  ExpectRejected([] { MakeKelvinVoigt({.k = 1.0, .b = 0.0}, 2.0); }, "environment.surface");
  ExpectRejected([] { MakeHuntCrossley({.k = 1.0, .lambda = 0.0, .n = 0.5}, 0.0); }, "environment.n");
  ExpectRejected([] { MakeHuntCrossley({.k = INFINITY, .lambda = 0.0, .n = 1.0}, 0.0); }, "environment.k");
  ExpectRejected([] { MakeHuntCrossley({.k = 1.0, .lambda = -1.0, .n = 1.0}, 0.0); }, "environment.lambda");
  ExpectRejected([] { MakePiecewise({.points = {}, .damping = 0.0}, 0.0); }, "environment.points.length");
  ExpectRejected([] { MakePiecewise({.points = {{1e-3, 1.0}, {5e-4, 1.0}}, .damping = 0.0}, 0.0); },
                 "environment.points[1][0]");
  ExpectRejected([] { MakePiecewise({.points = {{0.0, 1.0}, {1e-3, -1.0}}, .damping = 0.0}, 0.0); },
                 "environment.points[1][1]");
  ExpectRejected([] { MakePiecewise({.points = {{0.0, 1.0}, {0.0, 2.0}, {0.0, 3.0}}, .damping = 0.0}, 0.0); },
                 "environment.points[2][0]");
  ExpectRejected([] { MakePiecewise({.points = {{0.0, 1.0}}, .damping = -1.0}, 0.0); }, "environment.damping");
  ExpectRejected([] { MakeLayered({}); }, "environment.layers.length");
  ExpectRejected([] { MakePreset("glass", 0.0); }, "environment.name");
  ExpectRejected([] { MakePreset("gel", NAN); }, "environment.surface");
}

}  // namespace
}  // namespace haptics
