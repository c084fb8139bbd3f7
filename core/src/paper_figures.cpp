#include "haptics/paper_figures.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>

#include "haptics/check.h"

namespace haptics {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const char* const kMaterials[] = {"gel", "sponge", "steel"};

std::size_t Stride(std::size_t n) { return std::max<std::size_t>(1, (n + kFigureMaxRows - 1) / kFigureMaxRows); }

// t, f_h, x_m, x_s, fhat_m, fhat_s of a run (Figs. 5-7, 12).
FigureTable ForcePosition(const std::string& id, const std::vector<TelemetryRecord>& run) {
  FigureTable t{id, {"t", "f_h", "x_m", "x_s", "fhat_m", "fhat_s"}, std::vector<std::vector<double>>(6)};
  for (std::size_t i = 0; i < run.size(); i += Stride(run.size())) {
    const TelemetryRecord& r = run[i];
    for (auto [c, v] : {std::pair{0, r.t}, {1, r.f_h}, {2, r.x_m}, {3, r.x_s}, {4, r.fhat_m}, {5, r.fhat_s}}) {
      t.data[c].push_back(v);
    }
  }
  return t;
}

// t and S of each named run (Figs. 8, 9a); the runs share one time base.
FigureTable Residuals(const std::string& id, const std::vector<std::pair<std::string, const std::vector<TelemetryRecord>*>>& runs) {
  FigureTable t{id, {"t"}, {{}}};
  for (const auto& [name, run] : runs) {
    t.columns.push_back("s_" + name);
    t.data.emplace_back();
  }
  const std::vector<TelemetryRecord>& first = *runs.front().second;
  for (std::size_t i = 0; i < first.size(); i += Stride(first.size())) {
    t.data[0].push_back(first[i].t);
    for (std::size_t r = 0; r < runs.size(); ++r) {
      const auto& run = *runs[r].second;
      t.data[r + 1].push_back(i < run.size() ? run[i].s : kNaN);
    }
  }
  return t;
}

// Stiffness against penetration (Figs. 9b, 10, 11): the online estimate on the
// identified contact samples the scorer counts (p > 0, t ≥ its settle time, k_ok), and
// the memorized and true curves at ẋ = 0.
FigureTable Stiffness(const std::string& id, const std::vector<TelemetryRecord>& run, const MemorizedMaterial& mem) {
  struct Row {
    double p, k_online, k_true_online, k_memorized, k_true;
  };
  std::vector<Row> rows;
  const double settle = ScoreOptions{}.settle_after;
  std::vector<const TelemetryRecord*> identified;
  for (const TelemetryRecord& r : run) {
    if (r.p > 0.0 && r.t >= settle && r.k_ok == 1.0) identified.push_back(&r);
  }
  for (std::size_t i = 0; i < identified.size(); i += Stride(identified.size())) {
    rows.push_back({identified[i]->p, identified[i]->k_nn, identified[i]->k_true, kNaN, kNaN});
  }
  for (const CurveSample& c : mem.curve) rows.push_back({c.p, kNaN, kNaN, c.k_curve, c.k_true});
  std::stable_sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) { return a.p < b.p; });
  FigureTable t{id, {"p", "k_online", "k_true_online", "k_memorized", "k_true"}, std::vector<std::vector<double>>(5)};
  for (const Row& r : rows) {
    for (auto [c, v] : {std::pair{0, r.p}, {1, r.k_online}, {2, r.k_true_online}, {3, r.k_memorized}, {4, r.k_true}}) {
      t.data[c].push_back(v);
    }
  }
  return t;
}

// Fig. 13: the curves of the materials sharing the first network, on its position axis.
FigureTable SharedNetwork(const std::string& id, const MemorizedMaterial& a, const MemorizedMaterial& b) {
  std::vector<std::array<double, 5>> rows;
  for (const CurveSample& c : a.curve) rows.push_back({c.p + a.shift, c.k_true, c.k_curve, kNaN, kNaN});
  for (const CurveSample& c : b.curve) rows.push_back({c.p + b.shift, kNaN, kNaN, c.k_true, c.k_curve});
  std::stable_sort(rows.begin(), rows.end(), [](const auto& l, const auto& r) { return l[0] < r[0]; });
  FigureTable t{id,
                {"x", "k_true_" + a.name, "k_memorized_" + a.name, "k_true_" + b.name, "k_memorized_" + b.name},
                std::vector<std::vector<double>>(5)};
  for (const auto& row : rows) {
    for (std::size_t c = 0; c < row.size(); ++c) t.data[c].push_back(row[c]);
  }
  return t;
}

