// The real-time workers: each one thread that steps the experiments placed on it.
//
// Workers: `RtOptions::workers` threads (default: one per core), each with its own
// command queue, return queue, slot array and statistics. An experiment (a Slot) lives
// on one worker at a time; the control side chooses which (placement, experiments.h)
// and may move it (MoveFromNonRT): the old worker detaches it at a step boundary and
// hands it back, then the new one attaches it, with its pacing state, so the steps owed
// meanwhile are caught up and nothing is skipped. No worker waits for another: a
// command or a move touches only the queues of the workers concerned.
//
// Pacing, per worker: ticks at absolute deadlines on CLOCK_MONOTONIC (clock_nanosleep
// with TIMER_ABSTIME), next = previous + tick. At each tick every running experiment
// is owed  wall_elapsed · speed / T  steps; it runs them, up to a catch-up bound of
// `catchup_ticks` ticks' worth (default 20 ms, so a host stall of 10 ms plus a late
// tick is caught up in full). Anything beyond the bound is skipped (simulated time
// falls behind the wall clock) and counted as an overrun: the statistics say so,
// the loop never silently stretches time. If a worker is late by more than the
// bound, its deadline skips ahead to now and a loop overrun is counted.
//
// Time budget, per worker: all stepping in a tick ends by tick_budget · tick. Each
// paced experiment gets a fair share of what is left (the budget left over the
// experiments left, in an order that rotates every tick), so an experiment that costs
// more than its share falls behind alone (its steps stay owed, then are skipped and
// counted) and never slows the others. Admission control (experiments.h) keeps the sum
// of what the experiments of each worker need below the budget in the first place.
//
// Threads (ros2_control naming): methods ending in FromRT are called only by a worker
// thread; methods ending in FromNonRT only by control threads, serialized by the
// caller (one logical producer). A worker never allocates, locks, logs, parses JSON or
// blocks (except clock_nanosleep between ticks).
//
// Ownership: control threads build every object (Slot, Experiment, environment,
// operator) and hand raw pointers over through a command queue; the worker hands
// replaced objects back through its return queue, and control threads destroy them.
// So no destructor ever runs on a worker thread.
#pragma once

#include <array>
#include <atomic>
#include <boost/lockfree/spsc_queue.hpp>
#include <cstdint>
#include <memory>
#include <thread>
#include <unordered_map>
#include <vector>

#include "haptics/experiment.h"
#include "haptics/huge_pages.h"

namespace haptics::server {

//! CLOCK_MONOTONIC in nanoseconds.
std::int64_t MonotonicNs() noexcept;

//! One telemetry record as it leaves the real-time thread.
struct RtRecord {
  TelemetryRecord r;
  std::int64_t mono_ns = 0;  //!< CLOCK_MONOTONIC when the step ran [ns]
};

//! Histogram of step compute times: 4 buckets per octave (≈19 % resolution).
//! Single writer (the real-time thread), any number of readers.
class StepTimeHistogram {
 public:
  static constexpr int kBuckets = 4 * 40;
  void AddFromRT(std::int64_t ns) noexcept;
  //! Quantile q in [0, 1] [ns] (bucket upper edge), 0 when empty.
  double Quantile(double q) const;
  std::int64_t max() const { return max_.load(std::memory_order_relaxed); }
  void Clear();  //!< only while the experiment is not in the loop

 private:
  std::array<std::atomic<std::uint64_t>, kBuckets> buckets_{};
  std::atomic<std::int64_t> max_{0};
};

//! Per-experiment loop statistics: written by the real-time thread, read by anyone.
struct SlotStats {
  std::atomic<long long> steps{0};            //!< steps since creation
  std::atomic<long long> overruns{0};         //!< ticks whose owed steps exceeded the catch-up bound
  std::atomic<long long> skipped_steps{0};    //!< steps never run because of overruns
  std::atomic<long long> ring_drops{0};       //!< records lost because the telemetry ring was full
  std::atomic<double> max_lag_s{0};           //!< largest backlog of owed steps seen [s of sim time]
  std::atomic<std::int64_t> running_wall_ns{0};  //!< wall time spent running [ns]
  std::atomic<std::int64_t> running_sim_ns{0};   //!< simulated time advanced while running [ns]
  std::atomic<double> recent_ratio{0};        //!< sim/wall over the last second of running
  StepTimeHistogram step_ns;
};

//! An experiment in the loop. Built by control threads; fields marked RT are touched
//! only by the real-time thread once the slot has been added.
struct Slot {
  Slot(std::unique_ptr<Experiment> experiment, std::size_t ring_records)
      : exp(experiment.release()), sample_time(exp->config().sample_time), ring(ring_records) {}
  ~Slot() { delete exp; }
  Slot(const Slot&) = delete;
  Slot& operator=(const Slot&) = delete;

