// Sliding mode feedback-error-learning neural network (SMNN), (3)-(10), and its
// stiffness (30). p inputs, n hidden tanh neurons, one linear output.
//
//   (8)  τ_Hi = f(Σ_j w1_ij x_j),  f = tanh
//   (9)  NNF  = Σ_i w2_i τ_Hi                                            [N]
//   (3)  S    = NNF − F_env        (F_env: the RFOB estimate F̂s online)  [N]
//   (10) sign(S) = S / (|S| + σ)
//   (6)  ẇ1_ij = −α sign(S) w2_i x_j / (XᵀX)                  (× hidden_rate)
//   (6') ẇ1_ij = −α sign(S) w2_i f'(a_i) x_j / (XᵀX)           (hidden_slope)
//   (7)  ẇ2_i  = −α sign(S) τ_Hi / (T_Hᵀ T_H)                  (metric = kEuclidean)
//   (7') ẇ2    = −α sign(S) P T_H / (T_Hᵀ P T_H + c (1 − |sign(S)|))   (metric = kInformation)
//   (30) k = ∂NNF/∂x = Σ_i w2_i f'(a_i) w1_i,pos / scale                 [N/m]
//
// Inputs X = [ (x − origin)/scale, ẋ/velocity unit, (1) ]: the normalization is part
// of the network, and (30) differentiates through it. The optional bias input is 1.
// Both laws use the weights of the same instant. With the defaults every law and
// input is exactly the paper's (origin = position_offset, scale = position_scale,
// Euclidean normalization, hidden_rate 1).
//
// Time base. The laws are ODEs in time; they are integrated once per sample with
// explicit Euler over `law_dt` seconds. With law_dt equal to the sample time the laws
// run exactly as written in continuous time. Along (6)-(7) the output slews at
//   dNNF/dt = −α sign(S) (1 + hidden_rate Σ_i w2_i² f'(a_i))   [N per law-second],
// so α = 2.8 at law_dt = T = 0.1 ms moves NNF only a few N/s, slower than the
// operator's force (~30 N/s). law_dt > T makes that rate explicit; inside the
// boundary layer |S| < σ the per-sample gain α·law_dt·(1+G)/σ must stay below ~1
// for the discrete law not to chatter.
//
// Information metric (7'). (7) moves W2 along the minimum-Euclidean-norm direction
// that changes NNF at the current input by −α sign(S) dt. Any direction d with
// T_Hᵀd = 1 gives the same Ṡ, so the sliding condition (5) and the bound (11) are
// unchanged; (7') takes the minimum-norm direction in the metric of the past hidden
// outputs, P = (Σ λ^k T_H T_Hᵀ + λ^K/P0 I)⁻¹, updated by the recursive-least-squares
// recursion P ← (P − P T_H T_Hᵀ P / (λ + T_HᵀPT_H)) / λ. Corrections then go where
// past data does not pin the map, instead of shifting the whole map to fit the
// present sample: with slowly moving inputs the Euclidean law tracks F̂s by
// re-shifting weights and ∂NNF/∂x is arbitrary; (7') tracks and identifies. The
// division by λ is skipped while tr P > metric_trace_max·n·P0 (anti-windup for long
// runs in directions the data never excites).
//
// Boundary-layer damping c (`boundary_damping`, 0: the normalization of (7') is q =
// T_HᵀPT_H alone). Along (7') the output at the present input moves by
// −α sign(S) dt · q/(q + c(1 − |sign(S)|)). Outside the boundary layer (|S| ≫ σ,
// |sign(S)| → 1) that is the paper's −α sign(S) dt: the reaching law, the sliding
// condition (5) and the bound (11) are unchanged. Inside it, with c = 0, every sample
// removes a fixed share of its own residual however well past data pins the map there
// (q small): the map tracks each sample's noise and ∂NNF/∂x wanders with it. With c > 0
// the step there is the recursive-least-squares gain P T_H/(T_HᵀPT_H + c), c in the
// place of λ (the sample's noise against the metric's prior): where the data already
// pins the map the law averages new samples instead of tracking them, and where it
// does not (q ≫ c) it learns as fast as before. 0.1 sits in the middle of the range
// (0.03-0.5) where every group of the fidelity matrix improved; at 1 the averaging is
// too slow to keep S within the fit test (README, Fidelity). With the information metric the
// output weights are the only fast learners; hidden_rate scales (6) (0 keeps W1 at its
// random initial value: a random-feature network).
//
// Hidden slope (6'). (6) moves every hidden row by w2_i x_j whatever its neuron's
// slope; the bound (13) on f' is what the convergence proof uses. Offline, over many
// epochs, that keeps pushing saturated neurons further into saturation and the map
// goes flat (∂NNF/∂x → 0). (6') weights the row by f'(a_i) = 1 − τ_i², the chain rule
// of (8)-(9): ∂NNF/∂w1_ij = w2_i f'(a_i) x_j. Memorization uses it.
//
// Contact-relative coordinates (optional, no prior knowledge of surface or material).
// origin_force > 0: the position origin is x at the first sample whose target exceeds
// origin_force (contact detected from F̂s); scale_force > 0: the position unit is
// scale_factor·(x − origin) at the first sample whose target exceeds scale_force (the
// penetration that produced a reference force, so every material spans a comparable
// input range). Learning starts once both are latched; the latched values live in the
// state (Reset/Initial clears them). velocity_rate > 0: once the position unit latches,
// the velocity unit is velocity_rate × that unit (per second), so that every material
// sees the same input geometry in velocity too; with a fixed velocity_scale a soft spring
// (1 kN/m, pressed 13 mm at 40 mm/s) spans 0.8 velocity units and steel (0.13 mm at
// 0.2 mm/s) 0.004, and ∂NNF/∂x trades against ∂NNF/∂ẋ along a trajectory on which x
// and ẋ move together. 300/s sits in the middle of the range (100-1000/s) where every
// group of the fidelity matrix improved over the fixed 0.05 m/s (README, Fidelity).
//
// Directional forgetting (forgetting_mode = kDirectional; the identifying configuration
// keeps exponential forgetting: with directional forgetting its fidelity matrix medians
// were worse, p90 17.0 → 24.7 %, wrong share 1.86 → 4.91 %, measured with the fixed
// velocity unit). Exponential forgetting divides all of P by λ every sample, so P grows
// in every direction the present data does not excite (a held force, a plateau, out of
// contact) and the next corrections wander there: the long-run drift of k. Directional
// forgetting (Bittanti, Bolzern and Campi, 1990) forgets only along the present hidden
// output: in information form R ← R + ε T_H T_Hᵀ with ε = λ − (1 − λ)/q, q = T_HᵀPT_H,
// i.e. P ← P − ε/(λ(1 + q)) · (PT_H)(PT_H)ᵀ. Unexcited directions keep their information,
// excited ones settle at q ≈ (1 − λ)/λ: no windup, no trace bound needed.
//
// Stiffness confidence. With W1 fixed, NNF is linear in W2 and k = gᵀW2 with
// g_i = ∂τ_i/∂x = f'(a_i)·w1_i,x/scale. P is the inverse of the (forgotten) information
// of the hidden outputs seen, so var(k) ≈ σ_S²·gᵀPg, σ_S² the recent variance of the
// a-priori residual S (exponential average over `confidence.residual_samples`). k is
// identified (`k_ok`) while in contact, k > 0, sd ≤ `confidence.sd_ratio`·|k|, the
// map fits the present force, |S| ≤ `confidence.fit_ratio` × the peak force seen, and the
// contact moves: the mean of |ẋ|/scale over `confidence.motion_samples` is at least
// `confidence.motion_min` (1/s; a held force, e.g. a step's plateau, says nothing of the
// slope, and its σ_S² falls to nothing while the map fits one point; the identifying
// configuration averages over 200 samples, 20 ms, short enough that the mean no longer
// carries a step's impact when the settling map's k_sd falls below its bound); otherwise
// the published stiffness holds its last identified value (never wanders). The fit test
// matters where the statistics cannot see a bad map: a relative sd is easily small on
// an absurdly large |k|, and the averaged σ_S² lags a map that has just gone wrong here.
// Nor is the first `confidence.onset_ratio` of the force range (F̂s below that share of the
// peak force seen): the onset of contact is where every contact map is least smooth (the
// force's slope jumps from 0 to k, or, for Hunt-Crossley n > 1, k ∝ p^(n−1) has unbounded
// curvature), and a smooth network's slope right there is off by more than its variance
// says (a 1 kN/m spring: 25-33 % low over the first 0.25 mm; Hunt-Crossley n = 1.5: 57 %
// of the claims in the first 0.05 mm wrong).
// A negative stiffness is never identified: every material this tool models is passive
// and monotone in penetration. Nor is k where the map's elastic force, NNF − ∂NNF/∂ẋ·ẋ
// (its force at ẋ = 0, every material here being linear in ṗ), is negative: the map has
// then let its velocity term carry more than all of the force, trading ∂/∂x against ∂/∂ẋ
// along a trajectory on which x and ẋ move together (gel at 20 rad/s: k half the truth
// on the fast release).
// Slope test (`confidence.slope_samples` > 0). Along the contact's recent path (the last
// slope_samples samples, exponentially weighted; cleared out of contact) the data has a
// slope of its own, the least-squares k_data = Σ(x − x̄)(F̂s − F̄)/Σ(x − x̄)² [N/m], with
// variance residual/((w − 2)·Σ(x − x̄)²); the map's slope along the same path is
// ∂NNF/∂x + ∂NNF/∂ẋ·Σ(x − x̄)(ẋ − ẋ̄)/Σ(x − x̄)². Where k_data is known (its sd ≤
// `slope_sd_ratio`·|k_data|) and the two differ by more than `slope_tolerance` × the
// smaller of |k| and |k_data|, k is not identified. A smooth network cannot follow a
// slope that jumps (steel: 62 → 120 kN/m at 0.05 mm of a 0.13 mm press comes out as a
// ramp; its wrong claims lie below the jump, a median 27 % low), and none of the
// statistics above sees it: the map fits the force there. Where x barely moves (a
// turnaround, a held force) k_data is not known and the test is silent. The identifying
// configuration: 20 samples (2 ms), 20 %, 10 %.
// Velocity curvature (`confidence.curvature_tolerance` > 0, on the same path). Every
// material here is linear in ṗ, F = E(p) + B(p)·ṗ, so ∂²F/∂ẋ² = 0. Along one periodic
// path (a sinusoid's ellipse in (x, ẋ)) ẋ² is a function of x, and a map can carry part
// of the force's dependence on x in a term even in ẋ: it then has the data's slope
// along the path while its ∂NNF/∂x is wrong, by −∂²NNF/∂ẋ²·ẋ·dẋ/dx to first order
// (dẋ/dx = Σ(x − x̄)(ẋ − ẋ̄)/Σ(x − x̄)², the path's own). Where that exceeds
// curvature_tolerance·|k|, k is not identified (a softening material at 12 rad/s,
// pressed 5 mm: claimed 1.3 × k_true over the deep half without it). The identifying
// configuration: 10 %.
//
// Re-identification. The position origin latches on a rising edge of the contact
// detector only (never in the middle of a contact, e.g. right after the environment
// was swapped while pressing). A later contact that begins farther than
// `input.onset_tolerance`·scale from the origin means the surface moved: the network
// restarts from its initial weights. A first press that turns back before its force
// reaches scale_force latches the unit from its deepest penetration instead
// (`input.peak_scale_factor`), so a light touch is learned too. That unit is provisional:
// a later press that leaves its range with the force above scale_force re-latches the
// unit the regular way and restarts (the turn may have been the bounce of a first
// impact, the press still to come). A penetration beyond
// `input.range_max` units (a press much deeper than the one that latched the unit, or
// a damped approach that reached scale_force early) leaves the range the hidden
// neurons cover (with W1 in [−1, 1] they saturate a few units out, and ∂NNF/∂x → 0):
// learning stops until the next press begins (a new contact onset, or, still in
// contact, the penetration rising again within 1/range_max of that press's deepest),
// where the network restarts with the unit re-latched so that the deepest penetration
// is range_max/2 units. Restarting at once, at the deepest point, left a fresh network
// to extrapolate the whole release from a few samples near the top, and on a softening
// material it diverged on 4 of 10 seeds. That restart outranks the moved-surface one
// when the next press's onset is also far from the origin (a heavily damped material
// that never releases between presses). A force above scale_force at or before the
// origin means the origin latched too deep (the force observer lags a fast impact:
// after a change of material the slave bounces off steel at 0.2 m/s and the origin
// landed 31 µm in, a third of steel's whole range; every later press then sat below
// it): the network restarts and the origin latches again on the next contact.
//
// Guards. XᵀX, T_HᵀT_H and T_HᵀPT_H are floored at 1e-12 (the paper divides by them;
// with no bias input X = 0 is reachable). `weight_bound` > 0 projects each hidden row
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
using MetricMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxNeurons, kMaxNeurons>;

