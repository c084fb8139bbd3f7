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
};

inline constexpr std::array<std::string_view, 18> kTelemetryFields = {
    "t", "x_m", "x_s", "v_m", "v_s", "f_h", "f_e", "fhat_m", "fhat_s",
    "f_nn", "s", "k_nn", "k_true", "k_rls", "b_rls", "i_m", "i_s", "p"};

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

}  // namespace haptics
