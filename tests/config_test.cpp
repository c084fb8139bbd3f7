// Configuration loading: config/default.json equals the built-in defaults, and every
// kind of bad configuration is rejected naming its JSON path.
#include "haptics/config.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <utility>

#include "haptics/check.h"
#include "haptics/experiment.h"
#include "haptics/memorize.h"

namespace haptics {
namespace {

using nlohmann::json;

json ReadConfigFile(const std::string& name) {
  std::ifstream in(std::string(HAPTICS_SOURCE_DIR) + "/config/" + name);
  EXPECT_TRUE(in.good()) << "cannot read config/" << name;
  std::stringstream buffer;
  buffer << in.rdbuf();
  return json::parse(buffer.str());
}

// Field-by-field equality of two configurations, every field of every Params (a field
// added to a struct must be added here: the randomized round trip below then covers it).
void ExpectSameEnvironment(const Environment& a, const Environment& b, const std::string& at);

void ExpectSamePairs(const std::vector<std::pair<double, double>>& a, const std::vector<std::pair<double, double>>& b,
                     const std::string& at) {
  ASSERT_EQ(a.size(), b.size()) << at;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].first, b[i].first) << at << "[" << i << "]";
    EXPECT_EQ(a[i].second, b[i].second) << at << "[" << i << "]";
  }
}

void ExpectSameSmnn(const SmnnParams& na, const SmnnParams& nb) {
  EXPECT_EQ(na.neurons, nb.neurons);
  EXPECT_EQ(na.alpha, nb.alpha);
  EXPECT_EQ(na.sigma, nb.sigma);
  EXPECT_EQ(na.init_weight, nb.init_weight);
  EXPECT_EQ(na.law_dt, nb.law_dt);
  EXPECT_EQ(na.weight_bound, nb.weight_bound);
  EXPECT_EQ(na.metric, nb.metric);
  EXPECT_EQ(na.hidden_rate, nb.hidden_rate);
  EXPECT_EQ(na.hidden_slope, nb.hidden_slope);
  EXPECT_EQ(na.forgetting, nb.forgetting);
  EXPECT_EQ(na.metric_init, nb.metric_init);
  EXPECT_EQ(na.metric_trace_max, nb.metric_trace_max);
  EXPECT_EQ(na.boundary_damping, nb.boundary_damping);
  EXPECT_EQ(na.input.position_offset, nb.input.position_offset);
  EXPECT_EQ(na.input.position_scale, nb.input.position_scale);
  EXPECT_EQ(na.input.velocity_scale, nb.input.velocity_scale);
  EXPECT_EQ(na.input.bias, nb.input.bias);
  EXPECT_EQ(na.input.origin_force, nb.input.origin_force);
  EXPECT_EQ(na.input.scale_force, nb.input.scale_force);
  EXPECT_EQ(na.input.scale_factor, nb.input.scale_factor);
}

void ExpectSameProfile(const Profile& a, const Profile& b) {
  ASSERT_EQ(a.index(), b.index());
  if (const auto* pa = std::get_if<SinusoidProfile>(&a)) {
    const auto& pb = std::get<SinusoidProfile>(b);
    EXPECT_EQ(pa->amplitude, pb.amplitude);
    EXPECT_EQ(pa->omega, pb.omega);
    EXPECT_EQ(pa->phase, pb.phase);
    EXPECT_EQ(pa->offset, pb.offset);
  } else if (const auto* pa = std::get_if<RampProfile>(&a)) {
    const auto& pb = std::get<RampProfile>(b);
    EXPECT_EQ(pa->rate, pb.rate);
    EXPECT_EQ(pa->max, pb.max);
  } else if (const auto* pa = std::get_if<StepProfile>(&a)) {
    const auto& pb = std::get<StepProfile>(b);
    EXPECT_EQ(pa->level, pb.level);
    EXPECT_EQ(pa->at, pb.at);
  } else if (const auto* pa = std::get_if<ChirpProfile>(&a)) {
    const auto& pb = std::get<ChirpProfile>(b);
    EXPECT_EQ(pa->amplitude, pb.amplitude);
    EXPECT_EQ(pa->offset, pb.offset);
    EXPECT_EQ(pa->f0, pb.f0);
    EXPECT_EQ(pa->f1, pb.f1);
    EXPECT_EQ(pa->duration, pb.duration);
  } else if (const auto* pa = std::get_if<TableProfile>(&a)) {
    ExpectSamePairs(pa->points, std::get<TableProfile>(b).points, "profile.points");
  } else {
    EXPECT_EQ(std::get<LiveProfile>(a).initial, std::get<LiveProfile>(b).initial);
  }
}