struct InputScaling {
  double position_offset = 0.0;  //!< subtracted from x [m] (unless origin_force latches one)
  double position_scale = 1e-3;  //!< x units per unit input [m] (unless scale_force latches one)
  double velocity_scale = 0.05;  //!< ẋ units per unit input [m/s] (unless velocity_rate > 0 and a unit latched)
  double velocity_rate = 0.0;    //!< > 0: ẋ unit = this × the latched position unit [1/s]
  bool bias = true;              //!< append a constant input 1
  double origin_force = 0.0;     //!< > 0: origin = x where the target first exceeds this [N]
  double scale_force = 0.0;      //!< > 0: scale = scale_factor·(x − origin) where the target first exceeds this [N]
  double scale_factor = 4.0;     //!< unit length per latched penetration [-]
  double peak_scale_factor = 0.0;  //!< > 0: a first press that turns back below scale_force latches this × its depth [-]
  double onset_tolerance = 0.0;  //!< > 0: restart when a contact begins this many scales from the origin [-]
  double range_max = 0.0;        //!< > 0: a penetration beyond this many units re-latches the unit and restarts [-]
  //! The experiment feeds x through the reaction force observer's own low-pass (28), the
  //! lag its target F̂s carries (see Experiment::Step). Only the experiment reads it.
  bool match_observer = false;
};

