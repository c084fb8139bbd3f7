#include "haptics/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "haptics/config.h"

namespace haptics {
namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  if (v.size() % 2 == 1) return v[mid];
  const double upper = v[mid];
  return 0.5 * (upper + *std::max_element(v.begin(), v.begin() + mid));
}

struct Bands {
  std::vector<double> edges;  // lower edges, ascending, edges[0] = 0
  double top = 0.0;
};

}  // namespace

RunOutput Run(const ExperimentConfig& config, double duration) {
  Experiment experiment(config);
  const long long steps = std::llround(duration / config.sample_time);
  RunOutput out;
  out.records.reserve(static_cast<std::size_t>(steps));
  for (long long i = 0; i < steps; ++i) out.records.push_back(experiment.Step());
  out.nonfinite_events = experiment.state().smnn.nonfinite_events;
  return out;
}

RunScore ScoreRun(const std::vector<TelemetryRecord>& records, const std::vector<double>& band_edges, bool thirds,
                  const ScoreOptions& options) {
  RunScore score;
  // Settled-contact mask and the run's global facts.
  std::vector<char> settled(records.size(), 0);
  double contact_start = -1.0;
  double first_contact = -1.0;
  double p_max = 0.0;
  for (std::size_t i = 0; i < records.size(); ++i) {
    const TelemetryRecord& r = records[i];
    score.peak_force = std::max(score.peak_force, r.f_e);
    if (r.p > 0.0) {
      if (contact_start < 0.0) contact_start = r.t;
      if (first_contact < 0.0) first_contact = r.t;
    } else {
      contact_start = -1.0;
    }
    if (r.p > 0.0 && r.t >= options.settle_after && r.t - contact_start >= options.contact_settle) {
      settled[i] = 1;
      p_max = std::max(p_max, r.p);
    }
  }
  score.first_contact = std::max(first_contact, 0.0);

  // Convergence: the last sample after first contact with |s| at or above the bound.
  const double bound = options.converged_fraction * score.peak_force;
  double last_bad = score.first_contact;
  for (const TelemetryRecord& r : records) {
    if (r.t >= score.first_contact && std::abs(r.s) >= bound) last_bad = r.t;
  }
  score.convergence_s = last_bad - score.first_contact;
  double sum_sq = 0.0;
  long long n_after = 0;
  for (const TelemetryRecord& r : records) {
    if (r.t > last_bad) {
      sum_sq += r.s * r.s;
      ++n_after;
    }
  }
  score.force_rmse = n_after > 0 ? std::sqrt(sum_sq / n_after) : std::numeric_limits<double>::quiet_NaN();

  // Bands in penetration.
  Bands bands{{0.0}, p_max};
  if (thirds) {
    bands.edges = {0.0, p_max / 3.0, 2.0 * p_max / 3.0};
  } else {
    for (double e : band_edges) bands.edges.push_back(e);
  }
  std::vector<std::vector<double>> kt(bands.edges.size()), kn(bands.edges.size()), kr(bands.edges.size());
  std::vector<double> all_t, all_n, all_r;
  for (std::size_t i = 0; i < records.size(); ++i) {
    if (!settled[i]) continue;
    const TelemetryRecord& r = records[i];
    all_t.push_back(r.k_true);
    all_n.push_back(r.k_nn);
    all_r.push_back(r.k_rls);
    score.max_pos_err = std::max(score.max_pos_err, std::abs(r.x_m - r.x_s));
    score.max_force_err = std::max(score.max_force_err, std::abs(r.f_h - r.f_e));
    const std::size_t b =
        static_cast<std::size_t>(std::upper_bound(bands.edges.begin(), bands.edges.end(), r.p) - bands.edges.begin()) - 1;
    kt[b].push_back(r.k_true);
    kn[b].push_back(r.k_nn);
    kr[b].push_back(r.k_rls);
  }
  score.k_true = Median(all_t);
  score.k_smnn = Median(all_n);
  score.k_rls = Median(all_r);
  score.smnn_rel_err = score.k_true != 0.0 ? (score.k_smnn - score.k_true) / score.k_true : 0.0;
  for (std::size_t b = 0; b < bands.edges.size(); ++b) {
    const double hi = b + 1 < bands.edges.size() ? bands.edges[b + 1] : bands.top;
    score.bands.push_back({bands.edges[b], hi, Median(kt[b]), Median(kn[b]), Median(kr[b]),
                           static_cast<long long>(kt[b].size())});
  }
  return score;
}