  Experiment* exp;  //!< owned; swapped by kReplaceExperiment (the old one comes back)
  const double sample_time;  //!< T [s], for readers (exp belongs to the real-time thread)
  //! RT → publisher: the steps on the publish grid.
  boost::lockfree::spsc_queue<RtRecord, boost::lockfree::allocator<HugePageAllocator<RtRecord>>> ring;
  //! The publish grid: the worker pushes the record of step n when n % publish_every == 0.
  //! The publisher sets it (PublishGrid, publisher.h) to the coarsest grid that still
  //! holds every row its consumers take, so steps nobody reads never cross the ring.
  std::atomic<long long> publish_every{1};
  SlotStats stats;
  std::atomic<bool> running{false};     //!< mirror of the RT state for readers
  std::atomic<double> sim_time{0};      //!< mirror of exp->time() for readers [s]
  std::atomic<bool> fault{false};       //!< mirror of exp->faulted(): the loop diverged, stepping stopped
  std::atomic<long long> reset_count{0};
  std::atomic<int> worker{-1};          //!< the worker it is placed on (set by control)
  //! Live operator input: how many kSetLiveForce commands the worker has applied, and
  //! CLOCK_MONOTONIC when it applied the last one (records stepped later show it) [ns].
  std::atomic<long long> live_force_applied{0};
  std::atomic<std::int64_t> live_force_applied_ns{0};

  // RT-only state.
  bool rt_running = false;
  bool rt_fast = false;
  double rt_speed = 1.0;
  double rt_due = 0;             //!< steps owed [-]
  std::int64_t rt_last_ns = 0;   //!< wall time of the last accounting [ns]
  std::int64_t rt_window_start_ns = 0;
  long long rt_window_steps = 0;
};

//! A command applied by the real-time thread at a step boundary. Plain data: pointers
//! to objects built by the control side.
struct Command {
  enum class Type : std::uint8_t {
    kAdd, kRemove, kStart, kPause, kReset, kSetSpeed, kSetLiveForce,
    kSetEnvironment, kSwapOperator, kReplaceExperiment,
    kDetach,       //!< a move, first half: the worker lets go of the slot and hands it back
    kAttach,       //!< a move, second half: the new worker takes the slot with its pacing state
    kInjectStall,  //!< fault injection (tests, benches): the worker sleeps `value` seconds, as a host stall
  };
  //! Holders for replaced objects: filled by control, returned by RT, destroyed by control.
  struct EnvironmentSwap { EnvironmentPtr next, previous; };
  struct OperatorSwap { OperatorParams params; };

  Type type = Type::kStart;
  Slot* slot = nullptr;
  double value = 0;                  //!< speed [×], live force [N] or stall [s]
  bool fast = false;                 //!< kSetSpeed: as fast as possible
  EnvironmentSwap* environment = nullptr;
  OperatorSwap* op = nullptr;
  Experiment* experiment = nullptr;  //!< kReplaceExperiment: in: new one, back: old one
};

struct RtOptions {
  std::int64_t tick_ns = 1'000'000;  //!< loop period [ns]
  int catchup_ticks = 20;            //!< owed steps beyond this many ticks are skipped
  double tick_budget = 0.8;          //!< share of a tick all stepping may use [-]; the rest is slack
  double fast_budget = 0.5;          //!< share of a tick fast experiments may use [-]
  bool sched_fifo = true;
  int priority = 80;
  bool lock_memory = true;
  //! One thread per core at SCHED_IDLE that spins while nothing else wants the core, so
  //! that the core never halts between ticks. On a virtual machine a halted vCPU goes
  //! back to the host, which may hand it back tens of milliseconds late: measured here,
  //! alternated, the load bench at N = 256 met its target in 9 of 12 runs with it and 4
  //! of 12 without, but on another day 0 of 4 with it and 2 of 5 without
  //! (server/README.md). It costs every core at 100 % while the server runs.
  bool keep_cpus_awake = false;
  std::size_t command_queue = 4096;
  std::size_t max_slots = 64;        //!< per worker (any worker may hold every experiment)
  int workers = 0;                   //!< worker threads; 0 = one per core
};

//! Worker-level statistics.
struct LoopStats {
  std::atomic<long long> ticks{0};
  std::atomic<long long> overruns{0};      //!< ticks whose deadline was missed beyond the bound
  std::atomic<std::int64_t> max_lag_ns{0};  //!< worst wake-up lateness [ns]
  std::atomic<std::int64_t> last_tick_work_ns{0};
  std::atomic<std::int64_t> max_tick_work_ns{0};
  std::atomic<int> slots{0};
};

//! One worker thread: the loop of ticks over the slots placed on it.
class RtWorker {
 public:
  RtWorker(const RtOptions& options, int index);
  ~RtWorker();
  RtWorker(const RtWorker&) = delete;
  RtWorker& operator=(const RtWorker&) = delete;