enum class SmnnForgetting {
  kExponential,  //!< P ← (P − …)/λ, with the trace bound as anti-windup
  kDirectional,  //!< forget only along the present hidden output (see header)
};

struct SmnnConfidence {
  double sd_ratio = 0.05;          //!< identified while k_sd ≤ sd_ratio·|k| [-]
  double residual_samples = 1000;  //!< averaging length of σ_S² [samples]
  double activity_samples = 5000;  //!< averaging length of the learning activity Δk [samples]
  double fit_ratio = 0.0;          //!< > 0: identified only while |S| ≤ fit_ratio × peak |target| [-]
  double onset_ratio = 0.0;        //!< > 0: identified only while the target ≥ onset_ratio × peak |target| [-]
  double motion_min = 0.0;         //!< > 0: identified only while the recent mean |ẋ|/scale ≥ this [1/s]
  double motion_samples = 500;     //!< averaging length of |ẋ|/scale [samples]
  double slope_samples = 0.0;      //!< > 0: the slope test's window, F̂s against x along the path [samples]
  double slope_tolerance = 0.2;    //!< identified only while the map's slope along the path differs from the data's by at most this × the smaller of the two [-]
  double slope_sd_ratio = 0.1;     //!< the data's slope vetoes only while its own sd ≤ this × its value [-]
  double curvature_tolerance = 0.0;  //!< > 0 (with slope_samples > 0): identified only while the map's k error implied by ∂²NNF/∂ẋ² along the path is within this of |k| [-]
};

