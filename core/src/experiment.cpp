#include "haptics/experiment.h"

#include <cmath>

#include "haptics/check.h"

namespace haptics {
namespace {

ObserverParams DobParams(const ExperimentConfig& c) {
  return {.cutoff = c.observer.gd, .mass_nominal = c.plant.mass_nominal, .kt_nominal = c.plant.kt_nominal};
}

ObserverParams RfobParams(const ExperimentConfig& c) {
  return {.cutoff = c.observer.gob,
          .mass_nominal = c.plant.mass_nominal,
          .kt_nominal = c.plant.kt_nominal,
          .viscous = c.observer.viscous,
          .coulomb = c.observer.coulomb,
          .coulomb_velocity = c.plant.coulomb_velocity};
}

const ExperimentConfig& Validated(const ExperimentConfig& c) {
  c.Validate();
  return c;
}

}  // namespace

void EstimatorParams::Validate(std::string_view path) const {
  smnn.Validate(JoinPath(path, "smnn"));
  rls.Validate(JoinPath(path, "rls"));
  hc.Validate(JoinPath(path, "hc"));
  CheckRange(JoinPath(path, "contact_force"), contact_force, 0.0, 100.0);
}

void ObserverGains::Validate(std::string_view path) const {
  CheckPositive(JoinPath(path, "gd"), gd, 1e6);
  CheckPositive(JoinPath(path, "gob"), gob, 1e6);
  CheckRange(JoinPath(path, "viscous"), viscous, 0.0, 1e4);
  CheckRange(JoinPath(path, "coulomb"), coulomb, 0.0, 1e3);
}

void ExperimentConfig::Validate() const {
  CheckRange("sample_time", sample_time, 1e-6, 1e-2);
  plant.Validate("plant");
  observer.Validate("observer");
  controller.Validate("controller");
  operator_input.Validate("operator");
  estimator.Validate("estimator");
  if (!environment) throw ParamError("environment", "missing");
}

Experiment::Experiment(ExperimentConfig config)
    : config_(Validated(config)),
      dob_(DobParams(config_), config_.sample_time, "observer"),
      rfob_(RfobParams(config_), config_.sample_time, "observer"),
      smnn_(config_.estimator.smnn),
      rls_(config_.estimator.rls),
      hc_(config_.estimator.hc) {
  Reset();
}

void Experiment::Reset() {
  state_ = ExperimentState{};
  state_.dob_m = dob_.Initial(0.0);
  state_.dob_s = dob_.Initial(0.0);
  state_.rfob_m = rfob_.Initial(0.0);
  state_.rfob_s = rfob_.Initial(0.0);
  if (const auto* live = std::get_if<LiveProfile>(&config_.operator_input.profile)) {
    state_.operator_input.live_force = live->initial;
  }
  state_.smnn = smnn_.Initial(config_.seed);
  state_.rls = rls_.Initial();
  state_.hc = hc_.Initial();
}

void Experiment::SetEnvironment(EnvironmentPtr environment) {
  if (!environment) return;
  config_.environment = std::move(environment);
  state_.smnn = smnn_.Initial(config_.seed);
  state_.rls = rls_.Initial();
  state_.hc = hc_.Initial();
}

void Experiment::SetOperator(const OperatorParams& params) {
  params.Validate("operator");
  config_.operator_input = params;
}

const TelemetryRecord& Experiment::Step() {
  ExperimentState& st = state_;
  if (st.fault) return st.last;
  const double T = config_.sample_time;
  const double t = st.step * T;
  const MotorParams& plant = config_.plant;
  const Environment& env = *config_.environment;

  // 1. Sample the sensors (positions, velocities) and the operator's force.
  const MotorState master = st.master;
  const MotorState slave = st.slave;
  const double f_h = OperatorForce(config_.operator_input, st.operator_input, t, master.x, master.v);

  // 2. Observers (27)-(28) from their state at this sample.
  const double fdis_m = dob_.Estimate(st.dob_m, master.v);
  const double fdis_s = dob_.Estimate(st.dob_s, slave.v);
  const double fhat_m = rfob_.Estimate(st.rfob_m, master.v);
  const double fhat_s = rfob_.Estimate(st.rfob_s, slave.v);

  // 3. Bilateral control (19)-(22) and DOB compensation: I = (Mn ẍref + F̂dis)/Ktn.
  const AccelerationRefs ref =
      BilateralReferences(config_.controller, master.x, master.v, slave.x, slave.v, fhat_m, fhat_s);
  const double i_m = (plant.mass_nominal * ref.master + fdis_m) / plant.kt_nominal;
  const double i_s = (plant.mass_nominal * ref.slave + fdis_s) / plant.kt_nominal;

  // 4. Observers see the currents they will apply over this sample.
  ObserverState dob_m = st.dob_m, dob_s = st.dob_s, rfob_m = st.rfob_m, rfob_s = st.rfob_s;
  dob_.Update(dob_m, i_m, master.v);
  dob_.Update(dob_s, i_s, slave.v);
  rfob_.Update(rfob_m, i_m, master.v);
  rfob_.Update(rfob_s, i_s, slave.v);

  // 5. Estimators on the slave's sample: SMNN (3)-(10), (30), and the RLS Kelvin-Voigt
  //    and Hunt-Crossley baselines.
  const bool in_contact = fhat_s > config_.estimator.contact_force;
  //    The SMNN's target F̂s is the reaction force through the RFOB's low-pass (28), so
  //    with input.match_observer its position input goes through the same recursion: both
  //    carry the same lag (the filtered-regressor form of equation-error identification).
  //    Without it a fast press reads as force lagging position, which a map of x alone
  //    cannot absorb: on a 1 kN/m spring pressed at 20 mm/s, 0.8 ms of lag is 0.017 mm,
  //    a fifth of the first 0.08 mm of contact. The velocity input stays as measured.
  const bool matched = config_.estimator.smnn.input.match_observer;
  const SmnnEval nn = smnn_.Evaluate(st.smnn, matched ? st.smnn_x : slave.x, slave.v);
  double s = nn.force - fhat_s;
  if (config_.estimator.smnn_learn == LearnWhen::kAlways || in_contact) s = smnn_.Learn(st.smnn, nn, fhat_s);
  const StiffnessEstimate k_nn = smnn_.Identify(st.smnn, nn, in_contact);
  //    The two baselines' RLS steps, paired where both learn (RlsStepPair: bit for bit
  //    the two steps).
  Eigen::Vector3d phi_kv;
  const bool learn_kv = rls_.Regressor(st.rls, slave.x, slave.v, in_contact, phi_kv);
  const HuntCrossleyEstimator::Regression hc_r =
      hc_.Regressor(st.hc, slave.x, slave.v, fhat_s, config_.estimator.contact_force);
  if (learn_kv && hc_r.usable) {
    RlsStepPair(st.rls.fit, phi_kv, fhat_s, rls_.params(), st.hc.fit, hc_r.phi, hc_r.y, hc_.params().rls);
  } else if (learn_kv) {
    RlsStep(st.rls.fit, phi_kv, fhat_s, rls_.params());
  } else if (hc_r.usable) {
    RlsStep(st.hc.fit, hc_r.phi, hc_r.y, hc_.params().rls);
  }
  const RlsEstimate kv = rls_.Estimate(st.rls);
  const RlsEstimate hc = hc_.Estimate(st.hc, hc_r);

  // 6. Plants over [t, t + T]: operator force held on the master, environment in the
  //    loop of every slave sub-step.
  const Contact contact = env.Evaluate(slave.x, slave.v);
  const MotorState master_next = StepMotor(plant, master, i_m, [f_h](double, double) { return f_h; }, T);
  //    The first sub-step starts at (slave.x, slave.v), where `contact` was just evaluated
  //    (Evaluate is const and pure): reused, not evaluated twice.
  const MotorState slave_next = StepMotor(
      plant, slave, i_s,
      [&env, &contact, first = true](double x, double v) mutable {
        if (first) {
          first = false;
          return -contact.force;
        }
        return -env.Evaluate(x, v).force;
      },
      T);

  // 7. Commit, unless the loop diverged: then keep the last good state and stop.
  const double check = master_next.x + master_next.v + slave_next.x + slave_next.v + dob_m.z + dob_s.z + rfob_m.z +
                       rfob_s.z + i_m + i_s + f_h;
  const bool in_travel = std::abs(master_next.x) <= kTravelLimit && std::abs(slave_next.x) <= kTravelLimit;
  if (!std::isfinite(check) || !in_travel) {
    st.fault = true;
    return st.last;
  }
  st.master = master_next;
  st.slave = slave_next;
  st.dob_m = dob_m;
  st.dob_s = dob_s;
  st.rfob_m = rfob_m;
  st.rfob_s = rfob_s;
  st.smnn_x = rfob_.Lag(st.smnn_x, slave.x);
  ++st.step;

  // 8. Telemetry of this sample.
  TelemetryRecord& r = st.last;
  r.t = t;
  r.x_m = master.x;
  r.x_s = slave.x;
  r.v_m = master.v;
  r.v_s = slave.v;
  r.f_h = f_h;
  r.f_e = contact.force;
  r.fhat_m = fhat_m;
  r.fhat_s = fhat_s;
  r.f_nn = nn.force;
  r.s = s;
  r.k_nn = k_nn.k;
  r.k_sd = k_nn.sd;
  r.k_ok = k_nn.ok ? 1.0 : 0.0;
  r.k_rls_ok = kv.ok ? 1.0 : 0.0;
  r.k_hc = hc.k;
  r.k_hc_ok = hc.ok ? 1.0 : 0.0;
  r.k_true = contact.stiffness;
  r.k_rls = kv.k;
  r.b_rls = kv.b;
  r.i_m = i_m;
  r.i_s = i_s;
  r.p = std::max(0.0, slave.x - env.surface());
  return r;
}

}  // namespace haptics
