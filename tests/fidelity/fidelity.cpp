// Fidelity suite: every estimator scored pointwise (score.h) over a matrix of
// materials, inputs and plants, seeds 1..N, against the material's ground truth.
//
//   fidelity [--full] [--seeds N] [--duration S] [--markdown] [--set PATH=VALUE ...]
//
// Quick mode (CTest fidelity): seeds 1-3, 10 s per run. --full (CTest fidelity_full):
// seeds 1-10, the README table. --set applies to every case before its own settings (to
// score a variant of the estimator over the whole matrix).
// Prints one row per case (worst over seeds of the SMNN's p90 over all contact, its p90
// in the worst band, coverage and wrong share; RLS and Hunt-Crossley p90 beside), then
// the group summaries. The quick mode exits 1 when a group breaks its regression limit
// (limits at the bottom of this file: the measured figures with a margin, so that a
// broken estimator fails while seed noise does not).
// The issue's targets are printed beside each case as met/missed. In the full mode as
// shipped (no --set) it also exits 1 when a case of kMeetsTargets misses them.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "haptics/config.h"
#include "haptics/report.h"
#include "haptics/score.h"

namespace {

using haptics::Estimator;
using nlohmann::json;

struct Case {
  std::string group;  // "preset" or "matrix"
  std::string name;
  std::vector<std::string> sets;  // path=value, as hapticsim --set
  haptics::BandSpec bands;
  bool excites = true;  // false for a held force (step plateau): coverage not required
};

std::vector<Case> Matrix() {
  const std::string gel = R"(environment={"type":"preset","name":"gel","surface":0.001})";
  const std::string sponge = R"(environment={"type":"preset","name":"sponge","surface":0.001})";
  const std::string steel = R"(environment={"type":"preset","name":"steel","surface":0.001})";
  auto kv = [](double k, double b) {
    return "environment={\"type\":\"kelvin_voigt\",\"k\":" + std::to_string(k) + ",\"b\":" + std::to_string(b) +
           ",\"surface\":0.001}";
  };
  auto hc = [](double k, double n) {
    return "environment={\"type\":\"hunt_crossley\",\"k\":" + std::to_string(k) + ",\"lambda\":0,\"n\":" +
           std::to_string(n) + ",\"surface\":0.001}";
  };
  const std::string jump =
      R"(environment={"type":"piecewise","points":[[0,2000],[0.0005,2000],[0.0005,40000]],"damping":10,"surface":0.001})";
  const std::string soft =
      R"(environment={"type":"piecewise","points":[[0,20000],[0.0008,5000]],"damping":10,"surface":0.001})";
  const std::string layered =
      R"(environment={"type":"layered","layers":[{"surface":0.001,"environment":{"type":"preset","name":"gel"}},{"surface":0.002,"environment":{"type":"kelvin_voigt","k":20000,"b":10}}]})";
  const std::string ramp = R"(operator.profile={"type":"ramp","rate":5,"max":13})";
  const std::string step = R"(operator.profile={"type":"step","level":8,"at":0.2})";
  const std::string chirp = R"(operator.profile={"type":"chirp","amplitude":5,"offset":6,"f0":0.3,"f1":3,"duration":10})";
  const std::string table = R"(operator.profile={"type":"table","points":[[0,0],[1,10],[2,2],[3,12],[4,4],[5,9],[6,1],[7,13],[8,3],[9,10],[10,0]]})";
  auto amp = [](double a) {
    return "operator.profile={\"type\":\"sinusoid\",\"amplitude\":" + std::to_string(a) + ",\"omega\":4.725,\"phase\":-1.5707963267948966,\"offset\":" + std::to_string(a) + "}";
  };
  auto omega = [](double w) {
    return "operator.profile={\"type\":\"sinusoid\",\"amplitude\":6.5,\"omega\":" + std::to_string(w) + ",\"phase\":-1.5707963267948966,\"offset\":6.5}";
  };
  const haptics::BandSpec none{}, thirds{{}, true}, steel_bands{{5e-5}, false}, jump_bands{{5e-4}, false};
  std::vector<Case> c = {
      {"preset", "gel", {gel}, none},
      {"preset", "sponge", {sponge}, thirds},
      {"preset", "steel", {steel}, steel_bands},
  };
  for (double k : {1e3, 1e4, 2e5}) {
    for (double b : {0.0, 100.0}) {
      char name[64];
      std::snprintf(name, sizeof name, "kv k=%g b=%g", k, b);
      c.push_back({"matrix", name, {kv(k, b)}, none});
    }
  }
  c.push_back({"matrix", "hc n=1 k=6e3", {hc(6e3, 1.0)}, thirds});
  c.push_back({"matrix", "hc n=1.4 k=9e4", {hc(9e4, 1.4)}, thirds});
  c.push_back({"matrix", "hc n=1.5 k=2.5e5", {hc(2.5e5, 1.5)}, thirds});
  c.push_back({"matrix", "hc n=2 k=3e6", {hc(3e6, 2.0)}, thirds});
  c.push_back({"matrix", "piecewise jump x20", {jump}, jump_bands});
  c.push_back({"matrix", "piecewise softening", {soft}, thirds});
  c.push_back({"matrix", "layered gel+kv", {layered}, {{1e-3}, false}});
  for (double s : {0.0, 0.003, 0.005}) {
    char name[64], set[96];
    std::snprintf(name, sizeof name, "gel surface %g mm", s * 1e3);
    std::snprintf(set, sizeof set, "environment={\"type\":\"preset\",\"name\":\"gel\",\"surface\":%g}", s);
    c.push_back({"matrix", name, {set}, none});
  }
  for (const auto& [mat, mname, bands] : {std::tuple{gel, "gel", none}, std::tuple{sponge, "sponge", thirds},
                                          std::tuple{steel, "steel", steel_bands}}) {
    for (double a : {0.5, 2.0, 10.0}) {
      c.push_back({"matrix", std::string(mname) + " amplitude " + std::to_string(a).substr(0, 4), {mat, amp(a)}, bands});
    }
    for (double w : {1.0, 10.0, 15.0, 20.0}) {
      c.push_back({"matrix", std::string(mname) + " omega " + std::to_string(w).substr(0, 4), {mat, omega(w)}, bands});
    }
    c.push_back({"matrix", std::string(mname) + " ramp", {mat, ramp}, bands});
    c.push_back({"matrix", std::string(mname) + " step", {mat, step}, bands, false});
    c.push_back({"matrix", std::string(mname) + " chirp", {mat, chirp}, bands});
    c.push_back({"matrix", std::string(mname) + " table", {mat, table}, bands});
    for (double m : {0.09, 0.15}) {
      c.push_back({"matrix", std::string(mname) + " mass " + std::to_string(m).substr(0, 4), {mat, "plant.mass=" + std::to_string(m)}, bands});
    }
  }
  return c;
}

struct Worst {
  double run_p90 = 0;   // p90 over all identified contact
  double band_p90 = 0;  // p90 in the worst band (0 without bands)
  double coverage = 1, wrong = 0, rls_p90 = 0, hc_p90 = 0;
  double p90() const { return std::max(run_p90, band_p90); }
};

double Nz(double v) { return std::isfinite(v) ? v : 1e9; }  // no identified sample: worst

// The cases that meet every issue target in the full mode (seeds 1-10, 10 s), held
// there: --full fails when one of them stops meeting them (a ratchet; add a case when
// it starts to). Filled from `fidelity --full`.
const std::vector<std::string> kMeetsTargets = {
    "gel",
    "kv k=1000 b=0",
    "kv k=10000 b=0",
    "kv k=10000 b=100",
    "kv k=200000 b=0",
    "kv k=200000 b=100",
    "hc n=1 k=6e3",
    "hc n=1.4 k=9e4",
    "hc n=1.5 k=2.5e5",
    "hc n=2 k=3e6",
    "gel surface 0 mm",
    "gel surface 3 mm",
    "gel surface 5 mm",
    "gel amplitude 0.50",
    "gel amplitude 2.00",
    "gel amplitude 10.0",
    "gel omega 1.00",
    "gel omega 10.0",
    "gel step",
    "gel chirp",
    "gel table",
    "gel mass 0.09",
    "gel mass 0.15",
    "sponge amplitude 2.00",
    "sponge amplitude 10.0",
    "sponge omega 10.0",
    "sponge omega 15.0",
    "sponge omega 20.0",
    "sponge step",
    "sponge table",
    "sponge mass 0.09",
    "sponge mass 0.15",
    "steel amplitude 0.50",
    "steel step"};

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  bool full = false, markdown = false;
  int seeds = 3;
  double duration = 10.0;
  std::vector<std::string> common_sets;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--full")) {
      full = true;
      seeds = 10;
    } else if (!std::strcmp(argv[i], "--markdown")) {
      markdown = true;
    } else if (!std::strcmp(argv[i], "--seeds") && i + 1 < argc) {
      seeds = std::atoi(argv[++i]);
    } else if (!std::strcmp(argv[i], "--duration") && i + 1 < argc) {
      duration = std::atof(argv[++i]);
    } else if (!std::strcmp(argv[i], "--set") && i + 1 < argc && std::strchr(argv[i + 1], '=')) {
      common_sets.emplace_back(argv[++i]);
    } else {
      std::fprintf(stderr, "usage: fidelity [--full] [--seeds N] [--duration S] [--markdown] [--set PATH=VALUE ...]\n");
      return 2;
    }
  }
  if (seeds < 1 || seeds > 100 || !(duration >= 1.0 && duration <= 600.0)) {
    std::fprintf(stderr, "fidelity: --seeds 1..100, --duration 1..600 s\n");
    return 2;
  }
  const std::vector<Case> cases = Matrix();
  std::printf("fidelity: %zu cases x seeds 1-%d x %.0f s%s\n", cases.size(), seeds, duration, full ? " (full)" : "");
  const char* fmt = markdown ? "| %-26s | %6.1f%% | %6.1f%% | %5.1f%% | %5.2f%% | %6.1f%% | %6.1f%% | %s |\n"
                             : "%-26s smnn p90 %6.1f%%  band p90 %6.1f%%  coverage %5.1f%%  wrong %5.2f%%  | rls p90 %6.1f%%  "
                               "hc p90 %6.1f%%  | targets %s\n";
  if (markdown) {
    std::printf("| case | smnn p90 | band p90 | coverage | wrong | rls p90 | hc p90 | issue targets |\n"
                "|---|---|---|---|---|---|---|---|\n");
  }
  // The full mode as shipped holds every case that meets the issue's targets there.
  const bool ratchet = seeds == 10 && duration == 10.0 && common_sets.empty();
  bool ratchet_ok = true;
  struct Group {
    std::vector<double> p90, coverage, wrong, rls_p90;
    int target_misses = 0;
  };
  Group preset, matrix;
  for (const Case& c : cases) {
    Worst w;
    for (int seed = 1; seed <= seeds; ++seed) {
      json j = haptics::DefaultConfigJson();
      std::vector<std::string> sets = common_sets;
      sets.insert(sets.end(), c.sets.begin(), c.sets.end());
      for (const std::string& set : sets) {
        const std::size_t eq = set.find('=');
        haptics::SetByPath(j, set.substr(0, eq), set.substr(eq + 1));
      }
      j["seed"] = seed;
      const haptics::RunOutput run = haptics::Run(haptics::LoadExperimentConfig(j), duration);
      const haptics::RunScore s = haptics::ScoreRun(run.records, c.bands);
      w.run_p90 = std::max(w.run_p90, run.fault ? 1e9 : Nz(s.k.smnn.k_err_p90));
      for (const haptics::BandScore& b : s.bands) {
        if (b.k.smnn.identified) w.band_p90 = std::max(w.band_p90, b.k.smnn.k_err_p90);
      }
      w.coverage = std::min(w.coverage, s.k.smnn.coverage);
      w.wrong = std::max(w.wrong, s.k.smnn.wrong_share);
      w.rls_p90 = std::max(w.rls_p90, Nz(s.k.rls.k_err_p90));
      w.hc_p90 = std::max(w.hc_p90, Nz(s.k.hc.k_err_p90));
    }
    // The issue's targets. Presets: p90 over all contact ≤ 10 %, every band's ≤ 15 %,
    // coverage ≥ 90 %, wrong ≤ 1 %. Matrix: p90 ≤ 15 %, read here for all contact and
    // for every band alike, coverage ≥ 70 % where the input excites, wrong ≤ 1 %.
    const bool met = c.group == "preset"
                         ? (w.run_p90 <= 0.10 && w.band_p90 <= 0.15 && w.coverage >= 0.90 && w.wrong <= 0.01)
                         : (w.wrong <= 0.01 && (!c.excites || (w.coverage >= 0.70 && w.p90() <= 0.15)));
    std::printf(fmt, c.name.c_str(), 100 * std::min(w.run_p90, 99.99), 100 * std::min(w.band_p90, 99.99),
                100 * w.coverage, 100 * w.wrong, 100 * std::min(w.rls_p90, 99.99), 100 * std::min(w.hc_p90, 99.99),
                met ? "met" : "missed");
    if (ratchet && !met && std::find(kMeetsTargets.begin(), kMeetsTargets.end(), c.name) != kMeetsTargets.end()) {
      std::printf("  FAIL: %s met every issue target on seeds 1-10 and no longer does\n", c.name.c_str());
      ratchet_ok = false;
    }
    if (ratchet && met && std::find(kMeetsTargets.begin(), kMeetsTargets.end(), c.name) == kMeetsTargets.end()) {
      std::printf("  note: %s now meets every issue target: add it to kMeetsTargets\n", c.name.c_str());
    }
    Group& g = c.group == "preset" ? preset : matrix;
    g.p90.push_back(w.p90());
    if (c.excites) g.coverage.push_back(w.coverage);
    g.wrong.push_back(w.wrong);
    g.rls_p90.push_back(w.rls_p90);
    if (!met) ++g.target_misses;
  }
  // Regression limits: the quick mode's measured group figures (seeds 1-3) with a
  // margin. Median over cases of the worst-over-seeds figures; see the README. They
  // hold the default mode only: the worst over more seeds is a different figure.
  struct Limit {
    const char* name;
    const Group& g;
    double median_p90, median_coverage, median_wrong;
  };
  const Limit limits[] = {{"preset", preset, 0.125, 0.90, 0.01}, {"matrix", matrix, 0.125, 0.80, 0.01}};
  const bool judged = seeds == 3 && duration == 10.0 && common_sets.empty();
  bool ok = true;
  for (const Limit& l : limits) {
    const double p90 = haptics::Median(l.g.p90), cov = haptics::Median(l.g.coverage), wrong = haptics::Median(l.g.wrong);
    const bool pass = p90 <= l.median_p90 && cov >= l.median_coverage && wrong <= l.median_wrong;
    std::printf("group %-6s: median over cases of worst p90 (all contact or band) %.1f%% (limit %.1f%%), coverage %.1f%% (limit %.0f%%), "
                "wrong %.2f%% (limit %.1f%%); RLS median p90 %.1f%%; issue targets missed in %d of %zu cases: %s\n",
                l.name, 100 * p90, 100 * l.median_p90, 100 * cov, 100 * l.median_coverage, 100 * wrong,
                100 * l.median_wrong, 100 * haptics::Median(l.g.rls_p90), l.g.target_misses, l.g.p90.size(),
                judged ? (pass ? "PASS" : "FAIL") : "not judged (limits hold seeds 1-3, 10 s, no --set)");
    ok = ok && (pass || !judged);
  }
  if (ratchet) {
    std::printf("cases held to the issue's targets (seeds 1-10): %zu, %s\n", kMeetsTargets.size(),
                ratchet_ok ? "PASS" : "FAIL");
  }
  return ok && ratchet_ok ? 0 : 1;
}