void ExpectSameEnvironment(const Environment& a, const Environment& b, const std::string& at) {
  EXPECT_EQ(a.surface(), b.surface()) << at;
  ASSERT_EQ(a.spec().index(), b.spec().index()) << at;
  if (const auto* sa = std::get_if<PresetSpec>(&a.spec())) {
    EXPECT_EQ(sa->name, std::get<PresetSpec>(b.spec()).name) << at;
  } else if (const auto* sa = std::get_if<KelvinVoigtParams>(&a.spec())) {
    const auto& sb = std::get<KelvinVoigtParams>(b.spec());
    EXPECT_EQ(sa->k, sb.k) << at;
    EXPECT_EQ(sa->b, sb.b) << at;
  } else if (const auto* sa = std::get_if<HuntCrossleyParams>(&a.spec())) {
    const auto& sb = std::get<HuntCrossleyParams>(b.spec());
    EXPECT_EQ(sa->k, sb.k) << at;
    EXPECT_EQ(sa->lambda, sb.lambda) << at;
    EXPECT_EQ(sa->n, sb.n) << at;
  } else if (const auto* sa = std::get_if<PiecewiseParams>(&a.spec())) {
    const auto& sb = std::get<PiecewiseParams>(b.spec());
    ExpectSamePairs(sa->points, sb.points, at + ".points");
    EXPECT_EQ(sa->damping, sb.damping) << at;
  } else if (const auto* sa = std::get_if<LayeredSpec>(&a.spec())) {
    const auto& sb = std::get<LayeredSpec>(b.spec());
    ASSERT_EQ(sa->layers.size(), sb.layers.size()) << at;
    for (std::size_t i = 0; i < sa->layers.size(); ++i) {
      ExpectSameEnvironment(*sa->layers[i], *sb.layers[i], at + ".layers[" + std::to_string(i) + "]");
    }
  } else {
    const auto& na = std::get<NetworkSpec>(a.spec());
    const auto& nb = std::get<NetworkSpec>(b.spec());
    EXPECT_EQ(na.shift, nb.shift) << at;
    EXPECT_EQ(na.model_name, nb.model_name) << at;
    ExpectSameSmnn(na.model->network.params(), nb.model->network.params());
    EXPECT_EQ(na.model->weights.w1, nb.model->weights.w1) << at;
    EXPECT_EQ(na.model->weights.w2, nb.model->weights.w2) << at;
  }
  // And by behaviour, on a grid of states.
  for (double x = 0.0; x < 4e-3; x += 1.1e-4) {
    for (double v : {-0.05, 0.0, 0.03}) {
      EXPECT_EQ(a.Evaluate(x, v).force, b.Evaluate(x, v).force) << at << " x=" << x;
      EXPECT_EQ(a.Evaluate(x, v).stiffness, b.Evaluate(x, v).stiffness) << at << " x=" << x;
    }
  }
}

void ExpectSameConfig(const ExperimentConfig& a, const ExperimentConfig& b) {
  EXPECT_EQ(a.sample_time, b.sample_time);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.plant.mass, b.plant.mass);
  EXPECT_EQ(a.plant.mass_nominal, b.plant.mass_nominal);
  EXPECT_EQ(a.plant.kt, b.plant.kt);
  EXPECT_EQ(a.plant.kt_nominal, b.plant.kt_nominal);
  EXPECT_EQ(a.plant.viscous, b.plant.viscous);
  EXPECT_EQ(a.plant.coulomb, b.plant.coulomb);
  EXPECT_EQ(a.plant.coulomb_velocity, b.plant.coulomb_velocity);
  EXPECT_EQ(a.plant.substeps, b.plant.substeps);
  EXPECT_EQ(a.observer.gd, b.observer.gd);
  EXPECT_EQ(a.observer.gob, b.observer.gob);
  EXPECT_EQ(a.observer.viscous, b.observer.viscous);
  EXPECT_EQ(a.observer.coulomb, b.observer.coulomb);
  EXPECT_EQ(a.controller.kp, b.controller.kp);
  EXPECT_EQ(a.controller.kv, b.controller.kv);
  EXPECT_EQ(a.controller.kf, b.controller.kf);
  ExpectSameProfile(a.operator_input.profile, b.operator_input.profile);
  EXPECT_EQ(a.operator_input.hand.damping, b.operator_input.hand.damping);
  EXPECT_EQ(a.operator_input.hand.stiffness, b.operator_input.hand.stiffness);
  ASSERT_TRUE(a.environment && b.environment);
  ExpectSameEnvironment(*a.environment, *b.environment, "environment");
  ExpectSameSmnn(a.estimator.smnn, b.estimator.smnn);
  EXPECT_EQ(a.estimator.smnn_learn, b.estimator.smnn_learn);
  EXPECT_EQ(a.estimator.contact_force, b.estimator.contact_force);
  EXPECT_EQ(a.estimator.rls.forgetting, b.estimator.rls.forgetting);
  EXPECT_EQ(a.estimator.rls.initial_variance, b.estimator.rls.initial_variance);
  EXPECT_EQ(a.estimator.rls.position_scale, b.estimator.rls.position_scale);
  EXPECT_EQ(a.estimator.rls.velocity_scale, b.estimator.rls.velocity_scale);
}

