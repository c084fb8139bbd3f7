#include "handlers.h"
#include "problem.h"
#include "haptics/telemetry_mcap.h"
#include "recording_csv.h"

namespace haptics::server {

using nlohmann::json;

void AddExperimentRoutes(Router& router, const Services& s) {
  Experiments& ex = s.experiments;
  const long long max_rows = s.config.recording.max_rows;
  router.Add({"GET", "/api/v1/experiments", "List experiments", [&ex, &s](RouteContext&) {
                return JsonResponse({{"experiments", ex.List()}, {"limit", s.config.limits.max_experiments}});
              }});
  router.Add({"POST", "/api/v1/experiments", "Create an experiment",
              [&ex, max_rows](RouteContext& c) {
                const json view = ex.Create(CreateRequest::Read(c.body, max_rows));
                HttpResponse r = JsonResponse(view, 201);
                r.headers.emplace_back("Location", "/api/v1/experiments/" + view["id"].get<std::string>());
                return r;
              },
              201, true, true});
  router.Add({"GET", "/api/v1/experiments/{id}", "An experiment with its loop statistics",
              [&ex](RouteContext& c) { return JsonResponse(ex.View(c.id)); }});
  router.Add({"PATCH", "/api/v1/experiments/{id}", "Change material, profile, estimator, speed or recording",
              [&ex, max_rows](RouteContext& c) {
                // An unknown id is 404 whatever the body.
                if (!ex.Exists(c.id)) throw HttpError(404, "not-found", "no experiment \"" + c.id + "\"", "id");
                return JsonResponse(ex.Patch(c.id, PatchRequest::Read(c.body, max_rows)));
              },
              200, true, true});
  router.Add({"DELETE", "/api/v1/experiments/{id}", "Delete an experiment",
              [&ex](RouteContext& c) {
                ex.Remove(c.id);
                HttpResponse r;
                r.status = 204;
                r.content_type.clear();
                return r;
              },
              204});
  const auto control = [&ex](Command::Type type) {
    return [&ex, type](RouteContext& c) { return JsonResponse(ex.Control(c.id, type)); };
  };
  router.Add({"POST", "/api/v1/experiments/{id}/start", "Start (resume) stepping", control(Command::Type::kStart)});
  router.Add({"POST", "/api/v1/experiments/{id}/pause", "Pause stepping", control(Command::Type::kPause)});
  router.Add({"POST", "/api/v1/experiments/{id}/reset", "Back to t = 0; clears the recording",
              control(Command::Type::kReset)});
  router.Add({"GET", "/api/v1/experiments/{id}/recording.csv", "The recording so far (CSV, header = field names)",
              [&ex](RouteContext& c) {
                const auto rec = ex.RecordingOf(c.id);
                const bool full = rec->info().full;
                const auto rows = rec->Rows();
                HttpResponse r;
                r.content_type = "text/csv; charset=utf-8";
                r.body = RecordingCsv(rows);  // formatted outside the recording's lock
                r.headers.emplace_back("X-Recording-Rows", std::to_string(rows.size()));
                r.headers.emplace_back("X-Recording-Full", full ? "true" : "false");
                return r;
              }});
  router.Add({"GET", "/api/v1/experiments/{id}/recording.mcap",
              "The recording so far as MCAP (zstd chunks, indexes, summary; metadata: version and config)",
              [&ex](RouteContext& c) {
                const auto rec = ex.RecordingOf(c.id);
                const bool full = rec->info().full;
                TelemetryMcapInfo info;
                info.experiment_id = c.id;
                info.library = std::string("haptic-server ") + SoftwareVersion();
                info.config = ex.View(c.id)["config"];
                info.extra_metadata["source"] = "haptic-server recording";
                const auto rows = rec->Rows();
                HttpResponse r;
                r.content_type = "application/octet-stream";
                r.body = TelemetryMcap(rows, info);  // written outside the recording's lock
                r.headers.emplace_back("Content-Disposition", "attachment; filename=\"" + c.id + ".mcap\"");
                r.headers.emplace_back("X-Recording-Rows", std::to_string(rows.size()));
                r.headers.emplace_back("X-Recording-Full", full ? "true" : "false");
                return r;
              }});
}

}  // namespace haptics::server
