#include "rt_loop.h"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>
#include <time.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>

namespace haptics::server {
namespace {

template <class T>
void AddRelaxed(std::atomic<T>& a, T v) noexcept {
  a.store(a.load(std::memory_order_relaxed) + v, std::memory_order_relaxed);
}
template <class T>
void MaxRelaxed(std::atomic<T>& a, T v) noexcept {
  if (v > a.load(std::memory_order_relaxed)) a.store(v, std::memory_order_relaxed);
}

timespec ToTimespec(std::int64_t ns) {
  timespec ts;
  ts.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  return ts;
}

}  // namespace

std::int64_t MonotonicNs() noexcept {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void StepTimeHistogram::AddFromRT(std::int64_t ns) noexcept {
  const auto v = static_cast<std::uint64_t>(std::max<std::int64_t>(ns, 1));
  const int msb = 63 - std::countl_zero(v);
  const int sub = msb >= 2 ? static_cast<int>((v >> (msb - 2)) & 3) : 0;
  const int b = std::min(kBuckets - 1, msb * 4 + sub);
  AddRelaxed<std::uint64_t>(buckets_[static_cast<std::size_t>(b)], 1);
  MaxRelaxed<std::int64_t>(max_, ns);
}

double StepTimeHistogram::Quantile(double q) const {
  std::uint64_t total = 0;
  for (const auto& b : buckets_) total += b.load(std::memory_order_relaxed);
  if (total == 0) return 0;
  const auto rank = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(total)));
  std::uint64_t seen = 0;
  for (int i = 0; i < kBuckets; ++i) {
    seen += buckets_[static_cast<std::size_t>(i)].load(std::memory_order_relaxed);
    if (seen >= std::max<std::uint64_t>(rank, 1)) {
      const int msb = i / 4, sub = i % 4;
      // Upper edge of the bucket: (4 + sub + 1) / 4 · 2^msb.
      return std::ldexp((4.0 + sub + 1.0) / 4.0, msb);
    }
  }
  return static_cast<double>(max());
}

void StepTimeHistogram::Clear() {
  for (auto& b : buckets_) b.store(0);
  max_.store(0);
}

RtWorker::RtWorker(const RtOptions& options, int index)
    : options_(options),
      index_(index),
      commands_(options.command_queue),
      returned_(options.command_queue + options.max_slots),
      slots_(new Slot*[options.max_slots]()) {}

RtWorker::~RtWorker() { Stop(); }

void RtWorker::Start() {
  thread_ = std::thread([this] {
    // Setup, before the loop: the only place this thread may fail or allocate. No
    // core affinity: the kernel's real-time balancer moves a worker to a free core when
    // another real-time thread holds its own (pinning would make it wait).
    if (options_.sched_fifo) {
      sched_param sp{};
      sp.sched_priority = options_.priority;
      fifo_ok_ = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
    }
    char name[16];
    std::snprintf(name, sizeof name, "haptics-rt%d", index_);
    pthread_setname_np(pthread_self(), name);
    ready_.store(true, std::memory_order_release);
    RunFromRT();
  });
  while (!ready_.load(std::memory_order_acquire)) std::this_thread::yield();
}

void RtWorker::Stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