TEST(Config, DefaultFileEqualsBuiltInDefaults) {
  const json file = ReadConfigFile("default.json");
  EXPECT_EQ(DefaultConfigJson(), file);
  // The file, the empty object and the Params structs' defaults must not drift apart.
  const ExperimentConfig from_file = LoadExperimentConfig(file);
  const ExperimentConfig from_empty = LoadExperimentConfig(json::object());
  ExpectSameConfig(from_file, from_empty);
  ExperimentConfig structs;
  structs.environment = MakePreset("gel", kDefaultSurface);
  ExpectSameConfig(from_file, structs);
}

TEST(Config, DefaultsAreThePapersTableI) {
  const ExperimentConfig c = LoadExperimentConfig(json::object());
  EXPECT_EQ(c.sample_time, 1e-4);
  EXPECT_EQ(c.controller.kp, 10000.0);
  EXPECT_EQ(c.controller.kv, 200.0);
  EXPECT_EQ(c.controller.kf, 1.0);
  EXPECT_EQ(c.observer.gd, 1200.0);
  EXPECT_EQ(c.observer.gob, 1200.0);
  EXPECT_EQ(c.plant.kt, 10.83);
  EXPECT_EQ(c.estimator.smnn.alpha, 2.8);
  EXPECT_EQ(c.environment->surface(), 1e-3);
  EXPECT_EQ(c.environment->Evaluate(1.5e-3, 0.0).stiffness, 6000.0);  // gel
}

TEST(Config, LoadsEveryEnvironmentAndProfileType) {
  const auto env = [](const char* text) { return LoadEnvironment(json::parse(text)); };
  EXPECT_NEAR(env(R"({"type":"kelvin_voigt","k":1000,"b":10,"surface":0})")->Evaluate(1e-3, 0.01).force, 1.1, 1e-15);
  EXPECT_NEAR(env(R"({"type":"hunt_crossley","k":1000,"lambda":0,"n":2,"surface":0})")->Evaluate(1e-2, 0).force,
              0.1, 1e-15);
  EXPECT_NEAR(env(R"({"type":"piecewise","points":[[0,1000]],"surface":0})")->Evaluate(1e-3, 0).force, 1.0, 1e-15);
  EXPECT_EQ(env(R"({"type":"preset","name":"steel"})")->Evaluate(1.01e-3, 0).stiffness, 62000.0);
  const EnvironmentPtr layered = env(R"({"type":"layered","layers":[
      {"surface":0.001,"environment":{"type":"kelvin_voigt","k":1000}},
      {"surface":0.002,"environment":{"type":"kelvin_voigt","k":3000}}]})");
  EXPECT_EQ(layered->surface(), 1e-3);
  EXPECT_NEAR(layered->Evaluate(3e-3, 0).force, 2.0 + 3.0, 1e-14);

  const auto profile = [](const char* text) { return LoadOperator(json::parse(text)).profile; };
  EXPECT_EQ(std::get<RampProfile>(profile(R"({"profile":{"type":"ramp","rate":2,"max":9}})")).max, 9.0);
  EXPECT_EQ(std::get<StepProfile>(profile(R"({"profile":{"type":"step","level":3,"at":0.5}})")).at, 0.5);
  EXPECT_EQ(std::get<ChirpProfile>(profile(R"({"profile":{"type":"chirp","f1":7}})")).f1, 7.0);
  EXPECT_EQ(std::get<TableProfile>(profile(R"({"profile":{"type":"table","points":[[0,1],[2,3]]}})")).points.size(), 2u);
  EXPECT_EQ(std::get<LiveProfile>(profile(R"({"profile":{"type":"live","initial":2}})")).initial, 2.0);
  EXPECT_EQ(std::get<SinusoidProfile>(profile(R"({"profile":{"omega":3}})")).omega, 3.0);  // type defaults
  const OperatorParams hand = LoadOperator(json::parse(R"({"hand":{"damping":0,"stiffness":50}})"));
  EXPECT_EQ(hand.hand.damping, 0.0);
  EXPECT_EQ(hand.hand.stiffness, 50.0);

  const ExperimentConfig c = LoadExperimentConfig(json::parse(R"({"estimator":{"smnn":{"learn":"contact"}}})"));
  EXPECT_EQ(c.estimator.smnn_learn, LearnWhen::kContact);
}

