// hapticsim: headless command-line runs of the haptic loop.
//
//   hapticsim run [--config FILE] [--set path=value ...] --duration S --out FILE.csv|FILE.mcap [--decimate N] [--quiet]
//   hapticsim reproduce [--config FILE] [--set path=value ...] [--duration S] [--epochs E] [--json]
//                       [--figures DIR] [--quiet]
//   hapticsim memorize --data FILE.csv[:shift_m] ... --epochs E [--neurons N] [--target fhat_s|f_e]
//                      [--set memorize.KEY=value ...] [--min-force F] [--no-shuffle] [--seed N]
//                      --out model.json [--quiet]
//   hapticsim curve --model model.json [--from P --to P --points N]
//   hapticsim score [--config FILE] [--set path=value ...] --duration S [--bands thirds|P1,P2,...]
//                   [--window S] [--json] [--quiet]
//   hapticsim sweep --grid PATH=VALUES ... [--config FILE] [--set path=value ...] --duration S
//                   --out FILE.csv|FILE.json [--jobs N] [--shard I/N | --shard-from-env] [--progress] [--quiet]
//   hapticsim sweep-merge OUT IN...
//
// run writes CSV, or MCAP when the output file name ends in ".mcap".
// Exit code 0 on success, 2 on bad input with a one-line message naming what is wrong,
// 1 with a one-line message on any other failure.
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "haptics/check.h"
#include "haptics/config.h"
#include "haptics/memorize.h"
#include "haptics/paper_figures.h"
#include "haptics/report.h"
#include "haptics/telemetry_mcap.h"
#include "paper_report.h"

#include "args.h"
#include "sweep.h"

namespace {

using haptics::ParamError;
using hapticsim::Args;
using hapticsim::ConfigJson;
using hapticsim::FileModels;
using hapticsim::Parse;
using hapticsim::ReadFile;
using nlohmann::json;

constexpr const char* kUsage =
    "usage:\n"
    "  hapticsim run [--config FILE] [--set path=value ...] --duration S --out FILE.csv|FILE.mcap\n"
    "                [--decimate N] [--quiet]\n"
    "  hapticsim reproduce [--config FILE] [--set path=value ...] [--duration S] [--epochs E] [--json]\n"
    "                      [--figures DIR] [--quiet]\n"
    "  hapticsim memorize --data FILE.csv[:shift_m] ... --epochs E [--neurons N] [--target fhat_s|f_e]\n"
    "                     [--set memorize.KEY=value ...] [--min-force F] [--no-shuffle] [--seed N]\n"
    "                     --out model.json\n"
    "  hapticsim curve --model model.json [--from P --to P --points N]\n"
    "  hapticsim score [--config FILE] [--set path=value ...] --duration S [--bands thirds|P1,P2,...]\n"
    "                  [--window S] [--json] [--quiet]\n"
    "  hapticsim sweep --grid PATH=VALUES ... [--config FILE] [--set path=value ...] --duration S\n"
    "                  --out FILE.csv|FILE.json [--jobs N] [--shard I/N | --shard-from-env] [--progress]\n"
    "                  [--quiet]     (VALUES: a JSON list [1,2.8,5] or an integer range 1..10)\n"
    "  hapticsim sweep-merge OUT IN...\n";

// The telemetry file of a run: CSV rows buffered in 1 MiB writes, or MCAP chunks.
class RunOutput {
 public:
  RunOutput(const std::string& path, const json& effective_config) : path_(path), out_(path, std::ios::binary) {
    if (!out_) throw ParamError(path, "cannot write file");
    if (path.size() >= 5 && path.compare(path.size() - 5, 5, ".mcap") == 0) {
      haptics::TelemetryMcapInfo info;
      info.library = std::string("hapticsim ") + haptics::SoftwareVersion();
      info.config = effective_config;
      info.extra_metadata["source"] = "hapticsim run";
      mcap_.emplace(out_, info);
    } else {
      buffer_ = haptics::CsvHeader();
    }
  }
  void Write(const haptics::TelemetryRecord& r) {
    if (mcap_) return mcap_->Write(r);
    haptics::AppendCsvRow(buffer_, r);
    if (buffer_.size() > (1 << 20)) Flush();
  }
  //! Completes the file (an MCAP file gets its summary); throws if writing failed.
  void Close() {
    if (mcap_) mcap_->Close();
    Flush();
    out_.flush();
    if (!out_) throw ParamError(path_, "write failed");
  }

