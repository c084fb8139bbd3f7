#include "app.h"

#include <spdlog/spdlog.h>

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "haptics/check.h"
#include "haptics/config.h"
#include "haptics/environment.h"
#include "haptics/memorize.h"
#include "haptics/telemetry.h"
#include "static_files.h"

namespace haptics::server {

using nlohmann::json;
namespace fs = std::filesystem;

// ---------------------------------------------------------------------------
// Data held per experiment and per job.

struct Recording {
  std::mutex mu;
  std::vector<TelemetryRecord> rows;
  bool enabled = true;
  double sample_hz = 1000;
  long long max_rows = 30000;
  bool full = false;
};

struct RecordingOptions {
  bool enabled = true;
  double sample_hz = 1000;
  long long max_rows = 30000;
  bool clear = false;
};

struct App::Entry {
  std::string id;
  json config;                     //!< the configuration it was built from
  std::shared_ptr<Slot> slot;
  std::atomic<bool> running{false};  //!< as commanded (the loop applies it at its next tick)
  std::atomic<double> speed{1};
  std::atomic<bool> fast{false};
  std::shared_ptr<Recording> rec = std::make_shared<Recording>();
  std::optional<json> model;       //!< memorized or uploaded network
  std::vector<std::shared_ptr<Subscriber>> subs;
  std::int64_t created_ns = 0;
  // Publisher-only.
  double pub_last_t = -1;
};

struct App::Job {
  std::string id, experiment;
  std::atomic<int> state{0};  // 0 queued, 1 running, 2 done, 3 failed, 4 cancelled
  std::atomic<int> epoch{0}, epochs{0};
  std::atomic<double> rms{0};
  std::atomic<bool> cancel{false};
  std::mutex mu;
  std::string error;
  std::thread thread;
};

// ---------------------------------------------------------------------------
// Problems (RFC 9457) and small helpers.

namespace {

const char* StatusTitle(int status) {
  switch (status) {
    case 400: return "Bad Request";
    case 401: return "Unauthorized";
    case 403: return "Forbidden";
    case 404: return "Not Found";
    case 405: return "Method Not Allowed";
    case 409: return "Conflict";
    case 413: return "Content Too Large";
    case 422: return "Unprocessable Content";
    case 426: return "Upgrade Required";
    case 429: return "Too Many Requests";
    case 503: return "Service Unavailable";
    default: return "Error";
  }
}

}  // namespace

HttpResponse Problem(int status, const std::string& slug, const std::string& detail, const std::string& field) {
  json p = {{"type", "urn:haptics:problem:" + slug}, {"title", StatusTitle(status)}, {"status", status}, {"detail", detail}};
  if (!field.empty()) p["field"] = field;
  HttpResponse r;
  r.status = status;
  r.content_type = "application/problem+json";
  r.body = p.dump();
  return r;
}

namespace {

HttpResponse Json(const json& j, int status = 200) {
  HttpResponse r;
  r.status = status;
  r.body = j.dump();
  return r;
}

void AppendNumber(std::string& out, double v) {
  if (!std::isfinite(v)) {
    out += "null";
    return;
  }
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}

const std::string& FieldsJson() {
  static const std::string s = [] {
    std::string f = "[";
    for (std::size_t i = 0; i < kTelemetryFields.size(); ++i) {
      f += (i ? ",\"" : "\"") + std::string(kTelemetryFields[i]) + "\"";
    }
    return f + "]";
  }();
  return s;
}

std::map<std::string, std::string> ParseQuery(std::string_view q) {
  std::map<std::string, std::string> out;
  std::size_t start = 0;
  while (start < q.size()) {
    std::size_t amp = q.find('&', start);
    if (amp == std::string_view::npos) amp = q.size();
    const std::string_view kv = q.substr(start, amp - start);
    const std::size_t eq = kv.find('=');
    auto key = PercentDecode(kv.substr(0, eq), false);
    auto val = eq == std::string_view::npos ? std::optional<std::string>("") : PercentDecode(kv.substr(eq + 1), false);
    if (key && val) out[*key] = *val;
    start = amp + 1;
  }
  return out;
}

bool ValidId(const std::string& id) {
  static const std::regex re("[A-Za-z0-9_-]{1,64}");
  return std::regex_match(id, re);
}

// Reads one numeric query parameter; throws ParamError naming it.
double QueryNumber(const std::map<std::string, std::string>& q, const std::string& key, double fallback) {
  auto it = q.find(key);
  if (it == q.end()) return fallback;
  char* end = nullptr;
  const double v = std::strtod(it->second.c_str(), &end);
  if (it->second.empty() || *end != '\0' || !std::isfinite(v)) throw ParamError(key, "expected a finite number");
  return v;
}

bool TimingSafeEqual(const std::string& a, const std::string& b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i % (b.size() ? b.size() : 1)]);
  return diff == 0;
}

}  // namespace

// ---------------------------------------------------------------------------
// The route table.

struct App::Ctx {
  const HttpRequest& req;
  std::string path;
  std::map<std::string, std::string> query;
  std::string id;  //!< the {id} segment
  json body;
};

struct App::Route {
  std::string method;
  std::string pattern;   //!< segments; "{id}" matches one, "{path}" the rest
  std::string summary;
  bool mutating = false;
  bool body = false;     //!< takes a JSON body
  bool upload = false;   //!< the larger body limit
  int success = 200;
  std::function<HttpResponse(App&, Ctx&)> handler;
};

namespace {

std::vector<std::string> Split(std::string_view path) {
  std::vector<std::string> out;
  std::size_t start = 1;
  if (path.size() <= 1) return out;
  while (start <= path.size()) {
    std::size_t slash = path.find('/', start);
    if (slash == std::string_view::npos) slash = path.size();
    out.emplace_back(path.substr(start, slash - start));
    start = slash + 1;
  }
  return out;
}

// True if `path` matches `pattern`; fills the {id} segment.
bool Match(const std::string& pattern, const std::string& path, std::string& id) {
  if (pattern == "/") return path == "/";
  const auto ps = Split(pattern), xs = Split(path);
  if (!ps.empty() && ps.back() == "{path}") {
    // Static files: anything outside /api and /metrics.
    return !xs.empty() && xs[0] != "api" && xs[0] != "metrics";
  }
  if (ps.size() != xs.size()) return false;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    if (ps[i] == "{id}") {
      if (xs[i].empty()) return false;
      id = xs[i];
    } else if (ps[i] != xs[i]) {
      return false;
    }
  }
  return true;
}

}  // namespace

// Route handlers: each a function of the request context.
struct Routes {
  static HttpResponse Health(App& a, App::Ctx&) {
    std::lock_guard lock(a.mu_);
    return Json({{"status", "ok"},
                 {"uptime_s", static_cast<double>(MonotonicNs() - a.start_ns_) * 1e-9},
                 {"experiments", a.entries_.size()},
                 {"realtime", {{"sched_fifo", a.rt_->sched_fifo_granted()}, {"memory_locked", a.rt_->memory_locked()}}}});
  }

  static HttpResponse Materials(App&, App::Ctx&) {
    json presets = json::array();
    for (const auto& name : PresetNames()) {
      presets.push_back({{"name", name},
                         {"paper_stiffness", PaperStiffness(name)},
                         {"environment", {{"type", "preset"}, {"name", name}, {"surface", kDefaultSurface}}}});
    }
    return Json({{"presets", presets},
                 {"types", {"preset", "kelvin_voigt", "hunt_crossley", "piecewise", "layered", "network"}},
                 {"examples",
                  {{"kelvin_voigt", {{"type", "kelvin_voigt"}, {"k", 6000}, {"b", 0}, {"surface", kDefaultSurface}}},
                   {"hunt_crossley", {{"type", "hunt_crossley"}, {"k", 6000}, {"lambda", 3e4}, {"n", 1}}},
                   {"piecewise", {{"type", "piecewise"}, {"points", {{0, 2000}, {0.001, 10000}}}, {"damping", 20}}},
                   {"network", {{"type", "network"}, {"model", "<experiment id with a model>"}, {"shift", 0}}}}}});
  }

