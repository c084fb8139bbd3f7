// One telemetry record per step, SI units. The field names are the design brief's
// and are shared by CSV headers, JSON frames and the UI; do not rename them.
#pragma once

#include <array>
#include <string>
#include <string_view>

namespace haptics {

struct TelemetryRecord {
  double t = 0;       //!< simulated time [s]
  double x_m = 0;     //!< master position [m]
  double x_s = 0;     //!< slave position [m]
  double v_m = 0;     //!< master velocity [m/s]
  double v_s = 0;     //!< slave velocity [m/s]
  double f_h = 0;     //!< operator force on the master [N]
  double f_e = 0;     //!< true environment reaction on the slave [N]
  double fhat_m = 0;  //!< RFOB estimate on the master (≈ −f_h) [N]
  double fhat_s = 0;  //!< RFOB estimate on the slave (≈ f_e) [N]
  double f_nn = 0;    //!< SMNN output NNF (9) [N]
  double s = 0;       //!< sliding variable S = NNF − F̂s (3) [N]
  double k_nn = 0;    //!< SMNN stiffness ∂NNF/∂x (30) [N/m]
  double k_true = 0;  //!< true local stiffness ∂Fe/∂x (29) [N/m]
  double k_rls = 0;   //!< RLS Kelvin-Voigt stiffness [N/m]
  double b_rls = 0;   //!< RLS Kelvin-Voigt damping [N·s/m]
  double i_m = 0;     //!< master current reference [A]
  double i_s = 0;     //!< slave current reference [A]
  double p = 0;       //!< true penetration x_s − surface, 0 out of contact [m]
  double k_sd = 0;    //!< SMNN stiffness standard deviation, from its own information [N/m]
  double k_ok = 0;    //!< 1 when the SMNN stiffness is identified, else 0 (k_nn then holds) [-]
  double k_rls_ok = 0;  //!< 1 when the RLS stiffness is identified [-]
  double k_hc = 0;      //!< Hunt-Crossley baseline local stiffness ∂F/∂x [N/m]
  double k_hc_ok = 0;   //!< 1 when the Hunt-Crossley stiffness is identified [-]
};

//! One telemetry field: its name, SI unit ("1" for dimensionless) and meaning (CSV
//! headers, JSON frames, JSON Schema descriptions, MCAP and Foxglove channels, UI).
//! One line per field; the record's order.
struct TelemetryFieldInfo {
  std::string_view name;
  std::string_view unit;
  std::string_view description;
};
inline constexpr std::array<TelemetryFieldInfo, 23> kTelemetryFieldInfo = {{
    {"t", "s", "simulated time"},
    {"x_m", "m", "master position"},
    {"x_s", "m", "slave position"},
    {"v_m", "m/s", "master velocity"},
    {"v_s", "m/s", "slave velocity"},
    {"f_h", "N", "operator force on the master"},
    {"f_e", "N", "true environment reaction on the slave"},
    {"fhat_m", "N", "RFOB reaction estimate on the master (about -f_h)"},
    {"fhat_s", "N", "RFOB reaction estimate on the slave (about f_e)"},
    {"f_nn", "N", "SMNN output NNF, eq. (9)"},
    {"s", "N", "sliding variable S = NNF - fhat_s, eq. (3)"},
    {"k_nn", "N/m", "SMNN stiffness dNNF/dx, eq. (30); holds its last identified value while k_ok is 0"},
    {"k_true", "N/m", "true local stiffness dFe/dx, eq. (29)"},
    {"k_rls", "N/m", "RLS Kelvin-Voigt stiffness (held while k_rls_ok is 0)"},
    {"b_rls", "N*s/m", "RLS Kelvin-Voigt damping"},
    {"i_m", "A", "master current reference"},
    {"i_s", "A", "slave current reference"},
    {"p", "m", "true penetration x_s - surface, 0 out of contact"},
    {"k_sd", "N/m", "standard deviation of the SMNN stiffness, from its own information"},
    {"k_ok", "1", "1 when the SMNN stiffness is identified, else 0"},
    {"k_rls_ok", "1", "1 when the RLS stiffness is identified, else 0"},
    {"k_hc", "N/m", "Hunt-Crossley baseline local stiffness (held while k_hc_ok is 0)"},
    {"k_hc_ok", "1", "1 when the Hunt-Crossley stiffness is identified, else 0"},
}};
static_assert(sizeof(TelemetryRecord) == kTelemetryFieldInfo.size() * sizeof(double),
              "every TelemetryRecord member has a line in kTelemetryFieldInfo");

//! The field names in record order.
inline constexpr std::array<std::string_view, kTelemetryFieldInfo.size()> kTelemetryFields = [] {
  std::array<std::string_view, kTelemetryFieldInfo.size()> names{};
  for (std::size_t i = 0; i < names.size(); ++i) names[i] = kTelemetryFieldInfo[i].name;
  return names;
}();

using TelemetryValues = std::array<double, kTelemetryFields.size()>;

//! The record's values in kTelemetryFields order.
TelemetryValues ToValues(const TelemetryRecord& r);
//! Index of a field name in kTelemetryFields, or −1.
int TelemetryFieldIndex(std::string_view name);

//! "t,x_m,...\n": the CSV header row.
std::string CsvHeader();
//! Appends one CSV row; numbers in shortest round-trip form, so a CSV file
//! reproduces the run's doubles exactly.
void AppendCsvRow(std::string& out, const TelemetryRecord& r);

//! Appends {"t":…,"x_m":…,…}: one JSON object, keys in kTelemetryFields order,
//! numbers in the same shortest round-trip form as the CSV (a non-finite value,
//! which the loop never publishes, would be written as null).
void AppendJsonObject(std::string& out, const TelemetryRecord& r);
//! A JSON Schema (draft 2020-12) of that object: every field a number, its unit
//! and meaning in "description" (from kTelemetryFieldInfo).
std::string TelemetryJsonSchema();

}  // namespace haptics
