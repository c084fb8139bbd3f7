// Recursive-least-squares Kelvin-Voigt baseline estimator.
//
//   F̂s = k (x − x0) + b ẋ = k x + b ẋ + c,     c = −k x0  (x0, the rest position,
//                                                          is not known)
// with regressor φ = [ (x − x_ref)/x_scale, ẋ/v_scale, 1 ] and parameters θ = [k', b', c'],
// x_ref the slave position at the onset of the current contact (conditioning only:
// the intercept absorbs it). Exponentially weighted RLS with forgetting factor λ:
//
//   K = P φ / (λ + φᵀ P φ),   θ ← θ + K (F̂s − φᵀ θ),   P ← (P − K φᵀ P) / λ
//
// It learns only in contact (the caller's contact detector, F̂s above a threshold);
// out of contact θ and P are frozen. The trace of P is capped at its initial value so that forgetting
// without excitation cannot wind the covariance up.
#pragma once

#include <Eigen/Core>
#include <string_view>

namespace haptics {

struct RlsParams {
  double forgetting = 0.999;      //!< λ [-], memory ≈ T/(1−λ)
  double initial_variance = 1e4;  //!< P(0) = initial_variance · I (scaled regressors)
  double position_scale = 1e-3;   //!< x_scale [m]
  double velocity_scale = 0.05;   //!< v_scale [m/s]

  void Validate(std::string_view path) const;
};

struct RlsState {
  Eigen::Vector3d theta = Eigen::Vector3d::Zero();  //!< [k', b', c'] in scaled units
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  double contact_reference = 0.0;  //!< x_ref [m]
  bool in_contact = false;
};

struct RlsEstimate {
  double k = 0.0;  //!< [N/m]
  double b = 0.0;  //!< [N·s/m]
};

class RlsEstimator {
 public:
  RlsEstimator() = default;
  explicit RlsEstimator(const RlsParams& params, std::string_view path = "estimator.rls");

  RlsState Initial() const;
  //! One RLS update with the slave state and the RFOB force; frozen while
  //! `in_contact` is false. Real-time safe.
  void Update(RlsState& s, double x, double v, double force, bool in_contact) const;
  RlsEstimate Estimate(const RlsState& s) const;

  const RlsParams& params() const { return p_; }

 private:
  RlsParams p_;
};

}  // namespace haptics
