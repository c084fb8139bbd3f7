#include "haptics/config.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "haptics/check.h"
#include "haptics/memorize.h"

namespace haptics {
namespace {

using nlohmann::json;

std::string TypeName(const json& j) {
  if (j.is_number()) return "number";
  return j.type_name();
}

// Reads the keys of one JSON object, each optional, and rejects any key it was not
// asked for. Each accessor names the full path in its error.
class ObjectReader {
 public:
  ObjectReader(const json& j, std::string path) : j_(j), path_(std::move(path)) {
    if (!j_.is_object()) throw ParamError(path_, "expected an object, got " + TypeName(j_));
  }

  const std::string& path() const { return path_; }
  std::string At(std::string_view key) const { return JoinPath(path_, key); }
  bool Has(std::string_view key) {
    known_.insert(std::string(key));
    return j_.contains(key);
  }

  void Number(std::string_view key, double& out) {
    if (!Has(key)) return;
    const json& v = j_.at(std::string(key));
    if (!v.is_number()) throw ParamError(At(key), "expected a number, got " + TypeName(v));
    out = v.get<double>();
  }
  template <class Int>
  void Integer(std::string_view key, Int& out, long long lo, long long hi) {
    if (!Has(key)) return;
    const json& v = j_.at(std::string(key));
    // A float counts when it is integral; the range check comes first, since casting
    // an out-of-range double (1e30) to long long is undefined behaviour.
    const bool integral_float = v.is_number_float() && std::abs(v.get<double>()) < 0x1p62 &&
                                v.get<double>() == std::trunc(v.get<double>());
    if (!v.is_number_integer() && !integral_float) {
      throw ParamError(At(key), "expected an integer, got " + (v.is_number() ? v.dump() : TypeName(v)));
    }
    const long long value = v.is_number_unsigned() ? static_cast<long long>(std::min<unsigned long long>(
                                                         v.get<unsigned long long>(), 1ULL << 62))
                                                   : v.get<long long>();
    CheckCount(At(key), value, lo, hi);
    out = static_cast<Int>(value);
  }
  void Bool(std::string_view key, bool& out) {
    if (!Has(key)) return;
    const json& v = j_.at(std::string(key));
    if (!v.is_boolean()) throw ParamError(At(key), "expected true or false, got " + TypeName(v));
    out = v.get<bool>();
  }
  void String(std::string_view key, std::string& out) {
    if (!Has(key)) return;
    const json& v = j_.at(std::string(key));
    if (!v.is_string()) throw ParamError(At(key), "expected a string, got " + TypeName(v));
    out = v.get<std::string>();
  }
  //! The sub-object at key, or an empty object when missing.
  const json& Object(std::string_view key) {
    static const json empty = json::object();
    if (!Has(key)) return empty;
    const json& v = j_.at(std::string(key));
    if (!v.is_object()) throw ParamError(At(key), "expected an object, got " + TypeName(v));
    return v;
  }
  //! [[a, b], ...] pairs of numbers.
  void Pairs(std::string_view key, std::vector<std::pair<double, double>>& out) {
    if (!Has(key)) return;
    const json& v = j_.at(std::string(key));
    if (!v.is_array()) throw ParamError(At(key), "expected an array of [a, b] pairs, got " + TypeName(v));
    std::vector<std::pair<double, double>> pairs;
    for (std::size_t i = 0; i < v.size(); ++i) {
      const std::string at = At(key) + "[" + std::to_string(i) + "]";
      const json& p = v[i];
      if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number()) {
        throw ParamError(at, "expected a pair of numbers [a, b], got " + p.dump());
      }
      pairs.emplace_back(p[0].get<double>(), p[1].get<double>());
    }
    out = std::move(pairs);
  }
  //! Throws for the first key that no accessor asked for.
  void RejectUnknown() const {
    for (const auto& [key, value] : j_.items()) {
      if (known_.count(key)) continue;
      std::string allowed;
      for (const auto& k : known_) allowed += (allowed.empty() ? "" : ", ") + k;
      throw ParamError(At(key), "unknown key (allowed: " + allowed + ")");
    }
  }

