// The experiment registry: every live experiment, its effective configuration, its
// recording, model and stream clients, and the commands that carry changes to the
// real-time loop (rt_loop.h).
//
// Threads: all methods lock the registry; HTTP handlers (I/O thread), the publisher,
// memorize workers and WebSocket sessions call them. Only one logical producer pushes
// commands at a time (the lock), as the loop's SPSC queue requires. Changes are
// all-or-nothing: everything is validated and built before the first command is sent.
//
// Admission control: an experiment's need of loop time is speed / T · (cost of a
// step), the cost measured on a probe copy when its configuration is built. The paced
// running experiments of one worker together may need at most realtime.max_load
// seconds of that worker's time per second; a request beyond is refused (422 when the
// experiment alone needs more, 409 when it fits beside the others on no worker), so
// each worker's tick budget (rt_loop.h) is a guard, not the rule.
//
// Placement: a new experiment goes to the worker whose paced running experiments need
// the least (ChooseWorker). When an experiment's need changes (start, speed, a PATCH
// that changes its cost) it is placed again, and after a pause or a delete the busiest
// worker hands one experiment to the least busy if that narrows the gap; a move costs
// the experiment a few milliseconds of catch-up and the others nothing (rt_loop.h).
#pragma once

#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "haptics/config.h"
#include "recording.h"
#include "rt_loop.h"
#include "server_config.h"
#include "subscriber.h"

namespace haptics {
class ObjectReader;
}

namespace haptics::server {

struct ExperimentEntry {
  std::string id;
  nlohmann::json config;  //!< the configuration it runs (guarded by the registry)
  std::shared_ptr<Slot> slot;
  std::atomic<bool> running{false};  //!< as commanded (the loop applies it at its next tick)
  std::atomic<double> speed{1};
  std::atomic<bool> fast{false};
  std::shared_ptr<Recording> recording;
  std::optional<nlohmann::json> model;            //!< memorized or uploaded network (guarded)
  std::vector<std::shared_ptr<Subscriber>> subs;  //!< stream clients (guarded)
  double step_cost_ns = 0;                        //!< measured at creation (guarded) [ns]
  double publisher_last_t = -1;                   //!< publisher-only: detects a reset
  std::atomic<long long> live_force_sent{0};      //!< operator inputs sent to the loop
  long long publisher_live_seen = 0;              //!< publisher-only: inputs whose effect has gone out
};

//! What one worker carries, for placement and admission.
struct WorkerLoad {
  double need = 0;      //!< loop time per wall second its paced running experiments need [s/s]
  int experiments = 0;  //!< experiments placed on it, in any state
};

//! Placement of an experiment that needs `need` [s/s], now on worker `current` (-1: a
//! new one): the least-loaded worker (by need, then experiments, then index). One that
//! is placed stays where it is unless it does not fit there beside the others (`cap`,
//! 0 = no cap) or the least-loaded worker carries less than its own need below it.
std::size_t ChooseWorker(const std::vector<WorkerLoad>& loads, double need, int current, double cap);

//! Live operator input of an experiment as the publisher sees it.
struct LiveInput {
  long long sent = 0;             //!< inputs sent to the loop (ExperimentEntry::live_force_sent)
  long long applied = 0;          //!< of those, applied by the worker (Slot::live_force_applied)
  std::int64_t applied_ns = 0;    //!< when the last was applied: rows stepped later show it [ns]
};
LiveInput LiveInputOf(const ExperimentEntry& e);

//! When a client's next frame goes out, given live input: as its frame rate says; now,
//! because its rows show input it has not seen yet (an early frame); or held, because
//! input was sent that its rows do not show yet (so the frame it gets next shows it).
//! `shown`: the inputs its frames already showed; `last_row_ns`: its newest row's step.
enum class LiveTiming { kAsDue, kNow, kHold };
LiveTiming LiveInputTiming(const LiveInput& in, long long shown, bool has_rows, std::int64_t last_row_ns);
//! How long a frame may be held for live input past its due time [ns] (a paused loop).
inline constexpr std::int64_t kLiveHoldNs = 50'000'000;

//! One experiment that moving from the busiest to the least busy worker would bring
//! closer together: the index into `needs` (each experiment's need on the busiest
//! worker) of the best candidate, or -1 when no move narrows the gap `gap` [s/s].
int RebalanceCandidate(const std::vector<double>& needs, double gap);

//! "speed" and "fast", as a create or patch body gives them.
struct RunChange {
  std::optional<double> speed;  //!< [×] real time, in [0.1, 10]
  std::optional<bool> fast;     //!< as fast as a share of each tick allows
  void Read(ObjectReader& r);
};

struct CreateRequest {
  std::string id;             //!< "" = the next free exp-N
  nlohmann::json config = nlohmann::json::object();  //!< the experiment configuration ({} = the defaults)
  RunChange run = {};
  bool start = true;
  std::optional<RecordingChange> recording = {};
  static CreateRequest Read(const nlohmann::json& body, long long max_rows);
};

struct PatchRequest {
  std::optional<nlohmann::json> environment, operator_input, estimator;
  RunChange run;
  std::optional<RecordingChange> recording;
  static PatchRequest Read(const nlohmann::json& body, long long max_rows);
};

class Experiments {
 public:
  Experiments(const ServerConfig& config, RtLoop& rt) : config_(config), rt_(rt) {}

