// Parameter sweeps: every point of a grid (sweep_grid.h) run and scored, on a pool of
// threads, and the results as CSV or JSON documents that shards can be merged from.
//
// A point's configuration is the base JSON (a config file or the default, with --set)
// with the point's value set at each axis' path. It runs for `duration` seconds of
// simulated time and is scored record by record as it runs (RunScorer, score.h), exactly as
// `hapticsim score` does; its figures are the score's JSON (report.h ToJson) flattened
// to dotted names ("smnn.k_err_p50", "force_rmse", "max_pos_err", …), with
// `diverged_at_s` (null unless the loop diverged; the figures then cover the run up to
// there). Points are independent and seeded by their own configuration: the rows are
// the same whatever the number of threads, and always in grid order.
//
// Outputs, one row per point in grid order:
//   CSV   point,grid_size,sweep_id,<axis paths…>,<figure names…>; a string value as
//         itself, any other value as JSON, quoted as RFC 4180 when it holds , " or a
//         line break; null and NaN empty. sweep_id is a hash of the sweep's description
//         (SweepDescription), so that merging refuses shards of different sweeps.
//   JSON  {"sweep": description, "shard": {"index", "count"} (sharded only),
//          "rows": [{"point", "params": {path: value}, "figures": {name: value}}]}
// Merging the outputs of shards 0/N … N−1/N gives the unsharded output byte for byte.
#pragma once

#include <atomic>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "haptics/config.h"
#include "haptics/report.h"
#include "haptics/sweep_grid.h"

namespace haptics {

//! Simulated seconds a point may run (each running thread holds its point's records:
//! 600 s at 10 kHz are about 1 GB).
inline constexpr double kMaxSweepDuration = 600;

//! What a sweep runs.
struct SweepSpec {
  nlohmann::json base;  //!< the configuration every point starts from
  SweepGrid grid;
  double duration = 0;  //!< simulated time per point [s]
  LoadOptions load;     //!< how a network environment's model file is found
};

//! One axis from "PATH=VALUES": VALUES a JSON list ("[1,2.8,5]", "[\"gel\",\"steel\"]")
//! or an integer range "a..b". ParamError "--grid PATH" (or "--grid TEXT") when the list
//! is malformed, not a list, holds a non-finite number or the range is empty.
SweepAxis ParseGridAxis(std::string_view text);

//! The configuration JSON of `point`: the base with the point's values set.
nlohmann::json PointConfig(const SweepSpec& spec, long long point);

//! Checks the whole sweep before anything runs: the duration, and every point's
//! configuration loaded as a run would load it. ParamError naming the point and its
//! values, then the field: "grid point 4 (estimator.smnn.alpha=-1, seed=2):
//! estimator.smnn.alpha: -1 is out of range: …".
void ValidateSweep(const SweepSpec& spec);

//! The description every output carries: {"grid": [{"path", "values"}], "points",
//! "duration", "config": base}.
nlohmann::json SweepDescription(const SweepSpec& spec);

struct SweepRow {
  long long point = 0;
  nlohmann::json figures;  //!< flat object, SweepFigureNames() keys
};

//! The figure names of every row, in column order.
const std::vector<std::string>& SweepFigureNames();

//! Runs and scores one point (validated configurations only).
SweepRow RunSweepPoint(const SweepSpec& spec, long long point);
//! What a sweep's thread reuses from point to point: the scorer's storage, which takes
//! each record as it is made (no run is stored). Allocated per point, such storage was
//! faulted in page by page every time (glibc gives blocks above its mmap threshold back
//! to the kernel when freed): 30 points of 20 s took 10.9 s of CPU and 553 000 page
//! faults, against 2.5 s and 11 000 with it reused (one thread, one run each).
struct SweepBuffers {
  RunScorer scorer;
};
//! The same in `buffers`.
SweepRow RunSweepPoint(const SweepSpec& spec, long long point, SweepBuffers& buffers);

//! Called with the points finished so far and the points to run.
using SweepProgress = std::function<void(long long done, long long total)>;

//! Runs the points of `range` on `threads` threads (1: on the calling thread) and
//! returns their rows in grid order. `progress` is called on the calling thread after
//! each point (one thread) or every ~100 ms and at the end; `cancel`, when it turns
//! true, stops the run after the points in progress (the rows then are incomplete).
std::vector<SweepRow> RunSweep(const SweepSpec& spec, PointRange range, int threads,
                               const SweepProgress& progress = {}, const std::atomic<bool>* cancel = nullptr);

//! The CSV document of `rows` (header's format).
std::string SweepCsv(const SweepSpec& spec, const std::vector<SweepRow>& rows);
//! The JSON document of `rows`; `shard` is recorded when given.
nlohmann::json SweepJson(const SweepSpec& spec, const std::vector<SweepRow>& rows,
                         std::optional<Shard> shard = std::nullopt);

//! A shard's output to merge: its name (for errors) and its text, CSV or JSON.
struct SweepPart {
  std::string name;
  std::string text;
};
//! Joins shard outputs of one sweep, all CSV or all JSON, into the unsharded output.
//! ParamError naming the input for a mixed format, another sweep's output, a malformed
//! row, overlapping shards or missing points (CheckShardCover).
std::string MergeSweepOutputs(const std::vector<SweepPart>& parts);

}  // namespace haptics
