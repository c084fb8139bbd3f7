// hapticsim sweep: a grid of configurations run and scored on a pool of threads;
// hapticsim sweep-merge: the outputs of its shards joined.
//
// Sharding: --shard I/N runs points [⌊I·size/N⌋, ⌊(I+1)·size/N⌋) (sweep_grid.h);
// --shard-from-env takes I from JOB_COMPLETION_INDEX (set by a Kubernetes Indexed Job
// in each pod) and N from HAPTICS_SWEEP_SHARDS (set in the Job's manifest to its
// `completions`; docker/k8s/sweep-job.yaml).
#include "sweep.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "args.h"
#include "haptics/check.h"
#include "haptics/sweep.h"

namespace hapticsim {

using haptics::ParamError;

namespace {

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

long long EnvInteger(const char* name, long long lo, long long hi) {
  const char* text = std::getenv(name);
  if (!text || !*text) throw ParamError(name, "is not set (--shard-from-env reads it)");
  char* end = nullptr;
  const long long value = std::strtoll(text, &end, 10);
  if (*end != '\0' || value < lo || value > hi) {
    throw ParamError(name, "\"" + std::string(text) + "\" is not an integer in [" + std::to_string(lo) + ", " +
                               std::to_string(hi) + "]");
  }
  return value;
}

std::optional<haptics::Shard> ShardOf(const Args& args) {
  const bool from_env = args.flags.count("shard-from-env");
  if (from_env && args.Has("shard")) throw ParamError("--shard", "give --shard I/N or --shard-from-env, not both");
  if (args.Has("shard")) return haptics::ParseShard(args.Get("shard"), "--shard");
  if (!from_env) return std::nullopt;
  const long long count = EnvInteger("HAPTICS_SWEEP_SHARDS", 1, haptics::kMaxSweepShards);
  return haptics::MakeShard(EnvInteger("JOB_COMPLETION_INDEX", 0, haptics::kMaxSweepShards - 1), count,
                            "JOB_COMPLETION_INDEX");
}

// "sweep: [#######.............]  12/30 points  4.1 s, ETA 6 s" on one line of stderr.
class ProgressBar {
 public:
  explicit ProgressBar(bool enabled) : enabled_(enabled), start_(std::chrono::steady_clock::now()) {}
  void Show(long long done, long long total) {
    if (!enabled_) return;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    constexpr int kWidth = 30;
    const int filled = total > 0 ? static_cast<int>(kWidth * done / total) : kWidth;
    std::string bar(static_cast<std::size_t>(filled), '#');
    bar.resize(kWidth, '.');
    char eta[32] = "";
    if (done > 0 && done < total) std::snprintf(eta, sizeof eta, ", ETA %.0f s", elapsed * (total - done) / done);
    std::fprintf(stderr, "\rsweep: [%s] %lld/%lld points  %.1f s%s   ", bar.c_str(), done, total, elapsed, eta);
    std::fflush(stderr);
  }
  void Finish() {
    if (enabled_) std::fputc('\n', stderr);
  }

 private:
  bool enabled_;
  std::chrono::steady_clock::time_point start_;
};

void WriteFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw ParamError(path, "cannot write file");
  out << text;
  out.flush();
  if (!out) throw ParamError(path, "write failed");
}

}  // namespace

int Sweep(int argc, char** argv) {
  const Args args = Parse(argc, argv, {{"grid", true}, {"config", true}, {"set", true}, {"duration", true},
                                       {"out", true}, {"jobs", true}, {"shard", true}, {"shard-from-env", false},
                                       {"progress", false}, {"quiet", false}});
  std::vector<haptics::SweepAxis> axes;
  for (const std::string& text : args.All("grid")) axes.push_back(haptics::ParseGridAxis(text));
  haptics::SweepSpec spec;
  spec.grid = haptics::SweepGrid(std::move(axes));
  // A --set inside a grid path would be overwritten at every point: say so instead.
  for (const std::string& assignment : args.All("set")) {
    const std::string path = assignment.substr(0, assignment.find('='));
    for (const haptics::SweepAxis& axis : spec.grid.axes()) {
      if (haptics::PathsOverlap(path, axis.path) && path.size() >= axis.path.size()) {
        throw ParamError("--set " + path, "is swept by --grid " + axis.path);
      }
    }
  }
  spec.base = ConfigJson(args);
  spec.load = FileModels();
  args.Get("duration");  // required
  spec.duration = args.Number("duration", 0.0, 0.0, haptics::kMaxSweepDuration);
  const std::string out_path = args.Get("out");
  const bool as_json = EndsWith(out_path, ".json");
  if (!as_json && !EndsWith(out_path, ".csv")) throw ParamError("--out", "\"" + out_path + "\" must end in .csv or .json");
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  const int jobs = static_cast<int>(args.Integer("jobs", cores, 1, 1024));
  const std::optional<haptics::Shard> shard = ShardOf(args);
  haptics::ValidateSweep(spec);  // every point, before any runs

  const haptics::PointRange range =
      shard ? haptics::ShardRange(spec.grid.size(), *shard) : haptics::PointRange{0, spec.grid.size()};
  ProgressBar bar(!args.flags.count("quiet") && (args.flags.count("progress") || isatty(STDERR_FILENO)));
  const std::vector<haptics::SweepRow> rows = haptics::RunSweep(spec, range, jobs, [&](long long done, long long total) {
    bar.Show(done, total);
  });
  bar.Finish();
  WriteFile(out_path, as_json ? haptics::SweepJson(spec, rows, shard).dump() + "\n" : haptics::SweepCsv(spec, rows));
  return 0;
}

int SweepMerge(int argc, char** argv) {
  if (argc < 4) throw ParamError("sweep-merge", "usage: hapticsim sweep-merge OUT IN... (the shards' outputs)");
  std::vector<haptics::SweepPart> parts;
  for (int i = 3; i < argc; ++i) parts.push_back({argv[i], ReadFile(argv[i])});
  WriteFile(argv[2], haptics::MergeSweepOutputs(parts));
  return 0;
}

}  // namespace hapticsim
