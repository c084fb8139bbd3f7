// RLS Kelvin-Voigt baseline: exact recovery with rich excitation, frozen out of contact.
#include "haptics/rls.h"

#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <vector>

#include "haptics/check.h"

namespace haptics {
namespace {

constexpr double kT = 1e-4;

// x(t) = x0 + 0.3 mm + Σ A_i sin(ω_i t), three incommensurate tones: rich in both x
// and ẋ, so [x, ẋ, 1] is persistently exciting.
struct Excitation {
  double x0 = 1.0e-3;
  double x(double t) const {
    return x0 + 3e-4 + 2e-4 * std::sin(3.1 * t) + 1e-4 * std::sin(17.3 * t + 0.4) + 5e-5 * std::sin(61.0 * t + 1.1);
  }
  double v(double t) const {
    return 2e-4 * 3.1 * std::cos(3.1 * t) + 1e-4 * 17.3 * std::cos(17.3 * t + 0.4) +
           5e-5 * 61.0 * std::cos(61.0 * t + 1.1);
  }
};

TEST(Rls, RecoversExactKelvinVoigtParameters) {
  struct Case { double k, b; };
  for (const Case c : {Case{6000.0, 15.0}, Case{62000.0, 0.0}, Case{2000.0, 80.0}}) {
    const RlsEstimator rls(RlsParams{});
    RlsState s = rls.Initial();
    const Excitation ex;
    for (int n = 0; n < 50000; ++n) {  // 5 s at 10 kHz
      const double t = n * kT, x = ex.x(t), v = ex.v(t);
      rls.Update(s, x, v, c.k * (x - ex.x0) + c.b * v, true);
    }
    const RlsEstimate e = rls.Estimate(s);
    // Noise-free data: measured |Δk| ≤ 7.6e-10 N/m, |Δb| ≤ 5.9e-12 N·s/m (the prior's
    // effect decays with forgetting); tolerances 10x.
    EXPECT_NEAR(e.k, c.k, 8e-9) << c.k;
    EXPECT_NEAR(e.b, c.b, 6e-11) << c.k;
  }
}

TEST(Rls, FrozenOutOfContact) {
  const RlsEstimator rls(RlsParams{});
  RlsState s = rls.Initial();
  const Excitation ex;
  for (int n = 0; n < 20000; ++n) {
    const double t = n * kT;
    rls.Update(s, ex.x(t), ex.v(t), 6000.0 * (ex.x(t) - ex.x0), true);
  }
  ASSERT_TRUE(rls.Estimate(s).ok);
  const RlsState before = s;
  ASSERT_TRUE(s.in_contact);
  for (int n = 0; n < 1000; ++n) rls.Update(s, 0.0, -0.1, 123.0 * n, false);  // garbage, but not in contact
  EXPECT_FALSE(s.in_contact);
  EXPECT_EQ(s.fit.theta, before.fit.theta);
  EXPECT_EQ(s.fit.covariance, before.fit.covariance);
  EXPECT_EQ(s.contact_reference, before.contact_reference);
  RlsState copy = before;
  const RlsEstimate out = rls.Estimate(s);
  EXPECT_EQ(out.k, rls.Estimate(copy).k);
  EXPECT_FALSE(out.ok);  // out of contact: held, not claimed
}

TEST(Rls, NeverInContactNeverLearns) {
  const RlsEstimator rls(RlsParams{});
  RlsState s = rls.Initial();
  for (int n = 0; n < 100; ++n) rls.Update(s, 1e-3 * n, 0.01, 5.0, false);
  EXPECT_EQ(s.fit.theta, Eigen::Vector3d::Zero());
  const RlsEstimate e = rls.Estimate(s);
  EXPECT_EQ(e.k, 0.0);
  EXPECT_FALSE(e.ok);
}

// Re-contact at a different position re-centres x_ref; the intercept carries over, so
// an exact estimate predicts the force at the new contact without a transient.
TEST(Rls, ReContactKeepsAnExactEstimate) {
  const RlsEstimator rls(RlsParams{});
  RlsState s = rls.Initial();
  const Excitation ex;
  const double k = 6000.0, b = 15.0;
  for (int n = 0; n < 50000; ++n) {
    const double t = n * kT, x = ex.x(t), v = ex.v(t);
    rls.Update(s, x, v, k * (x - ex.x0) + b * v, true);
  }
  ASSERT_TRUE(rls.Estimate(s).ok);
  rls.Update(s, 0.0, 0.0, 0.0, false);
  const RlsEstimate before = rls.Estimate(s);
  const double x = 1.7e-3, v = 0.01;
  rls.Update(s, x, v, k * (x - ex.x0) + b * v, true);
  EXPECT_DOUBLE_EQ(s.contact_reference, x);
  // The prediction error at the new contact is ~0, so one update barely moves θ.
  // Measured |Δk| 9e-13 and 2e-10 N/m; tolerances 10x.
  EXPECT_NEAR(rls.Estimate(s).k, before.k, 1e-11);
  EXPECT_NEAR(rls.Estimate(s).k, k, 2e-9);
}

// σ²·P: with noise of known variance on the force, the published k_sd matches the
// spread of k over independent noise realizations (same excitation, 40 seeds).
TEST(Rls, StiffnessSdMatchesTheSpreadOverNoiseRealizations) {
  const RlsEstimator rls(RlsParams{});
  const Excitation ex;
  std::vector<double> ks, sds;
  for (unsigned seed = 1; seed <= 40; ++seed) {
    RlsState s = rls.Initial();
    std::uint64_t z = seed;
    auto noise = [&] {  // uniform in [−0.05, 0.05] N, variance 0.05²/3
      z = z * 6364136223846793005ULL + 1442695040888963407ULL;
      return 0.1 * (static_cast<double>(z >> 11) * 0x1.0p-53 - 0.5);
    };
    for (int n = 0; n < 50000; ++n) {
      const double t = n * kT, x = ex.x(t), v = ex.v(t);
      rls.Update(s, x, v, 6000.0 * (x - ex.x0) + 15.0 * v + noise(), true);
    }
    const RlsEstimate e = rls.Estimate(s);
    EXPECT_TRUE(e.ok);
    ks.push_back(e.k);
    sds.push_back(e.k_sd);
  }
  double mean = 0.0, var = 0.0, sd_mean = 0.0;
  for (double k : ks) mean += k / ks.size();
  for (double k : ks) var += (k - mean) * (k - mean) / (ks.size() - 1);
  for (double sd : sds) sd_mean += sd / sds.size();
  // Measured ratio 0.8-1.2 is the sampling spread of 40 realizations; bounds 0.6-1.6.
  EXPECT_GT(sd_mean / std::sqrt(var), 0.6);
  EXPECT_LT(sd_mean / std::sqrt(var), 1.6);
  EXPECT_NEAR(mean, 6000.0, 5.0 * std::sqrt(var));
}

// Without excitation in x (a held force) k is not identifiable: not claimed.
TEST(Rls, HeldForceIsNotIdentified) {
  const RlsEstimator rls(RlsParams{});
  RlsState s = rls.Initial();
  for (int n = 0; n < 20000; ++n) rls.Update(s, 1.5e-3, 0.0, 3.0 + 1e-3 * std::sin(n * 0.01), true);
  EXPECT_FALSE(rls.Estimate(s).ok);
}

// A step whose new θ or P would not be finite is skipped: the fit stays as it was. Here
// the gain P φ/(λ + φᵀPφ) is 50 on θ₀ (φ = [0.01, 0, 0], P = 10⁴ I) and the error is
// near the largest double, so θ₀ overflows while the error itself is finite.
TEST(Rls, StepThatWouldOverflowKeepsTheLastGoodFit) {
  const RlsParams p;
  RlsFit fit = InitialFit(p);
  const Eigen::Vector3d phi(0.01, 0.0, 0.0);
  RlsFit moved = fit;
  RlsStep(moved, phi, 1.0, p);  // an ordinary step changes the fit
  EXPECT_EQ(moved.updates, 1);
  EXPECT_NE(moved.theta(0), fit.theta(0));
  RlsStep(fit, phi, 1.7e308, p);
  EXPECT_EQ(fit.updates, 0);
  EXPECT_EQ(fit.theta, Eigen::Vector3d::Zero());
  EXPECT_EQ(fit.covariance, p.initial_variance * Eigen::Matrix3d::Identity());
  EXPECT_EQ(fit.residual_var, 0.0);
  RlsStep(moved, phi, std::numeric_limits<double>::quiet_NaN(), p);  // a non-finite force too
  EXPECT_EQ(moved.updates, 1);
}

// RlsStep updates P's upper triangle with two reciprocals; the textbook form divides and
// symmetrizes. Over 5 s of noisy data, step by step from the same fit, the two agree to
// rounding: θ and P within 1e-12 relative after each step, and the 5-s runs within 1e-9
// (the recursion is contractive: rounding does not grow).
TEST(Rls, StepMatchesTheTextbookForm) {
  const RlsParams p;
  const auto textbook = [&p](RlsFit& fit, const Eigen::Vector3d& phi, double y) {
    const Eigen::Vector3d pphi = fit.covariance * phi;
    const Eigen::Vector3d gain = pphi / (p.forgetting + phi.dot(pphi));
    const double error = y - phi.dot(fit.theta);
    Eigen::Matrix3d covariance = (fit.covariance - gain * pphi.transpose()) / p.forgetting;
    covariance = 0.5 * (covariance + covariance.transpose());
    const double cap = 3.0 * p.initial_variance;
    if (covariance.trace() > cap) covariance *= cap / covariance.trace();
    fit.theta += gain * error;
    fit.covariance = covariance;
    fit.residual_var += (error * error - fit.residual_var) / p.residual_samples;
    ++fit.updates;
  };
  const auto relative = [](const auto& a, const auto& b) { return (a - b).norm() / b.norm(); };
  const Excitation ex;
  RlsFit fast = InitialFit(p), slow = InitialFit(p);
  std::uint64_t z = 7;
  double worst_step = 0.0;
  for (int n = 0; n < 50000; ++n) {
    z = z * 6364136223846793005ULL + 1442695040888963407ULL;
    const double t = n * kT, noise = 0.1 * (static_cast<double>(z >> 11) * 0x1.0p-53 - 0.5);
    const Eigen::Vector3d phi((ex.x(t) - ex.x0) / p.position_scale, ex.v(t) / p.velocity_scale, 1.0);
    const double y = 6000.0 * (ex.x(t) - ex.x0) + 15.0 * ex.v(t) + noise;
    RlsFit one = slow;  // one step of each from the same fit
    RlsStep(one, phi, y, p);
    textbook(slow, phi, y);
    worst_step = std::max({worst_step, relative(one.theta, slow.theta), relative(one.covariance, slow.covariance)});
    RlsStep(fast, phi, y, p);
    EXPECT_EQ(one.covariance, one.covariance.transpose());  // exactly symmetric
  }
  EXPECT_LT(worst_step, 1e-12);
  EXPECT_LT(relative(fast.theta, slow.theta), 1e-9);
  EXPECT_LT(relative(fast.covariance, slow.covariance), 1e-9);
  EXPECT_EQ(fast.updates, slow.updates);
  std::printf("RlsStep against the textbook form: worst one-step relative difference %.2e; after 5 s: theta %.2e, P %.2e\n",
              worst_step, relative(fast.theta, slow.theta), relative(fast.covariance, slow.covariance));
}

// RlsStepPair runs two fits in the two lanes of SSE2 vectors: bit for bit two RlsSteps.
// Two parameter sets (shorter memories than the defaults, so that P reaches its cap), 20000 steps of random regressors: rich ones, and stretches of a constant
// regressor in which forgetting winds P up to the trace cap; and non-finite or
// overflowing targets in one lane or both, which each lane must skip on its own.
TEST(Rls, PairIsTwoSteps) {
  const RlsParams pa{.forgetting = 0.993};
  const RlsParams pb{.forgetting = 0.99, .initial_variance = 100.0, .residual_samples = 500};
  RlsFit a = InitialFit(pa), b = InitialFit(pb), a_ref = a, b_ref = b;
  std::uint64_t z = 11;
  const auto uniform = [&z] {
    z = z * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(z >> 11) * 0x1.0p-53 - 0.5;
  };
  const auto same = [](const RlsFit& x, const RlsFit& y) {
    return std::memcmp(x.theta.data(), y.theta.data(), sizeof(double) * 3) == 0 &&
           std::memcmp(x.covariance.data(), y.covariance.data(), sizeof(double) * 9) == 0 &&
           std::memcmp(&x.residual_var, &y.residual_var, sizeof(double)) == 0 && x.updates == y.updates;
  };
  int capped_a = 0, capped_b = 0, skipped_a = 0, skipped_b = 0;
  for (int n = 0; n < 20000; ++n) {
    const bool rich = (n / 2000) % 2 == 0;
    const Eigen::Vector3d phi_a = rich ? Eigen::Vector3d(uniform(), 3 * uniform(), 1.0) : Eigen::Vector3d(0, 0, 1);
    const Eigen::Vector3d phi_b = rich ? Eigen::Vector3d(1.0, uniform(), 0.1 * uniform()) : Eigen::Vector3d(1, 0, 0);
    double y_a = 5 * uniform() + 6 * phi_a(0), y_b = uniform() + phi_b(1);
    if (n % 97 == 0) y_a = std::numeric_limits<double>::quiet_NaN();
    if (n % 89 == 0) y_b = 1.7e308;  // overflows θ where the gain is large
    if (n % 83 == 0) y_b = -std::numeric_limits<double>::quiet_NaN();
    if (n % 1013 == 0) y_a = y_b = std::numeric_limits<double>::infinity();
    const long long ua = a_ref.updates, ub = b_ref.updates;
    RlsStep(a_ref, phi_a, y_a, pa);
    RlsStep(b_ref, phi_b, y_b, pb);
    RlsStepPair(a, phi_a, y_a, pa, b, phi_b, y_b, pb);
    ASSERT_TRUE(same(a, a_ref)) << "step " << n << ", lane a";
    ASSERT_TRUE(same(b, b_ref)) << "step " << n << ", lane b";
    skipped_a += a_ref.updates == ua, skipped_b += b_ref.updates == ub;
    capped_a += std::abs(a_ref.covariance.trace() - 3 * pa.initial_variance) < 1e-9 * pa.initial_variance;
    capped_b += std::abs(b_ref.covariance.trace() - 3 * pb.initial_variance) < 1e-9 * pb.initial_variance;
  }
  // Every path was taken: the cap in each lane, skips in each lane.
  EXPECT_GT(capped_a, 100);
  EXPECT_GT(capped_b, 100);
  EXPECT_GT(skipped_a, 100);
  EXPECT_GT(skipped_b, 100);
  std::printf("RlsStepPair = two RlsSteps over 20000 steps: capped %d / %d, skipped %d / %d\n", capped_a, capped_b,
              skipped_a, skipped_b);
}

TEST(Rls, RejectsBadParamsNamingThePath) {
  RlsParams p;
  p.forgetting = 1.5;
  try {
    RlsEstimator r(p);
    FAIL();
  } catch (const ParamError& e) {
    EXPECT_EQ(e.path(), "estimator.rls.forgetting");
  }
  p = RlsParams{};
  p.initial_variance = -1.0;
  try {
    RlsEstimator r(p, "rls");
    FAIL();
  } catch (const ParamError& e) {
    EXPECT_EQ(e.path(), "rls.initial_variance");
  }
}

}  // namespace
}  // namespace haptics