// Loads `text` and expects a ParamError naming `path`.
void ExpectRejected(const json& j, const std::string& path, const LoadOptions& options = {}) {
  try {
    LoadExperimentConfig(j, options);
    ADD_FAILURE() << "accepted " << j.dump() << ", expected an error at " << path;
  } catch (const ParamError& e) {
    EXPECT_EQ(e.path(), path) << j.dump() << ": " << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << "message does not name the path: " << e.what();
  }
}
void ExpectRejected(const char* text, const std::string& path) { ExpectRejected(json::parse(text), path); }

TEST(Config, UnknownKeysRejected) {
  ExpectRejected(R"({"bogus": 1})", "bogus");
  ExpectRejected(R"({"plant": {"masss": 0.1}})", "plant.masss");
  ExpectRejected(R"({"operator": {"hand": {"grip": 1}}})", "operator.hand.grip");
  ExpectRejected(R"({"operator": {"profile": {"type": "ramp", "amplitude": 1}}})", "operator.profile.amplitude");
  ExpectRejected(R"({"estimator": {"rls": {"lambda": 0.99}}})", "estimator.rls.lambda");
  ExpectRejected(R"({"estimator": {"smnn": {"input": {"scale": 1}}}})", "estimator.smnn.input.scale");
  ExpectRejected(R"({"environment": {"type": "kelvin_voigt", "lambda": 1}})", "environment.lambda");
}

TEST(Config, WrongTypesRejected) {
  ExpectRejected(R"({"controller": {"kp": "x"}})", "controller.kp");
  ExpectRejected(R"({"controller": {"kp": true}})", "controller.kp");
  ExpectRejected(R"({"plant": 5})", "plant");
  ExpectRejected(R"({"plant": {"substeps": 2.5}})", "plant.substeps");
  ExpectRejected(R"({"estimator": {"smnn": {"input": {"bias": "yes"}}}})", "estimator.smnn.input.bias");
  ExpectRejected(R"({"estimator": {"smnn": {"learn": "sometimes"}}})", "estimator.smnn.learn");
  ExpectRejected(R"({"environment": {"type": 3}})", "environment.type");
  ExpectRejected(R"({"seed": -1})", "seed");
  ExpectRejected(R"({"seed": 1.5})", "seed");
  ExpectRejected(R"({"seed": "1"})", "seed");
  EXPECT_THROW(LoadExperimentConfig(json::array()), ParamError);
}

TEST(Config, OutOfRangeRejected) {
  ExpectRejected(R"({"sample_time": 1})", "sample_time");
  ExpectRejected(R"({"plant": {"mass": -1}})", "plant.mass");
  ExpectRejected(R"({"plant": {"substeps": 0}})", "plant.substeps");
  ExpectRejected(R"({"observer": {"gd": 0}})", "observer.gd");
  ExpectRejected(R"({"controller": {"kv": -5}})", "controller.kv");
  ExpectRejected(R"({"operator": {"profile": {"omega": -1}}})", "operator.profile.omega");
  ExpectRejected(R"({"estimator": {"contact_force": -1}})", "estimator.contact_force");
  ExpectRejected(R"({"estimator": {"rls": {"forgetting": 2}}})", "estimator.rls.forgetting");
  ExpectRejected(R"({"estimator": {"smnn": {"alpha": 0}}})", "estimator.smnn.alpha");
  ExpectRejected(R"({"estimator": {"smnn": {"boundary_damping": -0.1}}})", "estimator.smnn.boundary_damping");
  // Confidence fields; the slope test's window is 0 (off) or at least 3 samples (a slope
  // and its variance).
  const std::pair<const char*, double> confidence[] = {{"onset_ratio", 1.5},     {"onset_ratio", -0.01},
                                                       {"slope_samples", 2.0},   {"slope_samples", -20.0},
                                                       {"slope_tolerance", -0.2}, {"slope_sd_ratio", -0.1},
                                                       {"curvature_tolerance", -0.1}, {"curvature_tolerance", 2e3}};
  for (const auto& [field, value] : confidence) {
    json j;
    j["estimator"]["smnn"]["confidence"][field] = value;
    ExpectRejected(j, std::string("estimator.smnn.confidence.") + field);
  }
  ExpectRejected(R"({"environment": {"type": "kelvin_voigt", "k": -1}})", "environment.k");
  ExpectRejected(R"({"environment": {"surface": 5}})", "environment.surface");
}

TEST(Config, NeuronCountMustBeAPositiveInteger) {
  ExpectRejected(R"({"estimator": {"smnn": {"neurons": -3}}})", "estimator.smnn.neurons");
  ExpectRejected(R"({"estimator": {"smnn": {"neurons": 0}}})", "estimator.smnn.neurons");
  ExpectRejected(R"({"estimator": {"smnn": {"neurons": 65}}})", "estimator.smnn.neurons");
  ExpectRejected(R"({"estimator": {"smnn": {"neurons": 2.5}}})", "estimator.smnn.neurons");
  ExpectRejected(R"({"estimator": {"smnn": {"neurons": 1e30}}})", "estimator.smnn.neurons");
  ExpectRejected(R"({"estimator": {"smnn": {"neurons": 18446744073709551615}}})", "estimator.smnn.neurons");
  // An integral float is an integer.
  EXPECT_EQ(LoadExperimentConfig(json::parse(R"({"estimator": {"smnn": {"neurons": 8.0}}})")).estimator.smnn.neurons, 8);
}