const RunScore& Online(const ReproductionReport& r, std::size_t i) {
  if (i >= r.materials.size()) throw ParamError("", "the reproduction has no material " + std::string(kMaterials[i]));
  return r.materials[i];
}
const MemorizedMaterial& Memorized(const ReproductionReport& r, std::size_t i) {
  if (i >= r.memorization.materials.size()) {
    throw ParamError("", "the reproduction has no memorized " + std::string(kMaterials[i]));
  }
  return r.memorization.materials[i];
}

}  // namespace

std::vector<FigureTable> PaperFigureTables(const ReproductionReport& report, const ReproductionRecords& records) {
  if (records.online.size() != 3 || records.ramp.size() != 3) {
    throw ParamError("", "the figures need the records of the three online runs and the three ramp runs");
  }
  std::vector<FigureTable> out;
  out.push_back(ForcePosition("fig5", records.online[0]));
  out.push_back(ForcePosition("fig6", records.online[1]));
  out.push_back(ForcePosition("fig7", records.online[2]));
  out.push_back(Residuals("fig8", {{"gel", &records.online[0]}, {"sponge", &records.online[1]}}));
  out.push_back(Residuals("fig9a", {{"steel", &records.online[2]}}));
  out.push_back(Stiffness("fig9b", records.online[2], Memorized(report, 2)));
  out.push_back(Stiffness("fig10", records.online[0], Memorized(report, 0)));
  out.push_back(Stiffness("fig11", records.online[1], Memorized(report, 1)));
  out.push_back(ForcePosition("fig12", records.ramp[0]));
  out.push_back(SharedNetwork("fig13", Memorized(report, 0), Memorized(report, 1)));
  return out;
}

std::vector<PaperCheck> PaperChecks(const ReproductionReport& report) {
  // Where each limit comes from.
  const std::string kIdentify = "online stiffness target per material (README, Scoring: p90 <= 10 %, coverage >= 90 %, wrong share <= 1 %)";
  const std::string kBand = "online stiffness target per band (p90 <= 15 %)";
  const std::string kCurve = "memorized curve within +-15 % over the pressed range (README, memorization)";
  const std::string kImitation = "imitation reproduces f_e within 5 % RMS of peak";
  const std::string kTracking = "no target in the paper or README: 5 % of the run's peak force, the imitation tolerance";
  const std::string kResidual = "S converged (|S| < 2 % of peak force for good) within the scorer's 0.5 s settling time";

  std::vector<PaperCheck> out;
  auto add = [&](std::string figure, std::string key, std::string label, std::string unit, double value, std::string op,
                 double limit, std::string basis) {
    const bool pass = op.empty() || (std::isfinite(value) && (op == "<=" ? value <= limit : value >= limit));
    out.push_back({std::move(figure), std::move(key), std::move(label), std::move(unit), value, std::move(op), limit, pass,
                   std::move(basis)});
  };
  auto info = [&](std::string figure, std::string key, std::string label, std::string unit, double value) {
    add(std::move(figure), std::move(key), std::move(label), std::move(unit), value, "", 0.0, "measured, no target");
  };

  const char* const bilateral[] = {"fig5", "fig6", "fig7"};
  const char* const residual[] = {"fig8", "fig8", "fig9a"};
  const char* const stiffness[] = {"fig10", "fig11", "fig9b"};
  for (std::size_t i = 0; i < 3; ++i) {
    const RunScore& s = Online(report, i);
    const std::string m = kMaterials[i];
    add(bilateral[i], m + ".max_force_err", "max |f_h - f_e| in settled contact", "N", s.max_force_err, "<=",
        0.05 * s.peak_force, kTracking);
    info(bilateral[i], m + ".max_pos_err", "max |x_m - x_s| in settled contact", "m", s.max_pos_err);
    add(residual[i], m + ".convergence_s", m + ": S converged after first contact", "s", s.residual.convergence_s, "<=",
        ScoreOptions{}.settle_after, kResidual);
    info(residual[i], m + ".force_rmse", m + ": RMS of S after convergence", "N", s.residual.rmse);

    const MemorizedMaterial& mem = Memorized(report, i);
    const std::string f = stiffness[i];
    info(f, m + ".paper_k", "the paper's stiffness", "N/m", s.paper_k);
    info(f, m + ".smnn.k_median", "online SMNN median k", "N/m", s.k.smnn.k_median);
    add(f, m + ".smnn.k_err_p90", "online SMNN p90 |k/k_true - 1|", "1", s.k.smnn.k_err_p90, "<=", 0.10, kIdentify);
    add(f, m + ".smnn.coverage", "online SMNN coverage", "1", s.k.smnn.coverage, ">=", 0.90, kIdentify);
    add(f, m + ".smnn.wrong_share", "online SMNN wrong share (> 25 % off)", "1", s.k.smnn.wrong_share, "<=", 0.01, kIdentify);
    if (s.bands.size() > 1) {
      for (std::size_t b = 0; b < s.bands.size(); ++b) {
        char label[96];
        std::snprintf(label, sizeof label, "online SMNN p90, band %.3f-%.3f mm", s.bands[b].p_lo * 1e3, s.bands[b].p_hi * 1e3);
        add(f, m + ".band" + std::to_string(b) + ".smnn.k_err_p90", label, "1", s.bands[b].k.smnn.k_err_p90, "<=", 0.15,
            kBand);
      }
    }
    for (std::size_t b = 0; b < mem.bands.size(); ++b) {
      char label[96];
      std::snprintf(label, sizeof label, "memorized median k, band %.3f-%.3f mm (true %.0f N/m)", mem.bands[b].p_lo * 1e3,
                    mem.bands[b].p_hi * 1e3, mem.bands[b].k_true);
      info(f, m + ".memorized.band" + std::to_string(b) + ".k_curve", label, "N/m", mem.bands[b].k_curve);
    }
    add(f, m + ".memorized.curve_max_rel_err", "memorized curve, max |k/k_true - 1|", "1", mem.curve_max_rel_err, "<=", 0.15,
        kCurve);
  }
  const MemorizedMaterial& gel = Memorized(report, 0);
  const MemorizedMaterial& sponge = Memorized(report, 1);
  info("fig12", "gel.ramp_p_max", "deepest penetration under the ramp", "m", gel.p_max);
  add("fig12", "gel.imitation_rel", "imitation of this run by the memorized gel: RMS f_e error / peak", "1", gel.imitation_rel,
      "<=", 0.05, kImitation);
  info("fig13", "sponge.shift", "position shift of the sponge in the shared network", "m", sponge.shift);
  add("fig13", "gel.memorized.curve_max_rel_err", "gel curve, max |k/k_true - 1|", "1", gel.curve_max_rel_err, "<=", 0.15, kCurve);
  add("fig13", "sponge.memorized.curve_max_rel_err", "sponge curve, max |k/k_true - 1|", "1", sponge.curve_max_rel_err, "<=",
      0.15, kCurve);
  return out;
}