ReproductionReport Reproduce(const nlohmann::json& base, double duration,
                             const std::function<void(const std::string&)>& progress) {
  struct Material {
    std::string name;
    std::vector<double> edges;
    bool thirds;
  };
  const std::vector<Material> materials{{"gel", {}, false}, {"sponge", {}, true}, {"steel", {5e-5}, false}};
  ReproductionReport report;
  for (const Material& m : materials) {
    if (progress) progress(m.name);
    nlohmann::json j = base;
    const double surface = j.contains("environment") && j["environment"].contains("surface")
                               ? j["environment"]["surface"].get<double>()
                               : kDefaultSurface;
    j["environment"] = {{"type", "preset"}, {"name", m.name}, {"surface", surface}};
    const ExperimentConfig config = LoadExperimentConfig(j);
    const RunOutput run = Run(config, duration);
    RunScore score = ScoreRun(run.records, m.edges, m.thirds);
    score.name = m.name;
    score.paper_k = PaperStiffness(m.name);
    score.nonfinite_events = run.nonfinite_events;
    report.max_pos_err = std::max(report.max_pos_err, score.max_pos_err);
    report.max_force_err = std::max(report.max_force_err, score.max_force_err);
    report.materials.push_back(std::move(score));
  }
  return report;
}

nlohmann::json ToJson(const ReproductionReport& report) {
  nlohmann::json materials = nlohmann::json::array();
  for (const RunScore& s : report.materials) {
    nlohmann::json bands = nlohmann::json::array();
    for (const BandScore& b : s.bands) {
      bands.push_back({{"p_lo", b.p_lo}, {"p_hi", b.p_hi}, {"k_true", b.k_true}, {"k_smnn", b.k_smnn},
                       {"k_rls", b.k_rls}, {"samples", b.samples}});
    }
    materials.push_back({{"name", s.name},
                         {"paper_k", s.paper_k},
                         {"k_true", s.k_true},
                         {"k_smnn", s.k_smnn},
                         {"k_rls", s.k_rls},
                         {"smnn_rel_err", s.smnn_rel_err},
                         {"force_rmse", s.force_rmse},
                         {"peak_force", s.peak_force},
                         {"convergence_s", s.convergence_s},
                         {"first_contact_s", s.first_contact},
                         {"max_pos_err", s.max_pos_err},
                         {"max_force_err", s.max_force_err},
                         {"nonfinite_events", s.nonfinite_events},
                         {"bands", bands}});
  }
  return {{"materials", materials},
          {"tracking", {{"max_pos_err", report.max_pos_err}, {"max_force_err", report.max_force_err}}}};
}

std::string ToTable(const ReproductionReport& report) {
  std::string out;
  char line[256];
  std::snprintf(line, sizeof line, "%-8s %-17s %9s %9s %9s %8s %10s %9s %9s\n", "material", "band p [mm]", "paper_k",
                "k_true", "k_smnn", "err", "k_rls", "rmse [N]", "conv [s]");
  out += line;
  for (const RunScore& s : report.materials) {
    std::snprintf(line, sizeof line, "%-8s %-17s %9.0f %9.0f %9.0f %+7.1f%% %10.0f %9.4f %9.3f\n", s.name.c_str(),
                  "all", s.paper_k, s.k_true, s.k_smnn, 100.0 * s.smnn_rel_err, s.k_rls, s.force_rmse,
                  s.convergence_s);
    out += line;
    for (const BandScore& b : s.bands) {
      char band[32];
      std::snprintf(band, sizeof band, "%.3f-%.3f", b.p_lo * 1e3, b.p_hi * 1e3);
      const double err = b.k_true != 0.0 ? 100.0 * (b.k_smnn - b.k_true) / b.k_true : 0.0;
      std::snprintf(line, sizeof line, "%-8s %-17s %9s %9.0f %9.0f %+7.1f%% %10.0f\n", "", band, "", b.k_true,
                    b.k_smnn, err, b.k_rls);
      out += line;
    }
  }
  std::snprintf(line, sizeof line, "tracking in settled contact: max |x_m - x_s| = %.1f um, max |f_h - f_e| = %.4f N\n",
                report.max_pos_err * 1e6, report.max_force_err);
  out += line;
  return out;
}

}  // namespace haptics