// Non-finite numbers. JSON has no literal for them; nlohmann 3.11 refuses to parse a
// number that overflows a double (1e400) with out_of_range 406, which ParseJson
// reports as a ParamError; values built in code can still hold ±inf and NaN.
TEST(Config, NonFiniteValuesRejected) {
  try {
    ParseJson(R"({"plant": {"mass": 1e400}})", "config.json");
    FAIL() << "1e400 parsed";
  } catch (const ParamError& e) {
    EXPECT_EQ(e.path(), "config.json");
  }
  json j = json::object();
  j["plant"]["mass"] = INFINITY;
  ExpectRejected(j, "plant.mass");
  j = json::object();
  j["controller"]["kf"] = -INFINITY;
  ExpectRejected(j, "controller.kf");
  j = json::object();
  j["estimator"]["smnn"]["sigma"] = NAN;
  ExpectRejected(j, "estimator.smnn.sigma");
  // From the command line, --set plant.mass=1e400 is not valid JSON, so it becomes a
  // string and is rejected as a wrong type at its path.
  j = json::object();
  SetByPath(j, "plant.mass", "1e400");
  ExpectRejected(j, "plant.mass");
}

TEST(Config, UnknownTypesRejected) {
  ExpectRejected(R"({"environment": {"type": "glass"}})", "environment.type");
  ExpectRejected(R"({"environment": {"name": "glass"}})", "environment.name");
  ExpectRejected(R"({"operator": {"profile": {"type": "square"}}})", "operator.profile.type");
}

TEST(Config, MalformedPiecewisePointsRejected) {
  ExpectRejected(R"({"environment": {"type": "piecewise"}})", "environment.points");
  ExpectRejected(R"({"environment": {"type": "piecewise", "points": 5}})", "environment.points");
  ExpectRejected(R"({"environment": {"type": "piecewise", "points": []}})", "environment.points.length");
  ExpectRejected(R"({"environment": {"type": "piecewise", "points": [[0.1]]}})", "environment.points[0]");
  ExpectRejected(R"({"environment": {"type": "piecewise", "points": [[0, 1], [0.1, "k"]]}})", "environment.points[1]");
  ExpectRejected(R"({"environment": {"type": "piecewise", "points": [[0.001, 1], [0, 2]]}})", "environment.points[1][0]");
  ExpectRejected(R"({"environment": {"type": "piecewise", "points": [[0, -1]]}})", "environment.points[0][1]");
  ExpectRejected(R"({"operator": {"profile": {"type": "table", "points": [[1, 1], [0, 2]]}}})",
                 "operator.profile.points[1][0]");
  ExpectRejected(R"({"operator": {"profile": {"type": "table", "points": [[1, 1, 1]]}}})", "operator.profile.points[0]");
}

TEST(Config, LayeredErrorsRejected) {
  ExpectRejected(R"({"environment": {"type": "layered"}})", "environment.layers");
  ExpectRejected(R"({"environment": {"type": "layered", "layers": {}}})", "environment.layers");
  ExpectRejected(R"({"environment": {"type": "layered", "layers": []}})", "environment.layers.length");
  ExpectRejected(R"({"environment": {"type": "layered", "layers": [{"environment": {}}]}})",
                 "environment.layers[0].surface");
  ExpectRejected(R"({"environment": {"type": "layered", "layers": [5]}})", "environment.layers[0]");
  ExpectRejected(R"({"environment": {"type": "layered", "layers": [
      {"surface": 0.001, "environment": {"surface": 0.002}}]}})",
                 "environment.layers[0].environment.surface");
  ExpectRejected(R"({"environment": {"type": "layered", "surface": 0, "layers": [{"surface": 0.001}]}})",
                 "environment.surface");
  ExpectRejected(R"({"environment": {"type": "layered", "layers": [{"surface": 0.001},
      {"surface": 0.002, "environment": {"type": "kelvin_voigt", "k": -1}}]}})",
                 "environment.layers[1].environment.k");
  ExpectRejected(R"({"environment": {"type": "layered", "layers": [{"surface": 0.001, "depth": 1}]}})",
                 "environment.layers[0].depth");
}

json SmallModel() {
  SmnnParams p;
  p.neurons = 2;
  const Smnn net(p);
  return ModelToJson({net, net.Initial(3)});
}

