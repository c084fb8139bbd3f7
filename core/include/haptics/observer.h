// Disturbance observer (27) and reaction force observer (28), gd and gob in rad/s.
//
// Both are the same first-order structure on one motor, driven by the current
// reference I [A] and the measured velocity ẋ [m/s]:
//
//   (27) F̂dis   = gd/(s+gd) · (Ktn I + gd Mn ẋ) − gd Mn ẋ
//   (28) F̂reac  = gob/(s+gob) · (Ktn I + gob Mn ẋ − F_int − F_g − F_c − D ẋ) − gob Mn ẋ
//
// The nominal plant Mn ẍ = Ktn I − F_dis gives F_dis = Ktn I − Mn ẍ, and writing
// Mn ẍ as gd Mn ẋ − gd Mn ẋ·gd/(s+gd) moves the derivative into the filter, so only
// velocity is needed. The RFOB additionally removes the modelled friction
// D ẋ + Fc ẋ/(|ẋ| + v_c); F_int and F_g are zero for this horizontal 1-DOF axis. The
// RFOB therefore estimates the reaction against +x motion: ≈ −Fh on the master,
// ≈ +Fe on the slave.
//
// Discretization: the filter state z obeys z' = g (u − z) with
// u = Ktn I + g Mn ẋ − friction(ẋ). With u held over a sample (zero-order hold,
// as the current is), the exact update is
//
//   z[k+1] = z[k] + (1 − e^{−g T}) (u[k] − z[k]),     F̂[k] = z[k] − g Mn ẋ[k]
//
// so a DOB facing a constant disturbance step rises exactly as 1 − e^{−g k T}.
#pragma once

#include <string_view>

#include "haptics/plant.h"

namespace haptics {

struct ObserverParams {
  double cutoff = 1200.0;           //!< g (gd or gob) [rad/s]
  double mass_nominal = 0.12;       //!< Mn [kg]
  double kt_nominal = 10.83;        //!< Ktn [N/A]
  double viscous = 0.0;             //!< modelled D removed by an RFOB, 0 for a DOB [N·s/m]
  double coulomb = 0.0;             //!< modelled Fc removed by an RFOB, 0 for a DOB [N]
  double coulomb_velocity = 1e-3;   //!< v_c of the modelled Coulomb term [m/s]

  void Validate(std::string_view path) const;
};

struct ObserverState {
  double z = 0.0;  //!< low-pass filter state [N]
};

class Observer {
 public:
  Observer() = default;
  //! Validates the params; `sample_time` is T [s].
  Observer(const ObserverParams& params, double sample_time, std::string_view path = "observer");

  //! State with zero estimate for a motor moving at `velocity`.
  ObserverState Initial(double velocity) const;
  //! Current estimate F̂[k] = z[k] − g Mn ẋ[k] [N]. Real-time safe.
  double Estimate(const ObserverState& s, double velocity) const { return s.z - velocity_gain_ * velocity; }
  //! z[k] → z[k+1] with the current reference applied over this sample. Real-time safe.
  void Update(ObserverState& s, double current, double velocity) const {
    double u = p_.kt_nominal * current + velocity_gain_ * velocity;
    // A DOB models no friction: its term is zero, and skipping it saves a division.
    if (models_friction_) u -= FrictionForce(p_.viscous, p_.coulomb, p_.coulomb_velocity, velocity);
    s.z = Lag(s.z, u);
  }
  //! One sample of the filter g/(s+g) itself, y[k+1] = y[k] + (1 − e^{−g T})(u[k] − y[k]):
  //! for a signal that must carry the same lag as the estimate. Real-time safe.
  double Lag(double y, double u) const { return y + blend_ * (u - y); }

  const ObserverParams& params() const { return p_; }

 private:
  ObserverParams p_;
  double blend_ = 0.0;          //!< 1 − e^{−g T}
  double velocity_gain_ = 0.0;  //!< g Mn [N·s/m], the product as (27)-(28) write it
  bool models_friction_ = false;  //!< D or Fc nonzero (an RFOB)
};

}  // namespace haptics
