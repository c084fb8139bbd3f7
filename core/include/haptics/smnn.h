// Sliding mode feedback-error-learning neural network (SMNN), (3)-(10), and its
// stiffness (30). p inputs, n hidden tanh neurons, one linear output.
//
//   (8)  τ_Hi = f(Σ_j w1_ij x_j),  f = tanh
//   (9)  NNF  = Σ_i w2_i τ_Hi                                            [N]
//   (3)  S    = NNF − F_env        (F_env: the RFOB estimate F̂s online)  [N]
//   (10) sign(S) = S / (|S| + σ)
//   (6)  ẇ1_ij = −α sign(S) w2_i x_j / (XᵀX)
//   (7)  ẇ2_i  = −α sign(S) τ_Hi / (T_Hᵀ T_H)
//   (30) k = ∂NNF/∂x = Σ_i w2_i f'(a_i) w1_i,pos / position_scale        [N/m]
//
// Inputs X = [ (x − position_offset)/position_scale, ẋ/velocity_scale, (1) ]: the
// normalization is part of the network, and (30) differentiates through it.
// The optional bias input is 1. Both laws use the weights of the same instant.
//
// Time base. The laws are ODEs in time; they are integrated once per sample with
// explicit Euler over `law_dt` seconds. With law_dt equal to the sample time the laws
// run exactly as written in continuous time. Along (6)-(7) the output slews at
//   dNNF/dt = −α sign(S) (1 + Σ_i w2_i² f'(a_i))          [N per law-second],
// so α = 2.8 at law_dt = T = 0.1 ms moves NNF only a few N/s, slower than the
// operator's force (~30 N/s). law_dt > T makes that rate explicit; inside the
// boundary layer |S| < σ the per-sample gain α·law_dt·(1+G)/σ must stay below ~1
// for the discrete law not to chatter.
//
// Guards. XᵀX and T_HᵀT_H are floored at 1e-12 (the paper divides by them; with
// no bias input X = 0 is reachable). `weight_bound` > 0 projects each hidden row
// W1_i and each w2_i back onto the bounds B_W1, B_W2 of (15)-(16). An update that
// makes any weight or the output non-finite is rejected: the last good weights stay
// and `nonfinite_events` counts it.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string_view>

namespace haptics {

inline constexpr int kMaxNeurons = 64;
inline constexpr int kMaxInputs = 3;

using InputVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxInputs, 1>;
using HiddenVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxNeurons, 1>;
using InputWeights = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxNeurons, kMaxInputs>;

struct InputScaling {
  double position_offset = 0.0;  //!< subtracted from x [m]
  double position_scale = 1e-3;  //!< x units per unit input [m]
  double velocity_scale = 0.05;  //!< ẋ units per unit input [m/s]
  bool bias = true;              //!< append a constant input 1
};

struct SmnnParams {
  int neurons = 12;           //!< n hidden neurons [-]
  double alpha = 2.8;         //!< α, learning rate [N/s in law time]
  double sigma = 0.015;       //!< σ, chattering threshold of (10) [N]
  double init_weight = 1.0;   //!< initial weights uniform in [−init_weight, init_weight]
  double law_dt = 1e-4;       //!< Δt integrating (6)-(7) once per sample [s]
  double weight_bound = 0.0;  //!< B_W1 = B_W2 projection, 0 = off
  InputScaling input;

  int inputs() const { return input.bias ? 3 : 2; }
  void Validate(std::string_view path) const;
};

struct SmnnState {
  InputWeights w1;           //!< W1 (n × p)
  HiddenVector w2;           //!< W2 (n × 1)
  long long updates = 0;           //!< learning steps taken
  long long nonfinite_events = 0;  //!< rejected non-finite updates
};

//! One forward pass: everything (6)-(10) and (30) need at this instant.
struct SmnnEval {
  InputVector input;    //!< X, normalized
  HiddenVector hidden;  //!< T_H
  double force = 0.0;      //!< NNF [N]
  double stiffness = 0.0;  //!< ∂NNF/∂x [N/m]
  double damping = 0.0;    //!< ∂NNF/∂ẋ [N·s/m]
};

class Smnn {
 public:
  Smnn() = default;
  explicit Smnn(const SmnnParams& params, std::string_view path = "estimator.smnn");

  //! Weights uniform in [−init_weight, init_weight] from a SplitMix/mt19937_64 stream.
  SmnnState Initial(std::uint64_t seed) const;
  //! (8), (9), (30). Real-time safe: no allocation.
  SmnnEval Evaluate(const SmnnState& s, double x, double v) const;
  //! (3), (6), (7), (10) for one sample at the point `e` was evaluated at; returns S.
  //! Real-time safe: no allocation.
  double Learn(SmnnState& s, const SmnnEval& e, double target) const;

  const SmnnParams& params() const { return p_; }

 private:
  SmnnParams p_;
};

//! A trained network: structure plus weights, immutable once built (memorized model,
//! network environment).
struct SmnnModel {
  Smnn network;
  SmnnState weights;
};

}  // namespace haptics
