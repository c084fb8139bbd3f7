// Operator (human hand) on the master: a force profile f(t) [N], optionally with
// a hand impedance, so that the operator is more than a pure force source:
//
//   Fh = f(t) − b_h ẋm − k_h xm                                                [N]
//
// (xm measured from the master's start position, b_h [N·s/m], k_h [N/m]).
// Profiles:
//   sinusoid  f = A sin(ω t + φ) + offset      (paper: 6.5 sin(4.725 t − π/2) + 6.5)
//   ramp      f = min(rate t, max)             (Fig. 12, unidirectional increasing)
//   step      f = level for t ≥ at, else 0
//   chirp     f = offset + A sin(2π (f0 t + (f1 − f0) t² / (2 D))) for t ≤ D, then
//             continues at f1 with continuous phase
//   table     piecewise linear through [[t, f], ...], held constant beyond its ends
//   live      a value set from outside between steps (browser slider, WebSocket)
#pragma once

#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace haptics {

struct SinusoidProfile {
  double amplitude = 6.5;         //!< A [N]
  double omega = 4.725;           //!< ω [rad/s]
  double phase = -1.5707963267948966;  //!< φ [rad]
  double offset = 6.5;            //!< [N]
};
struct RampProfile {
  double rate = 5.0;  //!< [N/s]
  double max = 13.0;  //!< [N]
};
struct StepProfile {
  double level = 5.0;  //!< [N]
  double at = 0.1;     //!< [s]
};
struct ChirpProfile {
  double amplitude = 3.0;  //!< [N]
  double offset = 5.0;     //!< [N]
  double f0 = 0.5;         //!< start frequency [Hz]
  double f1 = 5.0;         //!< end frequency [Hz]
  double duration = 10.0;  //!< sweep duration D [s]
};
struct TableProfile {
  std::vector<std::pair<double, double>> points{{0.0, 0.0}, {1.0, 5.0}};  //!< [[t s, f N], ...], t increasing
};
struct LiveProfile {
  double initial = 0.0;  //!< force before the first live value arrives [N]
};

using Profile = std::variant<SinusoidProfile, RampProfile, StepProfile, ChirpProfile, TableProfile, LiveProfile>;

//! The profile's type name as used in JSON ("sinusoid", "ramp", ...).
std::string_view ProfileName(const Profile& profile);

struct HandParams {
  double damping = 10.0;   //!< b_h [N·s/m]; a relaxed grip, damps contact impacts
  double stiffness = 0.0;  //!< k_h [N/m]
};

struct OperatorParams {
  Profile profile = SinusoidProfile{};
  HandParams hand;

  void Validate(std::string_view path) const;
};

struct OperatorState {
  double live_force = 0.0;  //!< the latest live value [N] (live profile only)
};

//! Profile force f(t) [N]. Real-time safe.
double ProfileForce(const Profile& profile, const OperatorState& s, double t);
//! Operator force Fh [N] on the master at time t with master state (xm, ẋm). Real-time safe.
double OperatorForce(const OperatorParams& p, const OperatorState& s, double t, double xm, double vm);

}  // namespace haptics
