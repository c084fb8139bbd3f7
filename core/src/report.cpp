#include "haptics/report.h"

#include <algorithm>
#include <cstdint>
#include <cmath>
#include <cstdio>
#include <limits>

#include "haptics/check.h"
#include "haptics/config.h"
#include "haptics/huge_pages.h"
#include "haptics/memorize.h"
#include "haptics/paper_figures.h"

namespace haptics {
RunSummary Run(const ExperimentConfig& config, double duration,
               const std::function<void(const TelemetryRecord&)>& sink) {
  Experiment experiment(config);
  const long long steps = std::llround(duration / config.sample_time);
  RunSummary summary;
  for (; summary.records < steps; ++summary.records) {
    const TelemetryRecord& r = experiment.Step();
    if (experiment.faulted()) break;
    sink(r);
  }
  summary.nonfinite_events = experiment.state().smnn.nonfinite_events;
  summary.fault = experiment.faulted();
  return summary;
}

RunOutput Run(const ExperimentConfig& config, double duration) {
  RunOutput out;  // 184 bytes per sample: 37 MB for 20 s
  ReserveOnHugePages(out.records, static_cast<std::size_t>(std::max(0LL, std::llround(duration / config.sample_time))));
  const RunSummary summary = Run(config, duration, [&out](const TelemetryRecord& r) { out.records.push_back(r); });
  out.nonfinite_events = summary.nonfinite_events;
  out.fault = summary.fault;
  return out;
}

ReproductionReport ReproduceOnline(const nlohmann::json& base, double duration,
                                   const std::function<void(const std::string&)>& progress,
                                   std::vector<std::vector<TelemetryRecord>>* online) {
  ReproductionReport report;
  struct Material {
    std::string name;
    std::vector<double> edges;
    bool thirds;
  };
  const std::vector<Material> materials{{"gel", {}, false}, {"sponge", {}, true}, {"steel", {5e-5}, false}};
  for (const Material& m : materials) {
    if (progress) progress(m.name);
    nlohmann::json j = base;
    const double surface = j.contains("environment") && j["environment"].contains("surface")
                               ? j["environment"]["surface"].get<double>()
                               : kDefaultSurface;
    j["environment"] = {{"type", "preset"}, {"name", m.name}, {"surface", surface}};
    const ExperimentConfig config = LoadExperimentConfig(j);
    RunOutput run = Run(config, duration);
    if (run.fault) {
      throw ParamError("", m.name + ": the loop diverged at t = " + FormatNumber(run.records.size() * config.sample_time) +
                               " s; the configuration is unstable");
    }
    RunScore score = ScoreRun(run.records, {m.edges, m.thirds});
    score.name = m.name;
    score.paper_k = PaperStiffness(m.name);
    score.nonfinite_events = run.nonfinite_events;
    report.max_pos_err = std::max(report.max_pos_err, score.max_pos_err);
    report.max_force_err = std::max(report.max_force_err, score.max_force_err);
    report.materials.push_back(std::move(score));
    if (online) online->push_back(std::move(run.records));
  }
  return report;
}

ReproductionReport Reproduce(const nlohmann::json& base, double duration,
                             const std::function<void(const std::string&)>& progress, int epochs,
                             ReproductionRecords* records) {
  ReproductionReport report = ReproduceOnline(base, duration, progress, records ? &records->online : nullptr);
  if (progress) progress("memorization");
  report.memorization =
      ReproduceMemorization(base, kMemorizationNeurons, epochs, records ? &records->ramp : nullptr);
  return report;
}

nlohmann::json LawScoreboards(const nlohmann::json& config, double duration) {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [name, file] : {std::pair{"default", &DefaultConfigJson()}, std::pair{"paper", &PaperExactConfigJson()}}) {
    const nlohmann::json law = ToJson(LoadExperimentConfig(*file))["estimator"]["smnn"];
    nlohmann::json j = config;
    j["estimator"]["smnn"] = law;
    nlohmann::json materials = nlohmann::json::array();
    for (const RunScore& s : ReproduceOnline(j, duration).materials) materials.push_back(ToJson(s));
    out[name] = {{"smnn", law}, {"materials", std::move(materials)}};
  }
  return out;
}