void RtWorker::ApplyFromRT(Command& c) noexcept {
  Slot* s = c.slot;
  using T = Command::Type;
  switch (c.type) {
    case T::kAdd:
      if (slot_count_ < options_.max_slots) slots_[slot_count_++] = s;
      s->rt_last_ns = MonotonicNs();
      s->rt_window_start_ns = s->rt_last_ns;
      break;
    case T::kAttach:
      // The pacing state came with the slot: the steps owed since its last accounting
      // on the old worker are run here.
      if (slot_count_ < options_.max_slots) slots_[slot_count_++] = s;
      break;
    case T::kRemove:
    case T::kDetach:
      for (std::size_t i = 0; i < slot_count_; ++i) {
        if (slots_[i] == s) {
          slots_[i] = slots_[--slot_count_];
          break;
        }
      }
      returned_.push(c);
      break;
    case T::kInjectStall: {
      const timespec ts = ToTimespec(static_cast<std::int64_t>(c.value * 1e9));
      while (clock_nanosleep(CLOCK_MONOTONIC, 0, &ts, nullptr) == EINTR) {
      }
      break;
    }
    case T::kStart:
      if (!s->rt_running) {
        s->rt_running = true;
        s->rt_due = 0;
        s->rt_last_ns = MonotonicNs();
        s->rt_window_start_ns = s->rt_last_ns;
        s->rt_window_steps = 0;
      }
      s->running.store(true, std::memory_order_relaxed);
      break;
    case T::kPause:
      s->rt_running = false;
      s->running.store(false, std::memory_order_relaxed);
      break;
    case T::kReset:
      s->exp->Reset();
      s->rt_due = 0;
      s->sim_time.store(0, std::memory_order_relaxed);
      s->fault.store(false, std::memory_order_relaxed);
      AddRelaxed<long long>(s->reset_count, 1);
      break;
    case T::kSetSpeed:
      s->rt_speed = c.value;
      s->rt_fast = c.fast;
      break;
    case T::kSetLiveForce:
      s->exp->SetLiveForce(c.value);
      s->live_force_applied_ns.store(MonotonicNs(), std::memory_order_relaxed);
      s->live_force_applied.fetch_add(1, std::memory_order_release);
      break;
    case T::kSetEnvironment:
      // Shared-pointer copies only (atomic counts, no allocation): the holder keeps the
      // previous environment alive, so its last release happens on the control side.
      c.environment->previous = s->exp->config().environment;
      s->exp->SetEnvironment(c.environment->next);
      returned_.push(c);
      break;
    case T::kSwapOperator:
      s->exp->SwapOperator(c.op->params);
      returned_.push(c);
      break;
    case T::kReplaceExperiment:
      std::swap(s->exp, c.experiment);
      s->rt_due = 0;
      s->sim_time.store(0, std::memory_order_relaxed);
      s->fault.store(false, std::memory_order_relaxed);
      AddRelaxed<long long>(s->reset_count, 1);
      returned_.push(c);
      break;
  }
}

void RtWorker::StepSlotFromRT(Slot& s, std::int64_t now, std::int64_t budget_end) noexcept {
  SlotStats& st = s.stats;
  const double T = s.exp->config().sample_time;
  const std::int64_t elapsed = now - s.rt_last_ns;
  s.rt_last_ns = now;
  long long steps;
  if (s.rt_fast) {
    steps = -1;  // until the budget is spent
  } else {
    s.rt_due += static_cast<double>(elapsed) * 1e-9 * s.rt_speed / T;
    const double bound = std::max(1.0, std::ceil(static_cast<double>(options_.catchup_ticks * options_.tick_ns) *
                                                 1e-9 * s.rt_speed / T));
    MaxRelaxed(st.max_lag_s, s.rt_due * T);
    if (s.rt_due > bound) {
      AddRelaxed<long long>(st.overruns, 1);
      AddRelaxed<long long>(st.skipped_steps, static_cast<long long>(s.rt_due - bound));
      s.rt_due = bound;
    }
    steps = static_cast<long long>(s.rt_due);
    s.rt_due -= static_cast<double>(steps);
  }
  std::int64_t t0 = now;
  long long done = 0;
  const long long every = std::max(1LL, s.publish_every.load(std::memory_order_relaxed));
  while (!s.exp->faulted() && t0 < budget_end && (steps < 0 || done < steps)) {
    const TelemetryRecord& r = s.exp->Step();
    if (s.exp->faulted()) break;  // the step was discarded; nothing to publish
    const std::int64_t t1 = MonotonicNs();
    st.step_ns.AddFromRT(t1 - t0);
    // The record is step n's (r.t = n·T); the state has counted it (step = n + 1).
    if ((s.exp->state().step - 1) % every == 0 && !s.ring.push(RtRecord{r, t1})) {
      AddRelaxed<long long>(st.ring_drops, 1);
    }
    t0 = t1;
    ++done;
  }
  if (steps > done) s.rt_due += static_cast<double>(steps - done);  // out of budget: still owed
  AddRelaxed<long long>(st.steps, done);
  AddRelaxed<std::int64_t>(st.running_wall_ns, elapsed);
  AddRelaxed<std::int64_t>(st.running_sim_ns, static_cast<std::int64_t>(static_cast<double>(done) * T * 1e9));
  s.sim_time.store(s.exp->time(), std::memory_order_relaxed);
  s.fault.store(s.exp->faulted(), std::memory_order_relaxed);
  // Sim/wall ratio over a window of about one second.
  s.rt_window_steps += done;
  const std::int64_t window = now - s.rt_window_start_ns;
  if (window >= 1'000'000'000) {
    st.recent_ratio.store(static_cast<double>(s.rt_window_steps) * T / (static_cast<double>(window) * 1e-9),
                          std::memory_order_relaxed);
    s.rt_window_steps = 0;
    s.rt_window_start_ns = now;
  }
}

