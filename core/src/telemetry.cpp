#include "haptics/telemetry.h"

#include <charconv>
#include <cmath>
#include <nlohmann/json.hpp>

namespace haptics {

TelemetryValues ToValues(const TelemetryRecord& r) {
  return {r.t, r.x_m, r.x_s, r.v_m, r.v_s, r.f_h, r.f_e, r.fhat_m, r.fhat_s,
          r.f_nn, r.s, r.k_nn, r.k_true, r.k_rls, r.b_rls, r.i_m, r.i_s, r.p,
          r.k_sd, r.k_ok, r.k_rls_ok, r.k_hc, r.k_hc_ok};
}

int TelemetryFieldIndex(std::string_view name) {
  for (std::size_t i = 0; i < kTelemetryFields.size(); ++i) {
    if (kTelemetryFields[i] == name) return static_cast<int>(i);
  }
  return -1;
}

std::string CsvHeader() {
  std::string out;
  for (std::size_t i = 0; i < kTelemetryFields.size(); ++i) {
    if (i > 0) out += ',';
    out += kTelemetryFields[i];
  }
  out += '\n';
  return out;
}

void AppendCsvRow(std::string& out, const TelemetryRecord& r) {
  char buffer[32];
  const TelemetryValues values = ToValues(r);
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i > 0) out += ',';
    const auto result = std::to_chars(buffer, buffer + sizeof buffer, values[i]);
    out.append(buffer, result.ptr);
  }
  out += '\n';
}

void AppendJsonObject(std::string& out, const TelemetryRecord& r) {
  char buffer[32];
  const TelemetryValues values = ToValues(r);
  out += '{';
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i > 0) out += ',';
    out += '"';
    out += kTelemetryFields[i];
    out += "\":";
    if (!std::isfinite(values[i])) {
      out += "null";
      continue;
    }
    const auto result = std::to_chars(buffer, buffer + sizeof buffer, values[i]);
    out.append(buffer, result.ptr);
  }
  out += '}';
}

std::string TelemetryJsonSchema() {
  nlohmann::ordered_json properties = nlohmann::ordered_json::object();
  nlohmann::ordered_json required = nlohmann::ordered_json::array();
  for (const TelemetryFieldInfo& f : kTelemetryFieldInfo) {
    const std::string name(f.name);
    properties[name] = {{"type", "number"},
                        {"description", std::string(f.description) + " [" + std::string(f.unit) + "]"}};
    required.push_back(name);
  }
  const nlohmann::ordered_json schema = {
      {"$schema", "https://json-schema.org/draft/2020-12/schema"},
      {"title", "haptics.Telemetry"},
      {"description", "One step of the bilateral haptic loop and its estimators, SI units"},
      {"type", "object"},
      {"properties", properties},
      {"required", required},
  };
  return schema.dump();
}

}  // namespace haptics