MemorizationReport ReproduceMemorization(const nlohmann::json& base, int neurons, int epochs,
                                         std::vector<std::vector<TelemetryRecord>>* recordings) {
  // One recording per material under the Fig. 12 ramp. Gel and sponge share one
  // network, the sponge shifted by 4 mm (Fig. 13); steel, whose stiffness doubles at
  // 0.05 mm, is memorized in a network of its own (as a memorize job on one recording
  // does).
  struct Item {
    std::string name;
    double shift;
    int network;
    std::vector<double> band_edges;  // interior edges [m]; empty = thirds of the pressed depth
  };
  const std::vector<Item> items{{"gel", 0.0, 0, {0.0}}, {"sponge", 4e-3, 0, {}}, {"steel", 0.0, 1, {0.0, 5e-5}}};
  const int networks = 2;
  nlohmann::json j = base;
  j["operator"]["profile"] = {{"type", "ramp"}, {"rate", 5.0}, {"max", 13.0}};
  const double duration = 3.0;
  const double surface = j.contains("environment") && j["environment"].contains("surface")
                             ? j["environment"]["surface"].get<double>()
                             : kDefaultSurface;

  std::vector<ExperimentConfig> configs;
  std::vector<RunOutput> runs;
  std::vector<std::vector<Dataset>> datasets(networks);
  for (const Item& item : items) {
    j["environment"] = {{"type", "preset"}, {"name", item.name}, {"surface", surface}};
    configs.push_back(LoadExperimentConfig(j));
    runs.push_back(Run(configs.back(), duration));
    Dataset ds;
    ds.name = item.name;
    ds.shift = item.shift;
    for (const TelemetryRecord& r : runs.back().records) {
      ds.x.push_back(r.x_s);
      ds.v.push_back(r.v_s);
      ds.force.push_back(r.fhat_s);
    }
    datasets[item.network].push_back(std::move(ds));
  }
  SmnnParams params = MemorizationSmnnParams();
  params.neurons = neurons;
  TrainOptions options;
  options.epochs = epochs;
  options.min_force = configs.front().estimator.contact_force;
  options.seed = configs.front().seed;
  std::vector<std::shared_ptr<const SmnnModel>> models;
  MemorizationReport report;
  report.neurons = neurons;
  for (int n = 0; n < networks; ++n) {
    const TrainResult trained = Memorize(params, datasets[n], options);
    models.push_back(std::make_shared<const SmnnModel>(trained.model));
    report.epochs = std::max(report.epochs, static_cast<int>(trained.history.size()));
    report.final_rms_error = std::max(report.final_rms_error, trained.history.back().rms_error);
  }

  for (std::size_t m = 0; m < items.size(); ++m) {
    const SmnnModel& model = *models[items[m].network];
    MemorizedMaterial out;
    out.name = items[m].name;
    out.shift = items[m].shift;
    for (const TelemetryRecord& r : runs[m].records) out.p_max = std::max(out.p_max, r.p);
    // The memorized curve against the true stiffness over the pressed range: 50 points
    // from the surface to the deepest penetration, and the medians per band.
    const Environment& truth = *configs[m].environment;
    std::vector<double> edges = items[m].band_edges;
    if (edges.empty()) edges = {0.0, out.p_max / 3.0, 2.0 * out.p_max / 3.0};
    std::vector<std::vector<double>> band_true(edges.size()), band_curve(edges.size());
    std::vector<double> errors;
    const int points = 50;
    for (int i = 1; i <= points; ++i) {
      const double p = out.p_max * i / points;
      const double k_true = truth.Evaluate(surface + p, 0.0).stiffness;
      const double k_curve = model.network.Evaluate(model.weights, surface + p + out.shift, 0.0).stiffness;
      errors.push_back(std::abs(k_curve - k_true) / k_true);
      const std::size_t b = static_cast<std::size_t>(std::upper_bound(edges.begin(), edges.end(), p) - edges.begin()) - 1;
      out.curve.push_back({p, k_true, k_curve});
      band_true[b].push_back(k_true);
      band_curve[b].push_back(k_curve);
    }
    out.curve_max_rel_err = *std::max_element(errors.begin(), errors.end());
    out.curve_median_rel_err = Median(errors);
    for (std::size_t b = 0; b < edges.size(); ++b) {
      const double hi = b + 1 < edges.size() ? edges[b + 1] : out.p_max;
      out.bands.push_back({edges[b], hi, Median(band_true[b]), Median(band_curve[b])});
    }
    // Imitation: the network replaces the material under the same operator input.
    ExperimentConfig imitation = configs[m];
    imitation.environment = MakeNetworkEnvironment(models[items[m].network], out.shift, surface);
    const RunOutput replay = Run(imitation, duration);
    double sum_sq = 0.0, peak = 0.0;
    for (std::size_t i = 0; i < replay.records.size(); ++i) {
      const double d = replay.records[i].f_e - runs[m].records[i].f_e;
      sum_sq += d * d;
      peak = std::max(peak, runs[m].records[i].f_e);
    }
    out.imitation_rmse = std::sqrt(sum_sq / replay.records.size());
    out.imitation_rel = out.imitation_rmse / peak;
    report.materials.push_back(out);
  }
  if (recordings) {
    for (RunOutput& run : runs) recordings->push_back(std::move(run.records));
  }
  return report;
}

