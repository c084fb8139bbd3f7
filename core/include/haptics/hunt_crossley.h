// Hunt-Crossley baseline estimator: the classic nonlinear contact model fitted online
// by recursive least squares on its log-linearization,
//
//   F̂s = k pⁿ (1 + λ ṗ)   ⇒   log F̂s ≈ log k + n log(p/p_scale) + λ' ṗ/v_scale
//
// φ = [1, log(p/p_scale), ṗ/v_scale], θ = [log k', n, λ'] (rls.h). p = x − x0, x0 the
// slave position at the onset of the current contact (F̂s crossing the contact
// detector from below). Samples with F̂s below `min_force_ratio` × the detector
// threshold are not used (the logarithm of a force near the detection threshold is
// dominated by where contact was detected). The local stiffness at fixed ẋ,
//
//   k_hc = ∂F/∂x = n F(p, ṗ) / p,   F(p, ṗ) = exp(φᵀθ)                         [N/m]
//
// has gradient ∂k_hc/∂θ = k_hc φ + [0, F/p, 0], so var(k_hc) = σ² gᵀPg.
#pragma once

#include <string_view>

#include "haptics/rls.h"

namespace haptics {

struct HuntCrossleyEstimatorParams {
  RlsParams rls{.forgetting = 0.999, .initial_variance = 100.0, .position_scale = 1e-3, .velocity_scale = 0.05};
  double min_force_ratio = 4.0;  //!< learn above this × the contact detector's force [-]

  void Validate(std::string_view path) const;
};

struct HuntCrossleyState {
  RlsFit fit;
  double onset = 0.0;      //!< x0 [m]
  bool in_contact = false;
  double k_held = 0.0;     //!< last identified stiffness [N/m]
};

class HuntCrossleyEstimator {
 public:
  HuntCrossleyEstimator() = default;
  explicit HuntCrossleyEstimator(const HuntCrossleyEstimatorParams& params, std::string_view path = "estimator.hc");

  HuntCrossleyState Initial() const;
  //! One update with the slave state and the RFOB force; `contact_force` is the contact
  //! detector's threshold [N]. Returns the published estimate (k_sd in k of RlsEstimate).
  //! Real-time safe.
  RlsEstimate Update(HuntCrossleyState& s, double x, double v, double force, double contact_force) const;

  //! Update in its parts, so that the caller can pair the RLS step with another
  //! (RlsStepPair): the contact bookkeeping and the regressor, then, after
  //! RlsStep(s.fit, r.phi, r.y) where r.usable, the estimate.
  struct Regression {
    Eigen::Vector3d phi;  //!< [1, log(p/p_scale), ṗ/v_scale]
    double y = 0.0;       //!< log F̂s
    double p = 0.0;       //!< [m]
    bool usable = false;  //!< learn on this sample
  };
  Regression Regressor(HuntCrossleyState& s, double x, double v, double force, double contact_force) const;
  RlsEstimate Estimate(HuntCrossleyState& s, const Regression& r) const;

  const HuntCrossleyEstimatorParams& params() const { return p_; }

 private:
  HuntCrossleyEstimatorParams p_;
};

}  // namespace haptics