 private:
  const json& j_;
  std::string path_;
  std::set<std::string> known_;
};

std::string RequiredType(ObjectReader& r, std::string_view fallback) {
  std::string type(fallback);
  r.String("type", type);
  return type;
}

MotorParams LoadPlant(const json& j) {
  ObjectReader r(j, "plant");
  MotorParams p;
  r.Number("mass", p.mass);
  r.Number("mass_nominal", p.mass_nominal);
  r.Number("kt", p.kt);
  r.Number("kt_nominal", p.kt_nominal);
  r.Number("viscous", p.viscous);
  r.Number("coulomb", p.coulomb);
  r.Number("coulomb_velocity", p.coulomb_velocity);
  r.Integer("substeps", p.substeps, 1, 100);
  r.RejectUnknown();
  p.Validate("plant");
  return p;
}

ObserverGains LoadObserver(const json& j) {
  ObjectReader r(j, "observer");
  ObserverGains g;
  r.Number("gd", g.gd);
  r.Number("gob", g.gob);
  r.Number("viscous", g.viscous);
  r.Number("coulomb", g.coulomb);
  r.RejectUnknown();
  g.Validate("observer");
  return g;
}

ControllerParams LoadController(const json& j) {
  ObjectReader r(j, "controller");
  ControllerParams c;
  r.Number("kp", c.kp);
  r.Number("kv", c.kv);
  r.Number("kf", c.kf);
  r.RejectUnknown();
  c.Validate("controller");
  return c;
}

Profile LoadProfile(const json& j, const std::string& path) {
  ObjectReader r(j, path);
  const std::string type = RequiredType(r, "sinusoid");
  Profile profile;
  if (type == "sinusoid") {
    SinusoidProfile p;
    r.Number("amplitude", p.amplitude);
    r.Number("omega", p.omega);
    r.Number("phase", p.phase);
    r.Number("offset", p.offset);
    profile = p;
  } else if (type == "ramp") {
    RampProfile p;
    r.Number("rate", p.rate);
    r.Number("max", p.max);
    profile = p;
  } else if (type == "step") {
    StepProfile p;
    r.Number("level", p.level);
    r.Number("at", p.at);
    profile = p;
  } else if (type == "chirp") {
    ChirpProfile p;
    r.Number("amplitude", p.amplitude);
    r.Number("offset", p.offset);
    r.Number("f0", p.f0);
    r.Number("f1", p.f1);
    r.Number("duration", p.duration);
    profile = p;
  } else if (type == "table") {
    TableProfile p;
    r.Pairs("points", p.points);
    profile = p;
  } else if (type == "live") {
    LiveProfile p;
    r.Number("initial", p.initial);
    profile = p;
  } else {
    throw ParamError(r.At("type"), "unknown profile \"" + type + "\": must be one of sinusoid, ramp, step, chirp, table, live");
  }
  r.RejectUnknown();
  return profile;
}

// `allow_learn`: the `learn` key of estimator.smnn belongs to the online use of the
// network (LoadEstimator reads it), not to the network's params.
SmnnParams LoadSmnnParamsImpl(const json& j, std::string_view path, bool allow_learn, const SmnnParams& base);

EstimatorParams LoadEstimator(const json& j) {
  ObjectReader r(j, "estimator");
  EstimatorParams e;
  r.Number("contact_force", e.contact_force);
  e.smnn = LoadSmnnParamsImpl(r.Object("smnn"), "estimator.smnn", /*allow_learn=*/true, e.smnn);
  {
    // `learn` belongs to the online use of the network, not to the network itself.
    const json& smnn = r.Object("smnn");
    if (smnn.contains("learn")) {
      const json& v = smnn["learn"];
      if (v == "always") {
        e.smnn_learn = LearnWhen::kAlways;
      } else if (v == "contact") {
        e.smnn_learn = LearnWhen::kContact;
      } else {
        throw ParamError("estimator.smnn.learn", v.dump() + " is not allowed: must be \"always\" or \"contact\"");
      }
    }
  }
  {
    ObjectReader rls(r.Object("rls"), "estimator.rls");
    rls.Number("forgetting", e.rls.forgetting);
    rls.Number("initial_variance", e.rls.initial_variance);
    rls.Number("position_scale", e.rls.position_scale);
    rls.Number("velocity_scale", e.rls.velocity_scale);
    rls.RejectUnknown();
  }
  r.RejectUnknown();
  e.Validate("estimator");
  return e;
}

SmnnParams LoadSmnnParamsImpl(const json& j, std::string_view path, bool allow_learn, const SmnnParams& base) {
  ObjectReader r(j, std::string(path));
  SmnnParams p = base;
  r.Integer("neurons", p.neurons, 1, kMaxNeurons);
  r.Number("alpha", p.alpha);
  r.Number("sigma", p.sigma);
  r.Number("init_weight", p.init_weight);
  r.Number("law_dt", p.law_dt);
  r.Number("weight_bound", p.weight_bound);
  if (r.Has("metric")) {
    std::string metric;
    r.String("metric", metric);
    if (metric == "euclidean") {
      p.metric = SmnnMetric::kEuclidean;
    } else if (metric == "information") {
      p.metric = SmnnMetric::kInformation;
    } else {
      throw ParamError(r.At("metric"), "\"" + metric + "\" is not allowed: must be \"euclidean\" or \"information\"");
    }
  }
  r.Number("hidden_rate", p.hidden_rate);
  r.Bool("hidden_slope", p.hidden_slope);
  r.Number("forgetting", p.forgetting);
  r.Number("metric_init", p.metric_init);
  r.Number("metric_trace_max", p.metric_trace_max);
  {
    ObjectReader in(r.Object("input"), r.At("input"));
    in.Number("position_offset", p.input.position_offset);
    in.Number("position_scale", p.input.position_scale);
    in.Number("velocity_scale", p.input.velocity_scale);
    in.Bool("bias", p.input.bias);
    in.Number("origin_force", p.input.origin_force);
    in.Number("scale_force", p.input.scale_force);
    in.Number("scale_factor", p.input.scale_factor);
    in.RejectUnknown();
  }
  if (allow_learn) r.Has("learn");  // accepted here, read by LoadEstimator
  r.RejectUnknown();
  p.Validate(path);
  return p;
}

}  // namespace

