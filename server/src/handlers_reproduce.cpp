// The paper's reproduction as a job (the dashboard's Paper view, web/paper.html): the
// same computation as `hapticsim reproduce --figures` (report.h, paper_figures.h), on a
// job worker, with progress by stage; its result is the figures' data.
//
//   POST /api/v1/reproductions  {"duration": 1-20 s (default 4), "epochs": 1-2000 (default
//        the reproduction's 2000), "config": a configuration read as `hapticsim
//        reproduce --config FILE` reads its file (default: config/default.json)}
//   GET  /api/v1/jobs/{id}           state, progress, stage (handlers_jobs.cpp)
//   GET  /api/v1/jobs/{id}/result    {config, duration, epochs, report, tables, laws}
//        laws: the scoreboard under the default and the paper's SMNN law (LawScoreboards)
#include <stdexcept>

#include "haptics/config.h"
#include "haptics/json_reader.h"
#include "haptics/paper_figures.h"
#include "haptics/report.h"
#include "handlers.h"
#include "problem.h"

namespace haptics::server {

using nlohmann::json;

namespace {

//! The duration cap keeps one job to about two minutes of a core even at 2000 epochs.
constexpr double kMaxDuration = 20.0;

//! Thrown from the progress callback to stop the reproduction once the job is cancelled
//! (the job then ends cancelled, jobs.cpp).
struct Cancelled : std::runtime_error {
  Cancelled() : std::runtime_error("cancelled") {}
};

struct ReproduceRequest {
  double duration = 4.0;
  int epochs = kMemorizationEpochs;
  json config;  //!< the effective base configuration (validated)
};

ReproduceRequest ReadReproduce(const json& body) {
  ObjectReader r(body, "");
  ReproduceRequest req;
  r.Number("duration", req.duration, 1.0, kMaxDuration);
  r.Integer("epochs", req.epochs, 1, kMemorizationEpochs);
  // As `hapticsim reproduce --config FILE` reads its file: keys left out take the
  // loader's defaults (a merge onto default.json would keep default keys the file omits).
  const json base = r.Has("config") ? r.Object("config") : DefaultConfigJson();
  r.RejectUnknown();
  try {
    req.config = ToJson(LoadExperimentConfig(base));  // every error names its field
  } catch (const ParamError& e) {
    throw ParamError(JoinPath("config", e.path()), e.message());
  }
  return req;
}

}  // namespace

void AddReproduceRoutes(Router& router, const Services& s) {
  Jobs& jobs = s.jobs;
  router.Add({"POST", "/api/v1/reproductions", "Reproduce the paper's figures (a job; its result is the figures' data)",
              [&jobs](RouteContext& c) {
                const ReproduceRequest req = ReadReproduce(c.body);
                JobSpec spec;
                spec.kind = "reproduce";
                spec.view = {{"duration", req.duration}, {"epochs", req.epochs}, {"stage", ""}};
                spec.run = [req](JobContext& context) -> json {
                  // Stages in order; the memorization is most of the work at its default epochs.
                  const std::vector<std::pair<std::string, double>> stages{
                      {"gel", 0.0}, {"sponge", 0.05}, {"steel", 0.1}, {"memorization", 0.15}};
                  ReproductionRecords records;
                  const ReproductionReport report = Reproduce(
                      req.config, req.duration,
                      [&](const std::string& stage) {
                        if (context.cancelled()) throw Cancelled{};
                        double fraction = 0.0;
                        for (const auto& [name, at] : stages) fraction = name == stage ? at : fraction;
                        context.Progress(fraction, {{"stage", stage}});
                      },
                      req.epochs, &records);
                  if (context.cancelled()) return nullptr;
                  context.Progress(0.97, {{"stage", "scoreboards"}});
                  const json laws = LawScoreboards(req.config, req.duration);
                  if (context.cancelled()) return nullptr;
                  context.Progress(0.99, {{"stage", "figures"}});
                  return PaperFiguresJson(req.config, req.duration, req.epochs, report,
                                          PaperFigureTables(report, records), laws);
                };
                const json view = jobs.Submit(std::move(spec));
                HttpResponse r = JsonResponse(view, 202);
                r.headers.emplace_back("Location", "/api/v1/jobs/" + view["id"].get<std::string>());
                return r;
              },
              202, true});
}

}  // namespace haptics::server