  //! Starts the thread; returns once it has tried SCHED_FIFO.
  void Start();
  //! Stops and joins the thread (idempotent).
  void Stop();

  bool PushFromNonRT(const Command& c) { return commands_.push(c); }
  std::size_t CommandRoomFromNonRT() const { return commands_.write_available(); }
  bool PopReturnedFromNonRT(Command& c) { return returned_.pop(c); }

  int index() const { return index_; }
  const LoopStats& stats() const { return stats_; }
  bool sched_fifo_granted() const { return fifo_ok_; }

 private:
  void RunFromRT();
  void ApplyFromRT(Command& c) noexcept;
  void StepSlotFromRT(Slot& s, std::int64_t now, std::int64_t budget_end) noexcept;

  const RtOptions& options_;
  const int index_;
  boost::lockfree::spsc_queue<Command> commands_;
  boost::lockfree::spsc_queue<Command> returned_;
  std::unique_ptr<Slot*[]> slots_;  //!< RT-only array of active slots
  std::size_t slot_count_ = 0;
  std::size_t rotation_ = 0;        //!< RT-only: where this tick's round starts
  LoopStats stats_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> ready_{false};
  bool fifo_ok_ = false;
  std::thread thread_;
};

//! The workers, and the routing of commands to the worker that holds each slot.
class RtLoop {
 public:
  explicit RtLoop(const RtOptions& options);
  ~RtLoop();

  //! Tries mlockall, then starts every worker; returns once each has tried SCHED_FIFO.
  void Start();
  //! Stops and joins every worker (idempotent).
  void Stop();

  //! Queues a command for the worker of c.slot (kAdd: the worker in c.slot->worker);
  //! while the slot is moving, it waits control-side and follows the slot. False if
  //! that worker's queue is full (nothing was sent).
  bool PushFromNonRT(const Command& c);
  //! Moves a slot to worker `to` (no-op if it is there); its commands keep their order.
  void MoveFromNonRT(Slot* slot, int to);
  //! Free places in the fullest command queue (call from the producer side).
  std::size_t CommandRoomFromNonRT() const;
  //! Takes one returned command (with the objects to destroy); false if none. Also
  //! completes moves whose first half has come back.
  bool PopReturnedFromNonRT(Command& c);

  std::size_t worker_count() const { return workers_.size(); }
  const RtWorker& worker(std::size_t i) const { return *workers_[i]; }
  //! True if every worker runs under SCHED_FIFO; if mlockall succeeded.
  bool sched_fifo_granted() const;
  bool memory_locked() const;
  //! Cores held awake by a spinning SCHED_IDLE thread (RtOptions::keep_cpus_awake).
  int cpus_kept_awake() const { return awake_count_.load(); }
  const RtOptions& options() const { return options_; }

 private:
  //! A slot between two workers: commands for it wait here, in order.
  struct Move {
    enum class Phase : std::uint8_t { kDetaching, kDetached, kAttached };
    int to = 0;
    Phase phase = Phase::kDetaching;  //!< kDetach sent; came back; kAttach sent
    std::vector<Command> waiting;     //!< commands for the slot meanwhile, in order
  };
  void FlushMoveFromNonRT(Slot* slot, Move& m);
  void StartWakers();
  void StopWakers();

  RtOptions options_;
  std::vector<std::unique_ptr<RtWorker>> workers_;
  std::unordered_map<Slot*, Move> moves_;  //!< control-side
  bool mlock_ok_ = false;
  std::vector<std::thread> wakers_;  //!< keep_cpus_awake: one per core
  std::atomic<bool> wakers_stop_{false};
  std::atomic<int> awake_count_{0};
};

}  // namespace haptics::server
