#include "haptics/hunt_crossley.h"

#include <cmath>

#include "haptics/check.h"

namespace haptics {

void HuntCrossleyEstimatorParams::Validate(std::string_view path) const {
  rls.Validate(path);
  CheckRange(JoinPath(path, "min_force_ratio"), min_force_ratio, 1.0, 1e6);
}

HuntCrossleyEstimator::HuntCrossleyEstimator(const HuntCrossleyEstimatorParams& params, std::string_view path)
    : p_(params) {
  p_.Validate(path);
}

HuntCrossleyState HuntCrossleyEstimator::Initial() const {
  HuntCrossleyState s;
  s.fit = InitialFit(p_.rls);
  s.fit.theta(1) = 1.0;  // start from a linear spring
  return s;
}

RlsEstimate HuntCrossleyEstimator::Update(HuntCrossleyState& s, double x, double v, double force,
                                          double contact_force) const {
  const Regression r = Regressor(s, x, v, force, contact_force);
  if (r.usable) RlsStep(s.fit, r.phi, r.y, p_.rls);
  return Estimate(s, r);
}

HuntCrossleyEstimator::Regression HuntCrossleyEstimator::Regressor(HuntCrossleyState& s, double x, double v,
                                                                   double force, double contact_force) const {
  const bool contact = force > contact_force;
  if (contact && !s.in_contact) s.onset = x;  // contact onset: x0
  s.in_contact = contact;
  Regression r;
  r.p = x - s.onset;
  r.usable = contact && force > p_.min_force_ratio * contact_force && r.p > 0.0;
  if (r.usable) {
    r.phi = {1.0, std::log(r.p / p_.rls.position_scale), v / p_.rls.velocity_scale};
    r.y = std::log(force);
  }
  return r;
}

RlsEstimate HuntCrossleyEstimator::Estimate(HuntCrossleyState& s, const Regression& r) const {
  RlsEstimate e;
  if (r.usable) {
    const double f = std::exp(r.phi.dot(s.fit.theta));
    const double k = s.fit.theta(1) * f / r.p;
    Eigen::Vector3d g = k * r.phi;
    g(1) += f / r.p;
    e.k_sd = std::sqrt(std::max(0.0, RlsVariance(s.fit, g)));
    e.b = s.fit.theta(2) / p_.rls.velocity_scale * f;  // ∂F/∂ṗ
    e.ok = s.fit.updates > 0 && std::isfinite(k) && e.k_sd <= p_.rls.sd_ratio * std::abs(k);
    if (e.ok) s.k_held = k;
  }
  e.k = s.k_held;  // this sample's when identified, else the last identified
  return e;
}

}  // namespace haptics
