#include "haptics/smnn.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "haptics/check.h"
#include "smnn_kernel.h"

namespace haptics {
namespace {

constexpr double kNormFloor = 1e-12;  // floor of XᵀX, T_HᵀT_H and T_HᵀPT_H

}  // namespace

void SmnnParams::Validate(std::string_view path) const {
  CheckCount(JoinPath(path, "neurons"), neurons, 1, kMaxNeurons);
  CheckPositive(JoinPath(path, "alpha"), alpha, 1e6);
  CheckPositive(JoinPath(path, "sigma"), sigma, 1e3);
  CheckRange(JoinPath(path, "init_weight"), init_weight, 0.0, 100.0);
  CheckPositive(JoinPath(path, "law_dt"), law_dt, 1.0);
  CheckRange(JoinPath(path, "weight_bound"), weight_bound, 0.0, 1e6);
  CheckRange(JoinPath(path, "hidden_rate"), hidden_rate, 0.0, 1e3);
  CheckPositive(JoinPath(path, "forgetting"), forgetting, 1.0);
  CheckPositive(JoinPath(path, "metric_init"), metric_init, 1e12);
  CheckRange(JoinPath(path, "metric_trace_max"), metric_trace_max, 1.0, 1e12);
  CheckRange(JoinPath(path, "boundary_damping"), boundary_damping, 0.0, 1e6);
  CheckRange(JoinPath(path, "input.position_offset"), input.position_offset, -1.0, 1.0);
  CheckPositive(JoinPath(path, "input.position_scale"), input.position_scale, 1.0);
  CheckPositive(JoinPath(path, "input.velocity_scale"), input.velocity_scale, 100.0);
  CheckRange(JoinPath(path, "input.velocity_rate"), input.velocity_rate, 0.0, 1e6);
  CheckRange(JoinPath(path, "input.origin_force"), input.origin_force, 0.0, 1e3);
  CheckRange(JoinPath(path, "input.scale_force"), input.scale_force, 0.0, 1e3);
  CheckPositive(JoinPath(path, "input.scale_factor"), input.scale_factor, 1e3);
  CheckRange(JoinPath(path, "input.peak_scale_factor"), input.peak_scale_factor, 0.0, 1e3);
  CheckRange(JoinPath(path, "input.onset_tolerance"), input.onset_tolerance, 0.0, 1e3);
  CheckRange(JoinPath(path, "input.range_max"), input.range_max, 0.0, 1e3);
  CheckPositive(JoinPath(path, "confidence.sd_ratio"), confidence.sd_ratio, 1e3);
  CheckRange(JoinPath(path, "confidence.residual_samples"), confidence.residual_samples, 1.0, 1e9);
  CheckRange(JoinPath(path, "confidence.activity_samples"), confidence.activity_samples, 1.0, 1e9);
  CheckRange(JoinPath(path, "confidence.fit_ratio"), confidence.fit_ratio, 0.0, 1.0);
  CheckRange(JoinPath(path, "confidence.onset_ratio"), confidence.onset_ratio, 0.0, 1.0);
  CheckRange(JoinPath(path, "confidence.motion_min"), confidence.motion_min, 0.0, 1e3);
  CheckRange(JoinPath(path, "confidence.motion_samples"), confidence.motion_samples, 1.0, 1e9);
  if (const double n = confidence.slope_samples; n != 0.0 && !(n >= 3.0 && n <= 1e9)) {
    throw ParamError(JoinPath(path, "confidence.slope_samples"),
                     FormatNumber(n) + " is out of range: must be 0 (off) or a finite number in [3, 1e9]");
  }
  CheckRange(JoinPath(path, "confidence.slope_tolerance"), confidence.slope_tolerance, 0.0, 1e3);
  CheckRange(JoinPath(path, "confidence.slope_sd_ratio"), confidence.slope_sd_ratio, 0.0, 1e3);
  CheckRange(JoinPath(path, "confidence.curvature_tolerance"), confidence.curvature_tolerance, 0.0, 1e3);
  CheckRange(JoinPath(path, "dead_zone"), dead_zone, 0.0, 1.0);
  if (input.scale_force > 0.0 && input.origin_force > 0.0 && !(input.scale_force > input.origin_force)) {
    throw ParamError(JoinPath(path, "input.scale_force"), "must exceed input.origin_force (" +
                                                              FormatNumber(input.origin_force) + ")");
  }
}

SmnnParams IdentifyingSmnnParams() {
  SmnnParams p;  // n = 12, α = 2.8, σ = 0.015, initial weights in [−1, 1] (Table I)
  p.law_dt = 3e-3;
  p.metric = SmnnMetric::kInformation;
  p.hidden_rate = 0.0;
  p.forgetting = 0.9995;
  p.dead_zone = 0.003;
  p.confidence.sd_ratio = 0.1;
  p.confidence.activity_samples = 2000;
  p.confidence.fit_ratio = 0.006;
  p.confidence.onset_ratio = 0.01;
  p.confidence.motion_min = 0.01;
  p.confidence.motion_samples = 200;
  p.confidence.slope_samples = 20;
  p.confidence.curvature_tolerance = 0.1;
  p.metric_init = 300.0;
  p.metric_trace_max = 100.0;
  p.boundary_damping = 0.1;
  p.input.bias = true;
  p.input.velocity_scale = 0.05;
  p.input.velocity_rate = 300.0;
  p.input.match_observer = true;
  p.input.origin_force = 0.05;
  p.input.scale_force = 1.0;
  p.input.scale_factor = 8.0;
  p.input.peak_scale_factor = 0.4;
  p.input.onset_tolerance = 0.25;
  p.input.range_max = 3.0;
  return p;
}

double ConvergenceTimeBound(double s0, double alpha, double b_force_rate, int neurons, double b_slope, double b_w1,
                            double b_w2, double b_input_rate) {
  const double margin = alpha - b_force_rate - neurons * b_slope * b_w1 * b_w2 * b_input_rate;
  return margin > 0.0 ? std::abs(s0) / margin : std::numeric_limits<double>::infinity();
}

SmnnParams MemorizationSmnnParams() {
  SmnnParams p;  // α = 2.8, σ = 0.015, initial weights in [−1, 1] (Table I)
  p.neurons = 26;
  p.law_dt = 1e-3;
  p.hidden_slope = true;
  return p;
}

Smnn::Smnn() : kernels_(&detail::SelectSmnnKernels(SmnnIsa::kBaseline)) {}

Smnn::Smnn(const SmnnParams& params, std::string_view path, SmnnIsa isa)
    : p_(params), kernels_(&detail::SelectSmnnKernels(isa)) {
  p_.Validate(path);
  if (p_.confidence.slope_samples > 0.0) path_forgetting_ = 1.0 - 1.0 / p_.confidence.slope_samples;
}

SmnnIsa Smnn::isa() const {
  return kernels_ == &detail::SelectSmnnKernels(SmnnIsa::kBaseline) ? SmnnIsa::kBaseline : SmnnIsa::kAvx2;
}

SmnnState Smnn::Initial(std::uint64_t seed) const {
  // Uniform doubles from the top 53 bits of mt19937_64, whose output sequence the C++
  // standard fixes, so the initial weights are the same on every platform.
  std::mt19937_64 engine(seed);
  auto uniform = [&] {
    const double u = static_cast<double>(engine() >> 11) * 0x1.0p-53;  // [0, 1)
    return p_.init_weight * (2.0 * u - 1.0);
  };
  SmnnState s;
  s.seed = seed;
  s.w1.resize(p_.neurons, p_.inputs());
  s.w2.resize(p_.neurons);
  for (int i = 0; i < p_.neurons; ++i) {
    for (int j = 0; j < p_.inputs(); ++j) s.w1(i, j) = uniform();
  }
  for (int i = 0; i < p_.neurons; ++i) s.w2(i) = uniform();
  if (p_.metric == SmnnMetric::kInformation) {
    s.metric = MetricMatrix::Identity(p_.neurons, p_.neurons) * p_.metric_init;
  }
  return s;
}

SmnnEval Smnn::Evaluate(const SmnnState& s, double x, double v) const {
  SmnnEval e;
  const double scale = Scale(s);
  e.x = x;
  e.input.resize(p_.inputs());
  e.input(0) = (x - Origin(s)) / scale;
  const double velocity_scale = VelocityScale(s);
  e.input(1) = v / velocity_scale;
  if (p_.input.bias) e.input(2) = 1.0;
  const int n = p_.neurons;
  e.hidden.resize(n);
  e.slope_x.resize(n);
  const bool information = p_.metric == SmnnMetric::kInformation;
  const detail::ForwardSums sums = kernels_->forward(s, n, p_.input.bias, information, e);
  e.force = sums.force;
  if (information) e.stiffness_var = sums.gpg / (scale * scale);
  const double dx = sums.dx, dv = sums.dv;
  // (30) through the chain rule: ∂NNF/∂x = Σ w2_i (1 − τ_i²) w1_i0 / scale.
  e.stiffness = dx / scale;
  e.damping = dv / velocity_scale;
  e.damping_curvature = -2.0 * sums.dvv / (velocity_scale * velocity_scale);
  return e;
}

double Smnn::Learn(SmnnState& s, const SmnnEval& e, double target) const {
  const double S = e.force - target;  // (3)
  s.residual = S;
  s.target = target;
  if (Latch(s, e, target)) return S;
  s.target_peak = std::max(s.target_peak, std::abs(target));
  // Dead zone: inside it the map already fits within the data's accuracy; learning on
  // would only random-walk the weights along directions the data barely pins.
  if (std::abs(S) < p_.dead_zone * s.target_peak) {
    s.activity -= s.activity / p_.confidence.activity_samples;
    return S;
  }

  const double sign = S / (std::abs(S) + p_.sigma);  // (10)
  const double step = p_.alpha * sign * p_.law_dt;
  const double xx = std::max(e.input.squaredNorm(), kNormFloor);

  // New weights are computed aside and committed only if finite.
  HiddenVector w2 = s.w2;
  HiddenVector ph;  // P T_H (information metric)
  double q = 0.0;   // T_Hᵀ P T_H
  if (p_.metric == SmnnMetric::kEuclidean) {
    const double tt = std::max(e.hidden.squaredNorm(), kNormFloor);
    w2.noalias() -= (step / tt) * e.hidden;  // (7)
  } else {
    ph.resize(p_.neurons);
    kernels_->times(s, p_.neurons, e.hidden.data(), ph.data());
    q = std::max(e.hidden.dot(ph), kNormFloor);
    w2.noalias() -= (step / (q + p_.boundary_damping * (1.0 - std::abs(sign)))) * ph;  // (7')
  }
  const bool hidden_learns = p_.hidden_rate != 0.0;
  InputWeights w1;
  if (hidden_learns) {
    w1 = s.w1;
    const double rate = p_.hidden_rate * step / xx;
    if (p_.hidden_slope) {
      const HiddenVector slope = (1.0 - e.hidden.array().square()).matrix();
      w1.noalias() -= (rate * s.w2.cwiseProduct(slope)) * e.input.transpose();  // (6')
    } else {
      w1.noalias() -= (rate * s.w2) * e.input.transpose();  // (6)
    }
  }
  if (p_.weight_bound > 0.0) {
    // Projection onto (15)-(16): ‖W1_i‖ ≤ B_W1, |w2_i| ≤ B_W2.
    for (int i = 0; hidden_learns && i < p_.neurons; ++i) {
      const double norm = w1.row(i).norm();
      if (norm > p_.weight_bound) w1.row(i) *= p_.weight_bound / norm;
    }
    w2 = w2.cwiseMax(-p_.weight_bound).cwiseMin(p_.weight_bound);
  }
  const bool finite = std::isfinite(S) && w2.allFinite() && (!hidden_learns || w1.allFinite()) &&
                      (p_.metric == SmnnMetric::kEuclidean || ph.allFinite());
  if (!finite) {
    ++s.nonfinite_events;
    return std::isfinite(S) ? S : 0.0;
  }
  const double dk = (w2 - s.w2).dot(e.slope_x) / Scale(s);  // the change of (30) here
  s.w2 = w2;
  if (hidden_learns) s.w1 = w1;
  if (p_.metric == SmnnMetric::kInformation) {
    // RLS recursion of the metric, P ← (P − P T_H T_Hᵀ P / (λ + q)) / λ, in one pass;
    // forgetting paused while the new trace exceeds its bound (anti-windup).
    const int n = p_.neurons;
    const double lambda = p_.forgetting;
    if (p_.forgetting_mode == SmnnForgetting::kDirectional) {
      // P ← P − ε/(λ(1 + q)) (PT_H)(PT_H)ᵀ, ε = λ − (1 − λ)/q.
      const double epsilon = lambda - (1.0 - lambda) / q;
      const double c = epsilon / (lambda * (1.0 + q));
      HiddenVector cph = c * ph;
      kernels_->update(s, n, ph.data(), cph.data(), 1.0);
    } else {
      const HiddenVector gain = ph / (lambda + q);
      const double trace = s.metric.trace() - gain.dot(ph);
      const double forget = trace < p_.metric_trace_max * n * p_.metric_init ? 1.0 / lambda : 1.0;
      kernels_->update(s, n, gain.data(), ph.data(), forget);
    }
  }
  // σ_S²: the a-priori residual's recent variance, and the learning activity |Δk| =
  // |gᵀΔW2|/scale at the present point, for the stiffness confidence.
  s.residual_var += (S * S - s.residual_var) / p_.confidence.residual_samples;
  s.activity += (dk - s.activity) / p_.confidence.activity_samples;
  ++s.updates;
  return S;
}

void Smnn::Restart(SmnnState& s) const {
  SmnnState fresh = Initial(s.seed);
  fresh.updates = s.updates;
  fresh.nonfinite_events = s.nonfinite_events;
  fresh.restarts = s.restarts + 1;
  fresh.contact = s.contact;
  s = fresh;
}

void Smnn::RestartWithUnit(SmnnState& s, double scale) const {
  const double origin = s.origin;
  const bool origin_latched = s.origin_latched;
  Restart(s);
  s.origin = origin;
  s.origin_latched = origin_latched;
  s.scale = scale;
  s.scale_latched = true;
}

bool Smnn::Latch(SmnnState& s, const SmnnEval& e, double target) const {
  const InputScaling& in = p_.input;
  const bool contact = in.origin_force > 0.0 && target > in.origin_force;
  const bool onset = contact && !s.contact;
  s.contact = contact;
  if (in.origin_force > 0.0 && std::isfinite(e.x)) {
    // A contact that begins far from the latched origin: the surface moved, start over.
    // Not while the range guard waits (below): its restart keeps the depth the last press
    // reached, and this one would re-latch the unit at the next scale_force, which on a
    // heavily damped material (b·ẋ ≫ k·p at the onset, every onset deeper than the first
    // because it never releases) is again far too small, at every press. A surface that
    // did move is caught at the press after.
    if (onset && s.origin_latched && s.scale_latched && s.range_exceeded <= 0.0 && in.onset_tolerance > 0.0 &&
        std::abs(e.x - s.origin) > in.onset_tolerance * s.scale) {
      Restart(s);
    }
    if (!s.origin_latched) {
      if (!onset) return true;
      s.origin = e.x;
      s.origin_latched = true;
      return true;
    }
  }
  if (in.scale_force > 0.0) {
    const double extent = e.x - Origin(s);
    if (s.range_exceeded > 0.0 &&
        (onset || (extent <= s.range_exceeded / in.range_max && e.input(1) > 0.0))) {
      // The last press left the neurons' range (below) and the next one begins (its
      // onset, or the penetration rising again within 1/range_max of that press's
      // deepest): start it afresh with a unit that puts that depth range_max/2 units in.
      RestartWithUnit(s, 2.0 * s.range_exceeded / in.range_max);
    }
    const bool out_of_range = s.scale_latched && in.range_max > 0.0 && std::isfinite(extent) &&
                              (s.range_exceeded > 0.0 || extent > in.range_max * s.scale);
    if (out_of_range && s.unit_from_turn && target > in.scale_force && extent > 0.0) {
      // A unit from a light touch is provisional: a press that leaves its range with the
      // force above scale_force re-latches it the regular way (scale_factor × the
      // penetration here) and the network starts over, the origin kept. The turn may
      // have been the bounce of an impact at first contact, with the press going on
      // (sponge at 1 rad/s: a 0.1 mm unit from a 0.5 N bounce, then a 1.6 mm press, 16
      // units, out of range and unlearned for the 6 s of its first press).
      RestartWithUnit(s, in.scale_factor * extent);
      return true;
    }
    if (out_of_range) {
      // Out of the neurons' range: no learning until the next press, which restarts
      // with a unit fitted to this one (above). Restarting here, at the deepest point,
      // left a fresh network to extrapolate the whole release from the few samples near
      // the top; on a softening material its weights grew a thousandfold, P wound up to
      // its bound and the map never tracked again (4 of 10 seeds).
      s.range_exceeded = std::max(s.range_exceeded, extent);
      return true;
    }
    if (s.scale_latched && target > in.scale_force && extent <= 0.0) {
      // The force reached scale_force before the origin: the origin latched too deep (an
      // impact fast enough for the force observer's lag to matter, e.g. the bounce right
      // after a change of material). Start over from the next contact.
      Restart(s);
      return true;
    }
    if (!s.scale_latched) {
      // The unit: scale_factor × the penetration at scale_force, or, for a press that
      // turns back before reaching it (a small force), peak_scale_factor × the deepest
      // penetration of the first press, so the input range follows the force applied.
      const bool reached = target > in.scale_force;
      const bool turned = in.peak_scale_factor > 0.0 && e.input(1) <= 0.0 && target > 2.0 * in.origin_force;
      if ((reached || turned) && extent > 0.0 && std::isfinite(extent)) {
        s.scale = (reached ? in.scale_factor : in.peak_scale_factor) * extent;
        s.scale_latched = true;
        s.unit_from_turn = !reached;
      }
      return true;
    }
  }
  return false;
}

bool Smnn::SlopeAgrees(SmnnState& s, const SmnnEval& e, double v, bool in_contact) const {
  const SmnnConfidence& c = p_.confidence;
  if (c.slope_samples <= 0.0) return true;
  PathMoments& m = s.path;
  if (!in_contact) {
    m = PathMoments{};
    return true;
  }
  // Exponentially weighted means and centred moments (West's weighted update). The
  // samples are finite: the experiment commits only finite plant and observer states. A
  // non-finite one would make every comparison below false (the test silent) until the
  // contact ends and the path is cleared.
  const double lambda = path_forgetting_;
  m.weight = lambda * m.weight + 1.0;
  const double a = 1.0 / m.weight;
  const double dx = e.x - m.x, df = s.target - m.f, dv = v - m.v;
  m.x += a * dx;
  m.f += a * df;
  m.v += a * dv;
  const double b = 1.0 - a;
  m.xx = lambda * m.xx + b * dx * dx;
  m.xf = lambda * m.xf + b * dx * df;
  m.ff = lambda * m.ff + b * df * df;
  m.xv = lambda * m.xv + b * dx * dv;
  if (m.weight <= 2.0 || !(m.xx > 0.0)) return true;
  // Velocity curvature (header): for a material linear in ẋ the map's k is off by about
  // ∂²NNF/∂ẋ²·ẋ·dẋ/dx along the path, dẋ/dx = Σxv/Σxx; multiplied through by Σxx.
  if (c.curvature_tolerance > 0.0 &&
      std::abs(e.damping_curvature * v * m.xv) > c.curvature_tolerance * std::abs(e.stiffness) * m.xx) {
    return false;
  }
  // The data's slope, k_data = Σxf/Σxx (dF̂s/dx along the recent path, least squares),
  // known when its variance, residual/((w − 2)·Σxx) with residual = Σff − k_data·Σxf, is
  // below (slope_sd_ratio·k_data)²; the map's slope along the same path is ∂NNF/∂x +
  // ∂NNF/∂ẋ·Σxv/Σxx (the velocity term from the regression of ẋ on x), and the two agree
  // within slope_tolerance × the smaller of |k| and |k_data| (a share of the map's own k
  // would give a map above the data the larger slack). Both tests are multiplied
  // through by Σxx > 0 (no division on the real-time path).
  const double sd2 = c.slope_sd_ratio * c.slope_sd_ratio;
  const bool data_known = m.ff * m.xx - m.xf * m.xf < sd2 * (m.weight - 2.0) * m.xf * m.xf;
  if (!data_known) return true;
  return std::abs(m.xf - e.stiffness * m.xx - e.damping * m.xv) <=
         c.slope_tolerance * std::min(std::abs(e.stiffness) * m.xx, std::abs(m.xf));
}

StiffnessEstimate Smnn::Identify(SmnnState& s, const SmnnEval& e, bool in_contact) const {
  StiffnessEstimate out;
  // Two parts: the statistical spread σ_S²·gᵀPg, and how far learning has moved k here
  // over the recent averaging window (a map still being learned is not identified).
  const double moved = std::abs(s.activity) * p_.confidence.activity_samples;
  out.sd = std::sqrt(std::max(0.0, s.residual_var * e.stiffness_var) + moved * moved);
  const bool learning = s.updates > 0 && (p_.input.origin_force <= 0.0 || s.origin_latched) &&
                        (p_.input.scale_force <= 0.0 || s.scale_latched);
  // Without the information metric the network has no measure of its own confidence
  // (k_sd = 0): it claims every contact sample, and the scorer shows what that is worth.
  const bool confident = p_.metric == SmnnMetric::kEuclidean || out.sd <= p_.confidence.sd_ratio * std::abs(e.stiffness);
  const bool fits = p_.confidence.fit_ratio <= 0.0 || std::abs(s.residual) <= p_.confidence.fit_ratio * s.target_peak;
  const double v = e.input(1) * VelocityScale(s);  // ẋ [m/s]
  // Passive: k > 0, and the map's elastic force NNF − ∂NNF/∂ẋ·ẋ does not pull (header).
  const bool passive = p_.metric == SmnnMetric::kEuclidean || (e.stiffness > 0.0 && e.force - e.damping * v >= 0.0);
  const bool past_onset = s.target >= p_.confidence.onset_ratio * s.target_peak;
  // Information about ∂f/∂x comes only from a contact that moves: a held force fits the
  // map at one point whatever its slope there, and σ_S² and the activity decay while it
  // is held, so without this a step's plateau would be claimed at whatever k the impact left.
  const double rate = std::abs(v) / Scale(s);  // |ẋ|/scale
  if (std::isfinite(rate)) s.motion += (rate - s.motion) / p_.confidence.motion_samples;
  const bool moving = p_.metric == SmnnMetric::kEuclidean || p_.confidence.motion_min <= 0.0 ||
                      s.motion >= p_.confidence.motion_min;
  const bool slope_agrees = p_.metric == SmnnMetric::kEuclidean || SlopeAgrees(s, e, v, in_contact);
  out.ok = in_contact && learning && std::isfinite(e.stiffness) && confident && fits && passive && past_onset &&
           moving && slope_agrees;
  if (out.ok) {
    s.k_held = e.stiffness;
    s.identified = true;
  }
  out.k = out.ok ? e.stiffness : s.k_held;
  return out;
}

}  // namespace haptics
