// Placement of experiments on the real-time workers and admission control
// (experiments.h): the least loaded worker by measured need, moves that pay.
#include <cmath>
#include <cstdio>

#include "experiments.h"
#include "problem.h"

namespace haptics::server {

namespace {

std::string Fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

}  // namespace

std::size_t ChooseWorker(const std::vector<WorkerLoad>& loads, double need, int current, double cap) {
  std::size_t best = 0;
  for (std::size_t i = 1; i < loads.size(); ++i) {
    const WorkerLoad &a = loads[i], &b = loads[best];
    if (a.need < b.need || (a.need == b.need && a.experiments < b.experiments)) best = i;
  }
  if (current < 0 || static_cast<std::size_t>(current) >= loads.size()) return best;
  const auto here = static_cast<std::size_t>(current);
  const bool fits = cap <= 0 || loads[here].need + need <= cap;
  return fits && loads[here].need - loads[best].need <= need ? here : best;
}

int RebalanceCandidate(const std::vector<double>& needs, double gap) {
  // Moving x changes the gap to |gap - 2x|: it narrows when 0 < x < gap; best near gap / 2.
  int best = -1;
  double best_gap = gap;
  for (std::size_t i = 0; i < needs.size(); ++i) {
    const double after = std::abs(gap - 2 * needs[i]);
    if (needs[i] > 0 && after < best_gap) best = static_cast<int>(i), best_gap = after;
  }
  return best;
}

namespace {

// Loop time per wall second an experiment needs while it runs paced [s/s].
double Need(double cost_ns, double sample_time, double speed, bool fast) {
  return fast ? 0.0 : speed / sample_time * cost_ns * 1e-9;
}

double NeedOf(const ExperimentEntry& e) {
  return e.running.load() ? Need(e.step_cost_ns, e.slot->sample_time, e.speed.load(), e.fast.load()) : 0.0;
}

}  // namespace

std::vector<WorkerLoad> Experiments::WorkerLoadsLocked(const ExperimentEntry* self) const {
  std::vector<WorkerLoad> loads(rt_.worker_count());
  for (const auto& [id, e] : entries_) {
    const int w = e->slot->worker.load();
    if (e.get() == self || w < 0 || static_cast<std::size_t>(w) >= loads.size()) continue;
    loads[static_cast<std::size_t>(w)].need += NeedOf(*e);
    loads[static_cast<std::size_t>(w)].experiments += 1;
  }
  return loads;
}

int Experiments::PlaceLocked(const ExperimentEntry* self, double cost_ns, double sample_time, double speed, bool fast,
                             bool admit, const std::string& field) {
  const double cap = config_.realtime.max_load;
  const double need = Need(cost_ns, sample_time, speed, fast);
  const std::vector<WorkerLoad> loads = WorkerLoadsLocked(self);
  const int current = self ? self->slot->worker.load() : -1;
  const std::size_t w = ChooseWorker(loads, need, current, cap);
  if (!admit || cap <= 0 || fast) return static_cast<int>(w);  // fast experiments take only what is left of a tick
  const double rate = speed / sample_time;  // steps per wall second
  const std::string what = "it needs " + Fmt(rate) + " steps/s at " + Fmt(cost_ns * 1e-3) + " µs each = " + Fmt(need) +
                           " s of a real-time worker per second";
  if (need > cap) {
    throw HttpError(422, "too-costly",
                    what + "; a worker gives experiments at most " + Fmt(cap) +
                        " s/s: lower the speed or the sub-steps, or raise sample_time",
                    field);
  }
  if (loads[w].need + need > cap) {
    throw HttpError(409, "loop-full",
                    what + ", and the running experiments already need " + Fmt(loads[w].need) + " of the " + Fmt(cap) +
                        " s/s of the least busy of the " + std::to_string(loads.size()) +
                        " workers: pause or delete one, or lower a speed",
                    field);
  }
  return static_cast<int>(w);
}

void Experiments::RebalanceLocked() {
  const std::vector<WorkerLoad> loads = WorkerLoadsLocked(nullptr);
  if (loads.size() < 2) return;
  std::size_t hi = 0, lo = 0;
  for (std::size_t i = 1; i < loads.size(); ++i) {
    if (loads[i].need > loads[hi].need) hi = i;
    if (loads[i].need < loads[lo].need) lo = i;
  }
  std::vector<ExperimentEntry*> on_hi;
  std::vector<double> needs;
  for (const auto& [id, e] : entries_) {
    if (e->slot->worker.load() != static_cast<int>(hi)) continue;
    on_hi.push_back(e.get());
    needs.push_back(NeedOf(*e));
  }
  const int k = RebalanceCandidate(needs, loads[hi].need - loads[lo].need);
  if (k >= 0) rt_.MoveFromNonRT(on_hi[static_cast<std::size_t>(k)]->slot.get(), static_cast<int>(lo));
}

}  // namespace haptics::server