  static HttpResponse Profiles(App&, App::Ctx&) {
    return Json({{"profiles",
                  {{{"type", "sinusoid"}, {"amplitude", 6.5}, {"omega", 4.725}, {"phase", -1.5707963267948966}, {"offset", 6.5}},
                   {{"type", "ramp"}, {"rate", 5.0}, {"max", 13.0}},
                   {{"type", "step"}, {"level", 5.0}, {"at", 0.1}},
                   {{"type", "chirp"}, {"amplitude", 3.0}, {"offset", 5.0}, {"f0", 0.5}, {"f1", 5.0}, {"duration", 10.0}},
                   {{"type", "table"}, {"points", {{0.0, 0.0}, {1.0, 5.0}}}},
                   {{"type", "live"}, {"initial", 0.0}}}}});
  }

  static HttpResponse DefaultConfig(App&, App::Ctx&) { return Json(DefaultConfigJson()); }

  static HttpResponse ListExperiments(App& a, App::Ctx&) {
    std::lock_guard lock(a.mu_);
    json list = json::array();
    for (const auto& [id, e] : a.entries_) list.push_back(a.ViewLocked(*e));
    return Json({{"experiments", list}, {"limit", a.config_.limits.max_experiments}});
  }

  static HttpResponse CreateExperiment(App& a, App::Ctx& c) {
    std::lock_guard lock(a.mu_);
    a.DrainReturnedLocked();
    std::string id;
    if (c.body.contains("id")) {
      if (!c.body["id"].is_string() || !ValidId(c.body["id"].get<std::string>())) {
        throw ParamError("id", "must be 1 to 64 characters of A-Z, a-z, 0-9, _ and -");
      }
      id = c.body["id"].get<std::string>();
      if (a.entries_.count(id)) return Problem(409, "exists", "experiment \"" + id + "\" already exists", "id");
    } else {
      do id = "exp-" + std::to_string(a.next_experiment_++);
      while (a.entries_.count(id));
    }
    if (static_cast<int>(a.entries_.size()) >= a.config_.limits.max_experiments) {
      return Problem(409, "limit", "at most " + std::to_string(a.config_.limits.max_experiments) +
                                       " experiments may exist at once; delete one first");
    }
    auto e = a.CreateEntryLocked(id, c.body);
    HttpResponse r = Json(a.ViewLocked(*e), 201);
    r.headers.emplace_back("Location", "/api/v1/experiments/" + id);
    return r;
  }

  static std::shared_ptr<App::Entry> Find(App& a, const std::string& id) {
    auto it = a.entries_.find(id);
    return it == a.entries_.end() ? nullptr : it->second;
  }

  static HttpResponse NoExperiment(const std::string& id) {
    return Problem(404, "not-found", "no experiment \"" + id + "\"", "id");
  }

  static HttpResponse GetExperiment(App& a, App::Ctx& c) {
    std::lock_guard lock(a.mu_);
    auto e = Find(a, c.id);
    if (!e) return NoExperiment(c.id);
    return Json(a.ViewLocked(*e));
  }

  static HttpResponse PatchExperiment(App& a, App::Ctx& c) {
    std::lock_guard lock(a.mu_);
    a.DrainReturnedLocked();
    auto e = Find(a, c.id);
    if (!e) return NoExperiment(c.id);
    // 1. Validate everything and build every object; nothing changes on error.
    static const std::set<std::string> allowed = {"environment", "operator", "estimator", "speed", "fast", "recording"};
    for (const auto& [k, v] : c.body.items()) {
      if (!allowed.count(k)) {
        throw ParamError(k, "unknown key (allowed: environment, operator, estimator, speed, fast, recording)");
      }
    }
    LoadOptions opts;
    opts.resolve_model = [&a](const std::string& name) -> json {
      auto it = a.entries_.find(name);
      if (it == a.entries_.end() || !it->second->model) {
        throw ParamError("environment.model", "no stored model named \"" + name + "\" (use an experiment id with a model)");
      }
      return *it->second->model;
    };
    json next = e->config;
    std::unique_ptr<Experiment> rebuilt;
    EnvironmentPtr env;
    std::optional<OperatorParams> op;
    if (c.body.contains("environment")) {
      env = LoadEnvironment(c.body["environment"], opts, "environment");
      next["environment"] = c.body["environment"];
    }
    if (c.body.contains("operator")) {
      op = LoadOperator(c.body["operator"], "operator");
      next["operator"] = c.body["operator"];
    }
    if (c.body.contains("estimator")) {
      next["estimator"] = c.body["estimator"];
      rebuilt = std::make_unique<Experiment>(LoadExperimentConfig(next, opts));
    }
    double speed = e->speed.load();
    bool fast = e->fast.load();
    if (c.body.contains("speed")) {
      const json& v = c.body["speed"];
      if (!v.is_number()) throw ParamError("speed", "expected a number");
      speed = v.get<double>();
      CheckRange("speed", speed, 0.1, 10.0);
    }
    if (c.body.contains("fast")) {
      if (!c.body["fast"].is_boolean()) throw ParamError("fast", "expected true or false");
      fast = c.body["fast"].get<bool>();
    }
    std::optional<RecordingOptions> rec_next;
    if (c.body.contains("recording")) rec_next = ParseRecording(a, c.body["recording"], *e->rec);
    const std::size_t needed = 3;
    if (a.rt_->CommandRoomFromNonRT() < needed) return Problem(503, "busy", "the real-time command queue is full; retry");
    // 2. Apply.
    Slot* slot = e->slot.get();
    if (rebuilt) {
      Command cmd{.type = Command::Type::kReplaceExperiment, .slot = slot};
      cmd.experiment = rebuilt.release();
      a.PushLocked(cmd);
    } else {
      if (env) {
        Command cmd{.type = Command::Type::kSetEnvironment, .slot = slot};
        cmd.environment = new Command::EnvironmentSwap{env, nullptr};
        a.PushLocked(cmd);
      }
      if (op) {
        Command cmd{.type = Command::Type::kSwapOperator, .slot = slot};
        cmd.op = new Command::OperatorSwap{*op};
        a.PushLocked(cmd);
      }
    }
    if (speed != e->speed.load() || fast != e->fast.load()) {
      a.PushLocked(Command{.type = Command::Type::kSetSpeed, .slot = slot, .value = speed, .fast = fast});
      e->speed = speed;
      e->fast = fast;
    }
    if (rec_next) {
      std::lock_guard rl(e->rec->mu);
      e->rec->enabled = rec_next->enabled;
      e->rec->sample_hz = rec_next->sample_hz;
      e->rec->max_rows = rec_next->max_rows;
      if (static_cast<long long>(e->rec->rows.size()) > e->rec->max_rows) e->rec->rows.resize(static_cast<std::size_t>(e->rec->max_rows));
      e->rec->full = static_cast<long long>(e->rec->rows.size()) >= e->rec->max_rows;
      if (rec_next->clear) {
        e->rec->rows.clear();
        e->rec->full = false;
      }
    }
    e->config = next;
    return Json(a.ViewLocked(*e));
  }

