// Configuration loading: config/default.json equals the built-in defaults, and every
// kind of bad configuration is rejected naming its JSON path.
#include "haptics/config.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "haptics/check.h"
#include "haptics/memorize.h"

namespace haptics {
namespace {

using nlohmann::json;

json ReadDefaultFile() {
  std::ifstream in(std::string(HAPTICS_SOURCE_DIR) + "/config/default.json");
  EXPECT_TRUE(in.good()) << "cannot read config/default.json";
  std::stringstream buffer;
  buffer << in.rdbuf();
  return json::parse(buffer.str());
}

// Field-by-field equality of two configurations; the environment is compared by its
// behaviour on a grid of states.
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
  ASSERT_EQ(a.operator_input.profile.index(), b.operator_input.profile.index());
  if (const auto* sa = std::get_if<SinusoidProfile>(&a.operator_input.profile)) {
    const auto& sb = std::get<SinusoidProfile>(b.operator_input.profile);
    EXPECT_EQ(sa->amplitude, sb.amplitude);
    EXPECT_EQ(sa->omega, sb.omega);
    EXPECT_EQ(sa->phase, sb.phase);
    EXPECT_EQ(sa->offset, sb.offset);
  }
  EXPECT_EQ(a.operator_input.hand.damping, b.operator_input.hand.damping);
  EXPECT_EQ(a.operator_input.hand.stiffness, b.operator_input.hand.stiffness);
  ASSERT_TRUE(a.environment && b.environment);
  EXPECT_EQ(a.environment->surface(), b.environment->surface());
  for (double x = 0.0; x < 4e-3; x += 1.1e-4) {
    for (double v : {-0.05, 0.0, 0.03}) {
      EXPECT_EQ(a.environment->Evaluate(x, v).force, b.environment->Evaluate(x, v).force) << x;
      EXPECT_EQ(a.environment->Evaluate(x, v).stiffness, b.environment->Evaluate(x, v).stiffness) << x;
    }
  }
  const SmnnParams &na = a.estimator.smnn, &nb = b.estimator.smnn;
  EXPECT_EQ(na.neurons, nb.neurons);
  EXPECT_EQ(na.alpha, nb.alpha);
  EXPECT_EQ(na.sigma, nb.sigma);
  EXPECT_EQ(na.init_weight, nb.init_weight);
  EXPECT_EQ(na.law_dt, nb.law_dt);
  EXPECT_EQ(na.weight_bound, nb.weight_bound);
  EXPECT_EQ(na.input.position_offset, nb.input.position_offset);
  EXPECT_EQ(na.input.position_scale, nb.input.position_scale);
  EXPECT_EQ(na.input.velocity_scale, nb.input.velocity_scale);
  EXPECT_EQ(na.input.bias, nb.input.bias);
  EXPECT_EQ(a.estimator.smnn_learn, b.estimator.smnn_learn);
  EXPECT_EQ(a.estimator.contact_force, b.estimator.contact_force);
  EXPECT_EQ(a.estimator.rls.forgetting, b.estimator.rls.forgetting);
  EXPECT_EQ(a.estimator.rls.initial_variance, b.estimator.rls.initial_variance);
  EXPECT_EQ(a.estimator.rls.position_scale, b.estimator.rls.position_scale);
  EXPECT_EQ(a.estimator.rls.velocity_scale, b.estimator.rls.velocity_scale);
}

TEST(Config, DefaultFileEqualsBuiltInDefaults) {
  const json file = ReadDefaultFile();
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
  const SmnnParams q = LoadSmnnParams(SmnnParamsToJson(p), "model.params");
  EXPECT_EQ(SmnnParamsToJson(q), SmnnParamsToJson(p));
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

}  // namespace
}  // namespace haptics