TEST(Config, NetworkEnvironmentErrorsRejected) {
  ExpectRejected(R"({"environment": {"type": "network"}})", "environment.model");
  ExpectRejected(R"({"environment": {"type": "network", "model": "stored-1"}})", "environment.model");
  json j = json::object();
  j["environment"] = {{"type", "network"}, {"model", SmallModel()}};
  j["environment"]["model"]["format"] = "onnx";
  ExpectRejected(j, "environment.model.format");
  j["environment"]["model"] = SmallModel();
  j["environment"]["model"]["weights"]["w2"] = {1.0};
  ExpectRejected(j, "environment.model.weights.w2");
  j["environment"]["model"] = SmallModel();
  j["environment"]["model"]["params"]["neurons"] = -1;
  ExpectRejected(j, "environment.model.params.neurons");
  j["environment"]["model"] = SmallModel();
  j["environment"]["shift"] = 3.0;
  ExpectRejected(j, "environment.shift");
  // A resolver that fails names its own path; one that succeeds loads the model.
  LoadOptions options;
  options.resolve_model = [](const std::string& name) -> json {
    if (name == "good") return SmallModel();
    throw ParamError("environment.model", "no stored model \"" + name + "\"");
  };
  ExpectRejected(json::parse(R"({"environment": {"type": "network", "model": "missing"}})"), "environment.model",
                 options);
  const ExperimentConfig c =
      LoadExperimentConfig(json::parse(R"({"environment": {"type": "network", "model": "good", "surface": 0}})"),
                           options);
  const SmnnModel model = ModelFromJson(SmallModel());
  const double nnf = model.network.Evaluate(model.weights, 1e-3, 0.0).force;
  EXPECT_EQ(c.environment->Evaluate(1e-3, 0.0).force, std::max(0.0, nnf));
}

TEST(Config, SmnnParamsJsonRoundTrip) {
  SmnnParams p;
  p.neurons = 7;
  p.alpha = 3.25;
  p.sigma = 0.02;
  p.law_dt = 2e-3;
  p.weight_bound = 4.0;
  p.input.bias = false;
  p.input.position_offset = 1.1e-3;
  p.input.position_scale = 7e-4;
  p.input.velocity_scale = 0.03;
  const SmnnParams q = LoadSmnnParams(ToJson(p), "model.params");
  EXPECT_EQ(ToJson(q), ToJson(p));
  EXPECT_EQ(q.neurons, 7);
  EXPECT_EQ(q.input.position_scale, 7e-4);
  EXPECT_FALSE(q.input.bias);
  // `learn` is allowed only where the online estimator is configured.
  try {
    LoadSmnnParams(json::parse(R"({"learn": "always"})"), "model.params");
    FAIL();
  } catch (const ParamError& e) {
    EXPECT_EQ(e.path(), "model.params.learn");
  }
}

TEST(Config, SetByPathCreatesPathsAndParsesValues) {
  json j = json::object();
  SetByPath(j, "environment.name", "steel");
  SetByPath(j, "operator.profile.amplitude", "3.5");
  SetByPath(j, "estimator.smnn.input.bias", "false");
  SetByPath(j, "seed", "7");
  EXPECT_EQ(j["environment"]["name"], "steel");  // not JSON: taken as a string
  EXPECT_TRUE(j["operator"]["profile"]["amplitude"].is_number_float());
  EXPECT_EQ(j["operator"]["profile"]["amplitude"], 3.5);
  EXPECT_EQ(j["estimator"]["smnn"]["input"]["bias"], false);
  EXPECT_TRUE(j["seed"].is_number_unsigned());
  const ExperimentConfig c = LoadExperimentConfig(j);
  EXPECT_EQ(c.seed, 7u);
  EXPECT_FALSE(c.estimator.smnn.input.bias);
  EXPECT_EQ(std::get<SinusoidProfile>(c.operator_input.profile).amplitude, 3.5);
  EXPECT_EQ(c.environment->Evaluate(1.01e-3, 0.0).stiffness, 62000.0);
  // Overwrite, arrays and array indices.
  SetByPath(j, "environment", R"({"type":"layered","layers":[{"surface":0.001},{"surface":0.002}]})");
  SetByPath(j, "environment.layers.1.surface", "0.003");
  EXPECT_EQ(j["environment"]["layers"][1]["surface"], 0.003);
  EXPECT_EQ(LoadExperimentConfig(j).environment->Evaluate(3.5e-3, 0.0).force,
            MakePreset("gel", 1e-3)->Evaluate(3.5e-3, 0.0).force + MakePreset("gel", 3e-3)->Evaluate(3.5e-3, 0.0).force);
}

