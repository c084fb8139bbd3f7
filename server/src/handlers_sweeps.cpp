// POST /api/v1/sweeps: a parameter sweep (haptics/sweep.h) as a job. The body:
//
//   {"grid": [{"path": "estimator.smnn.alpha", "values": [1, 2.8, 5]},
//             {"path": "seed", "range": [1, 10]}],            // integers a..b inclusive
//    "config": {...},                                          // optional; {} = the defaults
//    "duration": 4}                                            // simulated seconds per point
//
// Every point's configuration is checked before the job is queued (422 naming the
// field and the point). A job runs its points one after the other, at nice 19;
// its view counts the points done, DELETE /jobs/{id} stops it after the point in
// progress, and GET /jobs/{id}/result is the same JSON document as `hapticsim sweep
// --out FILE.json`.
#include <pthread.h>
#include <sys/resource.h>
#include <unistd.h>

#include <exception>
#include <memory>
#include <thread>

#include "haptics/check.h"
#include "haptics/json_reader.h"
#include "haptics/sweep.h"
#include "handlers.h"
#include "problem.h"

namespace haptics::server {

using nlohmann::json;

namespace {

// Per sweep job: points, simulated seconds per point, simulated seconds in all
// (about 4 ms of one core per simulated second: a 10 s job at most).
constexpr long long kMaxPoints = 400;
constexpr double kMaxDuration = 60;
constexpr double kMaxTotalSeconds = 2400;
constexpr std::size_t kMaxAxes = 8;

SweepAxis ReadAxis(const json& j, const std::string& at) {
  ObjectReader r(j, at);
  SweepAxis axis;
  r.Require("path", "is required (a configuration path such as estimator.smnn.alpha)");
  r.String("path", axis.path);
  if (axis.path.empty() || axis.path.size() > 200) throw ParamError(r.At("path"), "must be 1 to 200 characters");
  const json* values = r.Array("values");
  const json* range = r.Array("range");
  if (!values == !range) throw ParamError(at, "give either \"values\" (a list) or \"range\" ([a, b], integers)");
  if (values) {
    if (values->empty()) throw ParamError(r.At("values"), "the list is empty");
    if (static_cast<long long>(values->size()) > kMaxPoints) {
      throw ParamError(r.At("values"), "holds more than " + std::to_string(kMaxPoints) + " values");
    }
    for (const json& v : *values) axis.values.push_back(v.dump());
  } else {
    long long bounds[2] = {0, 0};
    if (range->size() != 2) throw ParamError(r.At("range"), "must be [a, b]");
    for (std::size_t i = 0; i < 2; ++i) {
      const json& b = (*range)[i];
      const bool integer = b.is_number_integer() || b.is_number_unsigned();
      if (!integer || b.get<double>() < -1e9 || b.get<double>() > 1e9) {
        throw ParamError(AtIndex(r.At("range"), i), b.dump().substr(0, 40) + " is not an integer in [-1e9, 1e9]");
      }
      bounds[i] = b.get<long long>();
    }
    axis.values = IntegerRange(std::to_string(bounds[0]) + ".." + std::to_string(bounds[1]), r.At("range"));
  }
  r.RejectUnknown();
  return axis;
}

// The grid's own checks (duplicates, overlapping paths) name "--grid PATH": here the
// field is the axis, grid[i].
SweepGrid ReadGrid(const json& list) {
  if (list.empty()) throw ParamError("grid", "needs at least one axis");
  if (list.size() > kMaxAxes) throw ParamError("grid", "at most " + std::to_string(kMaxAxes) + " axes");
  std::vector<SweepAxis> axes;
  for (std::size_t i = 0; i < list.size(); ++i) axes.push_back(ReadAxis(list[i], AtIndex("grid", i)));
  long long points = 1;
  for (std::size_t i = 0; i < axes.size(); ++i) {
    points *= static_cast<long long>(axes[i].values.size());
    if (points > kMaxPoints) {
      throw ParamError(AtIndex("grid", i), "the grid would exceed " + std::to_string(kMaxPoints) + " points per sweep job");
    }
  }
  try {
    return SweepGrid(axes);
  } catch (const ParamError& e) {
    for (std::size_t i = axes.size(); i-- > 0;) {
      if (e.path() == "--grid " + axes[i].path) throw ParamError(AtIndex("grid", i), e.message());
    }
    throw;
  }
}

// Network environments may name an experiment holding a model: the models are copied
// while the sweep is checked, so that the job never looks them up again.
LoadOptions SnapshotModels(Experiments& ex, const std::shared_ptr<std::map<std::string, json>>& models) {
  return {[&ex, models](const std::string& name) -> json {
    if (const auto it = models->find(name); it != models->end()) return it->second;
    std::optional<json> model;
    try {
      model = ex.ModelOf(name);
    } catch (const HttpError&) {
    }
    if (!model) throw ParamError("", "no stored model named \"" + name.substr(0, 64) + "\"");
    return (*models)[name] = *model;
  }};
}

LoadOptions FromSnapshot(const std::shared_ptr<const std::map<std::string, json>>& models) {
  return {[models](const std::string& name) -> json {
    const auto it = models->find(name);
    if (it == models->end()) throw ParamError("", "no stored model named \"" + name.substr(0, 64) + "\"");
    return it->second;
  }};
}

JobSpec SweepJob(std::shared_ptr<const SweepSpec> spec) {
  JobSpec job;
  job.kind = "sweep";
  json paths = json::array();
  for (const SweepAxis& axis : spec->grid.axes()) paths.push_back(axis.path);
  job.view = {{"points", spec->grid.size()}, {"done", 0}, {"duration", spec->duration}, {"grid", paths}};
  job.run = [spec](JobContext& context) -> json {
    const long long total = spec->grid.size();
    std::vector<SweepRow> rows;
    std::exception_ptr error;
    // The points run on a thread of their own at the lowest priority (nice 19), so that
    // the real-time loop, the publisher and the I/O thread always come first; it ends
    // with the job (at most limits.max_jobs of them).
    std::thread points([&] {
      pthread_setname_np(pthread_self(), "haptics-sweep");
      setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), 19);
      try {
        rows = RunSweep(
            *spec, {0, total}, 1,
            [&](long long done, long long n) { context.Progress(static_cast<double>(done) / n, {{"done", done}}); },
            &context.cancel_flag());
      } catch (...) {
        error = std::current_exception();
      }
    });
    points.join();
    if (error) std::rethrow_exception(error);
    if (context.cancelled()) return nullptr;
    return SweepJson(*spec, rows);
  };
  return job;
}

}  // namespace