enum class SmnnMetric {
  kEuclidean,    //!< (7) as in the paper: T_H / (T_HᵀT_H)
  kInformation,  //!< (7'): P T_H / (T_HᵀPT_H), P from the RLS recursion
};

struct SmnnParams {
  int neurons = 12;           //!< n hidden neurons [-]
  double alpha = 2.8;         //!< α, learning rate [N/s in law time]
  double sigma = 0.015;       //!< σ, chattering threshold of (10) [N]
  double init_weight = 1.0;   //!< initial weights uniform in [−init_weight, init_weight]
  double law_dt = 1e-4;       //!< Δt integrating (6)-(7) once per sample [s]
  double weight_bound = 0.0;  //!< B_W1 = B_W2 projection, 0 = off
  SmnnMetric metric = SmnnMetric::kEuclidean;  //!< normalization of (7)
  double hidden_rate = 1.0;        //!< multiplier on (6); 0 freezes W1 [-]
  bool hidden_slope = false;       //!< (6'): weight (6) by f'(a_i)
  double forgetting = 1.0;         //!< λ of the information metric, (0, 1] [-]
  double metric_init = 3.0;        //!< P0: P starts at P0·I [-]
  double metric_trace_max = 100.0; //!< forgetting paused while tr P > this·n·P0 [-] (exponential)
  double boundary_damping = 0.0;   //!< c of (7'), damping inside the boundary layer (see header) [-]
  SmnnForgetting forgetting_mode = SmnnForgetting::kExponential;
  SmnnConfidence confidence;
  double dead_zone = 0.0;  //!< no learning while |S| < dead_zone × peak |target| since the (re)start [-]
  InputScaling input;

