// Motor plant: one linear motor with its moving load (master or slave), +x toward
// the environment.
//
//   Ma ẍ = Kta I + F_ext(x, ẋ) − D ẋ − Fc ẋ / (|ẋ| + v_c)                      [N]
//
// Ma, Kta are the actual mass and torque (force) constant; the controller and the
// observers only know the nominal Mn, Ktn, which may differ (ΔM, ΔKt of (25)-(26)).
// F_ext is the operator force on the master (+Fh) and the environment reaction on
// the slave (−Fe). Coulomb friction uses the smoothed sign ẋ/(|ẋ| + v_c), the same
// form as the paper's (10), so that the ODE stays Lipschitz at ẋ = 0 (v_c sets the
// width of the transition) and costs no transcendental function per sub-step.
//
// Integration: semi-implicit (symplectic) Euler over `substeps` equal sub-steps of
// the sample time, the motor current held (zero-order hold of the DAC) and F_ext
// re-evaluated at every sub-step, so stiff contact (steel, 1.2e5 N/m on 0.12 kg,
// ω·T = 0.1) stays well inside the method's stability bound ω·h < 2.
#pragma once

#include <cmath>
#include <string_view>

namespace haptics {

struct MotorParams {
  double mass = 0.12;              //!< Ma, actual moving mass [kg]
  double mass_nominal = 0.12;      //!< Mn, nominal mass known to the controller [kg]
  double kt = 10.83;               //!< Kta, actual force constant [N/A]
  double kt_nominal = 10.83;       //!< Ktn, nominal force constant [N/A]
  double viscous = 0.5;            //!< D, viscous friction [N·s/m]
  double coulomb = 0.05;           //!< Fc, Coulomb friction [N]
  double coulomb_velocity = 1e-3;  //!< v_c, width of the smoothed sign [m/s]
  int substeps = 2;                //!< plant sub-steps per sample [-]

  void Validate(std::string_view path) const;
};

struct MotorState {
  double x = 0.0;  //!< position [m]
  double v = 0.0;  //!< velocity [m/s]
  double a = 0.0;  //!< acceleration of the last sub-step [m/s²]
};

//! Friction force opposing motion, D ẋ + Fc ẋ/(|ẋ| + v_c) [N].
inline double FrictionForce(double viscous, double coulomb, double coulomb_velocity, double v) {
  return viscous * v + coulomb * v / (std::abs(v) + coulomb_velocity);
}

//! Advances the motor by `dt` seconds with `current` [A] held. `external_force(x, v)`
//! returns F_ext [N] and is called once per sub-step. Real-time safe.
template <class ExternalForce>
MotorState StepMotor(const MotorParams& p, MotorState s, double current, ExternalForce&& external_force,
                     double dt) {
  const double h = dt / p.substeps;
  const double drive = p.kt * current;
  for (int i = 0; i < p.substeps; ++i) {
    const double force = drive + external_force(s.x, s.v) - FrictionForce(p.viscous, p.coulomb, p.coulomb_velocity, s.v);
    s.a = force / p.mass;
    s.v += s.a * h;
    s.x += s.v * h;
  }
  return s;
}

//! (23)-(26): the total disturbance the DOB (27) estimates on a motor whose actual mass
//! and force constant differ from the nominal ones [N]:
//!   F_dis = F_L + ΔM ẍ − ΔKt I,  ΔM = Ma − Mn (25),  ΔKt = Kta − Ktn (26),
//! with F_L = F_int + F_ext + F_coulomb + D ẋ (23) the load (F_int = 0 on this axis;
//! F_ext here is the force resisting +x motion, −Fh on the master, +Fe on the slave).
//! Then Mn ẍ = Ktn I − F_dis holds exactly.
inline double TotalDisturbance(const MotorParams& p, double resisting_force, double v, double a, double current) {
  const double load = resisting_force + FrictionForce(p.viscous, p.coulomb, p.coulomb_velocity, v);  // (23)
  return load + (p.mass - p.mass_nominal) * a - (p.kt - p.kt_nominal) * current;                  // (24)
}

}  // namespace haptics

