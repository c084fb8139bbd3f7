// Experiment configuration from JSON.
//
// Every key is optional; a missing key takes the default of its Params struct,
// which are the paper's Table I values (config/default.json lists them all, and a
// test checks that file equals the built-in defaults). Loading is strict: an
// unknown key, a wrong type, a non-finite or out-of-range value throws ParamError
// naming the JSON path, the value and the allowed range.
#pragma once

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "haptics/experiment.h"

namespace haptics {

//! Resolves the string form of a network environment's `model` (a file name, a
//! stored model's id) to the model's JSON. Throws ParamError if it cannot.
using ModelResolver = std::function<nlohmann::json(const std::string& name)>;

struct LoadOptions {
  ModelResolver resolve_model;  //!< empty: only inline model objects are accepted
};

//! config/default.json, compiled in: Table I, the default material and profile.
const nlohmann::json& DefaultConfigJson();

//! Builds and validates an experiment configuration.
ExperimentConfig LoadExperimentConfig(const nlohmann::json& j, const LoadOptions& options = {});
//! Parses only an environment object (the `environment` key); `path` prefixes errors.
EnvironmentPtr LoadEnvironment(const nlohmann::json& j, const LoadOptions& options = {},
                               std::string_view path = "environment");
//! Parses only an operator object (the `operator` key).
OperatorParams LoadOperator(const nlohmann::json& j, std::string_view path = "operator");
//! Parses only SMNN params (the `estimator.smnn` key); missing keys keep `base`'s values.
SmnnParams LoadSmnnParams(const nlohmann::json& j, std::string_view path = "estimator.smnn",
                          const SmnnParams& base = IdentifyingSmnnParams());
//! SMNN params as JSON, the inverse of LoadSmnnParams.
nlohmann::json SmnnParamsToJson(const SmnnParams& p);

//! Sets a value at a dotted path ("environment.k", "operator.profile.amplitude",
//! "environment.layers.0.surface"), creating objects as needed. `text` is parsed as
//! JSON when it is valid JSON, else taken as a string (so name=steel works).
void SetByPath(nlohmann::json& j, std::string_view dotted_path, std::string_view text);

//! The JSON parse error of `text` as a ParamError at `path` (for files and bodies).
nlohmann::json ParseJson(std::string_view text, std::string_view what);

}  // namespace haptics
