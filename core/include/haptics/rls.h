// The classic baselines beside the SMNN: recursive least squares on three parameters,
// exponentially weighted with forgetting factor λ,
//
//   K = P φ / (λ + φᵀ P φ),   θ ← θ + K (y − φᵀ θ),   P ← (P − K φᵀ P) / λ
//
// with the trace of P capped at 3·P(0) so that forgetting without excitation cannot wind
// the covariance up. σ² is the recent variance of the a-priori error y − φᵀθ (exponential
// average over `residual_samples`), so the covariance of θ is ≈ σ² P and the variance of
// a stiffness k = k(θ) is σ² gᵀPg with g = ∂k/∂θ. A stiffness is identified while in
// contact and sd ≤ sd_ratio·|k|; the published value holds its last identified value
// otherwise, like the SMNN's.
//
// Kelvin-Voigt (RlsEstimator):
//   F̂s = k (x − x0) + b ẋ = k x + b ẋ + c,     c = −k x0  (the rest position x0 is unknown)
// with regressor φ = [ (x − x_ref)/x_scale, ẋ/v_scale, 1 ], θ = [k', b', c'], x_ref the
// slave position at the onset of the current contact (conditioning only: the intercept
// absorbs it). Learns only in contact (the caller's detector, F̂s above a threshold);
// out of contact θ and P are frozen.
#pragma once

#include <Eigen/Core>
#include <string_view>

namespace haptics {

struct RlsParams {
  double forgetting = 0.999;      //!< λ [-], memory ≈ T/(1−λ)
  double initial_variance = 1e4;  //!< P(0) = initial_variance · I (scaled regressors)
  double position_scale = 1e-3;   //!< x_scale [m]
  double velocity_scale = 0.05;   //!< v_scale [m/s]
  double sd_ratio = 0.05;         //!< identified while sd(k) ≤ sd_ratio·|k| [-]
  double residual_samples = 1000; //!< averaging length of σ² [samples]

  void Validate(std::string_view path) const;
};

//! The three-parameter fit shared by the baselines.
struct RlsFit {
  Eigen::Vector3d theta = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  //!< P
  double residual_var = 0.0;                             //!< σ²
  long long updates = 0;
};

//! P(0) = initial_variance · I.
RlsFit InitialFit(const RlsParams& p);
//! One RLS step on (φ, y); a step that would make θ or P non-finite is skipped.
//! Real-time safe.
void RlsStep(RlsFit& fit, const Eigen::Vector3d& phi, double y, const RlsParams& p);
//! Two independent RLS steps at once, `a` in one lane of SSE2 vectors and `b` in the
//! other: each lane performs RlsStep's operations in RlsStep's order, so the result is
//! bit for bit that of RlsStep(a, …) and RlsStep(b, …) (RlsTest.PairIsTwoSteps). The
//! step's two baselines learn on the same samples: paired, they cost one step's
//! arithmetic. Real-time safe.
void RlsStepPair(RlsFit& a, const Eigen::Vector3d& phi_a, double y_a, const RlsParams& pa, RlsFit& b,
                 const Eigen::Vector3d& phi_b, double y_b, const RlsParams& pb);
//! σ² gᵀPg: the variance of a function of θ with gradient g.
double RlsVariance(const RlsFit& fit, const Eigen::Vector3d& g);

struct RlsState {
  RlsFit fit;
  double contact_reference = 0.0;  //!< x_ref [m]
  bool in_contact = false;
  double k_held = 0.0;             //!< last identified stiffness [N/m]
};

struct RlsEstimate {
  double k = 0.0;     //!< published stiffness [N/m] (held while not identified)
  double b = 0.0;     //!< [N·s/m]
  double k_sd = 0.0;  //!< [N/m]
  bool ok = false;    //!< identified
};

class RlsEstimator {
 public:
  RlsEstimator() = default;
  explicit RlsEstimator(const RlsParams& params, std::string_view path = "estimator.rls");

  RlsState Initial() const;
  //! One RLS update with the slave state and the RFOB force; frozen while
  //! `in_contact` is false. Real-time safe. Equal to Regressor, then RlsStep(s.fit, φ,
  //! force) when it returns true.
  void Update(RlsState& s, double x, double v, double force, bool in_contact) const;
  //! The contact bookkeeping of Update and its regressor φ; false while out of contact
  //! (nothing to learn).
  bool Regressor(RlsState& s, double x, double v, bool in_contact, Eigen::Vector3d& phi) const;
  //! The published estimate; updates the held value. Real-time safe.
  RlsEstimate Estimate(RlsState& s) const;

  const RlsParams& params() const { return p_; }

 private:
  RlsParams p_;
};

}  // namespace haptics
