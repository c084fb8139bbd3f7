#include <cmath>

#include "haptics/config.h"
#include "haptics/json_reader.h"
#include "haptics/memorize.h"
#include "haptics/model_file.h"
#include "handlers.h"
#include "problem.h"
#include "recording_csv.h"

namespace haptics::server {

using nlohmann::json;

namespace {

// What a memorize job trains: the recording as CSV, the target column, the network
// and options.
struct MemorizeSpec {
  std::string target = "fhat_s";
  SmnnParams params;
  TrainOptions options;
};

// The memorize body: {"epochs", "target", "min_force", "shuffle", "seed", "smnn"}. The
// offline network (Fig. 13) is MemorizationSmnnParams(), overridden by "smnn"; only
// contact samples count unless "min_force" says otherwise.
MemorizeSpec ReadMemorize(const json& body) {
  ObjectReader r(body, "");
  MemorizeSpec spec;
  spec.params = MemorizationSmnnParams();
  spec.options.min_force = 0.05;
  r.Integer("epochs", spec.options.epochs, 1, 10000);
  r.Enum("target", spec.target, {{"fhat_s", std::string("fhat_s")}, {"f_e", std::string("f_e")}});
  r.Number("min_force", spec.options.min_force, 0.0, 1000.0);
  r.Bool("shuffle", spec.options.shuffle);
  r.Integer("seed", spec.options.seed);
  if (r.Has("smnn")) spec.params = LoadSmnnParams(r.Object("smnn"), "smnn", MemorizationSmnnParams());
  r.RejectUnknown();
  return spec;
}

// The job: trains on the recording's copy, reporting each epoch, and stores the model
// in the experiment when done.
JobSpec MemorizeJob(Experiments& ex, const std::string& id, MemorizeSpec m, std::string csv) {
  JobSpec job;
  job.kind = "memorize";
  job.view = {{"experiment", id}, {"epoch", 0}, {"epochs", m.options.epochs}, {"rms_error", 0.0}};
  job.done_view = {{"model", "/api/v1/experiments/" + id + "/model"}};
  job.run = [&ex, id, m = std::move(m), csv = std::move(csv)](JobContext& context) -> json {
    Dataset ds = DatasetFromCsv(csv, m.target, "recording");
    ds.name = id;
    const TrainResult res = Memorize(m.params, {ds}, m.options, [&](const EpochReport& r) {
      context.Progress(static_cast<double>(r.epoch) / m.options.epochs, {{"epoch", r.epoch}, {"rms_error", r.rms_error}});
      return !context.cancelled();
    });
    if (context.cancelled()) return nullptr;
    ex.SetModel(id, ModelToJson(res.model, {{"experiment", id},
                                            {"job", context.id()},
                                            {"target", m.target},
                                            {"rows", ds.x.size()},
                                            {"epochs", res.history.size()}}));
    return nullptr;
  };
  return job;
}

HttpError NoModel(const std::string& id) {
  return HttpError(404, "no-model", "experiment \"" + id + "\" has no model yet: POST memorize or PUT one");
}

}  // namespace

void AddModelRoutes(Router& router, const Services& s) {
  Experiments& ex = s.experiments;
  Jobs& jobs = s.jobs;
  router.Add({"POST", "/api/v1/experiments/{id}/memorize", "Train a network on the recording (a job)",
              [&ex, &jobs](RouteContext& c) {
                const auto rec = ex.RecordingOf(c.id);  // 404 first
                MemorizeSpec spec = ReadMemorize(c.body);
                const auto rows = rec->Rows();
                if (rows.size() < 10) {
                  throw HttpError(409, "empty-recording", "the recording has fewer than 10 rows; start the experiment first");
                }
                const json view = jobs.Submit(MemorizeJob(ex, c.id, std::move(spec), RecordingCsv(rows)));
                HttpResponse r = JsonResponse(view, 202);
                r.headers.emplace_back("Location", "/api/v1/jobs/" + view["id"].get<std::string>());
                return r;
              },
              202, true});
  router.Add({"GET", "/api/v1/experiments/{id}/model", "The experiment's memorized network", [&ex](RouteContext& c) {
                auto model = ex.ModelOf(c.id);
                if (!model) throw NoModel(c.id);
                return JsonResponse(*model);
              }});
  router.Add({"PUT", "/api/v1/experiments/{id}/model", "Upload a network (haptics-smnn JSON)",
              [&ex](RouteContext& c) {
                if (!ex.Exists(c.id)) throw HttpError(404, "not-found", "no experiment \"" + c.id + "\"", "id");
                const SmnnModel m = ModelFromJson(c.body, "model");
                const json* meta = c.body.contains("metadata") ? &c.body["metadata"] : nullptr;
                json model = ModelToJson(m, meta && meta->is_object() ? *meta : json::object());
                ex.SetModel(c.id, model);
                return JsonResponse(model);
              },
              200, true, true});
  router.Add({"GET", "/api/v1/experiments/{id}/stiffness-curve", "Memorized stiffness k(x) = dNNF/dx at v = 0",
              [&ex](RouteContext& c) {
                auto model = ex.ModelOf(c.id);
                if (!model) throw NoModel(c.id);
                const double from = QueryNumber(c.target, "from", 0.0);
                const double to = QueryNumber(c.target, "to", 0.003);
                const long long points = QueryInteger(c.target, "points", 61, 2, 10000);
                CheckRange("from", from, -1.0, 1.0);
                CheckRange("to", to, -1.0, 1.0);
                if (!(to > from)) throw ParamError("to", "must be greater than from");
                json out = json::array();
                for (const auto& p : StiffnessCurve(ModelFromJson(*model, "model"), from, to, static_cast<int>(points))) {
                  out.push_back({{"x", p.x}, {"stiffness", p.stiffness}, {"force", p.force}});
                }
                return JsonResponse({{"experiment", c.id}, {"points", out}});
              }});
}

}  // namespace haptics::server