nlohmann::json ToJson(const PaperCheck& c) {
  auto number = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  nlohmann::json j = {{"figure", c.figure}, {"key", c.key},   {"label", c.label}, {"unit", c.unit},
                      {"value", number(c.value)}, {"op", c.op}, {"basis", c.basis}};
  if (!c.op.empty()) {
    j["limit"] = c.limit;
    j["pass"] = c.pass;
  }
  return j;
}

nlohmann::json ToJson(const FigureTable& t) {
  nlohmann::json data = nlohmann::json::array();
  for (const std::vector<double>& column : t.data) {
    nlohmann::json values = nlohmann::json::array();
    for (double v : column) values.push_back(std::isfinite(v) ? nlohmann::json(v) : nlohmann::json());
    data.push_back(std::move(values));
  }
  return {{"columns", t.columns}, {"data", std::move(data)}};
}

std::string ToCsv(const FigureTable& t) {
  std::string out;
  for (std::size_t c = 0; c < t.columns.size(); ++c) out += (c ? "," : "") + t.columns[c];
  out += "\n";
  const std::size_t rows = t.data.empty() ? 0 : t.data.front().size();
  char cell[32];
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t c = 0; c < t.data.size(); ++c) {
      if (c) out += ",";
      if (std::isfinite(t.data[c][r])) {
        std::snprintf(cell, sizeof cell, "%.9g", t.data[c][r]);
        out += cell;
      }
    }
    out += "\n";
  }
  return out;
}

nlohmann::json PaperFiguresJson(const nlohmann::json& config, double duration, int epochs,
                                const ReproductionReport& report, const std::vector<FigureTable>& tables,
                                const nlohmann::json& laws) {
  nlohmann::json by_id = nlohmann::json::object();
  for (const FigureTable& t : tables) by_id[t.id] = ToJson(t);
  return {{"config", config}, {"duration", duration}, {"epochs", epochs}, {"report", ToJson(report)},
          {"tables", by_id},  {"laws", laws}};
}

}  // namespace haptics
