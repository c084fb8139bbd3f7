// Experiment: the paper's haptic loop (Figs. 1-3) composed from its blocks. One
// Step() is one sample T; its body reads as the tick, in order.
#pragma once

#include <cstdint>
#include <string_view>
#include <utility>

#include "haptics/bilateral.h"
#include "haptics/environment.h"
#include "haptics/hunt_crossley.h"
#include "haptics/observer.h"
#include "haptics/operator.h"
#include "haptics/plant.h"
#include "haptics/rls.h"
#include "haptics/smnn.h"
#include "haptics/telemetry.h"

namespace haptics {

enum class LearnWhen { kAlways, kContact };

//! Travel of each motor [m]: a state beyond it is a diverged loop (a fault), as a real
//! device's end stops would trip.
inline constexpr double kTravelLimit = 1.0;

struct EstimatorParams {
  SmnnParams smnn = IdentifyingSmnnParams();  //!< see smnn.h; SmnnParams{} is the paper's exact law
  RlsParams rls;
  HuntCrossleyEstimatorParams hc;
  LearnWhen smnn_learn = LearnWhen::kAlways;  //!< SMNN learns every sample, or in contact only
  double contact_force = 0.05;                //!< contact detector: F̂s above this [N]

  void Validate(std::string_view path) const;
};

struct ObserverGains {
  double gd = 1200.0;      //!< DOB cutoff (27) [rad/s]
  double gob = 1200.0;     //!< RFOB cutoff (28) [rad/s]
  double viscous = 0.5;    //!< friction D modelled in the RFOB [N·s/m]
  double coulomb = 0.05;   //!< friction Fc modelled in the RFOB [N]

  void Validate(std::string_view path) const;
};

struct ExperimentConfig {
  double sample_time = 1e-4;  //!< T [s], paper: 0.1 ms
  std::uint64_t seed = 1;     //!< initial SMNN weights
  MotorParams plant;          //!< both motors
  ObserverGains observer;
  ControllerParams controller;
  OperatorParams operator_input;
  EnvironmentPtr environment;  //!< never null after loading
  EstimatorParams estimator;

  //! Validates every block (the environment validates when it is built).
  void Validate() const;
};

struct ExperimentState {
  long long step = 0;
  MotorState master, slave;
  ObserverState dob_m, dob_s, rfob_m, rfob_s;
  OperatorState operator_input;
  SmnnState smnn;
  RlsState rls;
  HuntCrossleyState hc;
  double smnn_x = 0.0;  //!< the slave position through the RFOB's filter [m] (input.match_observer)
  TelemetryRecord last;
  //! A plant or observer state went non-finite, or a motor left its travel of
  //! ±kTravelLimit (an unstable configuration): the step that caused it was discarded
  //! and stepping has stopped until Reset().
  bool fault = false;
};

class Experiment {
 public:
  explicit Experiment(ExperimentConfig config);

  //! Advances one sample and returns its telemetry. Real-time safe: no allocation,
  //! no locks, no I/O. After a fault it returns the last good record unchanged.
  const TelemetryRecord& Step();
  //! True once the loop has diverged (see ExperimentState::fault).
  bool faulted() const { return state_.fault; }
  //! Back to t = 0 with the initial weights of `seed`.
  void Reset();

  //! Live operator force for the `live` profile, effective from the next step.
  void SetLiveForce(double force) { state_.operator_input.live_force = force; }
  //! Swaps the environment at a step boundary (no allocation: pointer swap). The
  //! estimators start a new identification: SMNN weights, latches and the baselines reset.
  void SetEnvironment(EnvironmentPtr environment);
  //! Replaces the operator profile and hand.
  void SetOperator(const OperatorParams& params);
  //! Real-time variant of SetOperator for an already validated `params`: swaps it in
  //! at a step boundary and hands the old operator back in `params`, so that no
  //! allocation or deallocation happens on the caller's (real-time) thread.
  void SwapOperator(OperatorParams& params) noexcept { std::swap(config_.operator_input, params); }

  const ExperimentConfig& config() const { return config_; }
  const ExperimentState& state() const { return state_; }
  const Smnn& network() const { return smnn_; }
  double time() const { return state_.step * config_.sample_time; }

 private:
  ExperimentConfig config_;
  Observer dob_, rfob_;
  Smnn smnn_;
  RlsEstimator rls_;
  HuntCrossleyEstimator hc_;
  ExperimentState state_;
};

}  // namespace haptics
