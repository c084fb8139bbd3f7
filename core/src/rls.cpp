#include "haptics/rls.h"

#include "haptics/check.h"

namespace haptics {

void RlsParams::Validate(std::string_view path) const {
  CheckRange(JoinPath(path, "forgetting"), forgetting, 0.9, 1.0);
  CheckPositive(JoinPath(path, "initial_variance"), initial_variance, 1e12);
  CheckPositive(JoinPath(path, "position_scale"), position_scale, 1.0);
  CheckPositive(JoinPath(path, "velocity_scale"), velocity_scale, 100.0);
}

RlsEstimator::RlsEstimator(const RlsParams& params, std::string_view path) : p_(params) { p_.Validate(path); }

RlsState RlsEstimator::Initial() const {
  RlsState s;
  s.covariance = p_.initial_variance * Eigen::Matrix3d::Identity();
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
    s.theta(2) += s.theta(0) * (x - s.contact_reference) / p_.position_scale;
    s.contact_reference = x;
    s.in_contact = true;
  }
  const Eigen::Vector3d phi((x - s.contact_reference) / p_.position_scale, v / p_.velocity_scale, 1.0);
  const Eigen::Vector3d pphi = s.covariance * phi;
  const double denom = p_.forgetting + phi.dot(pphi);
  const Eigen::Vector3d gain = pphi / denom;
  const double error = force - phi.dot(s.theta);
  Eigen::Matrix3d covariance = (s.covariance - gain * pphi.transpose()) / p_.forgetting;
  covariance = 0.5 * (covariance + covariance.transpose());  // keep P symmetric under rounding
  const double cap = 3.0 * p_.initial_variance;
  if (covariance.trace() > cap) covariance *= cap / covariance.trace();
  const Eigen::Vector3d theta = s.theta + gain * error;
  if (!theta.allFinite() || !covariance.allFinite()) return;  // keep the last good estimate
  s.theta = theta;
  s.covariance = covariance;
}

RlsEstimate RlsEstimator::Estimate(const RlsState& s) const {
  return {s.theta(0) / p_.position_scale, s.theta(1) / p_.velocity_scale};
}

}  // namespace haptics