void RtWorker::RunFromRT() {
  const std::int64_t tick = options_.tick_ns;
  std::int64_t deadline = MonotonicNs();
  while (!stop_.load(std::memory_order_relaxed)) {
    const std::int64_t start = MonotonicNs();
    MaxRelaxed<std::int64_t>(stats_.max_lag_ns, start - deadline);
    // 1. Commands, at a step boundary; only while the return queue has room.
    Command c;
    for (int i = 0; i < 256 && returned_.write_available() > 0 && commands_.pop(c); ++i) ApplyFromRT(c);
    stats_.slots.store(static_cast<int>(slot_count_), std::memory_order_relaxed);
    // 2. Steps owed by each running experiment, within the tick's budget: paced ones
    //    each get a fair share of what is left; fast ones share what remains after them.
    const std::int64_t budget_end = start + static_cast<std::int64_t>(options_.tick_budget * static_cast<double>(tick));
    std::size_t paced = 0, fast = 0;
    for (std::size_t i = 0; i < slot_count_; ++i) {
      paced += slots_[i]->rt_running && !slots_[i]->rt_fast;
      fast += slots_[i]->rt_running && slots_[i]->rt_fast;
    }
    for (int pass = 0; pass < 2; ++pass) {
      std::size_t left = pass == 0 ? paced : fast;
      for (std::size_t k = 0; k < slot_count_ && left > 0; ++k) {
        Slot& s = *slots_[(rotation_ + k) % slot_count_];
        if (!s.rt_running || s.rt_fast != (pass == 1)) continue;
        const std::int64_t now = MonotonicNs();
        std::int64_t share = (budget_end - now) / static_cast<std::int64_t>(left--);
        if (pass == 1) {
          share = std::min<std::int64_t>(
              share, static_cast<std::int64_t>(options_.fast_budget * static_cast<double>(tick) / static_cast<double>(fast)));
        }
        StepSlotFromRT(s, now, now + std::max<std::int64_t>(share, 0));
      }
    }
    if (slot_count_ > 0) rotation_ = (rotation_ + 1) % slot_count_;
    // 3. Next absolute deadline; if we are too far behind, skip ahead and count it.
    const std::int64_t end = MonotonicNs();
    stats_.last_tick_work_ns.store(end - start, std::memory_order_relaxed);
    MaxRelaxed<std::int64_t>(stats_.max_tick_work_ns, end - start);
    AddRelaxed<long long>(stats_.ticks, 1);
    deadline += tick;
    if (end - deadline > options_.catchup_ticks * tick) {
      AddRelaxed<long long>(stats_.overruns, 1);
      deadline = end;
    }
    const timespec ts = ToTimespec(deadline);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
  }
}

}  // namespace haptics::server