 private:
  void Flush() {
    out_ << buffer_;
    buffer_.clear();
  }
  std::string path_;
  std::ofstream out_;
  std::string buffer_;
  std::optional<haptics::TelemetryMcapWriter> mcap_;
};

int Run(const Args& args) {
  const json config_json = ConfigJson(args);
  const haptics::ExperimentConfig config = haptics::LoadExperimentConfig(config_json, FileModels());
  args.Get("duration");  // required
  const double duration = args.Number("duration", 0.0, config.sample_time, 1e5);
  const long long decimate = args.Integer("decimate", 1, 1, 1000000);
  const std::string out_path = args.Get("out");
  RunOutput out(out_path, haptics::ToJson(config));  // the full effective configuration
  const bool quiet = args.flags.count("quiet");

  haptics::Experiment experiment(config);
  const long long steps = std::llround(duration / config.sample_time);
  int last_percent = -1;
  for (long long i = 0; i < steps; ++i) {
    const haptics::TelemetryRecord& r = experiment.Step();
    if (experiment.faulted()) {
      out.Close();
      throw ParamError("", "the loop diverged at t = " + haptics::FormatNumber(experiment.time()) +
                                  " s: the configuration is unstable (" + out_path + " ends there)");
    }
    if (i % decimate == 0) out.Write(r);
    const int percent = static_cast<int>(100 * (i + 1) / steps);
    if (!quiet && percent / 10 != last_percent / 10) {
      std::fprintf(stderr, "\rrun: %3d%% (t = %.2f s)", percent, r.t);
      last_percent = percent;
    }
  }
  out.Close();
  if (!quiet) std::fprintf(stderr, "\n");
  return 0;
}

// --figures DIR also writes each figure's CSV and the offline HTML report (paper_report.h).
int Reproduce(const Args& args) {
  const double duration = args.Number("duration", 4.0, 1.0, 600.0);
  const int epochs = static_cast<int>(args.Integer("epochs", haptics::kMemorizationEpochs, 1, 100000));
  const bool quiet = args.flags.count("quiet");
  const json config = ConfigJson(args);
  haptics::ReproductionRecords records;
  const haptics::ReproductionReport report = haptics::Reproduce(
      config, duration,
      [&](const std::string& name) {
        if (!quiet) std::fprintf(stderr, "reproduce: %s\n", name.c_str());
      },
      epochs, args.Has("figures") ? &records : nullptr);
  if (args.Has("figures")) {
    const auto tables = haptics::PaperFigureTables(report, records);
    const json effective = haptics::ToJson(haptics::LoadExperimentConfig(config));
    hapticsim::WritePaperFigures(
        args.Get("figures"),
        haptics::PaperFiguresJson(effective, duration, epochs, report, tables, haptics::LawScoreboards(effective, duration)),
        tables);
  }
  if (args.flags.count("json")) {
    std::cout << haptics::ToJson(report).dump() << "\n";
  } else {
    std::cout << haptics::ToTable(report);
  }
  return 0;
}

int Memorize(const Args& args) {
  if (!args.Has("data")) throw ParamError("--data", "is required (FILE.csv[:shift_m], repeatable)");
  const std::string target = args.Has("target") ? args.Get("target") : "fhat_s";
  if (target != "fhat_s" && target != "f_e") throw ParamError("--target", "must be fhat_s or f_e");
  std::vector<haptics::Dataset> datasets;
  for (const std::string& spec : args.values.at("data")) {
    std::string path = spec;
    double shift = 0.0;
    const std::size_t colon = spec.rfind(':');
    if (colon != std::string::npos) {
      path = spec.substr(0, colon);
      const std::string shift_text = spec.substr(colon + 1);
      std::size_t used = 0;
      try {
        shift = std::stod(shift_text, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != shift_text.size()) throw ParamError("--data " + spec, "shift \"" + shift_text + "\" is not a number");
    }
    haptics::Dataset ds = haptics::DatasetFromCsv(ReadFile(path), target, path);
    ds.shift = shift;
    datasets.push_back(std::move(ds));
  }
  // The network: MemorizationSmnnParams(), overridden by --set memorize.<key>=value
  // (e.g. memorize.law_dt=0.002) and --neurons.
  json overrides = json::object();
  if (args.values.count("set")) {
    for (const std::string& assignment : args.values.at("set")) {
      const std::size_t eq = assignment.find('=');
      const std::string path = assignment.substr(0, eq);
      if (eq == std::string::npos || path.rfind("memorize.", 0) != 0) {
        throw ParamError("--set " + assignment, "memorize takes memorize.<smnn key>=value");
      }
      haptics::SetByPath(overrides, path.substr(9), assignment.substr(eq + 1));
    }
  }
  haptics::SmnnParams params = haptics::LoadSmnnParams(overrides, "memorize", haptics::MemorizationSmnnParams());
  params.neurons = static_cast<int>(args.Integer("neurons", params.neurons, 1, haptics::kMaxNeurons));
  haptics::TrainOptions options;
  args.Get("epochs");  // required
  options.epochs = static_cast<int>(args.Integer("epochs", 0, 1, 100000));
  options.min_force = args.Number("min-force", options.min_force, 0.0, 1e3);
  options.shuffle = !args.flags.count("no-shuffle");
  options.seed = args.Unsigned("seed", options.seed);  // initial weights and shuffling
  options.min_force = args.Has("min-force") ? options.min_force : 0.05;  // contact samples
  const bool quiet = args.flags.count("quiet");
  const std::string out_path = args.Get("out");

  const haptics::TrainResult result = haptics::Memorize(params, datasets, options, [&](const haptics::EpochReport& e) {
    if (!quiet) std::fprintf(stderr, "\rmemorize: epoch %d/%d, rms S = %.4f N", e.epoch, e.epochs, e.rms_error);
    return true;
  });
  if (!quiet) std::fprintf(stderr, "\n");
  json sources = json::array();
  for (const haptics::Dataset& ds : datasets) sources.push_back({{"file", ds.name}, {"shift", ds.shift}, {"samples", ds.x.size()}});
  const json metadata{{"datasets", sources},
                      {"target", target},
                      {"epochs", result.history.size()},
                      {"final_rms_error", result.history.back().rms_error}};
  std::ofstream out(out_path, std::ios::binary);
  if (!out) throw ParamError(out_path, "cannot write file");
  out << haptics::ModelToJson(result.model, metadata).dump(2) << "\n";
  if (!out) throw ParamError(out_path, "write failed");
  return 0;
}

int Curve(const Args& args) {
  const std::string path = args.Get("model");
  const haptics::SmnnModel model = haptics::ModelFromJson(haptics::ParseJson(ReadFile(path), path), path);
  const double from = args.Number("from", 0.0, -1.0, 1.0);
  const double to = args.Number("to", 5e-3, -1.0, 1.0);
  const int points = static_cast<int>(args.Integer("points", 101, 2, 100000));
  std::printf("position,stiffness,force\n");
  for (const haptics::CurvePoint& p : haptics::StiffnessCurve(model, from, to, points)) {
    std::printf("%.9g,%.9g,%.9g\n", p.x, p.stiffness, p.force);
  }
  return 0;
}

// Runs one configuration and scores every estimator pointwise (score.h), over the
// whole run and, with --window, over consecutive windows of simulated time.
int Score(const Args& args) {
  const haptics::ExperimentConfig config = haptics::LoadExperimentConfig(ConfigJson(args), FileModels());
  args.Get("duration");  // required
  const double duration = args.Number("duration", 0.0, config.sample_time, 1e5);
  haptics::BandSpec bands;
  if (args.Has("bands")) {
    const std::string text = args.Get("bands");
    if (text == "thirds") {
      bands.thirds = true;
    } else {
      std::stringstream list(text);
      std::string item;
      while (std::getline(list, item, ',')) {
        std::size_t used = 0;
        double edge = 0.0;
        try {
          edge = std::stod(item, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used != item.size() || !(edge > 0.0) || (!bands.edges.empty() && !(edge > bands.edges.back()))) {
          throw ParamError("--bands", "\"" + text + "\" must be thirds or increasing positive penetrations [m]");
        }
        bands.edges.push_back(edge);
      }
    }
  }
  const double window = args.Number("window", duration, config.sample_time, 1e5);
  const haptics::RunOutput run = haptics::Run(config, duration);
  if (run.fault) throw ParamError("", "the loop diverged: the configuration is unstable");
  json windows = json::array();
  const bool as_json = args.flags.count("json");
  if (!as_json) std::cout << haptics::ScoreTableHeader();
  for (double t0 = 0.0; t0 < duration - 0.5 * config.sample_time; t0 += window) {
    std::vector<haptics::TelemetryRecord> slice;
    for (const haptics::TelemetryRecord& r : run.records) {
      if (r.t >= t0 && r.t < t0 + window) slice.push_back(r);
    }
    haptics::RunScore score = haptics::ScoreRun(slice, bands);
    char name[64];
    std::snprintf(name, sizeof name, "%.1f-%.1f s", t0, std::min(t0 + window, duration));
    score.name = name;
    if (as_json) {
      windows.push_back(haptics::ToJson(score));
    } else {
      std::cout << haptics::ScoreTableRows(score);
    }
  }
  if (as_json) std::cout << json{{"windows", windows}}.dump() << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fputs("hapticsim: missing command (see hapticsim --help)\n", stderr);
    return 2;
  }
  if (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    std::fputs(kUsage, stdout);
    return 0;
  }
  const std::string command = argv[1];
  try {
    if (command == "run") {
      return Run(Parse(argc, argv, {{"config", true}, {"set", true}, {"duration", true}, {"out", true},
                                    {"decimate", true}, {"quiet", false}}));
    }
    if (command == "reproduce") {
      return Reproduce(Parse(argc, argv, {{"config", true}, {"set", true}, {"duration", true}, {"epochs", true},
                                          {"json", false}, {"figures", true}, {"quiet", false}}));
    }
    if (command == "memorize") {
      return Memorize(Parse(argc, argv, {{"data", true}, {"epochs", true}, {"neurons", true}, {"target", true},
                                         {"set", true}, {"min-force", true}, {"no-shuffle", false},
                                         {"seed", true}, {"out", true}, {"quiet", false}}));
    }
    if (command == "score") {
      return Score(Parse(argc, argv, {{"config", true}, {"set", true}, {"duration", true}, {"bands", true},
                                      {"window", true}, {"json", false}, {"quiet", false}}));
    }
    if (command == "sweep") return hapticsim::Sweep(argc, argv);
    if (command == "sweep-merge") return hapticsim::SweepMerge(argc, argv);
    if (command == "curve") {
      return Curve(Parse(argc, argv, {{"model", true}, {"from", true}, {"to", true}, {"points", true}}));
    }
    std::fprintf(stderr, "hapticsim: unknown command \"%s\" (see hapticsim --help)\n", command.c_str());
    return 2;
  } catch (const ParamError& e) {
    std::fprintf(stderr, "hapticsim %s: %s\n", command.c_str(), e.what());
    return 2;
  } catch (const nlohmann::json::exception& e) {
    std::fprintf(stderr, "hapticsim %s: bad JSON: %s\n", command.c_str(), e.what());
    return 2;
  } catch (const std::exception& e) {
    // Not the input's fault (out of memory, a failing disk): a message, never an abort.
    std::fprintf(stderr, "hapticsim %s: error: %s\n", command.c_str(), e.what());
    return 1;
  } catch (...) {
    std::fprintf(stderr, "hapticsim %s: unknown error\n", command.c_str());
    return 1;
  }
}