  // {"enabled", "sample_hz", "max_rows", "clear"}.
  static RecordingOptions ParseRecording(App& a, const json& j, const Recording& cur) {
    if (!j.is_object()) throw ParamError("recording", "expected an object");
    RecordingOptions r;
    r.enabled = cur.enabled;
    r.sample_hz = cur.sample_hz;
    r.max_rows = cur.max_rows;
    for (const auto& [k, v] : j.items()) {
      const std::string path = "recording." + k;
      if (k == "enabled" || k == "clear") {
        if (!v.is_boolean()) throw ParamError(path, "expected true or false");
        (k == "enabled" ? r.enabled : r.clear) = v.get<bool>();
      } else if (k == "sample_hz") {
        if (!v.is_number()) throw ParamError(path, "expected a number");
        r.sample_hz = v.get<double>();
        CheckRange(path, r.sample_hz, 0.1, 1e6);
      } else if (k == "max_rows") {
        if (!v.is_number_integer()) throw ParamError(path, "expected an integer");
        CheckCount(path, v.get<long long>(), 1, a.config_.recording.max_rows);
        r.max_rows = v.get<long long>();
      } else {
        throw ParamError(path, "unknown key (allowed: enabled, sample_hz, max_rows, clear)");
      }
    }
    return r;
  }

  static HttpResponse DeleteExperiment(App& a, App::Ctx& c) {
    std::lock_guard lock(a.mu_);
    a.DrainReturnedLocked();
    auto e = Find(a, c.id);
    if (!e) return NoExperiment(c.id);
    if (a.rt_->CommandRoomFromNonRT() < 1) return Problem(503, "busy", "the real-time command queue is full; retry");
    a.retiring_[e->slot.get()] = e->slot;
    a.PushLocked(Command{.type = Command::Type::kRemove, .slot = e->slot.get()});
    for (auto& s : e->subs) {
      if (s->close) s->close();
    }
    e->subs.clear();
    a.entries_.erase(c.id);
    HttpResponse r;
    r.status = 204;
    r.content_type.clear();
    return r;
  }

  static HttpResponse Control(App& a, App::Ctx& c, Command::Type type) {
    std::lock_guard lock(a.mu_);
    a.DrainReturnedLocked();
    auto e = Find(a, c.id);
    if (!e) return NoExperiment(c.id);
    if (!a.PushLocked(Command{.type = type, .slot = e->slot.get()})) {
      return Problem(503, "busy", "the real-time command queue is full; retry");
    }
    if (type == Command::Type::kStart) e->running = true;
    if (type == Command::Type::kPause) e->running = false;
    if (type == Command::Type::kReset) {
      std::lock_guard rl(e->rec->mu);
      e->rec->rows.clear();
      e->rec->full = false;
    }
    return Json(a.ViewLocked(*e));
  }

  static HttpResponse RecordingCsv(App& a, App::Ctx& c) {
    std::shared_ptr<Recording> rec;
    {
      std::lock_guard lock(a.mu_);
      auto e = Find(a, c.id);
      if (!e) return NoExperiment(c.id);
      rec = e->rec;
    }
    HttpResponse r;
    r.content_type = "text/csv; charset=utf-8";
    std::lock_guard rl(rec->mu);
    r.body = CsvHeader();
    r.body.reserve(rec->rows.size() * 200);
    for (const auto& row : rec->rows) AppendCsvRow(r.body, row);
    r.headers.emplace_back("X-Recording-Rows", std::to_string(rec->rows.size()));
    r.headers.emplace_back("X-Recording-Full", rec->full ? "true" : "false");
    return r;
  }

  static HttpResponse StartMemorize(App& a, App::Ctx& c) {
    std::lock_guard lock(a.mu_);
    auto e = Find(a, c.id);
    if (!e) return NoExperiment(c.id);
    // Options, validated before anything starts.
    TrainOptions opts;
    std::string target = "fhat_s";
    // The offline network (Fig. 13): MemorizationSmnnParams(), overridden by the body's
    // "smnn" object; contact samples only unless "min_force" says otherwise.
    SmnnParams params = MemorizationSmnnParams();
    opts.min_force = 0.05;
    for (const auto& [k, v] : c.body.items()) {
      if (k == "epochs") {
        if (!v.is_number_integer()) throw ParamError(k, "expected an integer");
        CheckCount(k, v.get<long long>(), 1, 10000);
        opts.epochs = v.get<int>();
      } else if (k == "target") {
        if (v != "fhat_s" && v != "f_e") throw ParamError(k, "must be \"fhat_s\" or \"f_e\"");
        target = v.get<std::string>();
      } else if (k == "min_force") {
        if (!v.is_number()) throw ParamError(k, "expected a number");
        opts.min_force = v.get<double>();
        CheckRange(k, opts.min_force, 0.0, 1000.0);
      } else if (k == "shuffle") {
        if (!v.is_boolean()) throw ParamError(k, "expected true or false");
        opts.shuffle = v.get<bool>();
      } else if (k == "seed") {
        if (!v.is_number_unsigned()) throw ParamError(k, "expected a non-negative integer");
        opts.seed = v.get<std::uint64_t>();
      } else if (k == "smnn") {
        params = LoadSmnnParams(v, "smnn", MemorizationSmnnParams());
      } else {
        throw ParamError(k, "unknown key (allowed: epochs, target, min_force, shuffle, seed, smnn)");
      }
    }
    int active = 0;
    for (const auto& [id, j] : a.jobs_) active += j->state.load() <= 1;
    if (active >= a.config_.limits.max_jobs) {
      return Problem(429, "busy", "at most " + std::to_string(a.config_.limits.max_jobs) + " memorize jobs run at once");
    }
    std::string csv;
    {
      std::lock_guard rl(e->rec->mu);
      if (e->rec->rows.size() < 10) {
        return Problem(409, "empty-recording", "the recording has fewer than 10 rows; start the experiment first");
      }
      csv = CsvHeader();
      for (const auto& row : e->rec->rows) AppendCsvRow(csv, row);
    }
    auto job = std::make_shared<App::Job>();
    job->id = "job-" + std::to_string(a.next_job_++);
    job->experiment = e->id;
    job->epochs = opts.epochs;
    std::weak_ptr<App::Entry> weak = e;
    App* app = &a;
    job->thread = std::thread([app, job, weak, csv = std::move(csv), target, params, opts] {
      job->state = 1;
      try {
        Dataset ds = DatasetFromCsv(csv, target, "recording");
        ds.name = job->experiment;
        TrainResult res = Memorize(params, {ds}, opts, [&](const EpochReport& r) {
          job->epoch = r.epoch;
          job->rms = r.rms_error;
          return !job->cancel.load();
        });
        if (job->cancel.load()) {
          job->state = 4;
          return;
        }
        json model = ModelToJson(res.model, {{"experiment", job->experiment}, {"job", job->id}, {"target", target},
                                             {"rows", ds.x.size()}, {"epochs", res.history.size()}});
        std::lock_guard lock(app->mu_);
        if (auto ent = weak.lock()) ent->model = std::move(model);
        job->state = 2;
      } catch (const std::exception& ex) {
        std::lock_guard jl(job->mu);
        job->error = ex.what();
        job->state = 3;
      }
    });
    a.jobs_[job->id] = job;
    HttpResponse r = Json(JobJson(*job), 202);
    r.headers.emplace_back("Location", "/api/v1/jobs/" + job->id);
    return r;
  }