TEST(Config, SetByPathErrors) {
  json j = json::parse(R"({"a": {"b": 1}, "list": [1, 2]})");
  auto expect = [&](const char* path, const std::string& error_path) {
    try {
      SetByPath(j, path, "1");
      ADD_FAILURE() << "accepted " << path;
    } catch (const ParamError& e) {
      EXPECT_EQ(e.path(), error_path);
    }
  };
  expect("", "--set");
  expect("a..b", "a..b");
  expect("a.b.c", "a.b.c");      // inside a number
  expect("list.2", "list.2");    // index out of range
  expect("list.x", "list.x");    // not an index
  EXPECT_EQ(j, json::parse(R"({"a": {"b": 1}, "list": [1, 2]})")) << "a failed SetByPath changed the document";
}

TEST(Config, ParseJsonErrorsNameTheSource) {
  EXPECT_EQ(ParseJson(R"({"a": [1, 2]})", "body")["a"][1], 2);
  for (const char* bad : {"{", "", "{\"a\": }", "[1, 2", "nul"}) {
    try {
      ParseJson(bad, "body");
      ADD_FAILURE() << "parsed " << bad;
    } catch (const ParamError& e) {
      EXPECT_EQ(e.path(), "body") << bad;
      EXPECT_NE(std::string(e.what()).find("malformed JSON"), std::string::npos);
    }
  }
}

// ---- Writing back: Load(ToJson(c)) reproduces c exactly ----

json SmallModel();

// Loads `j`, writes it back, reloads the dumped text, and expects the same config, the
// same JSON again, and bitwise-equal runs.
void ExpectRoundTrip(const json& j, const LoadOptions& options = {}, int steps = 300) {
  SCOPED_TRACE(j.dump());
  const ExperimentConfig a = LoadExperimentConfig(j, options);
  const json written = ToJson(a);
  const ExperimentConfig b = LoadExperimentConfig(ParseJson(written.dump(), "written"), options);
  ExpectSameConfig(a, b);
  EXPECT_EQ(ToJson(b), written);
  Experiment ea(a), eb(b);
  for (int i = 0; i < steps; ++i) {
    const TelemetryValues va = ToValues(ea.Step()), vb = ToValues(eb.Step());
    ASSERT_EQ(std::memcmp(va.data(), vb.data(), sizeof va), 0) << "step " << i;
  }
}

TEST(Config, ToJsonOfTheDefaultsIsTheDefaultFile) {
  // Every key present, every value the file's (numbers compare by value: 1200 == 1200.0).
  EXPECT_EQ(ToJson(LoadExperimentConfig(json::object())), ReadConfigFile("default.json"));
}

TEST(Config, RoundTripOfEveryPresetTypeAndProfile) {
  ExpectRoundTrip(json::object());
  ExpectRoundTrip(ReadConfigFile("paper-exact.json"));
  for (const std::string& name : PresetNames()) ExpectRoundTrip({{"environment", {{"type", "preset"}, {"name", name}}}});
  for (const char* env : {R"({"type":"kelvin_voigt","k":1234.5,"b":3.25,"surface":0.0007})",
                          R"({"type":"hunt_crossley","k":7000,"lambda":100,"n":1.5})",
                          R"({"type":"piecewise","points":[[0,1000],[0.001,1000],[0.001,3000]],"damping":2})",
                          R"({"type":"layered","layers":[{"surface":0.001,"environment":{"type":"preset","name":"steel"}},
                              {"surface":0.0015,"environment":{"type":"kelvin_voigt","k":100}}]})"}) {
    ExpectRoundTrip({{"environment", json::parse(env)}});
  }
  for (const char* profile : {R"({"type":"ramp","rate":2,"max":9})", R"({"type":"step","level":3,"at":0.05})",
                              R"({"type":"chirp","f1":7})", R"({"type":"table","points":[[0,1],[0.01,3]]})",
                              R"({"type":"live","initial":2})"}) {
    ExpectRoundTrip({{"operator", {{"profile", json::parse(profile)}}}});
  }
  ExpectRoundTrip(json::parse(R"({"estimator":{"smnn":{"learn":"contact","metric":"euclidean"}}})"));
  // A network environment, inline and by name (written back by name).
  ExpectRoundTrip({{"environment", {{"type", "network"}, {"model", SmallModel()}, {"shift", 1e-4}, {"surface", 0}}}});
  LoadOptions options;
  options.resolve_model = [](const std::string&) { return SmallModel(); };
  const json by_name = {{"environment", {{"type", "network"}, {"model", "stored-7"}}}};
  ExpectRoundTrip(by_name, options);
  EXPECT_EQ(ToJson(LoadExperimentConfig(by_name, options))["environment"]["model"], "stored-7");
}

