#include "haptics/observer.h"

#include <cmath>

#include "haptics/check.h"
#include "haptics/plant.h"

namespace haptics {

void ObserverParams::Validate(std::string_view path) const {
  CheckPositive(JoinPath(path, "cutoff"), cutoff, 1e6);
  CheckPositive(JoinPath(path, "mass_nominal"), mass_nominal, 1e3);
  CheckPositive(JoinPath(path, "kt_nominal"), kt_nominal, 1e4);
  CheckRange(JoinPath(path, "viscous"), viscous, 0.0, 1e4);
  CheckRange(JoinPath(path, "coulomb"), coulomb, 0.0, 1e3);
  CheckPositive(JoinPath(path, "coulomb_velocity"), coulomb_velocity, 1.0);
}

Observer::Observer(const ObserverParams& params, double sample_time, std::string_view path) : p_(params) {
  p_.Validate(path);
  CheckPositive("sample_time", sample_time, 1.0);
  blend_ = -std::expm1(-p_.cutoff * sample_time);
  velocity_gain_ = p_.cutoff * p_.mass_nominal;
  models_friction_ = p_.viscous != 0.0 || p_.coulomb != 0.0;
}

ObserverState Observer::Initial(double velocity) const { return {velocity_gain_ * velocity}; }

}  // namespace haptics
