#include "haptics/rls.h"

#include <cmath>

#include "haptics/check.h"

namespace haptics {
void RlsParams::Validate(std::string_view path) const {
  CheckRange(JoinPath(path, "forgetting"), forgetting, 0.9, 1.0);
  CheckPositive(JoinPath(path, "initial_variance"), initial_variance, 1e12);
  CheckPositive(JoinPath(path, "position_scale"), position_scale, 1.0);
  CheckPositive(JoinPath(path, "velocity_scale"), velocity_scale, 100.0);
  CheckPositive(JoinPath(path, "sd_ratio"), sd_ratio, 1e3);
  CheckRange(JoinPath(path, "residual_samples"), residual_samples, 1.0, 1e9);
}

RlsFit InitialFit(const RlsParams& p) {
  RlsFit fit;
  fit.covariance = p.initial_variance * Eigen::Matrix3d::Identity();
  return fit;
}

void RlsStep(RlsFit& fit, const Eigen::Vector3d& phi, double y, const RlsParams& p) {
  // P is symmetric: only its upper triangle is computed, then mirrored, so P stays exactly
  // symmetric (no 0.5 (P + Pᵀ) pass) and the step costs 6 entries instead of 9. Two
  // reciprocals replace 12 divisions. Against the textbook form (K = Pφ/(λ + φᵀPφ),
  // P ← (P − KφᵀP)/λ, then symmetrized) this moves θ and P by rounding only
  // (RlsTest.StepMatchesTheTextbookForm). Written out in scalars, each sum in the order
  // Eigen took it (so the bits are those of the Eigen form before: the dot products left
  // to right; P φ's first two rows as one packet, left to right, its last row right to
  // left), in fewer instructions.
  const Eigen::Matrix3d& P = fit.covariance;
  const double f0 = phi(0), f1 = phi(1), f2 = phi(2);
  const double pphi[3] = {(P(0, 0) * f0 + P(0, 1) * f1) + P(0, 2) * f2, (P(1, 0) * f0 + P(1, 1) * f1) + P(1, 2) * f2,
                          P(2, 0) * f0 + (P(2, 1) * f1 + P(2, 2) * f2)};
  const double inv_denom = 1.0 / (p.forgetting + ((f0 * pphi[0] + f1 * pphi[1]) + f2 * pphi[2]));
  const double inv_forgetting = 1.0 / p.forgetting;
  const double gain[3] = {pphi[0] * inv_denom, pphi[1] * inv_denom, pphi[2] * inv_denom};
  const double error = y - ((f0 * fit.theta(0) + f1 * fit.theta(1)) + f2 * fit.theta(2));
  double c00 = (P(0, 0) - gain[0] * pphi[0]) * inv_forgetting, c01 = (P(0, 1) - gain[0] * pphi[1]) * inv_forgetting,
         c02 = (P(0, 2) - gain[0] * pphi[2]) * inv_forgetting, c11 = (P(1, 1) - gain[1] * pphi[1]) * inv_forgetting,
         c12 = (P(1, 2) - gain[1] * pphi[2]) * inv_forgetting, c22 = (P(2, 2) - gain[2] * pphi[2]) * inv_forgetting;
  const double cap = 3.0 * p.initial_variance;
  const double trace = c00 + (c11 + c22);  // Eigen's order, as for P φ's last row
  if (trace > cap) {
    const double shrink = cap / trace;
    c00 *= shrink, c01 *= shrink, c02 *= shrink, c11 *= shrink, c12 *= shrink, c22 *= shrink;
  }
  const double t0 = fit.theta(0) + gain[0] * error, t1 = fit.theta(1) + gain[1] * error,
               t2 = fit.theta(2) + gain[2] * error;
  // Finite when every value is: x·0 is ±0 for finite x, NaN for ±inf and NaN. Keep the
  // last good fit otherwise.
  const double zero = (t0 * 0.0 + t1 * 0.0 + t2 * 0.0) + (c00 * 0.0 + c01 * 0.0 + c02 * 0.0) +
                      (c11 * 0.0 + c12 * 0.0 + c22 * 0.0) + error * 0.0;
  if (zero != 0.0) return;
  fit.theta = {t0, t1, t2};
  fit.covariance << c00, c01, c02, c01, c11, c12, c02, c12, c22;
  fit.residual_var += (error * error - fit.residual_var) / p.residual_samples;
  ++fit.updates;
}

double RlsVariance(const RlsFit& fit, const Eigen::Vector3d& g) {
  return fit.residual_var * g.dot(fit.covariance * g);
}

RlsEstimator::RlsEstimator(const RlsParams& params, std::string_view path) : p_(params) { p_.Validate(path); }

RlsState RlsEstimator::Initial() const {
  RlsState s;
  s.fit = InitialFit(p_);
  return s;
}

void RlsEstimator::Update(RlsState& s, double x, double v, double force, bool in_contact) const {
  if (!in_contact) {
    s.in_contact = false;
    return;
  }
  if (!s.in_contact) {
    // New contact: re-centre the position regressor. The intercept absorbs the
    // shift, so carry the estimate over: c' ← c' + k' (x_ref,new − x_ref,old)/x_scale.
    s.fit.theta(2) += s.fit.theta(0) * (x - s.contact_reference) / p_.position_scale;
    s.contact_reference = x;
    s.in_contact = true;
  }
  const Eigen::Vector3d phi((x - s.contact_reference) / p_.position_scale, v / p_.velocity_scale, 1.0);
  RlsStep(s.fit, phi, force, p_);
}

RlsEstimate RlsEstimator::Estimate(RlsState& s) const {
  RlsEstimate e;
  const double k = s.fit.theta(0) / p_.position_scale;
  e.b = s.fit.theta(1) / p_.velocity_scale;
  // RlsVariance with g = e_x: σ² P₀₀ (the product with a unit vector is exact).
  e.k_sd = std::sqrt(std::max(0.0, s.fit.residual_var * s.fit.covariance(0, 0))) / p_.position_scale;
  e.ok = s.in_contact && s.fit.updates > 0 && std::isfinite(k) && e.k_sd <= p_.sd_ratio * std::abs(k);
  if (e.ok) s.k_held = k;
  e.k = e.ok ? k : s.k_held;
  return e;
}

}  // namespace haptics
