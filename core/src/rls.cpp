#include "haptics/rls.h"

#include <emmintrin.h>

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

void RlsStepPair(RlsFit& a, const Eigen::Vector3d& phi_a, double y_a, const RlsParams& pa, RlsFit& b,
                 const Eigen::Vector3d& phi_b, double y_b, const RlsParams& pb) {
  // RlsStep above, line for line, on __m128d (lane 0: a, lane 1: b). SSE2 is baseline
  // x86-64 and rounds each lane as the scalar instruction does; the compiler cannot
  // contract a multiply and an add of intrinsics here (no FMA in the baseline build).
  const auto pair = [](double x, double y) { return _mm_set_pd(y, x); };
  const Eigen::Matrix3d& A = a.covariance;
  const Eigen::Matrix3d& B = b.covariance;
  const __m128d f0 = pair(phi_a(0), phi_b(0)), f1 = pair(phi_a(1), phi_b(1)), f2 = pair(phi_a(2), phi_b(2));
  const __m128d p00 = pair(A(0, 0), B(0, 0)), p01 = pair(A(0, 1), B(0, 1)), p02 = pair(A(0, 2), B(0, 2)),
                p10 = pair(A(1, 0), B(1, 0)), p11 = pair(A(1, 1), B(1, 1)), p12 = pair(A(1, 2), B(1, 2)),
                p20 = pair(A(2, 0), B(2, 0)), p21 = pair(A(2, 1), B(2, 1)), p22 = pair(A(2, 2), B(2, 2));
  const auto add = _mm_add_pd;
  const auto sub = _mm_sub_pd;
  const auto mul = _mm_mul_pd;
  const __m128d pphi0 = add(add(mul(p00, f0), mul(p01, f1)), mul(p02, f2));
  const __m128d pphi1 = add(add(mul(p10, f0), mul(p11, f1)), mul(p12, f2));
  const __m128d pphi2 = add(mul(p20, f0), add(mul(p21, f1), mul(p22, f2)));
  const __m128d forgetting = pair(pa.forgetting, pb.forgetting);
  const __m128d one = _mm_set1_pd(1.0);
  const __m128d inv_denom =
      _mm_div_pd(one, add(forgetting, add(add(mul(f0, pphi0), mul(f1, pphi1)), mul(f2, pphi2))));
  const __m128d inv_forgetting = _mm_div_pd(one, forgetting);
  const __m128d g0 = mul(pphi0, inv_denom), g1 = mul(pphi1, inv_denom), g2 = mul(pphi2, inv_denom);
  const __m128d th0 = pair(a.theta(0), b.theta(0)), th1 = pair(a.theta(1), b.theta(1)),
                th2 = pair(a.theta(2), b.theta(2));
  const __m128d error = sub(pair(y_a, y_b), add(add(mul(f0, th0), mul(f1, th1)), mul(f2, th2)));
  __m128d c00 = mul(sub(p00, mul(g0, pphi0)), inv_forgetting), c01 = mul(sub(p01, mul(g0, pphi1)), inv_forgetting),
          c02 = mul(sub(p02, mul(g0, pphi2)), inv_forgetting), c11 = mul(sub(p11, mul(g1, pphi1)), inv_forgetting),
          c12 = mul(sub(p12, mul(g1, pphi2)), inv_forgetting), c22 = mul(sub(p22, mul(g2, pphi2)), inv_forgetting);
  const __m128d cap = mul(_mm_set1_pd(3.0), pair(pa.initial_variance, pb.initial_variance));
  const __m128d trace = add(c00, add(c11, c22));
  // RlsStep's `if (trace > cap)` per lane: the factor is cap/trace where the trace is
  // over the cap and exactly 1 elsewhere (x·1 = x for every x, signed zeros included).
  const __m128d over = _mm_cmpgt_pd(trace, cap);
  const __m128d shrink = _mm_or_pd(_mm_and_pd(over, _mm_div_pd(cap, trace)), _mm_andnot_pd(over, one));
  c00 = mul(c00, shrink), c01 = mul(c01, shrink), c02 = mul(c02, shrink), c11 = mul(c11, shrink),
  c12 = mul(c12, shrink), c22 = mul(c22, shrink);
  const __m128d t0 = add(th0, mul(g0, error)), t1 = add(th1, mul(g1, error)), t2 = add(th2, mul(g2, error));
  // RlsStep's finiteness test: x·0 is ±0 for finite x and NaN for ±inf and NaN, and a sum
  // with a NaN term is NaN in any order, so each lane keeps or skips exactly as there.
  const __m128d zero = _mm_setzero_pd();
  __m128d z = add(add(mul(t0, zero), mul(t1, zero)), mul(t2, zero));
  z = add(z, add(add(mul(c00, zero), mul(c01, zero)), mul(c02, zero)));
  z = add(z, add(add(mul(c11, zero), mul(c12, zero)), mul(c22, zero)));
  z = add(z, mul(error, zero));
  const int finite = _mm_movemask_pd(_mm_cmpeq_pd(z, zero));
  const auto commit = [&](RlsFit& fit, int lane, const RlsParams& p) {
    const auto at = [lane](__m128d v) { return lane == 0 ? _mm_cvtsd_f64(v) : _mm_cvtsd_f64(_mm_unpackhi_pd(v, v)); };
    const double e = at(error), s01 = at(c01), s02 = at(c02), s12 = at(c12);
    fit.theta = {at(t0), at(t1), at(t2)};
    fit.covariance << at(c00), s01, s02, s01, at(c11), s12, s02, s12, at(c22);
    fit.residual_var += (e * e - fit.residual_var) / p.residual_samples;
    ++fit.updates;
  };
  if (finite & 1) commit(a, 0, pa);
  if (finite & 2) commit(b, 1, pb);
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
  Eigen::Vector3d phi;
  if (Regressor(s, x, v, in_contact, phi)) RlsStep(s.fit, phi, force, p_);
}

bool RlsEstimator::Regressor(RlsState& s, double x, double v, bool in_contact, Eigen::Vector3d& phi) const {
  if (!in_contact) {
    s.in_contact = false;
    return false;
  }
  if (!s.in_contact) {
    // New contact: re-centre the position regressor. The intercept absorbs the
    // shift, so carry the estimate over: c' ← c' + k' (x_ref,new − x_ref,old)/x_scale.
    s.fit.theta(2) += s.fit.theta(0) * (x - s.contact_reference) / p_.position_scale;
    s.contact_reference = x;
    s.in_contact = true;
  }
  phi = {(x - s.contact_reference) / p_.position_scale, v / p_.velocity_scale, 1.0};
  return true;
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
