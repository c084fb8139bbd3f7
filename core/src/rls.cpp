#include "haptics/rls.h"

#include <cmath>

#include "haptics/check.h"

namespace haptics {
namespace {

// True when every coefficient is finite: x·0 is ±0 for finite x and NaN for ±inf and
// NaN, and the sum keeps a NaN. One vectorized pass instead of a compare and branch
// per coefficient.
template <class Derived>
bool AllFinite(const Eigen::DenseBase<Derived>& m) {
  return (m.derived().array() * 0.0).sum() == 0.0;
}

}  // namespace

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
  // (RlsTest.StepMatchesTheTextbookForm).
  const Eigen::Matrix3d& P = fit.covariance;
  const Eigen::Vector3d pphi = P * phi;
  const double inv_denom = 1.0 / (p.forgetting + phi.dot(pphi));
  const double inv_forgetting = 1.0 / p.forgetting;
  const Eigen::Vector3d gain = pphi * inv_denom;
  const double error = y - phi.dot(fit.theta);
  Eigen::Matrix3d covariance;
  for (int i = 0; i < 3; ++i) {
    for (int j = i; j < 3; ++j) {
      covariance(i, j) = covariance(j, i) = (P(i, j) - gain(i) * pphi(j)) * inv_forgetting;
    }
  }
  const double cap = 3.0 * p.initial_variance;
  const double trace = covariance.trace();
  if (trace > cap) covariance *= cap / trace;
  const Eigen::Vector3d theta = fit.theta + gain * error;
  if (!AllFinite(theta) || !AllFinite(covariance) || !std::isfinite(error)) return;  // keep the last good fit
  fit.theta = theta;
  fit.covariance = covariance;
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
