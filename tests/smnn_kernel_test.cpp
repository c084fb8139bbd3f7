// The SMNN's per-sample kernels (core/src/smnn_kernel.cpp): every instruction-set path
// gives bit-identical results, the forward pass matches a straightforward implementation
// of (8), (9), (30) and gᵀPg, and the kernels' tanh is within rounding of tanh.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include "haptics/smnn.h"

namespace haptics {
namespace {

struct KernelCase {
  std::string name;
  SmnnParams params;
};

std::vector<KernelCase> KernelCases() {
  SmnnParams directional = IdentifyingSmnnParams();
  directional.forgetting_mode = SmnnForgetting::kDirectional;
  SmnnParams seven = IdentifyingSmnnParams();  // not a multiple of four: the one-at-a-time rest
  seven.neurons = 7;
  SmnnParams wide = IdentifyingSmnnParams();
  wide.neurons = 21;
  wide.input.bias = false;
  SmnnParams bounded = SmnnParams{};  // the paper's law, W1 learning, with the projection
  bounded.weight_bound = 2.0;
  return {{"identifying", IdentifyingSmnnParams()},
          {"directional", directional},
          {"seven", seven},
          {"wide_no_bias", wide},
          {"paper", SmnnParams{}},
          {"paper_bounded", bounded},
          {"memorization", MemorizationSmnnParams()}};
}

void PrintTo(const KernelCase& c, std::ostream* os) { *os << c.name; }

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

template <class M>
bool SameBits(const M& a, const M& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
  for (Eigen::Index i = 0; i < a.rows(); ++i) {
    for (Eigen::Index j = 0; j < a.cols(); ++j) {
      if (!SameBits(a(i, j), b(i, j))) return false;
    }
  }
  return true;
}

// A slave pressing a spring (6000 N/m at 1 mm) and letting go, with noise on the force:
// contact onsets latch the coordinates, the dead zone and learning alternate.
struct Sample {
  double x, v, target;
};
std::vector<Sample> PressAndRelease(int count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.01);
  std::vector<Sample> out;
  for (int k = 0; k < count; ++k) {
    const double t = k * 1e-4, w = 2.0 * 3.14159 * 1.5;
    const double x = 0.9e-3 + 0.8e-3 * (0.5 - 0.5 * std::cos(w * t));
    const double v = 0.8e-3 * 0.5 * w * std::sin(w * t);
    out.push_back({x, v, std::max(0.0, 6000.0 * (x - 1e-3)) + noise(rng)});
  }
  return out;
}

// kAuto takes AVX2 exactly when the CPU has it; kBaseline is always the baseline.
TEST(SmnnKernel, AutoTakesAvx2WhereTheCpuHasIt) {
  const SmnnParams p = IdentifyingSmnnParams();
  EXPECT_EQ(Smnn(p, "smnn", SmnnIsa::kBaseline).isa(), SmnnIsa::kBaseline);
#if defined(__x86_64__) && defined(__GNUC__)
  const SmnnIsa expected = __builtin_cpu_supports("avx2") ? SmnnIsa::kAvx2 : SmnnIsa::kBaseline;
#else
  const SmnnIsa expected = SmnnIsa::kBaseline;
#endif
  EXPECT_EQ(Smnn(p).isa(), expected);
  EXPECT_EQ(Smnn(p, "smnn", SmnnIsa::kAvx2).isa(), expected);
}

class SmnnKernelTest : public ::testing::TestWithParam<KernelCase> {};

// The AVX2 and baseline kernels: the same evaluations, residuals and states, bit for bit,
// over a run that latches, learns, sits in the dead zone and re-identifies.
TEST_P(SmnnKernelTest, InstructionSetPathsAreBitIdentical) {
  const Smnn avx2(GetParam().params, "smnn", SmnnIsa::kAvx2);
  const Smnn baseline(GetParam().params, "smnn", SmnnIsa::kBaseline);
  ASSERT_EQ(baseline.isa(), SmnnIsa::kBaseline);
  if (avx2.isa() != SmnnIsa::kAvx2) GTEST_SKIP() << "this CPU has no AVX2";
  SmnnState a = avx2.Initial(3), b = baseline.Initial(3);
  long long learned = 0;
  for (const Sample& p : PressAndRelease(40000, 5)) {
    const SmnnEval ea = avx2.Evaluate(a, p.x, p.v), eb = baseline.Evaluate(b, p.x, p.v);
    ASSERT_TRUE(SameBits(ea.force, eb.force) && SameBits(ea.stiffness, eb.stiffness) &&
                SameBits(ea.damping, eb.damping) && SameBits(ea.damping_curvature, eb.damping_curvature) &&
                SameBits(ea.stiffness_var, eb.stiffness_var) &&
                SameBits(ea.hidden, eb.hidden) && SameBits(ea.slope_x, eb.slope_x));
    ASSERT_TRUE(SameBits(avx2.Learn(a, ea, p.target), baseline.Learn(b, eb, p.target)));
    const StiffnessEstimate ka = avx2.Identify(a, ea, p.target > 0.05), kb = baseline.Identify(b, eb, p.target > 0.05);
    ASSERT_TRUE(SameBits(ka.k, kb.k) && SameBits(ka.sd, kb.sd) && ka.ok == kb.ok);
    learned = a.updates;
  }
  EXPECT_GT(learned, 1000);  // the run exercised the metric update, not only the forward pass
  EXPECT_TRUE(SameBits(a.w1, b.w1));
  EXPECT_TRUE(SameBits(a.w2, b.w2));
  EXPECT_TRUE(SameBits(a.metric, b.metric));
}

// The forward pass against a straightforward implementation: std::tanh, sums in order
// of i, gᵀ(Pg) through Eigen. Tolerance: each τ_i is within 3e-16 of tanh (both
// implementations), and a sum of n terms carries at most n roundings of ε = 1.1e-16
// relative to the sum of the magnitudes of its terms, in either implementation; with
// n ≤ 26 here, 2·(26 + 3)·ε < 1e-14, so each output is held to 1e-14 × Σ|terms|.
// Measured: at most 3.5e-16 × Σ|terms|.
TEST_P(SmnnKernelTest, ForwardPassMatchesAStraightforwardImplementation) {
  const SmnnParams& prm = GetParam().params;
  double worst = 0.0;  // |difference| / Σ|terms|
  for (const SmnnIsa isa : {SmnnIsa::kBaseline, SmnnIsa::kAvx2}) {
    const Smnn net(prm, "smnn", isa);
    SmnnState s = net.Initial(4);
    const std::vector<Sample> run = PressAndRelease(20000, 7);
    for (std::size_t k = 0; k < run.size(); ++k) {
      const Sample& p = run[k];
      const SmnnEval e = net.Evaluate(s, p.x, p.v);
      if (k % 97 != 0) {
        net.Learn(s, e, p.target);
        continue;
      }
      const int n = prm.neurons;
      const Eigen::VectorXd x = e.input;
      Eigen::VectorXd tau(n), g(n);
      double force = 0.0, force_scale = 0.0, dx = 0.0, dx_scale = 0.0, dv = 0.0, dv_scale = 0.0;
      double dvv = 0.0, dvv_scale = 0.0;  // ∂²NNF/∂X_v² = Σ w2_i f''(a_i) w1_i,v², f'' = −2τf'
      for (int i = 0; i < n; ++i) {
        double a = 0.0;
        for (int j = 0; j < prm.inputs(); ++j) a += s.w1(i, j) * x(j);
        tau(i) = std::tanh(a);
        const double slope = 1.0 - tau(i) * tau(i);
        g(i) = slope * s.w1(i, 0);
        force += s.w2(i) * tau(i);
        dx += s.w2(i) * slope * s.w1(i, 0);
        dv += s.w2(i) * slope * s.w1(i, 1);
        force_scale += std::abs(s.w2(i));
        dx_scale += std::abs(s.w2(i) * s.w1(i, 0));
        dv_scale += std::abs(s.w2(i) * s.w1(i, 1));
        dvv += s.w2(i) * (-2.0 * tau(i) * slope) * s.w1(i, 1) * s.w1(i, 1);
        dvv_scale += std::abs(2.0 * s.w2(i) * s.w1(i, 1) * s.w1(i, 1));
      }
      const double scale = s.scale_latched ? s.scale : prm.input.position_scale;  // (30) is per metre
      // The velocity unit follows the latched position unit when velocity_rate is set.
      const double velocity_unit = s.scale_latched && prm.input.velocity_rate > 0.0 ? prm.input.velocity_rate * s.scale
                                                                                   : prm.input.velocity_scale;
      ASSERT_DOUBLE_EQ(e.input(1), p.v / velocity_unit);
      for (int i = 0; i < n; ++i) ASSERT_NEAR(e.hidden(i), tau(i), 1e-15) << i;
      ASSERT_NEAR(e.force, force, 1e-14 * force_scale);
      ASSERT_NEAR(e.stiffness * scale, dx, 1e-14 * dx_scale);
      ASSERT_NEAR(e.damping * velocity_unit, dv, 1e-14 * dv_scale);
      const double curvature = e.damping_curvature * velocity_unit * velocity_unit;
      ASSERT_NEAR(curvature, dvv, 1e-14 * dvv_scale);
      worst = std::max({worst, std::abs(e.force - force) / force_scale, std::abs(e.stiffness * scale - dx) / dx_scale,
                        std::abs(e.damping * velocity_unit - dv) / dv_scale, std::abs(curvature - dvv) / dvv_scale});
      if (prm.metric == SmnnMetric::kInformation) {
        const Eigen::MatrixXd P = s.metric.topLeftCorner(n, n);
        const double gpg = g.dot(P * g);
        const double gpg_scale = g.cwiseAbs().dot(P.cwiseAbs() * g.cwiseAbs());
        ASSERT_NEAR(e.stiffness_var * scale * scale, gpg, 1e-14 * gpg_scale);
        worst = std::max(worst, std::abs(e.stiffness_var * scale * scale - gpg) / gpg_scale);
      }
      net.Learn(s, e, p.target);
    }
  }
  std::printf("worst difference %.2e of the sum of magnitudes\n", worst);
}

// The kernels' tanh against the exact value (long double tanhl, 64-bit significand),
// read through the product: with W1's x and ẋ columns zero, neuron i's activation is its
// bias weight exactly. Points: a dense sweep of [−25, 25], tiny and huge magnitudes, and
// the special values. Bound: 4 units in the last place relative (measured: 2.6, i.e.
// 3e-16 absolute at most; std::tanh: 1.9; the former 1 − 2/(e^{2a} + 1) with std::exp:
// 3.3e-16 absolute, but unbounded relative error near 0).
TEST(SmnnKernel, TanhIsWithinRoundingOfTheExactValue) {
  SmnnParams p;
  p.input.position_scale = 1.0;
  std::vector<double> points;
  for (int k = -250000; k <= 250000; ++k) points.push_back(k * 1e-4 + 1.234567e-9 * (k % 7));
  for (double a = 1e-300; a < 1e3; a *= 1.37) {
    points.push_back(a);
    points.push_back(-a);
  }
  for (const double a : {0.0, -0.0, 19.999, 20.0, 20.001, 1e308, std::numeric_limits<double>::infinity(),
                         -std::numeric_limits<double>::infinity(), std::numeric_limits<double>::denorm_min()}) {
    points.push_back(a);
  }
  for (const SmnnIsa isa : {SmnnIsa::kBaseline, SmnnIsa::kAvx2}) {
    const Smnn net(p, "smnn", isa);
    SmnnState s = net.Initial(1);
    s.w1.col(0).setZero();
    s.w1.col(1).setZero();
    double worst = 0.0;
    for (std::size_t start = 0; start < points.size(); start += p.neurons) {
      for (int i = 0; i < p.neurons; ++i) s.w1(i, 2) = points[(start + i) % points.size()];
      const SmnnEval e = net.Evaluate(s, 0.0, 0.0);
      for (int i = 0; i < p.neurons; ++i) {
        const double a = s.w1(i, 2);
        const long double exact = tanhl(static_cast<long double>(a));
        const double ulp = std::nextafter(std::abs(static_cast<double>(exact)), 2.0) - std::abs(static_cast<double>(exact));
        const double err = static_cast<double>(std::abs(static_cast<long double>(e.hidden(i)) - exact)) /
                           (ulp > 0.0 ? ulp : std::numeric_limits<double>::denorm_min());
        ASSERT_LE(err, 4.0) << "tanh(" << a << ") = " << e.hidden(i);
        if (a != 0.0) {  // (−0 enters the sum as +0)
          ASSERT_EQ(std::signbit(e.hidden(i)), std::signbit(a)) << a;
        }
        worst = std::max(worst, err);
      }
    }
    RecordProperty(isa == SmnnIsa::kAvx2 ? "worst_ulp_avx2" : "worst_ulp_baseline", std::to_string(worst));
    std::printf("worst error %.3f ulp\n", worst);
    s.w1(0, 2) = std::numeric_limits<double>::quiet_NaN();
    EXPECT_TRUE(std::isnan(net.Evaluate(s, 0.0, 0.0).hidden(0)));
  }
}

INSTANTIATE_TEST_SUITE_P(Configurations, SmnnKernelTest, ::testing::ValuesIn(KernelCases()),
                         [](const auto& info) { return info.param.name; });

}  // namespace
}  // namespace haptics