void AddSweepRoutes(Router& router, const Services& s) {
  Experiments& ex = s.experiments;
  Jobs& jobs = s.jobs;
  router.Add({"POST", "/api/v1/sweeps", "Run a parameter sweep (a job; its result is the rows)",
              [&ex, &jobs](RouteContext& c) {
                ObjectReader r(c.body, "");
                r.Require("grid", "is required: [{\"path\", \"values\" or \"range\"}, ...]");
                r.Require("duration", "is required (simulated seconds per point)");
                auto spec = std::make_shared<SweepSpec>();
                spec->grid = ReadGrid(*r.Array("grid"));
                r.Number("duration", spec->duration, 1e-3, kMaxDuration);
                spec->base = r.Object("config");
                r.RejectUnknown();
                const double total = spec->duration * static_cast<double>(spec->grid.size());
                if (total > kMaxTotalSeconds) {
                  throw ParamError("duration", FormatNumber(spec->duration) + " s × " + std::to_string(spec->grid.size()) +
                                                   " points exceed " + FormatNumber(kMaxTotalSeconds) +
                                                   " simulated seconds per sweep job");
                }
                auto models = std::make_shared<std::map<std::string, json>>();
                spec->load = SnapshotModels(ex, models);
                ValidateSweep(*spec);  // every point, before the job is queued
                spec->load = FromSnapshot(models);
                const json view = jobs.Submit(SweepJob(std::move(spec)));
                HttpResponse response = JsonResponse(view, 202);
                response.headers.emplace_back("Location", "/api/v1/jobs/" + view["id"].get<std::string>());
                return response;
              },
              202, true});
}

}  // namespace haptics::server