// Random configurations: every number of the full default document scaled by a random
// factor in (0.9, 1] (which keeps every default inside its range; the Hunt-Crossley
// exponent n, whose range starts at its default 1, goes up instead), random types,
// profiles, enums and flags. Seeded, so a failure reproduces.
TEST(Config, RoundTripOfRandomConfigs) {
  std::mt19937_64 rng(20240611);
  std::uniform_real_distribution<double> factor(0.9, 1.0);
  std::function<void(json&)> perturb = [&](json& node) {
    if (node.is_number_float()) {
      node = node.get<double>() * factor(rng);
    } else if (node.is_object() || node.is_array()) {
      for (auto& [key, child] : node.items()) {
        if (key == "n") {
          child = 2.0 - factor(rng);
        } else if (key == "forgetting") {  // λ ∈ [0.9, 1]: perturb 1 − λ instead
          child = 1.0 - (1.0 - child.get<double>()) * factor(rng);
        } else {
          perturb(child);
        }
      }
    }
  };
  const auto pick = [&](std::initializer_list<const char*> options) {
    return std::data(options)[std::uniform_int_distribution<std::size_t>(0, options.size() - 1)(rng)];
  };
  for (int trial = 0; trial < 60; ++trial) {
    json j = ToJson(LoadExperimentConfig(json::object()));
    j["seed"] = rng();
    j["plant"]["substeps"] = std::uniform_int_distribution<int>(1, 4)(rng);
    j["estimator"]["smnn"]["neurons"] = std::uniform_int_distribution<int>(1, 20)(rng);
    j["estimator"]["smnn"]["metric"] = pick({"euclidean", "information"});
    j["estimator"]["smnn"]["learn"] = pick({"always", "contact"});
    j["estimator"]["smnn"]["hidden_slope"] = rng() % 2 == 0;
    j["estimator"]["smnn"]["input"]["bias"] = rng() % 2 == 0;
    j["operator"]["profile"] = ToJson(LoadOperator(
        {{"profile", {{"type", pick({"sinusoid", "ramp", "step", "chirp", "table", "live"})}}}}))["profile"];
    const char* env = pick({"preset", "kelvin_voigt", "hunt_crossley", "piecewise", "layered", "network"});
    json e = {{"type", env}};
    if (e["type"] == "preset") e["name"] = pick({"gel", "sponge", "steel"});
    if (e["type"] == "piecewise") e["points"] = {{0.0, 3000.0}, {1e-3, 9000.0}};
    if (e["type"] == "layered") {
      e["layers"] = {{{"surface", 1e-3}, {"environment", {{"type", "hunt_crossley"}}}},
                     {{"surface", 2e-3}, {"environment", {{"type", "preset"}, {"name", "steel"}}}}};
    }
    if (e["type"] == "network") e["model"] = SmallModel();
    j["environment"] = ToJson(*LoadEnvironment(e));
    perturb(j);
    ExpectRoundTrip(j);
    if (HasFatalFailure()) return;
  }
}

// ---- Depth limits: no input recurses or copies per nesting level ----

std::string Nested(int depth, const char* open, const char* close) {
  std::string s;
  for (int i = 0; i < depth; ++i) s += open;
  for (int i = 0; i < depth; ++i) s += close;
  return s;
}

TEST(Config, ParseJsonLimitsTheDepth) {
  EXPECT_NO_THROW(ParseJson(Nested(kMaxJsonDepth, "[", "]"), "body"));
  EXPECT_NO_THROW(ParseJson("{\"a\":" + Nested(kMaxJsonDepth - 1, "[", "]") + "}", "body"));
  for (const std::string& deep : {Nested(kMaxJsonDepth + 1, "[", "]"), Nested(150000, "[", "]"),
                                  "{\"a\":" + Nested(kMaxJsonDepth, "{\"b\":", "}") + "}"}) {
    try {
      ParseJson(deep, "body");
      ADD_FAILURE() << "parsed " << deep.size() << " bytes of nesting";
    } catch (const ParamError& e) {
      EXPECT_EQ(e.path(), "body");
      EXPECT_NE(std::string(e.what()).find("deeper than 64 levels"), std::string::npos) << e.what();
    }
  }
}

TEST(Config, DeeplyLayeredEnvironmentRejectedNamingTheDepth) {
  // Built in code, so the parser's limit does not apply: 240 layered levels (the
  // attack), and two (the smallest nesting).
  for (int depth : {2, 240}) {
    json env = {{"type", "kelvin_voigt"}};
    for (int i = 0; i < depth; ++i) env = {{"type", "layered"}, {"layers", {{{"surface", 1e-3}, {"environment", env}}}}};
    try {
      LoadEnvironment(env);
      ADD_FAILURE() << "accepted " << depth << " levels of layered";
    } catch (const ParamError& e) {
      EXPECT_EQ(e.path(), "environment.layers[0].environment.type");
      EXPECT_NE(std::string(e.what()).find("nest at most 1 level"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace haptics
