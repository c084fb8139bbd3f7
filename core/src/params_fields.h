// The JSON keys of every Params struct, one line each, shared by the loader
// (ObjectReader) and the writer (ObjectWriter) so that Load(ToJson(x)) == x holds by
// construction. Private to the I/O library (config.cpp, model_file.cpp). Ranges live
// in each Params' Validate unless the struct has none. A new field is one line here.
//
// The templates are in namespace haptics (not anonymous), where ObjectReader::Nested
// and ObjectWriter::Nested find them by argument-dependent lookup.
#pragma once

#include <concepts>
#include <string>
#include <type_traits>

#include "haptics/experiment.h"
#include "haptics/json_reader.h"

namespace haptics {

template <class T, class U>
concept Is = std::same_as<std::remove_const_t<T>, U>;

template <class Io>
void Fields(Io& io, Is<MotorParams> auto& p) {
  io.Number("mass", p.mass);
  io.Number("mass_nominal", p.mass_nominal);
  io.Number("kt", p.kt);
  io.Number("kt_nominal", p.kt_nominal);
  io.Number("viscous", p.viscous);
  io.Number("coulomb", p.coulomb);
  io.Number("coulomb_velocity", p.coulomb_velocity);
  io.Integer("substeps", p.substeps, 1, 100);
}

template <class Io>
void Fields(Io& io, Is<ObserverGains> auto& g) {
  io.Number("gd", g.gd);
  io.Number("gob", g.gob);
  io.Number("viscous", g.viscous);
  io.Number("coulomb", g.coulomb);
}

template <class Io>
void Fields(Io& io, Is<ControllerParams> auto& c) {
  io.Number("kp", c.kp);
  io.Number("kv", c.kv);
  io.Number("kf", c.kf);
}

template <class Io>
void Fields(Io& io, Is<SinusoidProfile> auto& p) {
  io.Number("amplitude", p.amplitude);
  io.Number("omega", p.omega);
  io.Number("phase", p.phase);
  io.Number("offset", p.offset);
}
template <class Io>
void Fields(Io& io, Is<RampProfile> auto& p) {
  io.Number("rate", p.rate);
  io.Number("max", p.max);
}
template <class Io>
void Fields(Io& io, Is<StepProfile> auto& p) {
  io.Number("level", p.level);
  io.Number("at", p.at);
}
template <class Io>
void Fields(Io& io, Is<ChirpProfile> auto& p) {
  io.Number("amplitude", p.amplitude);
  io.Number("offset", p.offset);
  io.Number("f0", p.f0);
  io.Number("f1", p.f1);
  io.Number("duration", p.duration);
}
template <class Io>
void Fields(Io& io, Is<TableProfile> auto& p) {
  io.Pairs("points", p.points);
}
template <class Io>
void Fields(Io& io, Is<LiveProfile> auto& p) {
  io.Number("initial", p.initial);
}

template <class Io>
void Fields(Io& io, Is<HandParams> auto& h) {
  io.Number("damping", h.damping);
  io.Number("stiffness", h.stiffness);
}

template <class Io>
void Fields(Io& io, Is<KelvinVoigtParams> auto& p) {
  io.Number("k", p.k);
  io.Number("b", p.b);
}
template <class Io>
void Fields(Io& io, Is<HuntCrossleyParams> auto& p) {
  io.Number("k", p.k);
  io.Number("lambda", p.lambda);
  io.Number("n", p.n);
}
template <class Io>
void Fields(Io& io, Is<PiecewiseParams> auto& p) {
  io.Pairs("points", p.points);
  io.Number("damping", p.damping);
}

template <class Io>
void Fields(Io& io, Is<InputScaling> auto& in) {
  io.Number("position_offset", in.position_offset);
  io.Number("position_scale", in.position_scale);
  io.Number("velocity_scale", in.velocity_scale);
  io.Number("velocity_rate", in.velocity_rate);
  io.Bool("bias", in.bias);
  io.Number("origin_force", in.origin_force);
  io.Number("scale_force", in.scale_force);
  io.Number("scale_factor", in.scale_factor);
  io.Number("peak_scale_factor", in.peak_scale_factor);
  io.Number("onset_tolerance", in.onset_tolerance);
  io.Number("range_max", in.range_max);
  io.Bool("match_observer", in.match_observer);
}

template <class Io>
void Fields(Io& io, Is<SmnnConfidence> auto& c) {
  io.Number("sd_ratio", c.sd_ratio);
  io.Number("residual_samples", c.residual_samples);
  io.Number("activity_samples", c.activity_samples);
  io.Number("fit_ratio", c.fit_ratio);
  io.Number("onset_ratio", c.onset_ratio);
  io.Number("motion_min", c.motion_min);
  io.Number("motion_samples", c.motion_samples);
  io.Number("slope_samples", c.slope_samples);
  io.Number("slope_tolerance", c.slope_tolerance);
  io.Number("slope_sd_ratio", c.slope_sd_ratio);
  io.Number("curvature_tolerance", c.curvature_tolerance);
}

template <class Io>
void Fields(Io& io, Is<SmnnParams> auto& p) {
  io.Integer("neurons", p.neurons, 1, kMaxNeurons);
  io.Number("alpha", p.alpha);
  io.Number("sigma", p.sigma);
  io.Number("init_weight", p.init_weight);
  io.Number("law_dt", p.law_dt);
  io.Number("weight_bound", p.weight_bound);
  io.Enum("metric", p.metric, {{"euclidean", SmnnMetric::kEuclidean}, {"information", SmnnMetric::kInformation}});
  io.Number("hidden_rate", p.hidden_rate);
  io.Bool("hidden_slope", p.hidden_slope);
  io.Number("forgetting", p.forgetting);
  io.Number("metric_init", p.metric_init);
  io.Number("metric_trace_max", p.metric_trace_max);
  io.Number("boundary_damping", p.boundary_damping);
  io.Enum("forgetting_mode", p.forgetting_mode,
          {{"exponential", SmnnForgetting::kExponential}, {"directional", SmnnForgetting::kDirectional}});
  io.Number("dead_zone", p.dead_zone);
  io.Nested("confidence", p.confidence);
  io.Nested("input", p.input);
}

template <class Io>
void Fields(Io& io, Is<RlsParams> auto& p) {
  io.Number("forgetting", p.forgetting);
  io.Number("initial_variance", p.initial_variance);
  io.Number("position_scale", p.position_scale);
  io.Number("velocity_scale", p.velocity_scale);
  io.Number("sd_ratio", p.sd_ratio);
  io.Number("residual_samples", p.residual_samples);
}

template <class Io>
void Fields(Io& io, Is<HuntCrossleyEstimatorParams> auto& p) {
  Fields(io, p.rls);
  io.Number("min_force_ratio", p.min_force_ratio);
}

// The online use of the network: `learn` sits beside its params in estimator.smnn.
template <class Io>
void LearnField(Io& io, auto& learn) {
  io.Enum("learn", learn, {{"always", LearnWhen::kAlways}, {"contact", LearnWhen::kContact}});
}

template <class Io>
void Fields(Io& io, Is<EstimatorParams> auto& e) {
  io.Number("contact_force", e.contact_force);
  io.Nested("smnn", e.smnn, [&](auto& smnn) { LearnField(smnn, e.smnn_learn); });
  io.Nested("rls", e.rls);
  io.Nested("hc", e.hc);
}

//! Reads `T` from the object `j` at `path`, rejecting unknown keys; missing keys keep `base`'s values.
template <class T>
T ReadFields(const nlohmann::json& j, const std::string& path, T base = T{}) {
  ObjectReader r(j, path);
  Fields(r, base);
  r.RejectUnknown();
  return base;
}

//! Writes `T` as the object ReadFields<T> reads.
template <class T>
nlohmann::json WriteFields(const T& value) {
  ObjectWriter w;
  Fields(w, value);
  return w.Take();
}

}  // namespace haptics
