// Four-channel bilateral controller (19)-(22): acceleration references [m/s²].
//
// Goals (17)-(18): action equals reaction, F̂m + F̂s = 0 (with the RFOB signs,
// F̂m ≈ −Fh and F̂s ≈ +Fe, so Fh = Fe), and xm − xs = 0. With Cp(s) = Kv s + Kp (21)
// on the position difference and Cf = Kf (22) on the force sum:
//
//   (19) ẍm_ref = Kp (xs − xm) + Kv (ẋs − ẋm) − Kf (F̂m + F̂s)
//   (20) ẍs_ref = Kp (xm − xs) + Kv (ẋm − ẋs) − Kf (F̂m + F̂s)
//
// This is the paper's form with its Fm read as the operator's action on the master,
// Fm = −F̂m, and Fs = F̂s: Cf (Fm − Fs) = −Kf (F̂m + F̂s). Units: Kp [1/s²], Kv [1/s],
// Kf [m/s² per N]. The references become currents through the DOB (27):
// I = (Mn ẍref + F̂dis) / Ktn.
#pragma once

#include <string_view>

namespace haptics {

struct ControllerParams {
  double kp = 10000.0;  //!< Kp, position gain [1/s²]
  double kv = 200.0;    //!< Kv, velocity gain [1/s]
  double kf = 1.0;      //!< Kf, force gain [(m/s²)/N]

  void Validate(std::string_view path) const;
};

struct AccelerationRefs {
  double master = 0.0;  //!< ẍm_ref [m/s²]
  double slave = 0.0;   //!< ẍs_ref [m/s²]
};

//! (19)-(20). Real-time safe.
inline AccelerationRefs BilateralReferences(const ControllerParams& c, double xm, double vm, double xs,
                                            double vs, double fhat_m, double fhat_s) {
  const double position = c.kp * (xs - xm) + c.kv * (vs - vm);  // Cp(s)(Xs − Xm), (21)
  const double force = -c.kf * (fhat_m + fhat_s);                // Cf (Fm − Fs), (22)
  return {position + force, -position + force};
}

}  // namespace haptics
