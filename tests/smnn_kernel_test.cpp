// The SMNN's per-sample kernels (core/src/smnn_kernel.cpp): every instruction-set path
// gives bit-identical results, the two stored orders of P stay equal, and the forward
// pass matches a straightforward implementation of (8), (9), (30) and gᵀPg.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstring>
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
                SameBits(ea.damping, eb.damping) && SameBits(ea.stiffness_var, eb.stiffness_var) &&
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
  EXPECT_TRUE(SameBits(a.metric_rows, b.metric_rows));
}

// P is stored twice (by columns for P T_H, by rows for gᵀP); both receive the same
// operations, so they hold the same numbers.
TEST(SmnnKernel, BothStoredOrdersOfTheMetricAreEqual) {
  for (const KernelCase& c : KernelCases()) {
    if (c.params.metric != SmnnMetric::kInformation) continue;
    SCOPED_TRACE(c.name);
    const Smnn net(c.params, "smnn");
    SmnnState s = net.Initial(9);
    for (const Sample& p : PressAndRelease(20000, 6)) net.Learn(s, net.Evaluate(s, p.x, p.v), p.target);
    ASSERT_GT(s.updates, 500);
    ASSERT_EQ(s.metric.rows(), s.metric_rows.rows());
    EXPECT_TRUE(SameBits(s.metric, MetricMatrix(s.metric_rows)));
    EXPECT_FALSE(s.metric.isDiagonal(1e-12));  // learning has filled it in
  }
}

// The forward pass against a straightforward implementation: std::tanh, Eigen products.
// Tolerances: each τ_i differs from std::tanh by at most a few units of 1e-16 (both are
// within rounding of tanh), and every sum carries n roundings, so each output is held
// to 1e-14 times the sum of the magnitudes of its terms.
TEST_P(SmnnKernelTest, ForwardPassMatchesAStraightforwardImplementation) {
  const SmnnParams& prm = GetParam().params;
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
      }
      const double scale = s.scale_latched ? s.scale : prm.input.position_scale;  // (30) is per metre
      for (int i = 0; i < n; ++i) ASSERT_NEAR(e.hidden(i), tau(i), 1e-15) << i;
      ASSERT_NEAR(e.force, force, 1e-14 * force_scale);
      ASSERT_NEAR(e.stiffness * scale, dx, 1e-14 * dx_scale);
      ASSERT_NEAR(e.damping * prm.input.velocity_scale, dv, 1e-14 * dv_scale);
      if (prm.metric == SmnnMetric::kInformation) {
        const Eigen::MatrixXd P = s.metric.topLeftCorner(n, n);
        const double gpg = g.dot(P * g);
        const double gpg_scale = g.cwiseAbs().dot(P.cwiseAbs() * g.cwiseAbs());
        ASSERT_NEAR(e.stiffness_var * scale * scale, gpg, 1e-14 * gpg_scale);
      }
      net.Learn(s, e, p.target);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Configurations, SmnnKernelTest, ::testing::ValuesIn(KernelCases()),
                         [](const auto& info) { return info.param.name; });

}  // namespace
}  // namespace haptics
