// The Foxglove side of the publisher: channels that follow the experiments, and per
// client the subscriptions, their decimation and the batches of messageData handed
// to the client's session (foxglove_session.cpp).
//
// Threads: the publisher thread calls SyncExperiments, Publish, PublishStatus and
// Flush; sessions (I/O thread) call Attach, Detach, Channels and
// FoxgloveLink::SetSubscriptions. One mutex guards the channel table and the client
// list; each link guards its subscription list with its own.
//
// Memory per client is bounded like the own stream's: batches in transit to the
// session by a count and a byte count (the publisher drops and counts beyond them),
// batches queued in the session by the same bounds (the oldest telemetry batch is
// dropped and counted), and a wall-clock message budget as the own stream's row
// budget. A batch is flushed at frame_hz, or as soon as it holds
// kBatchMessages messages.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "foxglove_protocol.h"
#include "haptics/telemetry.h"

namespace haptics::server {

//! Frames for one client, written in order by its session.
struct FoxgloveBatch {
  std::vector<foxglove::Frame> frames;
  int messages = 0;        //!< messageData frames in it (what a drop loses)
  std::size_t bytes = 0;
  bool telemetry = false;  //!< droppable (telemetry); else control (advertise, status, replies)
};

//! One Foxglove client as the publisher sees it.
struct FoxgloveLink {
  static constexpr int kBatchMessages = 1000;

  //! Post to the client's I/O thread (never block).
  std::function<void(std::shared_ptr<const FoxgloveBatch>)> send;
  std::function<void()> channels_changed;
  std::function<void()> close;  //!< "going away" (shutdown)

  // Limits, set before Attach.
  int queue_frames = 32;              //!< batches in transit / queued in the session
  std::size_t queue_bytes = 4 << 20;  //!< bytes in transit / queued in the session
  double frame_hz = 30;               //!< batches per wall-clock second [Hz]
  double messages_per_s = 20000;      //!< telemetry messages per wall-clock second, at most (beyond: dropped, counted)

  std::atomic<int> transit_batches{0};
  std::atomic<std::int64_t> transit_bytes{0};
  std::atomic<long long> dropped_batches{0}, dropped_messages{0}, sent_messages{0};

  //! I/O thread: the session's subscriptions (by subscription id).
  void SetSubscriptions(const std::map<std::uint32_t, foxglove::Subscription>& subs);
  //! Publisher: hands a batch over unless too much is in transit (then counts the drop).
  void Post(std::shared_ptr<const FoxgloveBatch> batch);

  // Guarded by mu.
  std::mutex mu;
  std::map<std::uint32_t, foxglove::Subscription> subscriptions;
  long long version = 0;

  // Publisher-only.
  struct Decimation {
    std::uint32_t channel = 0;
    double sample_hz = 0, next_sample_t = 0, last_t = -1;
  };
  long long seen_version = -1;
  double budget = 0;  //!< messages it may still take this second
  std::int64_t budget_ns = 0;
  std::map<std::uint32_t, Decimation> decimation;  //!< by subscription id
  FoxgloveBatch pending;
  std::uint64_t pending_time_ns = 0;
  bool has_time = false;
  std::int64_t next_flush_ns = 0;
};

class FoxgloveHub {
 public:
  //! Publisher: the experiments that exist now, `ids` sorted ascending (binary search:
  //! each pass checks every channel). New ones get a telemetry and a status channel
  //! (ids never reused); gone ones lose theirs; clients are told.
  void SyncExperiments(const std::vector<std::string>& ids);
  std::vector<foxglove::Channel> Channels() const;

  void Attach(const std::shared_ptr<FoxgloveLink>& link);
  void Detach(const FoxgloveLink* link);
  std::size_t clients() const;
  //! Closes every client (shutdown).
  void CloseAll();

  //! Publisher: new records of `experiment` (sample time `dt` [s]), decimated per
  //! subscription, within each client's wall-clock message budget.
  void Publish(const std::string& experiment, const std::vector<TelemetryRecord>& records, double dt,
               std::int64_t now_ns);
  //! Publisher: appends to `out` the sample rate [Hz] of every subscription to the
  //! telemetry of `experiment`.
  void SampleRates(const std::string& experiment, std::vector<double>& out);
  //! Publisher: `status` (the experiment's status JSON) on its status channel; each
  //! client's copy carries that client's drops. `t` is the simulated time [s].
  void PublishStatus(const std::string& experiment, const nlohmann::json& status, double t);
  //! Publisher: sends the batches that are due (each ends with a time message).
  void Flush(std::int64_t now_ns, bool force = false);

 private:
  struct ExperimentChannels {
    std::uint32_t telemetry, status;
  };
  std::vector<std::shared_ptr<FoxgloveLink>> Links() const;
  //! The id of `experiment`'s telemetry (or status) channel, and the clients copied under
  //! the lock into `links`; 0 (and `links` empty) when it has no channel or no client.
  std::uint32_t ChannelLinks(const std::string& experiment, bool status, std::vector<std::shared_ptr<FoxgloveLink>>& links);
  static void Sync(FoxgloveLink& link);

  mutable std::mutex mu_;
  std::map<std::string, ExperimentChannels> channels_;
  std::uint32_t next_channel_ = 1;
  std::vector<std::shared_ptr<FoxgloveLink>> links_;
  std::string payload_;  //!< publisher-only scratch
};

}  // namespace haptics::server
