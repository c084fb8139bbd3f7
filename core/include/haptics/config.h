// Experiment configuration from JSON.
//
// Every key is optional; a missing key takes the default of its Params struct,
// which are the paper's Table I values (config/default.json lists them all, and a
// test checks that file equals the built-in defaults). Loading is strict: an
// unknown key, a wrong type, a non-finite or out-of-range value throws ParamError
// naming the JSON path, the value and the allowed range (haptics/json_reader.h holds
// the rules). Every Params writes back with ToJson, such that loading the result gives
// the same Params, bit for bit: the effective configuration can be stored, returned
// and merged into.
#pragma once

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "haptics/experiment.h"
#include "haptics/json_reader.h"
#include "haptics/model_file.h"  // the network environment's model

namespace haptics {

//! Resolves the string form of a network environment's `model` (a file name, a
//! stored model's id) to the model's JSON. Throws ParamError if it cannot; with an
//! empty path, the loader puts the error at the `model` key it was reading.
using ModelResolver = std::function<nlohmann::json(const std::string& name)>;

//! A layer of a layered environment may not itself be layered (a sum of sums is one sum):
//! loading recurses at most this many levels whatever the input.
inline constexpr int kMaxLayeredDepth = 1;

struct LoadOptions {
  ModelResolver resolve_model;  //!< empty: only inline model objects are accepted
};

//! config/default.json, compiled in: Table I, the default material and profile.
const nlohmann::json& DefaultConfigJson();
//! config/paper-exact.json, compiled in: the paper's exact SMNN law (Euclidean (7),
//! law_dt = T), every other key left to the loader's defaults.
const nlohmann::json& PaperExactConfigJson();

//! Builds and validates an experiment configuration.
ExperimentConfig LoadExperimentConfig(const nlohmann::json& j, const LoadOptions& options = {});
//! Parses only an environment object (the `environment` key); `path` prefixes errors.
EnvironmentPtr LoadEnvironment(const nlohmann::json& j, const LoadOptions& options = {},
                               std::string_view path = "environment");
//! Parses only an operator object (the `operator` key).
OperatorParams LoadOperator(const nlohmann::json& j, std::string_view path = "operator");
//! Parses only an estimator object (the `estimator` key, with estimator.smnn.learn).
EstimatorParams LoadEstimator(const nlohmann::json& j, std::string_view path = "estimator");
//! Parses only SMNN params (a model's `params`; no `learn`); missing keys keep `base`'s values.
SmnnParams LoadSmnnParams(const nlohmann::json& j, std::string_view path = "estimator.smnn",
                          const SmnnParams& base = IdentifyingSmnnParams());

//! The complete configuration as JSON, every key present: LoadExperimentConfig of the
//! result (with the same LoadOptions, for a network environment loaded by name)
//! reproduces `c` exactly.
nlohmann::json ToJson(const ExperimentConfig& c);
//! The `environment` object. A network environment loaded by name is written by name,
//! an inline one with its model inline.
nlohmann::json ToJson(const Environment& env);
nlohmann::json ToJson(const OperatorParams& op);
nlohmann::json ToJson(const EstimatorParams& e);
nlohmann::json ToJson(const SmnnParams& p);  //!< the inverse of LoadSmnnParams
nlohmann::json ToJson(const MotorParams& p);
nlohmann::json ToJson(const ObserverGains& g);
nlohmann::json ToJson(const ControllerParams& c);
nlohmann::json ToJson(const RlsParams& p);

//! Sets a value at a dotted path ("environment.k", "operator.profile.amplitude",
//! "environment.layers.0.surface"), creating objects as needed. `text` is parsed as
//! JSON when it is valid JSON, else taken as a string (so name=steel works).
void SetByPath(nlohmann::json& j, std::string_view dotted_path, std::string_view text);

}  // namespace haptics