namespace haptics::server {

RtLoop::RtLoop(const RtOptions& options) : options_(options) {
  const int cores = static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
  const int n = options_.workers > 0 ? options_.workers : cores;
  options_.workers = n;
  for (int i = 0; i < n; ++i) workers_.push_back(std::make_unique<RtWorker>(options_, i));
}

RtLoop::~RtLoop() { Stop(); }

void RtLoop::Start() {
  // Once for the process, before any worker runs (mlockall holds the address space's
  // lock while it faults everything in: a worker already running would stall behind it).
  // MCL_FUTURE under a small RLIMIT_MEMLOCK would make later allocations fail, so lock
  // memory only where the limit allows it (root, CAP_IPC_LOCK, raised limit).
  rlimit lim{};
  const bool roomy = getrlimit(RLIMIT_MEMLOCK, &lim) == 0 &&
                     (lim.rlim_cur == RLIM_INFINITY || lim.rlim_cur >= (rlim_t{1} << 30));
  if (options_.lock_memory && !mlock_ok_ && (roomy || geteuid() == 0)) mlock_ok_ = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
  if (options_.keep_cpus_awake && wakers_.empty()) StartWakers();
  for (auto& w : workers_) w->Start();
}

void RtLoop::StartWakers() {
  // A SCHED_IDLE thread runs only when no other thread wants its core, and gives the
  // core up at once, so it costs the others nothing but keeps the core from halting.
  // Pinned and demoted from here, through its handle, so that the count is known when
  // Start returns; all cores or none, since a spinner left at normal priority would take
  // its core from the server's own threads.
  const int cores = static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
  wakers_stop_.store(false);
  bool ok = true;
  for (int core = 0; core < cores && ok; ++core) {
    std::thread& t = wakers_.emplace_back([this] {
      while (!wakers_stop_.load(std::memory_order_relaxed)) __builtin_ia32_pause();
    });
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(core, &set);
    const sched_param sp{};
    char name[16];
    std::snprintf(name, sizeof name, "haptics-awake%u", static_cast<unsigned>(core) % 100U);  // names: 15 characters
    pthread_setname_np(t.native_handle(), name);
    ok = pthread_setaffinity_np(t.native_handle(), sizeof set, &set) == 0 &&
         pthread_setschedparam(t.native_handle(), SCHED_IDLE, &sp) == 0;
  }
  if (!ok) StopWakers();
  awake_count_.store(static_cast<int>(wakers_.size()));
}

void RtLoop::StopWakers() {
  wakers_stop_.store(true);
  for (auto& t : wakers_) t.join();
  wakers_.clear();
  awake_count_.store(0);
}

void RtLoop::Stop() {
  for (auto& w : workers_) w->Stop();
  StopWakers();
}

bool RtLoop::PushFromNonRT(const Command& c) {
  const auto it = moves_.find(c.slot);
  if (it != moves_.end()) {
    it->second.waiting.push_back(c);
    return true;
  }
  const int w = c.slot->worker.load(std::memory_order_relaxed);
  return w >= 0 && w < static_cast<int>(workers_.size()) && workers_[static_cast<std::size_t>(w)]->PushFromNonRT(c);
}

void RtLoop::MoveFromNonRT(Slot* slot, int to) {
  to = std::clamp(to, 0, static_cast<int>(workers_.size()) - 1);
  const auto it = moves_.find(slot);
  if (it != moves_.end()) {  // already on its way: follow the latest choice, unless it is arriving
    if (it->second.phase != Move::Phase::kAttached) {
      it->second.to = to;
      slot->worker.store(to, std::memory_order_relaxed);
    }
    return;
  }
  const int from = slot->worker.load(std::memory_order_relaxed);
  if (from == to) return;
  if (!workers_[static_cast<std::size_t>(from)]->PushFromNonRT(Command{.type = Command::Type::kDetach, .slot = slot})) {
    return;  // the old worker's queue is full: it stays where it is
  }
  Move m;
  m.to = to;
  moves_[slot] = std::move(m);
  slot->worker.store(to, std::memory_order_relaxed);
}

// After the old worker has let go: attach on the new one, then what waited, in order
// (as far as the new worker's queue takes them; the rest on the next call).
void RtLoop::FlushMoveFromNonRT(Slot* slot, Move& m) {
  RtWorker& to = *workers_[static_cast<std::size_t>(m.to)];
  if (m.phase == Move::Phase::kDetached) {
    if (!to.PushFromNonRT(Command{.type = Command::Type::kAttach, .slot = slot})) return;
    m.phase = Move::Phase::kAttached;
  }
  std::size_t sent = 0;
  while (sent < m.waiting.size() && to.PushFromNonRT(m.waiting[sent])) ++sent;
  m.waiting.erase(m.waiting.begin(), m.waiting.begin() + static_cast<std::ptrdiff_t>(sent));
}

std::size_t RtLoop::CommandRoomFromNonRT() const {
  std::size_t room = SIZE_MAX;
  for (const auto& w : workers_) room = std::min(room, w->CommandRoomFromNonRT());
  return room;
}

bool RtLoop::PopReturnedFromNonRT(Command& c) {
  const auto done = [](const Move& m) { return m.phase == Move::Phase::kAttached && m.waiting.empty(); };
  for (auto it = moves_.begin(); it != moves_.end();) {  // moves the new worker's full queue held up
    if (it->second.phase != Move::Phase::kDetaching) FlushMoveFromNonRT(it->first, it->second);
    it = done(it->second) ? moves_.erase(it) : std::next(it);
  }
  for (auto& w : workers_) {
    while (w->PopReturnedFromNonRT(c)) {
      if (c.type != Command::Type::kDetach) return true;
      const auto it = moves_.find(c.slot);
      if (it == moves_.end()) continue;
      it->second.phase = Move::Phase::kDetached;
      FlushMoveFromNonRT(c.slot, it->second);
      if (done(it->second)) moves_.erase(it);
    }
  }
  return false;
}

bool RtLoop::sched_fifo_granted() const {
  return std::all_of(workers_.begin(), workers_.end(), [](const auto& w) { return w->sched_fifo_granted(); });
}

bool RtLoop::memory_locked() const { return mlock_ok_; }

}  // namespace haptics::server