  static json JobJson(App::Job& j) {
    static const char* names[] = {"queued", "running", "done", "failed", "cancelled"};
    const int epochs = j.epochs.load();
    json out = {{"id", j.id},
                {"experiment", j.experiment},
                {"state", names[j.state.load()]},
                {"epoch", j.epoch.load()},
                {"epochs", epochs},
                {"progress", j.state.load() == 2 ? 1.0 : epochs ? static_cast<double>(j.epoch.load()) / epochs : 0.0},
                {"rms_error", j.rms.load()}};
    std::lock_guard lock(j.mu);
    if (!j.error.empty()) out["error"] = j.error;
    if (j.state.load() == 2) out["model"] = "/api/v1/experiments/" + j.experiment + "/model";
    return out;
  }

  static HttpResponse GetJob(App& a, App::Ctx& c) {
    std::lock_guard lock(a.mu_);
    auto it = a.jobs_.find(c.id);
    if (it == a.jobs_.end()) return Problem(404, "not-found", "no job \"" + c.id + "\"", "id");
    return Json(JobJson(*it->second));
  }

  static HttpResponse GetModel(App& a, App::Ctx& c) {
    std::lock_guard lock(a.mu_);
    auto e = Find(a, c.id);
    if (!e) return NoExperiment(c.id);
    if (!e->model) return Problem(404, "no-model", "experiment \"" + c.id + "\" has no model yet: POST memorize or PUT one");
    return Json(*e->model);
  }

  static HttpResponse PutModel(App& a, App::Ctx& c) {
    std::lock_guard lock(a.mu_);
    auto e = Find(a, c.id);
    if (!e) return NoExperiment(c.id);
    const SmnnModel m = ModelFromJson(c.body, "model");
    json meta = c.body.contains("metadata") && c.body["metadata"].is_object() ? c.body["metadata"] : json::object();
    e->model = ModelToJson(m, meta);
    return Json(*e->model);
  }

  static HttpResponse Curve(App& a, App::Ctx& c) {
    json model;
    {
      std::lock_guard lock(a.mu_);
      auto e = Find(a, c.id);
      if (!e) return NoExperiment(c.id);
      if (!e->model) return Problem(404, "no-model", "experiment \"" + c.id + "\" has no model yet");
      model = *e->model;
    }
    const double from = QueryNumber(c.query, "from", 0.0);
    const double to = QueryNumber(c.query, "to", 0.003);
    const double points = QueryNumber(c.query, "points", 61);
    CheckRange("from", from, -1.0, 1.0);
    CheckRange("to", to, -1.0, 1.0);
    if (!(to > from)) throw ParamError("to", "must be greater than from");
    if (points != std::floor(points)) throw ParamError("points", "expected an integer");
    CheckCount("points", static_cast<long long>(points), 2, 10000);
    const auto curve = StiffnessCurve(ModelFromJson(model, "model"), from, to, static_cast<int>(points));
    json out = json::array();
    for (const auto& p : curve) out.push_back({{"x", p.x}, {"stiffness", p.stiffness}, {"force", p.force}});
    return Json({{"experiment", c.id}, {"points", out}});
  }

  static HttpResponse Stream(App&, App::Ctx&) {
    HttpResponse r = Problem(426, "upgrade", "this is a WebSocket endpoint: connect with Upgrade: websocket");
    r.headers.emplace_back("Upgrade", "websocket");
    return r;
  }

  static HttpResponse Metrics(App& a, App::Ctx&) {
    HttpResponse r;
    r.content_type = "text/plain; version=0.0.4; charset=utf-8";
    r.body = a.MetricsText();
    return r;
  }

  static HttpResponse OpenApiDoc(App& a, App::Ctx&) { return Json(a.OpenApi()); }

  static HttpResponse Static(App& a, App::Ctx& c) {
    const auto file = ResolveStaticPath(a.config_.web_root, c.path);
    if (!file) return Problem(404, "not-found", "no such file");
    std::ifstream in(*file, std::ios::binary);
    if (!in) return Problem(404, "not-found", "no such file");
    std::ostringstream ss;
    ss << in.rdbuf();
    HttpResponse r;
    r.content_type = std::string(MimeType(file->filename().string()));
    r.body = ss.str();
    r.headers.emplace_back("X-Content-Type-Options", "nosniff");
    return r;
  }
};

// ---------------------------------------------------------------------------
// App.

App::App(ServerConfig config) : config_(std::move(config)) {
  RtOptions o;
  o.tick_ns = config_.realtime.tick_us * 1000LL;
  o.catchup_ticks = config_.realtime.catchup_ticks;
  o.sched_fifo = config_.realtime.sched_fifo;
  o.priority = config_.realtime.priority;
  o.lock_memory = config_.realtime.lock_memory;
  o.command_queue = static_cast<std::size_t>(config_.realtime.command_queue);
  o.max_slots = static_cast<std::size_t>(config_.limits.max_experiments) + 1;
  rt_ = std::make_unique<RtLoop>(o);
  start_ns_ = MonotonicNs();

  using T = Command::Type;
  auto R = [this](std::string m, std::string p, std::string summary, std::function<HttpResponse(App&, Ctx&)> h,
                  int success = 200, bool body = false, bool upload = false) {
    const bool mutating = m == "POST" || m == "PUT" || m == "PATCH" || m == "DELETE";
    routes_.push_back(Route{std::move(m), std::move(p), std::move(summary), mutating, body, upload, success, std::move(h)});
  };
  R("GET", "/api/v1/health", "Liveness and real-time status", Routes::Health);
  R("GET", "/api/v1/materials", "Material presets and environment types", Routes::Materials);
  R("GET", "/api/v1/profiles", "Operator force profiles with their defaults", Routes::Profiles);
  R("GET", "/api/v1/config/default", "The default experiment configuration (Table I)", Routes::DefaultConfig);
  R("GET", "/api/v1/experiments", "List experiments", Routes::ListExperiments);
  R("POST", "/api/v1/experiments", "Create an experiment", Routes::CreateExperiment, 201, true, true);
  R("GET", "/api/v1/experiments/{id}", "An experiment with its loop statistics", Routes::GetExperiment);
  R("PATCH", "/api/v1/experiments/{id}", "Change material, profile, estimator, speed or recording", Routes::PatchExperiment,
    200, true, true);
  R("DELETE", "/api/v1/experiments/{id}", "Delete an experiment", Routes::DeleteExperiment, 204);
  R("POST", "/api/v1/experiments/{id}/start", "Start (resume) stepping",
    [](App& a, Ctx& c) { return Routes::Control(a, c, T::kStart); });
  R("POST", "/api/v1/experiments/{id}/pause", "Pause stepping",
    [](App& a, Ctx& c) { return Routes::Control(a, c, T::kPause); });
  R("POST", "/api/v1/experiments/{id}/reset", "Back to t = 0; clears the recording",
    [](App& a, Ctx& c) { return Routes::Control(a, c, T::kReset); });
  R("GET", "/api/v1/experiments/{id}/recording.csv", "The recording so far (CSV, header = field names)",
    Routes::RecordingCsv);
  R("POST", "/api/v1/experiments/{id}/memorize", "Train a network on the recording (a job)", Routes::StartMemorize, 202,
    true);
  R("GET", "/api/v1/jobs/{id}", "A memorize job and its progress", Routes::GetJob);
  R("GET", "/api/v1/experiments/{id}/model", "The experiment's memorized network", Routes::GetModel);
  R("PUT", "/api/v1/experiments/{id}/model", "Upload a network (haptics-smnn JSON)", Routes::PutModel, 200, true, true);
  R("GET", "/api/v1/experiments/{id}/stiffness-curve", "Memorized stiffness k(x) = dNNF/dx at v = 0", Routes::Curve);
  R("GET", "/api/v1/experiments/{id}/stream", "WebSocket telemetry and operator input", Routes::Stream, 101);
  R("GET", "/metrics", "Prometheus metrics", Routes::Metrics);
  R("GET", "/api/v1/openapi.json", "This document", Routes::OpenApiDoc);
  R("GET", "/", "The web UI (web root index.html)", Routes::Static);
  R("GET", "/{path}", "Static files from the web root", Routes::Static);

  // The `default` experiment.
  std::lock_guard lock(mu_);
  CreateEntryLocked("default", json::object());
}

