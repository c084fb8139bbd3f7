// Scoring a run against ground truth, pointwise: every stiffness figure is about each
// estimator's published k against the material's true local stiffness k_true (29) on
// every contact sample, not about the training residual S.
//
//   contact        every sample with p > 0 and t ≥ settle_after (no drop after re-contacts)
//   identified     a contact sample the estimator itself marks identified (k_ok, …)
//   error          e = |k_est/k_true − 1| on an identified sample
//   k_err_p50/p90  percentiles of e over the identified samples
//   coverage       identified / contact samples
//   wrong_share    share of identified samples with e > wrong_error (25 %)
//   t_identify_s   from the first contact until k stays within ±identify_error (10 %):
//                  the first identified sample after the last identified one outside it;
//                  +∞ when there is none; a band's counts its own samples (p in it)
// Bands split contact by true penetration (sponge: thirds of the pressed depth; steel:
// below and above 0.05 mm). The training residual (S-based) and the tracking figures
// are kept beside, named as such.
#pragma once

#include <array>
#include <iterator>
#include <string>
#include <vector>

#include "haptics/telemetry.h"

namespace haptics {

struct ScoreOptions {
  double settle_after = 0.5;         //!< contact counts from this time on [s]
  double wrong_error = 0.25;         //!< identified samples beyond this are wrong [-]
  double identify_error = 0.10;      //!< t_identify_s band [-]
  double converged_fraction = 0.02;  //!< training residual: |S| bound, fraction of peak force
  double contact_settle = 0.1;       //!< tracking figures: time into a contact before it counts [s]
};

//! The estimators every run carries, in telemetry.
enum class Estimator { kSmnn, kRls, kHuntCrossley };
inline constexpr Estimator kEstimators[] = {Estimator::kSmnn, Estimator::kRls, Estimator::kHuntCrossley};
//! "smnn", "rls", "hc".
const char* EstimatorName(Estimator e);

struct StiffnessScore {
  long long contact = 0;     //!< contact samples
  long long identified = 0;  //!< of them, marked identified
  double k_err_p50 = 0.0;    //!< [-], NaN without identified samples
  double k_err_p90 = 0.0;    //!< [-], NaN without identified samples
  double coverage = 0.0;     //!< [-]
  double wrong_share = 0.0;  //!< [-]
  double t_identify_s = 0.0; //!< [s], +∞ if k never settles within ±identify_error
  double k_median = 0.0;     //!< median published k over identified samples [N/m], NaN if none
};

struct EstimatorScores {
  StiffnessScore smnn, rls, hc;
  const StiffnessScore& operator[](Estimator e) const;
  StiffnessScore& operator[](Estimator e);
};

struct BandScore {
  double p_lo = 0, p_hi = 0;  //!< penetration band [m]
  double k_true = 0;          //!< median true stiffness over the band's contact [N/m]
  EstimatorScores k;
};

struct TrainingResidual {
  double convergence_s = 0;  //!< first contact until |S| stays below converged_fraction·peak [s]
  double rmse = 0;           //!< RMS of S after convergence [N], NaN if it never converges
};

struct RunScore {
  std::string name;
  double paper_k = 0;        //!< the paper's reported stiffness [N/m] (reproduction only)
  double first_contact = 0;  //!< [s]
  double peak_force = 0;     //!< max f_e [N]
  double k_true = 0;         //!< median true stiffness over contact [N/m]
  EstimatorScores k;
  std::vector<BandScore> bands;
  TrainingResidual residual;
  double max_pos_err = 0;    //!< max |x_m − x_s| in settled contact [m]
  double max_force_err = 0;  //!< max |f_h − f_e| in settled contact [N]
  long long nonfinite_events = 0;
};

struct BandSpec {
  std::vector<double> edges;  //!< interior boundaries in penetration [m], ascending
  bool thirds = false;        //!< split the pressed depth into three instead
};

//! Scores a run's records (one per sample, in order): a RunScorer fed every record.
RunScore ScoreRun(const std::vector<TelemetryRecord>& records, const BandSpec& bands = {},
                  const ScoreOptions& options = {});

//! ScoreRun one record at a time, for who never stores the run (a sweep). It keeps what
//! the figures need and no more: per sample with p > 0 its time, penetration, k_true and
//! each estimator's k and flag (56 bytes), per sample from the first contact on its time
//! and S (16 bytes); a 184-byte record is dropped once added. Finish reads those a few
//! times, where ScoreRun over records went through every record a dozen times. Reset
//! keeps the storage, so a thread scoring run after run allocates (and page-faults) it
//! once.
class RunScorer {
 public:
  explicit RunScorer(const ScoreOptions& options = {}) { Reset(options); }
  //! Starts a new run, keeping the storage, and reserves it for `samples` at once (a
  //! run's length is known: one reservation instead of a doubling's copies and faults).
  void Reset(const ScoreOptions& options = {}, std::size_t samples = 0);
  //! The next sample of the run.
  void Add(const TelemetryRecord& r);
  //! The figures of the samples added since Reset; `bands` split contact by penetration.
  RunScore Finish(const BandSpec& bands);

 private:
  static constexpr std::size_t kCount = std::size(kEstimators);
  //! A sample with p > 0: t_identify_s counts it; the other figures only if `contact`
  //! (t ≥ settle_after).
  struct TouchedSample {
    double t, p, k_true;
    std::array<double, kCount> k;  //!< published, kEstimators' order
    std::array<bool, kCount> ok;
    bool contact;
  };
  struct ResidualSample {
    double t, s;
  };
  static_assert(sizeof(TouchedSample) == 56 && sizeof(ResidualSample) == 16, "the sizes the comment above states");
  //! The figures of the samples whose band is `which` (all with kAll).
  static constexpr int kAll = -1;
  EstimatorScores ScoreSelection(int which);
  double MedianTrue(int which);

  ScoreOptions o_;
  RunScore score_;
  double first_contact_ = -1.0, contact_start_ = -1.0, p_max_ = 0.0;
  std::vector<TouchedSample> touched_;
  std::vector<int> band_;  //!< per touched sample
  std::vector<ResidualSample> residual_;
  std::array<std::vector<double>, kCount> errors_, ks_;  //!< one selection's, reused
  std::vector<double> k_true_;
};

//! The median of `v` (mean of the two middle values for an even count), NaN when empty.
double Median(std::vector<double> v);
//! The q-quantile (0 ≤ q ≤ 1) of `v` by the nearest-rank rule, NaN when empty.
double Quantile(std::vector<double> v, double q);

}  // namespace haptics