  int inputs() const { return input.bias ? 3 : 2; }
  void Validate(std::string_view path) const;
};

//! (11): the finite time within which S reaches 0 under (6)-(7), given the bounds
//! (12)-(16) on ‖Ẋ‖, f', |Ḟ_env|, ‖W1_i‖ and |w2_i| [law-time s]. Infinite when α does
//! not exceed B_Ḟenv + n B_A B_W1 B_W2 B_ẋ (the learning rate is not large enough).
double ConvergenceTimeBound(double s0, double alpha, double b_force_rate, int neurons, double b_slope, double b_w1,
                            double b_w2, double b_input_rate);

//! The contact-identifying configuration (see the header comment): Table I's n, α, σ and
//! initial weights, the information metric with W1 fixed, contact-relative inputs.
//! P0, the input unit, the dead zone and the fit test were chosen on the fidelity
//! matrix (tests/fidelity), not on the presets; its figures are in the README.
SmnnParams IdentifyingSmnnParams();

//! The offline memorization configuration: Table I's α, σ and initial weights, the
//! paper's Euclidean (7) with the hidden slope (6'), law_dt = 1 ms per presented
//! sample, 26 neurons (Fig. 13). Memorize fits the input normalization to the data.
SmnnParams MemorizationSmnnParams();

//! Exponentially weighted moments of (x, F̂s, ẋ) over the present contact, for the slope
//! test: means and centred second moments, weight Σλ^k [samples].
struct PathMoments {
  double weight = 0.0;
  double x = 0.0, f = 0.0, v = 0.0;     //!< means [m], [N], [m/s]
  double xx = 0.0, xf = 0.0, ff = 0.0, xv = 0.0;  //!< centred sums
};

struct SmnnState {
  InputWeights w1;           //!< W1 (n × p)
  HiddenVector w2;           //!< W2 (n × 1)
  MetricMatrix metric;       //!< P (n × n), information metric only
  double origin = 0.0;       //!< latched position origin [m] (origin_latched)
  double scale = 0.0;        //!< latched position unit [m] (scale_latched)
  bool origin_latched = false;
  bool scale_latched = false;
  bool contact = true;        //!< the target was above origin_force last sample (true: wait for a release first)
  std::uint64_t seed = 0;     //!< of the initial weights, for restarts
  long long updates = 0;           //!< learning steps taken
  long long nonfinite_events = 0;  //!< rejected non-finite updates
  long long restarts = 0;          //!< re-identifications (moved surface, re-latched scale)
  double residual_var = 0.0;  //!< σ_S², average of S² while learning [N²]
  double k_held = 0.0;        //!< last identified stiffness [N/m]
  double target_peak = 0.0;   //!< peak |target| since the (re)start [N]
  double activity = 0.0;      //!< recent mean Δk the learning makes at the present point [N/m per sample]
  double motion = 0.0;        //!< recent mean |ẋ|/scale [1/s]
  double residual = 0.0;      //!< S of the last Learn (a priori) [N]
  double target = 0.0;        //!< F̂s of the last Learn [N]
  bool identified = false;    //!< some stiffness identified since the last (re)start
  double range_exceeded = 0.0;  //!< > 0: deepest extent of a press beyond range_max units; restart at the next press [m]
  bool unit_from_turn = false;  //!< the unit latched from a light touch (peak_scale_factor), not at scale_force
  PathMoments path;             //!< recent (x, F̂s, ẋ) of this contact (slope test)
};