nlohmann::json ToJson(const StiffnessScore& s) {
  return {{"k_err_p50", s.k_err_p50}, {"k_err_p90", s.k_err_p90}, {"coverage", s.coverage},
          {"wrong_share", s.wrong_share}, {"t_identify_s", std::isfinite(s.t_identify_s) ? nlohmann::json(s.t_identify_s) : nlohmann::json()},
          {"k_median", s.k_median}, {"contact", s.contact}, {"identified", s.identified}};
}

nlohmann::json ToJson(const RunScore& s) {
  nlohmann::json bands = nlohmann::json::array();
  for (const BandScore& b : s.bands) {
    nlohmann::json band = {{"p_lo", b.p_lo}, {"p_hi", b.p_hi}, {"k_true", b.k_true}, {"samples", b.k.smnn.contact},
                           {"k_smnn", b.k.smnn.k_median}, {"k_rls", b.k.rls.k_median}};
    for (Estimator e : kEstimators) band[EstimatorName(e)] = ToJson(b.k[e]);
    bands.push_back(std::move(band));
  }
  nlohmann::json out = {{"name", s.name},
                        {"paper_k", s.paper_k},
                        {"k_true", s.k_true},
                        {"k_smnn", s.k.smnn.k_median},
                        {"k_rls", s.k.rls.k_median},
                        {"smnn_rel_err", s.k.smnn.k_median / s.k_true - 1.0},
                        {"samples", s.k.smnn.contact},
                        {"training_residual", {{"convergence_s", s.residual.convergence_s}, {"rmse", s.residual.rmse}}},
                        {"force_rmse", s.residual.rmse},
                        {"convergence_s", s.residual.convergence_s},
                        {"peak_force", s.peak_force},
                        {"first_contact_s", s.first_contact},
                        {"max_pos_err", s.max_pos_err},
                        {"max_force_err", s.max_force_err},
                        {"nonfinite_events", s.nonfinite_events},
                        {"bands", bands}};
  for (Estimator e : kEstimators) out[EstimatorName(e)] = ToJson(s.k[e]);
  return out;
}

nlohmann::json ToJson(const ReproductionReport& report) {
  nlohmann::json materials = nlohmann::json::array();
  for (const RunScore& s : report.materials) materials.push_back(ToJson(s));
  nlohmann::json memorized = nlohmann::json::array();
  for (const MemorizedMaterial& m : report.memorization.materials) {
    nlohmann::json bands = nlohmann::json::array();
    for (const CurveBand& b : m.bands) {
      bands.push_back({{"p_lo", b.p_lo}, {"p_hi", b.p_hi}, {"k_true", b.k_true}, {"k_curve", b.k_curve}});
    }
    memorized.push_back({{"name", m.name},
                         {"shift", m.shift},
                         {"p_max", m.p_max},
                         {"curve_max_rel_err", m.curve_max_rel_err},
                         {"curve_median_rel_err", m.curve_median_rel_err},
                         {"curve_bands", bands},
                         {"imitation_rmse", m.imitation_rmse},
                         {"imitation_rel", m.imitation_rel}});
  }
  nlohmann::json checks = nlohmann::json::array();  // the figures' acceptance checks, of a complete reproduction
  if (report.materials.size() == 3 && report.memorization.materials.size() == 3) {
    for (const PaperCheck& c : PaperChecks(report)) checks.push_back(ToJson(c));
  }
  return {{"materials", materials},
          {"checks", checks},
          {"tracking", {{"max_pos_err", report.max_pos_err}, {"max_force_err", report.max_force_err}}},
          {"memorization",
           {{"neurons", report.memorization.neurons},
            {"epochs", report.memorization.epochs},
            {"final_rms_error", report.memorization.final_rms_error},
            {"materials", memorized}}}};
}

