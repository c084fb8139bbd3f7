#include "haptics/telemetry.h"

namespace haptics {

TelemetryValues ToValues(const TelemetryRecord& r) {
  return {r.t, r.x_m, r.x_s, r.v_m, r.v_s, r.f_h, r.f_e, r.fhat_m, r.fhat_s,
          r.f_nn, r.s, r.k_nn, r.k_true, r.k_rls, r.b_rls, r.i_m, r.i_s, r.p};
}

int TelemetryFieldIndex(std::string_view name) {
  for (std::size_t i = 0; i < kTelemetryFields.size(); ++i) {
    if (kTelemetryFields[i] == name) return static_cast<int>(i);
  }
  return -1;
}

}  // namespace haptics