App::~App() { Shutdown(); }

std::shared_ptr<App::Entry> App::CreateEntryLocked(const std::string& id, const json& body) {
  static const std::set<std::string> allowed = {"id", "config", "speed", "fast", "start", "recording"};
  for (const auto& [k, v] : body.items()) {
    if (!allowed.count(k)) throw ParamError(k, "unknown key (allowed: id, config, speed, fast, start, recording)");
  }
  json config = body.contains("config") ? body["config"] : DefaultConfigJson();
  LoadOptions opts;
  opts.resolve_model = [this](const std::string& name) -> json {
    auto it = entries_.find(name);
    if (it == entries_.end() || !it->second->model) throw ParamError("config.environment.model", "no stored model \"" + name + "\"");
    return *it->second->model;
  };
  std::unique_ptr<Experiment> exp;
  try {
    exp = std::make_unique<Experiment>(LoadExperimentConfig(config, opts));
  } catch (const ParamError& e) {
    throw ParamError(e.path().rfind("config", 0) == 0 ? e.path() : JoinPath("config", e.path()),
                     std::string(e.what()).substr(e.path().empty() ? 0 : e.path().size() + 2));
  }
  double speed = 1;
  bool fast = false, start = true;
  if (body.contains("speed")) {
    if (!body["speed"].is_number()) throw ParamError("speed", "expected a number");
    speed = body["speed"].get<double>();
    CheckRange("speed", speed, 0.1, 10.0);
  }
  if (body.contains("fast")) {
    if (!body["fast"].is_boolean()) throw ParamError("fast", "expected true or false");
    fast = body["fast"].get<bool>();
  }
  if (body.contains("start")) {
    if (!body["start"].is_boolean()) throw ParamError("start", "expected true or false");
    start = body["start"].get<bool>();
  }
  auto e = std::make_shared<Entry>();
  e->rec->enabled = config_.recording.enabled;
  e->rec->sample_hz = config_.recording.sample_hz;
  e->rec->max_rows = config_.recording.max_rows;
  if (body.contains("recording")) {
    const RecordingOptions r = Routes::ParseRecording(*this, body["recording"], *e->rec);
    e->rec->enabled = r.enabled;
    e->rec->sample_hz = r.sample_hz;
    e->rec->max_rows = r.max_rows;
  }
  if (rt_->CommandRoomFromNonRT() < 3) throw std::runtime_error("the real-time command queue is full");
  e->id = id;
  e->config = config;
  e->speed = speed;
  e->fast = fast;
  e->created_ns = MonotonicNs();
  e->slot = std::make_shared<Slot>(std::move(exp), static_cast<std::size_t>(config_.realtime.ring_records));
  PushLocked(Command{.type = Command::Type::kAdd, .slot = e->slot.get()});
  PushLocked(Command{.type = Command::Type::kSetSpeed, .slot = e->slot.get(), .value = speed, .fast = fast});
  if (start) PushLocked(Command{.type = Command::Type::kStart, .slot = e->slot.get()});
  e->running = start;
  entries_[id] = e;
  return e;
}

bool App::PushLocked(const Command& c) { return rt_->PushFromNonRT(c); }

void App::DrainReturnedLocked() {
  Command c;
  while (rt_->PopReturnedFromNonRT(c)) {
    switch (c.type) {
      case Command::Type::kRemove: retiring_.erase(c.slot); break;
      case Command::Type::kSetEnvironment: delete c.environment; break;
      case Command::Type::kSwapOperator: delete c.op; break;
      case Command::Type::kReplaceExperiment: delete c.experiment; break;
      default: break;
    }
  }
}

void App::Start() {
  if (started_) return;
  started_ = true;
  rt_->Start();
  if (config_.realtime.sched_fifo && !rt_->sched_fifo_granted()) {
    spdlog::warn("real-time thread: SCHED_FIFO refused (needs CAP_SYS_NICE or rtprio limit); running with normal priority");
  }
  if (config_.realtime.lock_memory && !rt_->memory_locked()) {
    spdlog::warn("real-time thread: mlockall refused or skipped (RLIMIT_MEMLOCK too small); memory may page");
  }
  publisher_ = std::thread([this] { PublisherLoop(); });
}

void App::Shutdown() {
  if (shut_down_) return;
  shut_down_ = true;
  if (started_) {
    rt_->Stop();
    stop_publisher_ = true;
    if (publisher_.joinable()) publisher_.join();
    PublishOnce(MonotonicNs());  // the last records still in the rings
  }
  {
    std::lock_guard lock(mu_);
    for (auto& [id, j] : jobs_) j->cancel = true;
  }
  for (auto& [id, j] : jobs_) {
    if (j->thread.joinable()) j->thread.join();
  }
  FlushRecordings();
  std::lock_guard lock(mu_);
  for (auto& [id, e] : entries_) {
    for (auto& s : e->subs) {
      if (s->close) s->close();
    }
    e->subs.clear();
  }
}

void App::FlushRecordings() {
  if (config_.recording.dir.empty()) return;
  std::lock_guard lock(mu_);
  std::error_code ec;
  fs::create_directories(config_.recording.dir, ec);
  for (const auto& [id, e] : entries_) {
    std::lock_guard rl(e->rec->mu);
    if (e->rec->rows.empty()) continue;
    std::string text = CsvHeader();
    for (const auto& row : e->rec->rows) AppendCsvRow(text, row);
    // Write then rename: a reader never sees a half-written file.
    const fs::path final_path = fs::path(config_.recording.dir) / (id + ".csv");
    const fs::path tmp = final_path.string() + ".tmp";
    {
      std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
      out << text;
      out.flush();
      if (!out) {
        spdlog::error("recording {}: cannot write {}", id, tmp.string());
        continue;
      }
    }
    fs::rename(tmp, final_path, ec);
    if (ec) spdlog::error("recording {}: cannot rename to {}: {}", id, final_path.string(), ec.message());
    else spdlog::info("recording {}: {} rows written to {}", id, e->rec->rows.size(), final_path.string());
  }
}

// ---------------------------------------------------------------------------
// Publisher: drain, decimate, record, broadcast.