namespace {

// "  3.1%  7.4%  96%  0.0%" for one estimator: p50, p90, coverage, wrong share.
std::string Cells(const StiffnessScore& k) {
  char cell[64];
  std::snprintf(cell, sizeof cell, " %6.1f%% %6.1f%% %4.0f%% %5.1f%%", 100 * k.k_err_p50, 100 * k.k_err_p90,
                100 * k.coverage, 100 * k.wrong_share);
  return cell;
}

}  // namespace

std::string ScoreTableHeader() {
  std::string out;
  char line[512];
  std::snprintf(line, sizeof line, "%-8s %-13s %7s %8s | %-39s | %-32s | %-32s\n", "", "", "", "", "smnn",
                "rls (Kelvin-Voigt)", "hc (Hunt-Crossley)");
  out += line;
  std::snprintf(line, sizeof line, "%-8s %-13s %7s %8s | %7s %7s %5s %6s %6s | %7s %7s %5s %6s | %7s %7s %5s %6s\n",
                "run", "band p [mm]", "paper_k", "k_true", "p50", "p90", "cov", "wrong", "t_id", "p50", "p90", "cov",
                "wrong", "p50", "p90", "cov", "wrong");
  return out + line;
}

std::string ScoreTableRows(const RunScore& s) {
  std::string out;
  char line[512];
  std::snprintf(line, sizeof line, "%-8s %-13s %7.0f %8.0f |%s %5.2fs |%s |%s\n", s.name.c_str(), "all", s.paper_k,
                s.k_true, Cells(s.k.smnn).c_str(), s.k.smnn.t_identify_s, Cells(s.k.rls).c_str(),
                Cells(s.k.hc).c_str());
  out += line;
  if (s.bands.size() < 2) return out;
  for (const BandScore& b : s.bands) {
    char band[32];
    std::snprintf(band, sizeof band, "%.3f-%.3f", b.p_lo * 1e3, b.p_hi * 1e3);
    std::snprintf(line, sizeof line, "%-8s %-13s %7s %8.0f |%s %6s |%s |%s\n", "", band, "", b.k_true,
                  Cells(b.k.smnn).c_str(), "", Cells(b.k.rls).c_str(), Cells(b.k.hc).c_str());
    out += line;
  }
  return out;
}

std::string ToTable(const ReproductionReport& report) {
  std::string out = ScoreTableHeader();
  char line[512];
  for (const RunScore& s : report.materials) out += ScoreTableRows(s);
  out += "training residual S = NNF - fhat_s:";
  for (const RunScore& s : report.materials) {
    std::snprintf(line, sizeof line, " %s rms %.4f N (converged %.3f s)", s.name.c_str(), s.residual.rmse,
                  s.residual.convergence_s);
    out += line;
  }
  out += "\n";
  std::snprintf(line, sizeof line, "tracking in settled contact: max |x_m - x_s| = %.1f um, max |f_h - f_e| = %.4f N\n",
                report.max_pos_err * 1e6, report.max_force_err);
  out += line;
  const MemorizationReport& mem = report.memorization;
  std::snprintf(line, sizeof line, "memorization (%d neurons, %d epochs, training rms S = %.4f N):\n", mem.neurons,
                mem.epochs, mem.final_rms_error);
  out += line;
  for (const MemorizedMaterial& m : mem.materials) {
    std::snprintf(line, sizeof line,
                  "  %-7s shift %.1f mm, pressed %.3f mm: curve error max %.1f%% median %.1f%%; imitation f_e rms "
                  "%.4f N = %.2f%% of peak\n",
                  m.name.c_str(), m.shift * 1e3, m.p_max * 1e3, 100 * m.curve_max_rel_err,
                  100 * m.curve_median_rel_err, m.imitation_rmse, 100 * m.imitation_rel);
    out += line;
    for (const CurveBand& b : m.bands) {
      std::snprintf(line, sizeof line, "          band %.3f-%.3f mm: k_true %.0f, memorized %.0f N/m (%+.1f%%)\n",
                    b.p_lo * 1e3, b.p_hi * 1e3, b.k_true, b.k_curve, 100.0 * (b.k_curve - b.k_true) / b.k_true);
      out += line;
    }
  }
  return out;
}

}  // namespace haptics
