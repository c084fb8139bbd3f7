#include "status.h"

#include <sstream>

namespace haptics::server {

using nlohmann::json;

void ServerCounters::CountStatus(int status) {
  std::lock_guard lock(mu_);
  ++status_counts_[status];
}

std::map<int, long long> ServerCounters::statuses() const {
  std::lock_guard lock(mu_);
  return status_counts_;
}

json StatusJson(const ExperimentEntry& e) {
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
          {"worker", s.worker.load()},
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

json ExperimentView(const ExperimentEntry& e) {
  json v = StatusJson(e);
  v.erase("type");
  v.erase("experiment");
  v["id"] = e.id;
  v["config"] = e.config;
  long long frames = 0, rows = 0;
  for (const auto& s : e.subs) {
    frames += s->dropped_frames.load();
    rows += s->dropped_rows.load();
  }
  v["clients"] = e.subs.size();
  v["drops"] = {{"frames", frames}, {"rows", rows}};
  v["recording"] = e.recording->ToJson();
  v["model"] = e.model.has_value();
  const std::string base = "/api/v1/experiments/" + e.id;
  v["links"] = {{"self", base}, {"stream", base + "/stream"}, {"recording", base + "/recording.csv"}};
  return v;
}

json WorkersJson(const RtLoop& rt) {
  json list = json::array();
  for (std::size_t i = 0; i < rt.worker_count(); ++i) {
    const RtWorker& w = rt.worker(i);
    const LoopStats& ls = w.stats();
    list.push_back({{"worker", i},
                    {"experiments", ls.slots.load()},
                    {"ticks", ls.ticks.load()},
                    {"overruns", ls.overruns.load()},
                    {"max_lag_s", static_cast<double>(ls.max_lag_ns.load()) * 1e-9},
                    {"last_tick_work_s", static_cast<double>(ls.last_tick_work_ns.load()) * 1e-9},
                    {"max_tick_work_s", static_cast<double>(ls.max_tick_work_ns.load()) * 1e-9},
                    {"sched_fifo", w.sched_fifo_granted()}});
  }
  return list;
}

std::string MetricsText(const RtLoop& rt, const std::vector<Experiments::Snapshot>& experiments,
                        const ServerCounters& counters) {
  std::ostringstream m;
  const auto metric = [&m](const char* name, const char* type, const char* help) {
    m << "# HELP " << name << ' ' << help << "\n# TYPE " << name << ' ' << type << '\n';
  };
  const auto per_worker = [&](const char* name, const char* type, const char* help, auto get) {
    metric(name, type, help);
    for (std::size_t i = 0; i < rt.worker_count(); ++i) m << name << "{worker=\"" << i << "\"} " << get(rt.worker(i)) << '\n';
  };
  per_worker("haptics_loop_ticks_total", "counter", "Real-time worker ticks.",
             [](const RtWorker& w) { return w.stats().ticks.load(); });
  per_worker("haptics_loop_overruns_total", "counter", "Ticks whose deadline was missed beyond the catch-up bound.",
             [](const RtWorker& w) { return w.stats().overruns.load(); });
  per_worker("haptics_loop_max_lag_seconds", "gauge", "Worst wake-up lateness of the worker.",
             [](const RtWorker& w) { return static_cast<double>(w.stats().max_lag_ns.load()) * 1e-9; });
  per_worker("haptics_loop_tick_work_seconds_max", "gauge", "Longest tick of work.",
             [](const RtWorker& w) { return static_cast<double>(w.stats().max_tick_work_ns.load()) * 1e-9; });
  per_worker("haptics_loop_experiments", "gauge", "Experiments placed on the worker.",
             [](const RtWorker& w) { return w.stats().slots.load(); });
  per_worker("haptics_loop_sched_fifo", "gauge", "1 if the worker runs under SCHED_FIFO.",
             [](const RtWorker& w) { return w.sched_fifo_granted() ? 1 : 0; });
  metric("haptics_loop_memory_locked", "gauge", "1 if mlockall succeeded.");
  m << "haptics_loop_memory_locked " << (rt.memory_locked() ? 1 : 0) << '\n';

  struct Row {
    std::string id;
    const SlotStats* s;
    std::size_t clients;
    long long dropped_frames, dropped_rows, rows;
    double ratio;
  };
  std::vector<Row> rows;
  for (const auto& [e, subs] : experiments) {
    long long df = 0, dr = 0;
    for (const auto& s : subs) {
      df += s->dropped_frames.load();
      dr += s->dropped_rows.load();
    }
    const SlotStats& st = e->slot->stats;
    const double wall = static_cast<double>(st.running_wall_ns.load());
    rows.push_back({e->id, &st, subs.size(), df, dr, static_cast<long long>(e->recording->info().rows),
                    wall > 0 ? static_cast<double>(st.running_sim_ns.load()) / wall : 0.0});
  }
  const auto per = [&](const char* name, const char* type, const char* help, auto get) {
    metric(name, type, help);
    for (const auto& r : rows) m << name << "{experiment=\"" << r.id << "\"} " << get(r) << '\n';
  };
  per("haptics_experiment_steps_total", "counter", "Steps run.", [](const Row& r) { return r.s->steps.load(); });
  per("haptics_experiment_overruns_total", "counter", "Ticks whose owed steps exceeded the catch-up bound.",
      [](const Row& r) { return r.s->overruns.load(); });
  per("haptics_experiment_skipped_steps_total", "counter", "Steps skipped by overruns.",
      [](const Row& r) { return r.s->skipped_steps.load(); });
  per("haptics_experiment_ring_drops_total", "counter", "Records lost to a full telemetry ring.",
      [](const Row& r) { return r.s->ring_drops.load(); });
  per("haptics_experiment_max_lag_seconds", "gauge", "Largest backlog of owed simulated time.",
      [](const Row& r) { return r.s->max_lag_s.load(); });
  per("haptics_experiment_sim_wall_ratio", "gauge", "Simulated over wall time while running.",
      [](const Row& r) { return r.ratio; });
  per("haptics_experiment_recent_sim_wall_ratio", "gauge", "Simulated over wall time, last second.",
      [](const Row& r) { return r.s->recent_ratio.load(); });
  metric("haptics_experiment_step_seconds", "summary", "Step compute time.");
  for (const auto& r : rows) {
    const auto q = [&](const char* quantile, double ns) {
      m << "haptics_experiment_step_seconds{experiment=\"" << r.id << "\",quantile=\"" << quantile << "\"} " << ns * 1e-9
        << '\n';
    };
    q("0.5", r.s->step_ns.Quantile(0.5));
    q("0.99", r.s->step_ns.Quantile(0.99));
    q("1", static_cast<double>(r.s->step_ns.max()));
  }
  per("haptics_experiment_clients", "gauge", "WebSocket clients.", [](const Row& r) { return r.clients; });
  per("haptics_ws_dropped_frames_total", "counter", "Telemetry frames dropped for slow clients.",
      [](const Row& r) { return r.dropped_frames; });
  per("haptics_ws_dropped_rows_total", "counter", "Telemetry rows dropped for slow clients.",
      [](const Row& r) { return r.dropped_rows; });
  per("haptics_recording_rows", "gauge", "Rows in the recording.", [](const Row& r) { return r.rows; });
  metric("haptics_experiments", "gauge", "Experiments that exist.");
  m << "haptics_experiments " << experiments.size() << '\n';
  metric("haptics_ws_clients", "gauge", "Open WebSocket streams.");
  m << "haptics_ws_clients " << counters.ws_clients.load() << '\n';
  metric("haptics_http_connections", "gauge", "Open connections.");
  m << "haptics_http_connections " << counters.connections.load() << '\n';
  metric("haptics_http_requests_total", "counter", "HTTP responses by status.");
  for (const auto& [code, n] : counters.statuses()) m << "haptics_http_requests_total{status=\"" << code << "\"} " << n << '\n';
  return m.str();
}

}  // namespace haptics::server