//! The published stiffness: (30) when identified, else the last identified value.
struct StiffnessEstimate {
  double k = 0.0;    //!< [N/m]
  double sd = 0.0;   //!< standard deviation of (30) at this point [N/m]
  bool ok = false;   //!< identified
};

//! One forward pass: everything (6)-(10) and (30) need at this instant.
struct SmnnEval {
  InputVector input;    //!< X, normalized
  HiddenVector hidden;  //!< T_H
  double x = 0.0;          //!< raw position the pass was made at [m]
  double force = 0.0;      //!< NNF [N]
  double stiffness = 0.0;  //!< ∂NNF/∂x [N/m]
  double damping = 0.0;    //!< ∂NNF/∂ẋ [N·s/m]
  double damping_curvature = 0.0;  //!< ∂²NNF/∂ẋ² [N·s²/m²]
  double stiffness_var = 0.0;  //!< gᵀPg/scale²: var(k)/σ_S² (information metric only) [1/m²]
  HiddenVector slope_x;        //!< g·scale: f'(a_i) w1_i,x
};

//! Instruction set of the per-sample kernels. Every choice gives bit-identical results
//! (same operations in the same order, no fused multiply-add); kAuto takes AVX2 when the
//! CPU has it, kAvx2 falls back to the baseline where it does not.
enum class SmnnIsa { kAuto, kBaseline, kAvx2 };

namespace detail {
struct SmnnKernels;
}

class Smnn {
 public:
  Smnn();
  explicit Smnn(const SmnnParams& params, std::string_view path = "estimator.smnn", SmnnIsa isa = SmnnIsa::kAuto);

  //! Weights uniform in [−init_weight, init_weight] from a SplitMix/mt19937_64 stream.
  SmnnState Initial(std::uint64_t seed) const;
  //! (8), (9), (30). Real-time safe: no allocation.
  SmnnEval Evaluate(const SmnnState& s, double x, double v) const;
  //! (3), (6), (7), (10) for one sample at the point `e` was evaluated at; returns S.
  //! Real-time safe: no allocation.
  double Learn(SmnnState& s, const SmnnEval& e, double target) const;
  //! The stiffness to publish after Learn at the point `e` was evaluated at, and its
  //! confidence; updates the held value. Real-time safe.
  StiffnessEstimate Identify(SmnnState& s, const SmnnEval& e, bool in_contact) const;

  const SmnnParams& params() const { return p_; }
  //! The kernels in use (kBaseline or kAvx2).
  SmnnIsa isa() const;

 private:
  double Origin(const SmnnState& s) const { return s.origin_latched ? s.origin : p_.input.position_offset; }
  double Scale(const SmnnState& s) const { return s.scale_latched ? s.scale : p_.input.position_scale; }
  double VelocityScale(const SmnnState& s) const {
    return s.scale_latched && p_.input.velocity_rate > 0.0 ? p_.input.velocity_rate * s.scale : p_.input.velocity_scale;
  }
  //! Back to the initial weights and metric, latches cleared (keeps the counters).
  void Restart(SmnnState& s) const;
  //! Restart, the origin kept and the unit latched at `scale` [m].
  void RestartWithUnit(SmnnState& s, double scale) const;
  //! Latching of the contact-relative coordinates; true when this sample must not be learned.
  bool Latch(SmnnState& s, const SmnnEval& e, double target) const;
  //! The slope test (header): updates the path moments; false when the data's own
  //! slope along the path confidently disagrees with the map's.
  bool SlopeAgrees(SmnnState& s, const SmnnEval& e, double v, bool in_contact) const;

  SmnnParams p_;
  const detail::SmnnKernels* kernels_;
  double path_forgetting_ = 0.0;  //!< 1 − 1/confidence.slope_samples (slope test)
};

//! A trained network: structure plus weights, immutable once built (memorized model,
//! network environment).
struct SmnnModel {
  Smnn network;
  SmnnState weights;
};

}  // namespace haptics
