#include "publisher.h"

#include <pthread.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include "status.h"

namespace haptics::server {

long long PublishGrid(const std::vector<double>& steps, long long max_every) {
  long long g = 0;  // gcd(0, n) = n
  for (const double m : steps) {
    const long long whole = std::llround(m);
    g = std::gcd(g, whole >= 1 && std::abs(m - static_cast<double>(whole)) <= 1e-9 * m ? whole : 1LL);
  }
  max_every = std::max(1LL, max_every);
  if (g == 0) return max_every;
  for (long long d = std::min(g, max_every); d > 1; --d) {
    if (g % d == 0) return d;
  }
  return 1;
}

void Publisher::Start() {
  writer_.Start();
  thread_ = std::thread([this] {
    pthread_setname_np(pthread_self(), "haptics-pub");
    while (!stop_.load()) {
      PublishOnce(MonotonicNs());
      experiments_.DrainReturned();
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  });
}

void Publisher::Stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

void Publisher::PublishOnce(std::int64_t now) {
  auto snapshot = experiments_.SnapshotAll();
  // In id order (SnapshotAll's), so that each pass's "is it still there" checks are
  // binary searches: a linear find per experiment was N² string comparisons a pass
  // (65 000 at N = 256).
  std::vector<std::string> ids;
  for (const auto& s : snapshot) ids.push_back(s.entry->id);
  const auto gone = [&](const std::string& id) { return !std::binary_search(ids.begin(), ids.end(), id); };
  foxglove_.SyncExperiments(ids);  // channels follow the experiments
  for (auto it = foxglove_status_ns_.begin(); it != foxglove_status_ns_.end();) {
    it = gone(it->first) ? foxglove_status_ns_.erase(it) : std::next(it);
  }
  foxglove_flush_now_ = false;
  for (auto it = files_.begin(); it != files_.end();) {  // a removed experiment's file is closed (and kept)
    it = gone(it->first) ? files_.erase(it) : std::next(it);
  }
  for (auto& [e, subs] : snapshot) Publish(*e, subs, now);
  foxglove_.Flush(now, foxglove_flush_now_);
}

void Publisher::CloseFiles() {
  files_.clear();
  writer_.Stop();
}

void Publisher::Publish(ExperimentEntry& e, std::vector<std::shared_ptr<Subscriber>>& subs, std::int64_t now) {
  Slot& slot = *e.slot;
  const double T = slot.sample_time;
  // 0. The grid the worker publishes on from now: what the consumers take, no more.
  grid_steps_.clear();
  for (const auto& s : subs) grid_steps_.push_back(1.0 / (s->sample_hz.load(std::memory_order_relaxed) * T));
  if (const long long every = e.recording->GridSteps(T); every > 0) grid_steps_.push_back(static_cast<double>(every));
  rates_.clear();
  foxglove_.SampleRates(e.id, rates_);
  for (const double hz : rates_) grid_steps_.push_back(1.0 / (hz * T));
  slot.publish_every.store(PublishGrid(grid_steps_, std::llround(kMaxPublishGapS / T)), std::memory_order_relaxed);

  FileState* file = nullptr;
  if (!config_.recording.dir.empty()) {
    FileState& f = files_[e.id];
    if (!f.sink) {
      f.sink = writer_.Open(std::filesystem::path(config_.recording.dir) / (e.id + ".rec"), e.recording);
      f.generation = e.recording->generation();
      // The rows live in the file from now on (no copy in memory), unless it did not
      // open: then in memory, as without files (its status shows the error).
      if (f.sink->opened()) e.recording->KeepRowsIn(f.sink);
    }
    file = &f;
  }
  on_grid_.clear();
  // The rows of one run so far go to the file (the writer thread's); a new run (reset,
  // clear) restarts it.
  const auto to_file = [&] {
    if (!file) return;
    const long long generation = e.recording->generation();
    const bool restart = file->generation != generation;
    file->generation = generation;
    if (restart || !on_grid_.empty()) file->sink->Hand(on_grid_, generation, now);
    on_grid_.clear();
  };
  // 1. Drain the ring (lock-free) and record, holding the recording's lock only to append.
  batch_.clear();
  RtRecord r;
  while (slot.ring.pop(r)) {
    if (r.r.t < e.publisher_last_t) {  // a reset: a new run begins
      if (!batch_.empty()) {
        records_.clear();
        for (const auto& b : batch_) records_.push_back(b.r);
        e.recording->AppendFromPublisher(records_, T, &on_grid_);
        to_file();
        batch_.clear();
      }
      e.recording->Clear();
      for (auto& s : subs) s->next_sample_t = 0;
    }
    e.publisher_last_t = r.r.t;
    batch_.push_back(r);
  }
  records_.clear();
  for (const auto& b : batch_) records_.push_back(b.r);
  e.recording->AppendFromPublisher(records_, T, &on_grid_);
  to_file();

  // 2. Foxglove clients (foxglove_hub.h): messageData per subscription, status once per status period;
  //    the batches go out at once when these records show new live input.
  foxglove_.Publish(e.id, records_, T, now);
  const LiveInput live = LiveInputOf(e);
  if (LiveInputTiming(live, e.publisher_live_seen, !batch_.empty(), batch_.empty() ? 0 : batch_.back().mono_ns) ==
      LiveTiming::kNow) {
    e.publisher_live_seen = live.sent;
    foxglove_flush_now_ = true;
  }
  std::int64_t& next_status = foxglove_status_ns_[e.id];
  if (now >= next_status) {
    next_status = now + static_cast<std::int64_t>(1e9 / config_.telemetry.status_hz);
    if (foxglove_.clients() > 0) foxglove_.PublishStatus(e.id, StatusJson(e), slot.sim_time.load());
  }

  // 3. Per client: decimate and format, no lock held.
  for (auto& s : subs) {
    const double rows_per_s = s->rows_per_s;
    if (now - s->budget_ns >= 0) {  // refill the wall-clock row budget, at most one second's worth
      s->row_budget = std::min(rows_per_s, s->row_budget + rows_per_s * static_cast<double>(now - s->budget_ns) * 1e-9);
      s->budget_ns = now;
    }
    const double dt = 1.0 / s->sample_hz.load(std::memory_order_relaxed);
    for (const RtRecord& rec : batch_) {
      const double t = rec.r.t;
      if (t + 0.5 * T < s->next_sample_t) continue;
      s->next_sample_t += dt;
      if (s->next_sample_t < t || s->next_sample_t > t + 2 * dt) s->next_sample_t = t + dt;
      if (s->row_budget < 1) {
        s->dropped_rows += 1;
        continue;
      }
      s->row_budget -= 1;
      s->frame.Add(rec.r, rec.mono_ns);
      if (s->frame.rows() >= s->frame_rows) s->next_frame_ns = now;  // full: send at once
    }
  }

  // 4. Frames and status.
  const double status_period = 1e9 / config_.telemetry.status_hz;
  for (auto& s : subs) {
    // Live input: a frame that shows it goes out at once; one that does not yet is held.
    if (s->live_shown < 0) s->live_shown = live.sent;
    const LiveTiming timing = LiveInputTiming(live, s->live_shown, s->frame.rows() > 0, s->frame.last_ns());
    if (timing == LiveTiming::kNow) s->next_frame_ns = now, s->live_shown = live.sent;
    const bool held = timing == LiveTiming::kHold && s->frame.rows() < s->frame_rows && now - s->next_frame_ns < kLiveHoldNs;
    if (!held && now >= s->next_frame_ns && s->frame.rows() > 0) {
      const double period = 1e9 / s->frame_hz.load(std::memory_order_relaxed);
      s->next_frame_ns += static_cast<std::int64_t>(period);
      if (s->next_frame_ns < now) s->next_frame_ns = now + static_cast<std::int64_t>(period);
      const int rows = s->frame.rows();
      s->Post(std::make_shared<const std::string>(s->frame.Take(e.id, s->seq++)), true, rows);
    }
    if (now >= s->next_status_ns) {
      s->next_status_ns = now + static_cast<std::int64_t>(status_period);
      nlohmann::json st = StatusJson(e);
      st["drops"] = {{"frames", s->dropped_frames.load()}, {"rows", s->dropped_rows.load()}};
      s->Post(std::make_shared<const std::string>(st.dump()), false, 0);
    }
  }
}

}  // namespace haptics::server