  //! Each returns the experiment's view (status.h) or throws HttpError / ParamError.
  nlohmann::json Create(const CreateRequest& req);
  nlohmann::json Patch(const std::string& id, const PatchRequest& req);
  nlohmann::json Control(const std::string& id, Command::Type type);  //!< start, pause, reset
  nlohmann::json View(const std::string& id);
  nlohmann::json List();
  void Remove(const std::string& id);

  //! The recording of `id` (its rows stay valid after the experiment is removed).
  std::shared_ptr<Recording> RecordingOf(const std::string& id);
  std::optional<nlohmann::json> ModelOf(const std::string& id);  //!< 404 when no experiment
  void SetModel(const std::string& id, nlohmann::json model);    //!< no-op when gone
  bool Exists(const std::string& id);
  std::size_t size();

  bool Subscribe(const std::string& id, const std::shared_ptr<Subscriber>& sub);
  void Unsubscribe(const std::string& id, const Subscriber* sub);
  //! Operator input from a stream; false if the command queue is full or `id` is gone.
  bool SetLiveForce(const std::string& id, double force);

  //! Every entry with a copy of its subscriber list (publisher, metrics, shutdown), in
  //! ascending order of id.
  struct Snapshot {
    std::shared_ptr<ExperimentEntry> entry;
    std::vector<std::shared_ptr<Subscriber>> subs;
  };
  std::vector<Snapshot> SnapshotAll();
  //! Destroys what the loop handed back (publisher, every few ms).
  void DrainReturned();
  //! Closes every stream (shutdown).
  void CloseAllStreams();

 private:
  std::shared_ptr<ExperimentEntry> GetLocked(const std::string& id);
  LoadOptions ModelLookupLocked();
  nlohmann::json ViewLocked(const ExperimentEntry& e) const;
  void DrainReturnedLocked();
  void RequireCommandRoomLocked(std::size_t n);
  //! Placement and admission control: the worker for the experiment (ChooseWorker).
  //! With `admit`, throws 422 when the experiment alone needs more of a worker than
  //! realtime.max_load, 409 when it does not fit beside the running experiments of any.
  int PlaceLocked(const ExperimentEntry* self, double step_cost_ns, double sample_time, double speed, bool fast,
                  bool admit, const std::string& field);
  std::vector<WorkerLoad> WorkerLoadsLocked(const ExperimentEntry* self) const;
  //! After a pause or delete: one move from the busiest to the least busy worker.
  void RebalanceLocked();

  const ServerConfig& config_;
  RtLoop& rt_;
  std::mutex mu_;
  std::map<std::string, std::shared_ptr<ExperimentEntry>> entries_;
  std::map<Slot*, std::shared_ptr<Slot>> retiring_;  //!< removed, until the loop hands the slot back
  long long next_number_ = 1;
};

}  // namespace haptics::server