SmnnParams LoadSmnnParams(const json& j, std::string_view path, const SmnnParams& base) {
  return LoadSmnnParamsImpl(j, path, /*allow_learn=*/false, base);
}

json SmnnParamsToJson(const SmnnParams& p) {
  return {{"neurons", p.neurons},
          {"alpha", p.alpha},
          {"sigma", p.sigma},
          {"init_weight", p.init_weight},
          {"law_dt", p.law_dt},
          {"weight_bound", p.weight_bound},
          {"metric", p.metric == SmnnMetric::kEuclidean ? "euclidean" : "information"},
          {"hidden_rate", p.hidden_rate},
          {"hidden_slope", p.hidden_slope},
          {"forgetting", p.forgetting},
          {"metric_init", p.metric_init},
          {"metric_trace_max", p.metric_trace_max},
          {"input",
           {{"position_offset", p.input.position_offset},
            {"position_scale", p.input.position_scale},
            {"velocity_scale", p.input.velocity_scale},
            {"bias", p.input.bias},
            {"origin_force", p.input.origin_force},
            {"scale_force", p.input.scale_force},
            {"scale_factor", p.input.scale_factor}}}};
}

OperatorParams LoadOperator(const json& j, std::string_view path) {
  ObjectReader r(j, std::string(path));
  OperatorParams op;
  if (r.Has("profile")) op.profile = LoadProfile(r.Object("profile"), r.At("profile"));
  {
    ObjectReader hand(r.Object("hand"), r.At("hand"));
    hand.Number("damping", op.hand.damping);
    hand.Number("stiffness", op.hand.stiffness);
    hand.RejectUnknown();
  }
  r.RejectUnknown();
  op.Validate(path);
  return op;
}

