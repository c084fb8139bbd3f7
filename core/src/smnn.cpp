#include "haptics/smnn.h"

#include <cmath>
#include <random>

#include "haptics/check.h"

namespace haptics {
namespace {

constexpr double kNormFloor = 1e-12;  // floor of XᵀX and T_HᵀT_H

bool AllFinite(const SmnnState& s) { return s.w1.allFinite() && s.w2.allFinite(); }

}  // namespace

void SmnnParams::Validate(std::string_view path) const {
  CheckCount(JoinPath(path, "neurons"), neurons, 1, kMaxNeurons);
  CheckPositive(JoinPath(path, "alpha"), alpha, 1e6);
  CheckPositive(JoinPath(path, "sigma"), sigma, 1e3);
  CheckRange(JoinPath(path, "init_weight"), init_weight, 0.0, 100.0);
  CheckPositive(JoinPath(path, "law_dt"), law_dt, 1.0);
  CheckRange(JoinPath(path, "weight_bound"), weight_bound, 0.0, 1e6);
  CheckRange(JoinPath(path, "input.position_offset"), input.position_offset, -1.0, 1.0);
  CheckPositive(JoinPath(path, "input.position_scale"), input.position_scale, 1.0);
  CheckPositive(JoinPath(path, "input.velocity_scale"), input.velocity_scale, 100.0);
}

Smnn::Smnn(const SmnnParams& params, std::string_view path) : p_(params) { p_.Validate(path); }

SmnnState Smnn::Initial(std::uint64_t seed) const {
  // Uniform doubles from the top 53 bits of mt19937_64, whose output sequence the C++
  // standard fixes, so the initial weights are the same on every platform.
  std::mt19937_64 engine(seed);
  auto uniform = [&] {
    const double u = static_cast<double>(engine() >> 11) * 0x1.0p-53;  // [0, 1)
    return p_.init_weight * (2.0 * u - 1.0);
  };
  SmnnState s;
  s.w1.resize(p_.neurons, p_.inputs());
  s.w2.resize(p_.neurons);
  for (int i = 0; i < p_.neurons; ++i) {
    for (int j = 0; j < p_.inputs(); ++j) s.w1(i, j) = uniform();
  }
  for (int i = 0; i < p_.neurons; ++i) s.w2(i) = uniform();
  return s;
}

SmnnEval Smnn::Evaluate(const SmnnState& s, double x, double v) const {
  SmnnEval e;
  e.input.resize(p_.inputs());
  e.input(0) = (x - p_.input.position_offset) / p_.input.position_scale;
  e.input(1) = v / p_.input.velocity_scale;
  if (p_.input.bias) e.input(2) = 1.0;
  e.hidden = (s.w1 * e.input).array().tanh().matrix();  // (8)
  e.force = s.w2.dot(e.hidden);                           // (9)
  // (30) through the chain rule: ∂NNF/∂x = Σ w2_i (1 − τ_i²) w1_i0 / position_scale.
  const HiddenVector gain = s.w2.cwiseProduct((1.0 - e.hidden.array().square()).matrix());
  e.stiffness = gain.dot(s.w1.col(0)) / p_.input.position_scale;
  e.damping = gain.dot(s.w1.col(1)) / p_.input.velocity_scale;
  return e;
}

double Smnn::Learn(SmnnState& s, const SmnnEval& e, double target) const {
  const double S = e.force - target;             // (3)
  const double sign = S / (std::abs(S) + p_.sigma);  // (10)
  const double step = p_.alpha * sign * p_.law_dt;
  const double xx = std::max(e.input.squaredNorm(), kNormFloor);
  const double tt = std::max(e.hidden.squaredNorm(), kNormFloor);

  SmnnState next = s;
  next.w1.noalias() -= (step / xx) * s.w2 * e.input.transpose();  // (6)
  next.w2.noalias() -= (step / tt) * e.hidden;                    // (7)
  if (p_.weight_bound > 0.0) {
    // Projection onto (15)-(16): ‖W1_i‖ ≤ B_W1, |w2_i| ≤ B_W2.
    for (int i = 0; i < p_.neurons; ++i) {
      const double norm = next.w1.row(i).norm();
      if (norm > p_.weight_bound) next.w1.row(i) *= p_.weight_bound / norm;
    }
    next.w2 = next.w2.cwiseMax(-p_.weight_bound).cwiseMin(p_.weight_bound);
  }
  if (!std::isfinite(S) || !AllFinite(next)) {
    ++s.nonfinite_events;
    return std::isfinite(S) ? S : 0.0;
  }
  next.updates = s.updates + 1;
  s = next;
  return S;
}

}  // namespace haptics