void App::PublisherLoop() {
  pthread_setname_np(pthread_self(), "haptics-pub");
  while (!stop_publisher_.load()) {
    PublishOnce(MonotonicNs());
    {
      std::lock_guard lock(mu_);
      DrainReturnedLocked();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

void App::PublishOnce(std::int64_t now) {
  struct Work {
    std::shared_ptr<Entry> e;
    std::vector<std::shared_ptr<Subscriber>> subs;
  };
  std::vector<Work> work;
  {
    std::lock_guard lock(mu_);
    work.reserve(entries_.size());
    for (const auto& [id, e] : entries_) work.push_back({e, e->subs});
  }
  const double status_period = 1e9 / config_.telemetry.status_hz;
  for (auto& [e, subs] : work) {
    Slot& slot = *e->slot;
    Recording& rec = *e->rec;
    std::unique_lock rl(rec.mu);
    RtRecord r;
    while (slot.ring.pop(r)) {
      const double t = r.r.t;
      const double T = slot.sample_time;
      if (t < e->pub_last_t) {  // reset: a new run begins
        rec.rows.clear();
        rec.full = false;
        for (auto& s : subs) s->next_sample_t = 0;
      }
      e->pub_last_t = t;
      if (rec.enabled && !rec.full) {
        const long long every = std::max(1LL, std::llround(1.0 / (rec.sample_hz * T)));
        if (std::llround(t / T) % every == 0) {
          if (static_cast<long long>(rec.rows.size()) < rec.max_rows) rec.rows.push_back(r.r);
          if (static_cast<long long>(rec.rows.size()) >= rec.max_rows) rec.full = true;
        }
      }
      for (auto& s : subs) {
        if (t + 0.5 * T < s->next_sample_t) continue;
        const double dt = 1.0 / s->sample_hz.load(std::memory_order_relaxed);
        s->next_sample_t += dt;
        if (s->next_sample_t < t || s->next_sample_t > t + 2 * dt) s->next_sample_t = t + dt;
        if (s->row_count == 0) s->first_ns = r.mono_ns;
        s->last_ns = r.mono_ns;
        s->rows += s->row_count ? ",[" : "[";
        const TelemetryValues v = ToValues(r.r);
        for (std::size_t i = 0; i < v.size(); ++i) {
          if (i) s->rows += ',';
          AppendNumber(s->rows, v[i]);
        }
        s->rows += ']';
        ++s->row_count;
      }
    }
    rl.unlock();
    std::string status;
    for (auto& s : subs) {
      if (now >= s->next_frame_ns && s->row_count > 0) {
        const double period = 1e9 / s->frame_hz.load(std::memory_order_relaxed);
        s->next_frame_ns += static_cast<std::int64_t>(period);
        if (s->next_frame_ns < now) s->next_frame_ns = now + static_cast<std::int64_t>(period);
        std::string f;
        f.reserve(s->rows.size() + 256);
        f += "{\"type\":\"telemetry\",\"experiment\":\"" + e->id + "\",\"seq\":" + std::to_string(s->seq++) +
             ",\"mono_ns\":[" + std::to_string(s->first_ns) + "," + std::to_string(s->last_ns) +
             "],\"fields\":" + FieldsJson() + ",\"rows\":[";
        f += s->rows;
        f += "]}";
        const int rows = s->row_count;
        s->rows.clear();
        s->row_count = 0;
        if (s->posted.load() >= s->queue_limit) {  // the I/O thread is behind: drop here, count it
          s->dropped_frames += 1;
          s->dropped_rows += rows;
        } else if (s->send) {
          s->posted += 1;
          s->send(std::make_shared<const std::string>(std::move(f)), true, rows);
        }
      }
      if (now >= s->next_status_ns) {
        s->next_status_ns = now + static_cast<std::int64_t>(status_period);
        if (status.empty()) status = StatusJson(*e).dump();
        json st = json::parse(status);
        st["drops"] = {{"frames", s->dropped_frames.load()}, {"rows", s->dropped_rows.load()}};
        if (s->send && s->posted.load() < s->queue_limit) {
          s->posted += 1;
          s->send(std::make_shared<const std::string>(st.dump()), false, 0);
        }
      }
    }
  }
}

json App::StatusJson(const Entry& e) const {
  const Slot& s = *e.slot;
  const SlotStats& st = s.stats;
  const double wall = static_cast<double>(st.running_wall_ns.load());
  const double ratio = wall > 0 ? static_cast<double>(st.running_sim_ns.load()) / wall : 0.0;
  const double speed = e.speed.load();
  return {{"type", "status"},
          {"experiment", e.id},
          {"state", s.fault.load() ? "fault" : e.running.load() ? "running" : "paused"},
          {"t", s.sim_time.load()},
          {"speed", speed},
          {"fast", e.fast.load()},
          {"stats",
           {{"steps", st.steps.load()},
            {"overruns", st.overruns.load()},
            {"skipped_steps", st.skipped_steps.load()},
            {"ring_drops", st.ring_drops.load()},
            {"max_lag_s", st.max_lag_s.load()},
            {"step_ns", {{"p50", st.step_ns.Quantile(0.5)}, {"p99", st.step_ns.Quantile(0.99)}, {"max", st.step_ns.max()}}},
            {"sim_wall_ratio", ratio},
            {"recent_sim_wall_ratio", st.recent_ratio.load()},
            {"realtime_factor", speed > 0 ? ratio / speed : 0.0}}}};
}

json App::ViewLocked(const Entry& e) const {
  json v = StatusJson(e);
  v.erase("type");
  v["id"] = e.id;
  v.erase("experiment");
  v["config"] = e.config;
  long long frames = 0, rows = 0;
  for (const auto& s : e.subs) {
    frames += s->dropped_frames.load();
    rows += s->dropped_rows.load();
  }
  v["clients"] = e.subs.size();
  v["drops"] = {{"frames", frames}, {"rows", rows}};
  {
    std::lock_guard rl(e.rec->mu);
    v["recording"] = {{"enabled", e.rec->enabled},
                      {"sample_hz", e.rec->sample_hz},
                      {"rows", e.rec->rows.size()},
                      {"max_rows", e.rec->max_rows},
                      {"full", e.rec->full}};
  }
  v["model"] = e.model.has_value();
  const std::string base = "/api/v1/experiments/" + e.id;
  v["links"] = {{"self", base}, {"stream", base + "/stream"}, {"recording", base + "/recording.csv"}};
  return v;
}

std::string App::MetricsText() {
  std::ostringstream m;
  auto metric = [&m](const char* name, const char* type, const char* help) {
    m << "# HELP " << name << ' ' << help << "\n# TYPE " << name << ' ' << type << '\n';
  };
  const LoopStats& ls = rt_->stats();
  metric("haptics_loop_ticks_total", "counter", "Real-time loop ticks.");
  m << "haptics_loop_ticks_total " << ls.ticks.load() << '\n';
  metric("haptics_loop_overruns_total", "counter", "Ticks whose deadline was missed beyond the catch-up bound.");
  m << "haptics_loop_overruns_total " << ls.overruns.load() << '\n';
  metric("haptics_loop_max_lag_seconds", "gauge", "Worst wake-up lateness of the real-time loop.");
  m << "haptics_loop_max_lag_seconds " << static_cast<double>(ls.max_lag_ns.load()) * 1e-9 << '\n';
  metric("haptics_loop_tick_work_seconds_max", "gauge", "Longest tick of work.");
  m << "haptics_loop_tick_work_seconds_max " << static_cast<double>(ls.max_tick_work_ns.load()) * 1e-9 << '\n';
  metric("haptics_loop_sched_fifo", "gauge", "1 if the real-time thread runs under SCHED_FIFO.");
  m << "haptics_loop_sched_fifo " << (rt_->sched_fifo_granted() ? 1 : 0) << '\n';
  metric("haptics_loop_memory_locked", "gauge", "1 if mlockall succeeded.");
  m << "haptics_loop_memory_locked " << (rt_->memory_locked() ? 1 : 0) << '\n';

  std::lock_guard lock(mu_);
  struct Row {
    std::string id;
    json s;
    std::size_t clients;
    long long df, dr, rows;
  };
  std::vector<Row> rows;
  for (const auto& [id, e] : entries_) {
    long long df = 0, dr = 0;
    for (const auto& s : e->subs) {
      df += s->dropped_frames.load();
      dr += s->dropped_rows.load();
    }
    std::size_t nrows;
    {
      std::lock_guard rl(e->rec->mu);
      nrows = e->rec->rows.size();
    }
    rows.push_back({id, StatusJson(*e)["stats"], e->subs.size(), df, dr, static_cast<long long>(nrows)});
  }
  auto per = [&](const char* name, const char* type, const char* help, auto get) {
    metric(name, type, help);
    for (const auto& r : rows) m << name << "{experiment=\"" << r.id << "\"} " << get(r) << '\n';
  };
  per("haptics_experiment_steps_total", "counter", "Steps run.", [](const Row& r) { return r.s["steps"].get<long long>(); });
  per("haptics_experiment_overruns_total", "counter", "Ticks whose owed steps exceeded the catch-up bound.",
      [](const Row& r) { return r.s["overruns"].get<long long>(); });
  per("haptics_experiment_skipped_steps_total", "counter", "Steps skipped by overruns.",
      [](const Row& r) { return r.s["skipped_steps"].get<long long>(); });
  per("haptics_experiment_ring_drops_total", "counter", "Records lost to a full telemetry ring.",
      [](const Row& r) { return r.s["ring_drops"].get<long long>(); });
  per("haptics_experiment_max_lag_seconds", "gauge", "Largest backlog of owed simulated time.",
      [](const Row& r) { return r.s["max_lag_s"].get<double>(); });
  per("haptics_experiment_sim_wall_ratio", "gauge", "Simulated over wall time while running.",
      [](const Row& r) { return r.s["sim_wall_ratio"].get<double>(); });
  per("haptics_experiment_recent_sim_wall_ratio", "gauge", "Simulated over wall time, last second.",
      [](const Row& r) { return r.s["recent_sim_wall_ratio"].get<double>(); });
  metric("haptics_experiment_step_seconds", "summary", "Step compute time.");
  for (const auto& r : rows) {
    m << "haptics_experiment_step_seconds{experiment=\"" << r.id << "\",quantile=\"0.5\"} "
      << r.s["step_ns"]["p50"].get<double>() * 1e-9 << '\n';
    m << "haptics_experiment_step_seconds{experiment=\"" << r.id << "\",quantile=\"0.99\"} "
      << r.s["step_ns"]["p99"].get<double>() * 1e-9 << '\n';
    m << "haptics_experiment_step_seconds{experiment=\"" << r.id << "\",quantile=\"1\"} "
      << static_cast<double>(r.s["step_ns"]["max"].get<long long>()) * 1e-9 << '\n';
  }
  per("haptics_experiment_clients", "gauge", "WebSocket clients.", [](const Row& r) { return r.clients; });
  per("haptics_ws_dropped_frames_total", "counter", "Telemetry frames dropped for slow clients.",
      [](const Row& r) { return r.df; });
  per("haptics_ws_dropped_rows_total", "counter", "Telemetry rows dropped for slow clients.",
      [](const Row& r) { return r.dr; });
  per("haptics_recording_rows", "gauge", "Rows in the recording.", [](const Row& r) { return r.rows; });
  metric("haptics_experiments", "gauge", "Experiments that exist.");
  m << "haptics_experiments " << entries_.size() << '\n';
  metric("haptics_ws_clients", "gauge", "Open WebSocket streams.");
  m << "haptics_ws_clients " << ws_clients_.load() << '\n';
  metric("haptics_http_connections", "gauge", "Open connections.");
  m << "haptics_http_connections " << connections_.load() << '\n';
  metric("haptics_http_requests_total", "counter", "HTTP responses by status.");
  std::lock_guard sl(status_mu_);
  for (const auto& [code, n] : status_counts_) m << "haptics_http_requests_total{status=\"" << code << "\"} " << n << '\n';
  return m.str();
}

void App::CountStatus(int status) {
  std::lock_guard lock(status_mu_);
  ++status_counts_[status];
}

// ---------------------------------------------------------------------------
// Routing.

namespace {

// JSON has no NaN or infinity, but a number literal can overflow a double (1e999).
// Such a literal becomes a string naming it, so that validation answers 422 naming
// the field ("expected a number") instead of a generic 400.
bool ParseBody(const std::string& text, json& out) {
  std::string body = text;
  for (int attempt = 0; attempt < 16; ++attempt) {
    try {
      out = json::parse(body);
      return true;
    } catch (const json::out_of_range& e) {
      static const std::regex lit("number overflow parsing '([^']*)'");
      std::cmatch m;
      if (e.id != 406 || !std::regex_search(e.what(), m, lit)) return false;
      const std::size_t at = body.find(m[1].str());
      if (at == std::string::npos) return false;
      body.replace(at, m[1].length(), "\"non-finite number " + m[1].str() + "\"");
    } catch (const json::exception&) {
      return false;
    }
  }
  return false;
}

}  // namespace

HttpResponse App::Handle(const HttpRequest& req) {
  const std::string& target = req.target;
  const std::size_t qpos = target.find('?');
  const std::string path = target.substr(0, qpos);
  const Route* route = nullptr;
  std::string id;
  std::vector<std::string> allow;
  for (const auto& r : routes_) {
    std::string rid;
    if (!Match(r.pattern, path, rid)) continue;
    if (r.method == req.method || (req.method == "HEAD" && r.method == "GET")) {
      if (!route) {
        route = &r;
        id = rid;
      }
    } else {
      allow.push_back(r.method);
    }
  }
  if (!route) {
    if (!allow.empty()) {
      std::string a;
      for (const auto& m : allow) a += (a.empty() ? "" : ", ") + m;
      HttpResponse r = Problem(405, "method-not-allowed", req.method + " is not allowed on " + path + " (allowed: " + a + ")");
      r.headers.emplace_back("Allow", a);
      return r;
    }
    return Problem(404, "no-route", "no route " + path);
  }
  if (route->mutating && !config_.token.empty() && !TimingSafeEqual(req.authorization, "Bearer " + config_.token)) {
    HttpResponse r = Problem(401, "unauthorized", "this request needs Authorization: Bearer <token>", "Authorization");
    r.headers.emplace_back("WWW-Authenticate", "Bearer realm=\"haptics\"");
    return r;
  }
  Ctx ctx{req, path, qpos == std::string::npos ? std::map<std::string, std::string>{} : ParseQuery(target.substr(qpos + 1)),
          id, json::object()};
  if (route->body && !req.body.empty()) {
    if (!ParseBody(req.body, ctx.body)) return Problem(400, "malformed-json", "the request body is not valid JSON");
    if (!ctx.body.is_object()) return Problem(422, "validation", "the request body must be a JSON object", "(body)");
  }
  try {
    return route->handler(*this, ctx);
  } catch (const ParamError& e) {
    return Problem(422, "validation", e.what(), e.path().empty() ? "(body)" : e.path());
  } catch (const nlohmann::json::exception& e) {
    return Problem(422, "validation", e.what(), "(body)");
  } catch (const std::exception& e) {
    spdlog::error("{} {}: {}", req.method, path, e.what());
    return Problem(503, "internal", e.what());
  }
}

std::size_t App::BodyLimit(const std::string& method, const std::string& target) const {
  const std::string path = target.substr(0, target.find('?'));
  for (const auto& r : routes_) {
    std::string id;
    if (r.method == method && Match(r.pattern, path, id)) return r.upload ? config_.limits.upload_bytes : config_.limits.body_bytes;
  }
  return config_.limits.body_bytes;
}

std::vector<std::string> App::RouteList() const {
  std::vector<std::string> out;
  for (const auto& r : routes_) out.push_back(r.method + " " + r.pattern);
  return out;
}

json App::OpenApi() const {
  json paths = json::object();
  for (const auto& r : routes_) {
    std::string m = r.method;
    std::transform(m.begin(), m.end(), m.begin(), [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
    json op = {{"summary", r.summary}, {"operationId", m + r.pattern}};
    json params = json::array();
    if (r.pattern.find("{id}") != std::string::npos) {
      params.push_back({{"name", "id"}, {"in", "path"}, {"required", true}, {"schema", {{"type", "string"}}}});
    }
    if (r.pattern.find("{path}") != std::string::npos) {
      params.push_back({{"name", "path"}, {"in", "path"}, {"required", true}, {"schema", {{"type", "string"}}}});
    }
    if (r.pattern.ends_with("/stream")) {
      params.push_back({{"name", "token"}, {"in", "query"}, {"required", false}, {"schema", {{"type", "string"}}}});
    }
    if (r.pattern.ends_with("stiffness-curve")) {
      for (const char* q : {"from", "to", "points"}) {
        params.push_back({{"name", q}, {"in", "query"}, {"required", false}, {"schema", {{"type", "number"}}}});
      }
    }
    if (!params.empty()) op["parameters"] = params;
    if (r.body) {
      op["requestBody"] = {{"required", false}, {"content", {{"application/json", {{"schema", {{"type", "object"}}}}}}}};
    }
    json responses = {{std::to_string(r.success), {{"description", "Success"}}}};
    const json problem = {{"description", "Problem"},
                          {"content", {{"application/problem+json", {{"schema", {{"$ref", "#/components/schemas/Problem"}}}}}}}};
    responses["404"] = problem;
    if (r.body) {
      responses["400"] = problem;
      responses["413"] = problem;
    }
    if (r.mutating || r.body || r.pattern.ends_with("stiffness-curve")) responses["422"] = problem;
    if (r.mutating) responses["401"] = problem;
    op["responses"] = responses;
    if (r.mutating) op["security"] = json::array({{{"bearer", json::array()}}, json::object()});
    paths[r.pattern][m] = op;
  }
  return {{"openapi", "3.1.0"},
          {"info", {{"title", "haptic-server"}, {"version", "1.0.0"},
                    {"description", "Real-time haptic impedance lab: experiments, telemetry, memorization."}}},
          {"paths", paths},
          {"components",
           {{"securitySchemes", {{"bearer", {{"type", "http"}, {"scheme", "bearer"}}}}},
            {"schemas",
             {{"Problem",
               {{"type", "object"},
                {"properties",
                 {{"type", {{"type", "string"}}},
                  {"title", {{"type", "string"}}},
                  {"status", {{"type", "integer"}}},
                  {"detail", {{"type", "string"}}},
                  {"field", {{"type", "string"}}}}}}}}}}}};
}

// ---------------------------------------------------------------------------
// WebSocket side.

std::optional<HttpResponse> App::CheckStream(const HttpRequest& req, const std::string& origin, const std::string& host,
                                             std::string& id, bool& may_operate) {
  const std::size_t qpos = req.target.find('?');
  const std::string path = req.target.substr(0, qpos);
  const auto parts = Split(path);
  if (parts.size() != 5 || parts[0] != "api" || parts[1] != "v1" || parts[2] != "experiments" || parts[4] != "stream") {
    return Problem(404, "no-route", "no WebSocket route " + path);
  }
  id = parts[3];
  if (!origin.empty()) {
    bool ok = origin == "http://" + host || origin == "https://" + host;
    for (const auto& o : config_.allowed_origins) ok = ok || o == "*" || o == origin;
    if (!ok) return Problem(403, "origin", "Origin " + origin + " is not allowed", "Origin");
  }
  {
    std::lock_guard lock(mu_);
    if (!entries_.count(id)) return Problem(404, "not-found", "no experiment \"" + id + "\"", "id");
  }
  const auto q = qpos == std::string::npos ? std::map<std::string, std::string>{} : ParseQuery(req.target.substr(qpos + 1));
  may_operate = config_.token.empty() || TimingSafeEqual(req.authorization, "Bearer " + config_.token) ||
                (q.count("token") && TimingSafeEqual(q.at("token"), config_.token));
  return std::nullopt;
}

bool App::Subscribe(const std::string& id, const std::shared_ptr<Subscriber>& sub) {
  std::lock_guard lock(mu_);
  auto it = entries_.find(id);
  if (it == entries_.end()) return false;
  sub->sample_hz = config_.telemetry.sample_hz;
  sub->frame_hz = config_.telemetry.frame_hz;
  sub->queue_limit = config_.limits.ws_queue_frames;
  sub->next_frame_ns = MonotonicNs();
  it->second->subs.push_back(sub);
  ws_clients_ += 1;
  return true;
}

void App::Unsubscribe(const std::string& id, const Subscriber* sub) {
  std::lock_guard lock(mu_);
  auto it = entries_.find(id);
  ws_clients_ -= 1;
  if (it == entries_.end()) return;
  auto& v = it->second->subs;
  v.erase(std::remove_if(v.begin(), v.end(), [sub](const auto& s) { return s.get() == sub; }), v.end());
}

std::string App::OnClientMessage(const std::string& id, Subscriber& sub, bool may_operate, const std::string& text) {
  auto error = [](int status, const std::string& detail, const std::string& field) {
    return json{{"type", "error"}, {"status", status}, {"detail", detail}, {"field", field}}.dump();
  };
  const json m = json::parse(text, nullptr, false);
  if (m.is_discarded() || !m.is_object() || !m.contains("type") || !m["type"].is_string()) {
    return error(400, "expected a JSON object with a string \"type\"", "type");
  }
  const std::string type = m["type"].get<std::string>();
  if (type == "operator") {
    if (!may_operate) return error(401, "operator input needs the token (Authorization header or ?token=)", "token");
    if (!m.contains("f_h") || !m["f_h"].is_number() || !std::isfinite(m["f_h"].get<double>()) ||
        std::abs(m["f_h"].get<double>()) > 1000.0) {
      return error(422, "f_h must be a finite number in [-1000, 1000] N", "f_h");
    }
    std::lock_guard lock(mu_);
    auto it = entries_.find(id);
    if (it == entries_.end()) return error(404, "the experiment is gone", "id");
    if (!PushLocked(Command{.type = Command::Type::kSetLiveForce, .slot = it->second->slot.get(), .value = m["f_h"].get<double>()})) {
      return error(503, "the real-time command queue is full", "f_h");
    }
    return "";
  }
  if (type == "subscribe") {
    double sample = sub.sample_hz.load(), frame = sub.frame_hz.load();
    if (m.contains("sample_hz")) {
      if (!m["sample_hz"].is_number() || !(m["sample_hz"].get<double>() >= 0.1 && m["sample_hz"].get<double>() <= 1e5)) {
        return error(422, "sample_hz must be in [0.1, 100000]", "sample_hz");
      }
      sample = m["sample_hz"].get<double>();
    }
    if (m.contains("frame_hz")) {
      if (!m["frame_hz"].is_number() || !(m["frame_hz"].get<double>() >= 0.1 && m["frame_hz"].get<double>() <= 1000)) {
        return error(422, "frame_hz must be in [0.1, 1000]", "frame_hz");
      }
      frame = m["frame_hz"].get<double>();
    }
    sub.sample_hz = sample;
    sub.frame_hz = frame;
    return json{{"type", "subscribed"}, {"sample_hz", sample}, {"frame_hz", frame}}.dump();
  }
  return error(422, "unknown message type \"" + type + "\" (operator, subscribe)", "type");
}

}  // namespace haptics::server
