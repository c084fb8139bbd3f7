#include "openapi.h"

#include <algorithm>
#include <cctype>

#include "telemetry_frame.h"

namespace haptics::server {

using nlohmann::json;

namespace {

json Parameters(const Route& r) {
  json params = json::array();
  const auto string_param = [&](const char* name, const char* in, bool required) {
    params.push_back({{"name", name}, {"in", in}, {"required", required}, {"schema", {{"type", "string"}}}});
  };
  if (r.pattern.find("{id}") != std::string::npos) string_param("id", "path", true);
  if (r.pattern.find("{path}") != std::string::npos) string_param("path", "path", true);
  if (r.pattern.ends_with("/stream")) {
    string_param("token", "query", false);
    json formats = json::array();
    for (const auto f : {TelemetryFormat::kJson, TelemetryFormat::kBinary32, TelemetryFormat::kBinary64}) {
      formats.push_back(FormatName(f));
    }
    params.push_back({{"name", "format"},
                      {"in", "query"},
                      {"required", false},
                      {"description", "telemetry as JSON text frames, or binary frames with Float32 or Float64 values "
                                      "(x-binary-telemetry); anything else is refused with 422, field \"format\""},
                      {"schema", {{"type", "string"}, {"enum", formats}, {"default", "json"}}}});
  }
  if (r.pattern.ends_with("stiffness-curve")) {
    for (const char* q : {"from", "to", "points"}) {
      params.push_back({{"name", q}, {"in", "query"}, {"required", false}, {"schema", {{"type", "number"}}}});
    }
  }
  return params;
}

json Responses(const Route& r) {
  json responses = {{std::to_string(r.success), {{"description", "Success"}}}};
  const json problem = {{"description", "Problem"},
                        {"content", {{"application/problem+json", {{"schema", {{"$ref", "#/components/schemas/Problem"}}}}}}}};
  responses["404"] = problem;
  if (r.body) {
    responses["400"] = problem;
    responses["413"] = problem;
    responses["415"] = problem;
  }
  if (r.mutating() || r.body || r.pattern.ends_with("stiffness-curve")) responses["422"] = problem;
  if (r.mutating()) responses["401"] = problem;
  return responses;
}

// The stream's messages, and the binary telemetry frame byte by byte (telemetry_frame.h).
json StreamDescription() {
  std::string text =
      "WebSocket. First message: hello (JSON text) {type, experiment, format, value_bytes, field_list, "
      "field_lists: {\"<id>\": [{name, unit, description}, ...]}}. Then telemetry frames in the chosen format "
      "and status frames (JSON text) once per second. Client messages (JSON text): subscribe {sample_hz, "
      "frame_hz}, operator {f_h}. Binary telemetry frame, little-endian:\n\n| offset | size | type | field | meaning |\n"
      "|---|---|---|---|---|\n";
  json header = json::array();
  for (const auto& f : kBinaryHeaderLayout) {
    const std::string size = f.size < 0 ? "L" : std::to_string(f.size);
    text += "| " + std::to_string(f.offset) + " | " + size + " | " + std::string(f.type) + " | " + std::string(f.name) +
            " | " + std::string(f.meaning) + " |\n";
    header.push_back({{"offset", f.offset}, {"size", size}, {"type", f.type}, {"name", f.name}, {"meaning", f.meaning}});
  }
  text += "\nThen, from offset H = 8 * ceil((50 + L) / 8): F * R values of value_bytes bytes, column-major (field 0's "
          "R values, then field 1's, ...), F fields in the order of the field list. Float64 values are exact; Float32 "
          "values are rounded, and column t holds t - t0.";
  return {{"description", text},
          {"x-binary-telemetry",
           {{"byte_order", "little-endian"},
            {"header", header},
            {"header_bytes", "8 * ceil((50 + id_bytes) / 8)"},
            {"values", "column-major: field_list order, rows values each; Float32 frames hold t - t0 in column t"},
            {"field_list", TelemetryFieldListId()}}}};
}

}  // namespace

json OpenApi(const std::vector<Route>& routes) {
  json paths = json::object();
  for (const auto& r : routes) {
    std::string m = r.method;
    std::transform(m.begin(), m.end(), m.begin(), [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
    json op = {{"summary", r.summary}, {"operationId", m + r.pattern}};
    if (r.pattern.ends_with("/stream")) op.update(StreamDescription());
    if (json params = Parameters(r); !params.empty()) op["parameters"] = std::move(params);
    if (r.body) {
      op["requestBody"] = {{"required", false}, {"content", {{"application/json", {{"schema", {{"type", "object"}}}}}}}};
    }
    op["responses"] = Responses(r);
    if (r.mutating()) op["security"] = json::array({{{"bearer", json::array()}}, json::object()});
    paths[r.pattern][m] = op;
  }
  return {{"openapi", "3.1.0"},
          {"info", {{"title", "haptic-server"}, {"version", "1.0.0"},
                    {"description", "Real-time haptic impedance lab: experiments, telemetry, memorization."}}},
          {"paths", paths},
          {"components",
           {{"securitySchemes", {{"bearer", {{"type", "http"}, {"scheme", "bearer"}}}}},
            {"schemas",
             {{"Problem",
               {{"type", "object"},
                {"properties",
                 {{"type", {{"type", "string"}}},
                  {"title", {{"type", "string"}}},
                  {"status", {{"type", "integer"}}},
                  {"detail", {{"type", "string"}}},
                  {"field", {{"type", "string"}}}}}}}}}}}};
}

}  // namespace haptics::server
