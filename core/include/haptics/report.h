// Runs, the paper's reproduction and its table. Scoring is in score.h.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "haptics/experiment.h"
#include "haptics/score.h"

namespace haptics {

struct RunOutput {
  std::vector<TelemetryRecord> records;
  long long nonfinite_events = 0;  //!< SMNN updates rejected during the run
  bool fault = false;              //!< the loop diverged; records end at the last good step
};

//! How a run ended, for who does not keep its records.
struct RunSummary {
  long long records = 0;           //!< samples handed over (the faulted step is not one)
  long long nonfinite_events = 0;  //!< SMNN updates rejected during the run
  bool fault = false;              //!< the loop diverged
};
//! Runs an experiment for `duration` seconds (or until it faults), handing each record to
//! `sink` as it is made, and keeps none (a sweep scores them on the fly: RunScorer).
RunSummary Run(const ExperimentConfig& config, double duration,
               const std::function<void(const TelemetryRecord&)>& sink);
//! Runs an experiment for `duration` seconds (or until it faults) and returns every record.
RunOutput Run(const ExperimentConfig& config, double duration);


//! The memorized curve's median over one penetration band, against the truth's.
struct CurveBand {
  double p_lo = 0, p_hi = 0;  //!< penetration band [m]
  double k_true = 0;          //!< median true stiffness at the band's curve points [N/m]
  double k_curve = 0;         //!< median memorized ∂NNF/∂x at ẋ = 0 there [N/m]
};

//! One point of a memorized curve: the truth and the network at ẋ = 0.
struct CurveSample {
  double p = 0;        //!< penetration [m] (the network sees surface + p + shift)
  double k_true = 0;   //!< true stiffness (29) [N/m]
  double k_curve = 0;  //!< memorized ∂NNF/∂x (30) [N/m]
};

//! Memorization (Figs. 12-13) and imitation of one material.
struct MemorizedMaterial {
  std::string name;
  double shift = 0;              //!< position shift in the network [m]
  double p_max = 0;              //!< deepest penetration of the recording [m]
  double curve_max_rel_err = 0;  //!< max |k_curve − k_true| / k_true over the pressed range
  double curve_median_rel_err = 0;
  std::vector<CurveBand> bands;  //!< gel: one band; sponge: thirds; steel: below/above 0.05 mm
  std::vector<CurveSample> curve;  //!< the scored points, surface to p_max
  double imitation_rmse = 0;     //!< RMS of f_e(imitation) − f_e(original) [N]
  double imitation_rel = 0;      //!< imitation_rmse / peak f_e of the original
};

struct MemorizationReport {
  int neurons = 0;
  int epochs = 0;
  double final_rms_error = 0;  //!< training RMS of S in the last epoch, the larger of the networks' [N]
  std::vector<MemorizedMaterial> materials;
};

//! The records behind a reproduction, for its figures: the online runs (gel, sponge,
//! steel under the configured profile) and the memorization's ramp recordings (same order).
struct ReproductionRecords {
  std::vector<std::vector<TelemetryRecord>> online;
  std::vector<std::vector<TelemetryRecord>> ramp;
};

struct ReproductionReport {
  std::vector<RunScore> materials;
  double max_pos_err = 0;    //!< over all materials [m]
  double max_force_err = 0;  //!< over all materials [N]
  MemorizationReport memorization;
};

//! The reproduction's memorization: Table I's 26 neurons (Fig. 13), and epochs. The
//! paper trains "by same input pairs until learning occurs". The shallow sponge range
//! is crossed only during the impact at first contact (~0.2 % of the samples, all at
//! ẋ ≈ 21 mm/s), so ∂NNF/∂x at ẋ = 0 there is an extrapolation that settles only once
//! the impact samples and the slow samples next to them are both fitted closely: it is
//! learned last. At 100 epochs the training RMS of S is still falling (0.005 N) and
//! the sponge curve misses ±15 % near the surface on 8 of seeds 1-10 (17.9-34.6 %); at
//! 1000 on seed 5 still (16.1 %, at the first point, 0.031 mm); at 2000 every seed 1-10
//! is within it (at most 13.2 %, README).
inline constexpr int kMemorizationNeurons = 26;
inline constexpr int kMemorizationEpochs = 2000;

//! Fig. 13: gel and sponge pressed by the unidirectional ramp of Fig. 12 (5 N/s up
//! to 13 N, 3 s), memorized into one network of `neurons` with the sponge shifted by
//! 4 mm; steel (stiffness ×2 at 0.05 mm) memorized into a second network alone; then
//! each replayed as a `network` environment under the same ramp. The curve is scored
//! at 50 points from the surface to the deepest penetration, and per band.
//! `recordings`, when given, receives the ramp runs' records.
MemorizationReport ReproduceMemorization(const nlohmann::json& base, int neurons, int epochs,
                                         std::vector<std::vector<TelemetryRecord>>* recordings = nullptr);

//! Runs gel, sponge and steel on `base` (a config JSON; its environment is replaced
//! by each preset at the same surface) for `duration` seconds each. `progress` is
//! called with each material's name before it runs (then "memorization"); it may throw
//! to abandon the reproduction. `epochs` is the memorization's; `records`, when given,
//! receives every run's records (the figures' data).
ReproductionReport Reproduce(const nlohmann::json& base, double duration,
                             const std::function<void(const std::string&)>& progress = {},
                             int epochs = kMemorizationEpochs, ReproductionRecords* records = nullptr);
//! Its online half alone: the three materials run and scored (no memorization);
//! `online`, when given, receives their records.
ReproductionReport ReproduceOnline(const nlohmann::json& base, double duration,
                                   const std::function<void(const std::string&)>& progress = {},
                                   std::vector<std::vector<TelemetryRecord>>* online = nullptr);

//! The estimator scoreboard of `config` under each SMNN law the Paper view compares:
//! "default" (config/default.json's estimator.smnn, the identifying law) and "paper"
//! (config/paper-exact.json's, the paper's exact law), each as the loader completes it,
//! put in place of `config`'s estimator.smnn; then ReproduceOnline. {"default": {"smnn":
//! law, "materials": [...]}, "paper": {...}}, the materials as ToJson(ReproductionReport)
//! writes them. The two files differ in estimator.smnn only, so with either as `config`
//! these are the materials of `hapticsim reproduce --json` and of `hapticsim reproduce
//! --config config/paper-exact.json --json`.
nlohmann::json LawScoreboards(const nlohmann::json& config, double duration);

nlohmann::json ToJson(const StiffnessScore& score);
nlohmann::json ToJson(const RunScore& score);
nlohmann::json ToJson(const ReproductionReport& report);
//! The fixed-width score table: its two header lines, and one run's rows (all contact,
//! then each band when there are several).
std::string ScoreTableHeader();
std::string ScoreTableRows(const RunScore& score);
//! A fixed-width text table of the report for people.
std::string ToTable(const ReproductionReport& report);

}  // namespace haptics