EnvironmentPtr LoadEnvironment(const json& j, const LoadOptions& options, std::string_view path_view) {
  const std::string path(path_view);
  ObjectReader r(j, path);
  const std::string type = RequiredType(r, "preset");
  double surface = kDefaultSurface;
  r.Number("surface", surface);
  EnvironmentPtr env;
  if (type == "preset") {
    std::string name = "gel";
    r.String("name", name);
    env = MakePreset(name, surface, r.At("name"));
  } else if (type == "kelvin_voigt") {
    KelvinVoigtParams p;
    r.Number("k", p.k);
    r.Number("b", p.b);
    env = MakeKelvinVoigt(p, surface, path);
  } else if (type == "hunt_crossley") {
    HuntCrossleyParams p;
    r.Number("k", p.k);
    r.Number("lambda", p.lambda);
    r.Number("n", p.n);
    env = MakeHuntCrossley(p, surface, path);
  } else if (type == "piecewise") {
    PiecewiseParams p;
    if (!r.Has("points")) throw ParamError(r.At("points"), "required for a piecewise environment");
    r.Pairs("points", p.points);
    r.Number("damping", p.damping);
    env = MakePiecewise(p, surface, path);
  } else if (type == "layered") {
    if (!r.Has("layers")) throw ParamError(r.At("layers"), "required for a layered environment");
    const json& layers = j.at("layers");
    if (!layers.is_array()) throw ParamError(r.At("layers"), "expected an array, got " + TypeName(layers));
    std::vector<EnvironmentPtr> built;
    for (std::size_t i = 0; i < layers.size(); ++i) {
      const std::string at = r.At("layers") + "[" + std::to_string(i) + "]";
      ObjectReader layer(layers[i], at);
      double layer_surface = kDefaultSurface;
      if (!layer.Has("surface")) throw ParamError(layer.At("surface"), "required for each layer");
      layer.Number("surface", layer_surface);
      json inner = layer.Object("environment");
      if (inner.contains("surface")) {
        throw ParamError(layer.At("environment.surface"), "set the layer's surface instead");
      }
      inner["surface"] = layer_surface;
      layer.RejectUnknown();
      built.push_back(LoadEnvironment(inner, options, layer.At("environment")));
    }
    if (r.Has("surface")) throw ParamError(r.At("surface"), "a layered environment takes each layer's surface");
    env = MakeLayered(std::move(built), path);
  } else if (type == "network") {
    if (!r.Has("model")) throw ParamError(r.At("model"), "required for a network environment");
    const json& model = j.at("model");
    json model_json;
    if (model.is_string()) {
      if (!options.resolve_model) throw ParamError(r.At("model"), "named models are not available here; inline the model object");
      model_json = options.resolve_model(model.get<std::string>());
    } else {
      model_json = model;
    }
    double shift = 0.0;
    r.Number("shift", shift);
    env = MakeNetworkEnvironment(std::make_shared<const SmnnModel>(ModelFromJson(model_json, r.At("model"))), shift,
                                 surface);
  } else {
    throw ParamError(r.At("type"), "unknown environment \"" + type +
                                       "\": must be one of preset, kelvin_voigt, hunt_crossley, piecewise, layered, network");
  }
  r.RejectUnknown();
  return env;
}

ExperimentConfig LoadExperimentConfig(const json& j, const LoadOptions& options) {
  ObjectReader r(j, "");
  ExperimentConfig c;
  r.Number("sample_time", c.sample_time);
  CheckRange("sample_time", c.sample_time, 1e-6, 1e-2);
  if (r.Has("seed")) {
    const json& v = j.at("seed");
    if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<long long>() >= 0)) {
      throw ParamError("seed", "expected a non-negative integer, got " + v.dump());
    }
    c.seed = v.get<std::uint64_t>();
  }
  c.plant = LoadPlant(r.Object("plant"));
  c.observer = LoadObserver(r.Object("observer"));
  c.controller = LoadController(r.Object("controller"));
  c.operator_input = LoadOperator(r.Object("operator"));
  c.environment = LoadEnvironment(r.Object("environment"), options);
  c.estimator = LoadEstimator(r.Object("estimator"));
  r.RejectUnknown();
  c.Validate();
  return c;
}

void SetByPath(json& j, std::string_view dotted_path, std::string_view text) {
  if (dotted_path.empty()) throw ParamError("--set", "empty path");
  json value = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (value.is_discarded()) value = std::string(text);
  json* node = &j;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = dotted_path.find('.', start);
    const std::string key(dotted_path.substr(start, dot == std::string_view::npos ? std::string_view::npos : dot - start));
    if (key.empty()) throw ParamError(std::string(dotted_path), "empty path segment");
    json* next;
    if (node->is_array()) {
      const bool numeric = std::all_of(key.begin(), key.end(), [](char ch) { return ch >= '0' && ch <= '9'; });
      if (!numeric || std::stoul(key) >= node->size()) {
        throw ParamError(std::string(dotted_path), "\"" + key + "\" is not an index of this array");
      }
      next = &(*node)[std::stoul(key)];
    } else {
      if (node->is_null()) *node = json::object();
      if (!node->is_object()) throw ParamError(std::string(dotted_path), "\"" + key + "\" is inside a non-object value");
      next = &(*node)[key];
    }
    if (dot == std::string_view::npos) {
      *next = value;
      return;
    }
    node = next;
    start = dot + 1;
  }
}

json ParseJson(std::string_view text, std::string_view what) {
  try {
    return json::parse(text);
  } catch (const json::exception& e) {
    // parse_error, and out_of_range 406 for a number that overflows a double (1e400).
    throw ParamError(std::string(what), std::string("malformed JSON: ") + e.what());
  }
}

}  // namespace haptics
