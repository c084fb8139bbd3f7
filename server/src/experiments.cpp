#include "experiments.h"

#include <algorithm>

#include "haptics/check.h"
#include "haptics/json_reader.h"
#include "problem.h"
#include "request.h"
#include "status.h"

namespace haptics::server {

using nlohmann::json;

namespace {

HttpError NotFound(const std::string& id) { return HttpError(404, "not-found", "no experiment \"" + id + "\"", "id"); }

// PATCH semantics, per section of the effective configuration: JSON merge patch
// (RFC 7396: keys replace, null removes, objects merge), except that an object whose
// "type" changes is replaced whole (a new material or profile starts from its own
// defaults, not from the keys of the old one).
json MergeSection(const json& current, const json& patch) {
  if (!patch.is_object() || !current.is_object()) return patch;
  if (patch.contains("type") && patch["type"] != current.value("type", json())) return patch;
  json out = current;
  for (const auto& [k, v] : patch.items()) {
    if (v.is_null()) out.erase(k);
    else out[k] = out.contains(k) ? MergeSection(out[k], v) : v;
  }
  return out;
}

// The cost of one step of `config` [ns]: the fastest of a few short batches on a
// probe built from the same JSON (never the instance the loop steps), so scheduling
// noise inflates it as little as possible.
double ProbeStepNs(const json& config, const LoadOptions& opts) {
  Experiment probe(LoadExperimentConfig(config, opts));
  double best = 1e300;
  for (int batch = 0; batch < 5 && !probe.faulted(); ++batch) {
    const std::int64_t t0 = MonotonicNs();
    for (int i = 0; i < 40 && !probe.faulted(); ++i) probe.Step();
    best = std::min(best, static_cast<double>(MonotonicNs() - t0) / 40.0);
  }
  return best < 1e300 ? best : 0.0;
}

// Re-raises a loader's error under `prefix` ("config" for a create body's config).
[[noreturn]] void Rethrow(const ParamError& e, std::string_view prefix) {
  throw ParamError(JoinPath(prefix, e.path()), e.message());
}

}  // namespace

void RunChange::Read(ObjectReader& r) {
  if (r.Has("speed")) {
    double v = 1;
    r.Number("speed", v, 0.1, 10.0);
    speed = v;
  }
  if (r.Has("fast")) {
    bool v = false;
    r.Bool("fast", v);
    fast = v;
  }
}

CreateRequest CreateRequest::Read(const json& body, long long max_rows) {
  ObjectReader r(body, "");
  CreateRequest q;
  r.String("id", q.id);
  if (r.Has("id") && !ValidId(q.id)) throw ParamError("id", "must be 1 to 64 characters of A-Z, a-z, 0-9, _ and -");
  q.config = r.Has("config") ? *r.Get("config") : json::object();
  q.run.Read(r);
  r.Bool("start", q.start);
  q.recording = RecordingChange::Read(r, "recording", max_rows);
  r.RejectUnknown();
  return q;
}

PatchRequest PatchRequest::Read(const json& body, long long max_rows) {
  ObjectReader r(body, "");
  PatchRequest q;
  if (const json* v = r.Get("environment")) q.environment = *v;
  if (const json* v = r.Get("operator")) q.operator_input = *v;
  if (const json* v = r.Get("estimator")) q.estimator = *v;
  q.run.Read(r);
  q.recording = RecordingChange::Read(r, "recording", max_rows);
  r.RejectUnknown();
  return q;
}

std::shared_ptr<ExperimentEntry> Experiments::GetLocked(const std::string& id) {
  const auto it = entries_.find(id);
  if (it == entries_.end()) throw NotFound(id);
  return it->second;
}

// The one model resolver: a network environment names an experiment holding a model.
LoadOptions Experiments::ModelLookupLocked() {
  LoadOptions opts;
  opts.resolve_model = [this](const std::string& name) -> json {
    const auto it = entries_.find(name);
    if (it == entries_.end() || !it->second->model) {
      throw ParamError("", "no stored model named \"" + name.substr(0, 64) +
                               "\" (use the id of an experiment with a model)");  // the loader names the path
    }
    return *it->second->model;
  };
  return opts;
}

void Experiments::RequireCommandRoomLocked(std::size_t n) {
  if (rt_.CommandRoomFromNonRT() < n) throw HttpError(503, "busy", "the real-time command queue is full; retry");
}

LiveInput LiveInputOf(const ExperimentEntry& e) {
  LiveInput in;
  in.sent = e.live_force_sent.load(std::memory_order_acquire);
  in.applied = e.slot->live_force_applied.load(std::memory_order_acquire);
  in.applied_ns = e.slot->live_force_applied_ns.load(std::memory_order_relaxed);
  return in;
}

LiveTiming LiveInputTiming(const LiveInput& in, long long shown, bool has_rows, std::int64_t last_row_ns) {
  if (in.sent <= shown) return LiveTiming::kAsDue;
  return in.applied >= in.sent && has_rows && last_row_ns >= in.applied_ns ? LiveTiming::kNow : LiveTiming::kHold;
}

json Experiments::Create(const CreateRequest& req) {
  std::lock_guard lock(mu_);
  DrainReturnedLocked();
  std::string id = req.id;
  if (!id.empty() && entries_.count(id)) throw HttpError(409, "exists", "experiment \"" + id + "\" already exists", "id");
  if (static_cast<int>(entries_.size()) >= config_.limits.max_experiments) {
    throw HttpError(409, "limit", "at most " + std::to_string(config_.limits.max_experiments) +
                                      " experiments may exist at once; delete one first");
  }
  if (id.empty()) {
    do id = "exp-" + std::to_string(next_number_++);
    while (entries_.count(id));
  }
  // The complete effective configuration: what was sent, every missing key at its default.
  std::unique_ptr<Experiment> exp;
  json config;
  double cost_ns = 0;
  try {
    const json& sent = req.config.empty() ? DefaultConfigJson() : req.config;
    ExperimentConfig built = LoadExperimentConfig(sent, ModelLookupLocked());
    config = ToJson(built);
    exp = std::make_unique<Experiment>(std::move(built));
    cost_ns = ProbeStepNs(config, ModelLookupLocked());
  } catch (const ParamError& e) {
    Rethrow(e, "config");
  }
  const double speed = req.run.speed.value_or(1.0);
  const bool fast = req.run.fast.value_or(false);
  const int worker = PlaceLocked(nullptr, cost_ns, exp->config().sample_time, speed, fast, req.start,
                                 req.run.speed ? "speed" : "config");
  RequireCommandRoomLocked(3);
  auto e = std::make_shared<ExperimentEntry>();
  RecordingOptions rec{config_.recording.enabled, config_.recording.sample_hz, config_.recording.max_rows};
  if (req.recording) rec = req.recording->AppliedTo(rec);
  e->id = id;
  e->config = config;
  e->speed = speed;
  e->fast = fast;
  e->step_cost_ns = cost_ns;
  e->recording = std::make_shared<Recording>(rec);
  e->slot = std::make_shared<Slot>(std::move(exp), static_cast<std::size_t>(config_.realtime.ring_records));
  Slot* slot = e->slot.get();
  slot->worker = worker;
  rt_.PushFromNonRT(Command{.type = Command::Type::kAdd, .slot = slot});
  rt_.PushFromNonRT(Command{.type = Command::Type::kSetSpeed, .slot = slot, .value = e->speed, .fast = e->fast});
  if (req.start) rt_.PushFromNonRT(Command{.type = Command::Type::kStart, .slot = slot});
  e->running = req.start;
  entries_[id] = e;
  return ViewLocked(*e);
}

json Experiments::Patch(const std::string& id, const PatchRequest& req) {
  std::lock_guard lock(mu_);
  DrainReturnedLocked();
  auto e = GetLocked(id);
  // 1. Merge into the effective configuration, validate all of it and build every
  //    object; nothing changes on error.
  json next = e->config;
  if (req.environment) next["environment"] = MergeSection(next["environment"], *req.environment);
  if (req.operator_input) next["operator"] = MergeSection(next["operator"], *req.operator_input);
  if (req.estimator) next["estimator"] = MergeSection(next["estimator"], *req.estimator);
  std::optional<ExperimentConfig> built;
  double cost_ns = e->step_cost_ns;
  if (next != e->config) {
    built = LoadExperimentConfig(next, ModelLookupLocked());
    next = ToJson(*built);
    cost_ns = ProbeStepNs(next, ModelLookupLocked());
  }
  const double speed = req.run.speed.value_or(e->speed.load());
  const bool fast = req.run.fast.value_or(e->fast.load());
  int worker = e->slot->worker.load();
  if (e->running.load()) {
    worker = PlaceLocked(e.get(), cost_ns, built ? built->sample_time : e->slot->sample_time, speed, fast, true,
                         req.run.speed ? "speed" : "(body)");
  }
  RequireCommandRoomLocked(4);
  // 2. Apply.
  // The estimator (the network's shape may change) rebuilds the experiment: t = 0.
  // Material and profile apply at a step boundary and the run goes on.
  Slot* slot = e->slot.get();
  rt_.MoveFromNonRT(slot, worker);  // (no-op when it stays)
  if (built && next["estimator"] != e->config["estimator"]) {
    Command cmd{.type = Command::Type::kReplaceExperiment, .slot = slot};
    cmd.experiment = new Experiment(std::move(*built));
    rt_.PushFromNonRT(cmd);
  } else if (built) {
    if (next["environment"] != e->config["environment"]) {
      Command cmd{.type = Command::Type::kSetEnvironment, .slot = slot};
      cmd.environment = new Command::EnvironmentSwap{built->environment, nullptr};
      rt_.PushFromNonRT(cmd);
    }
    if (next["operator"] != e->config["operator"]) {
      Command cmd{.type = Command::Type::kSwapOperator, .slot = slot};
      cmd.op = new Command::OperatorSwap{built->operator_input};
      rt_.PushFromNonRT(cmd);
    }
  }
  if (speed != e->speed.load() || fast != e->fast.load()) {
    rt_.PushFromNonRT(Command{.type = Command::Type::kSetSpeed, .slot = slot, .value = speed, .fast = fast});
    e->speed = speed;
    e->fast = fast;
  }
  if (req.recording) e->recording->Apply(req.recording->AppliedTo(e->recording->info().options), req.recording->clear);
  e->config = std::move(next);
  e->step_cost_ns = cost_ns;
  return ViewLocked(*e);
}

json Experiments::Control(const std::string& id, Command::Type type) {
  std::lock_guard lock(mu_);
  DrainReturnedLocked();
  auto e = GetLocked(id);
  RequireCommandRoomLocked(2);
  if (type == Command::Type::kStart && !e->running.load()) {
    const int worker = PlaceLocked(e.get(), e->step_cost_ns, e->slot->sample_time, e->speed.load(), e->fast.load(), true,
                                   "(body)");
    rt_.MoveFromNonRT(e->slot.get(), worker);
  }
  rt_.PushFromNonRT(Command{.type = type, .slot = e->slot.get()});
  if (type == Command::Type::kStart) e->running = true;
  if (type == Command::Type::kPause && e->running.exchange(false)) RebalanceLocked();
  if (type == Command::Type::kReset) e->recording->Clear();
  return ViewLocked(*e);
}

json Experiments::View(const std::string& id) {
  std::lock_guard lock(mu_);
  return ViewLocked(*GetLocked(id));
}

json Experiments::List() {
  std::lock_guard lock(mu_);
  json list = json::array();
  for (const auto& [id, e] : entries_) list.push_back(ViewLocked(*e));
  return list;
}

void Experiments::Remove(const std::string& id) {
  std::lock_guard lock(mu_);
  DrainReturnedLocked();
  auto e = GetLocked(id);
  RequireCommandRoomLocked(1);
  retiring_[e->slot.get()] = e->slot;
  rt_.PushFromNonRT(Command{.type = Command::Type::kRemove, .slot = e->slot.get()});
  for (auto& s : e->subs) {
    if (s->close) s->close();
  }
  e->subs.clear();
  entries_.erase(id);
  RebalanceLocked();
}

std::shared_ptr<Recording> Experiments::RecordingOf(const std::string& id) {
  std::lock_guard lock(mu_);
  return GetLocked(id)->recording;
}

std::optional<json> Experiments::ModelOf(const std::string& id) {
  std::lock_guard lock(mu_);
  return GetLocked(id)->model;
}

void Experiments::SetModel(const std::string& id, json model) {
  std::lock_guard lock(mu_);
  const auto it = entries_.find(id);
  if (it != entries_.end()) it->second->model = std::move(model);
}

bool Experiments::Exists(const std::string& id) {
  std::lock_guard lock(mu_);
  return entries_.count(id) > 0;
}

std::size_t Experiments::size() {
  std::lock_guard lock(mu_);
  return entries_.size();
}

bool Experiments::Subscribe(const std::string& id, const std::shared_ptr<Subscriber>& sub) {
  std::lock_guard lock(mu_);
  const auto it = entries_.find(id);
  if (it == entries_.end()) return false;
  it->second->subs.push_back(sub);
  return true;
}

void Experiments::Unsubscribe(const std::string& id, const Subscriber* sub) {
  std::lock_guard lock(mu_);
  const auto it = entries_.find(id);
  if (it == entries_.end()) return;
  auto& v = it->second->subs;
  v.erase(std::remove_if(v.begin(), v.end(), [sub](const auto& s) { return s.get() == sub; }), v.end());
}

bool Experiments::SetLiveForce(const std::string& id, double force) {
  std::lock_guard lock(mu_);
  const auto it = entries_.find(id);
  if (it == entries_.end() ||
      !rt_.PushFromNonRT(Command{.type = Command::Type::kSetLiveForce, .slot = it->second->slot.get(), .value = force})) {
    return false;
  }
  it->second->live_force_sent += 1;  // the publisher sends the frame that shows it early (publisher.h)
  return true;
}

std::vector<Experiments::Snapshot> Experiments::SnapshotAll() {
  std::lock_guard lock(mu_);
  std::vector<Snapshot> out;
  out.reserve(entries_.size());
  for (const auto& [id, e] : entries_) out.push_back({e, e->subs});
  return out;
}

void Experiments::DrainReturned() {
  std::lock_guard lock(mu_);
  DrainReturnedLocked();
}

void Experiments::DrainReturnedLocked() {
  Command c;
  while (rt_.PopReturnedFromNonRT(c)) {
    switch (c.type) {
      case Command::Type::kRemove: retiring_.erase(c.slot); break;
      case Command::Type::kSetEnvironment: delete c.environment; break;
      case Command::Type::kSwapOperator: delete c.op; break;
      case Command::Type::kReplaceExperiment: delete c.experiment; break;
      default: break;
    }
  }
}

void Experiments::CloseAllStreams() {
  std::lock_guard lock(mu_);
  for (auto& [id, e] : entries_) {
    for (auto& s : e->subs) {
      if (s->close) s->close();
    }
    e->subs.clear();
  }
}

json Experiments::ViewLocked(const ExperimentEntry& e) const {
  json v = ExperimentView(e);
  v["memory"] = MemoryBound(e.recording->info(), config_.realtime.ring_records,
                            static_cast<long long>(config_.limits.ws_queue_bytes), config_.limits.ws_frame_rows,
                            e.subs.size());
  return v;
}

}  // namespace haptics::server
