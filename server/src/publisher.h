// The publisher thread: every 2 ms it drains each experiment's telemetry ring,
// appends to the recording and hands its rows to the file on disk (recording_file.h:
// the writer thread formats and writes them), decimates per client, builds frames and
// hands them over, and sends each client a status frame once per `status_hz`.
//
// The publish grid: the real-time workers push only the steps some consumer takes
// (Slot::publish_every, PublishGrid below): at the defaults (rows at 1 kHz, T = 0.1 ms)
// one step in ten, so the ring, the workers' stores into it and the publisher's pass
// carry a tenth of the records.
//
// Nothing is formatted under the recording's lock. Per client, rows are taken on the
// client's simulated-time grid (sample_hz) and within a wall-clock row budget
// (rows_per_s); a frame goes out at frame_hz or as soon as it holds frame_rows rows,
// so no frame grows without bound, whatever the subscription. Live operator input
// (experiments.h LiveInputTiming): the first frame whose rows show it goes out at once,
// and a frame due before that is held (at most kLiveHoldNs), so the client's next frame
// shows the input; Foxglove batches are flushed at once.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "experiments.h"
#include "foxglove_hub.h"
#include "recording_file.h"
#include "server_config.h"

namespace haptics::server {

//! The publish grid (Slot::publish_every) of an experiment whose consumers (stream
//! and Foxglove clients, the recording) each take a row every `steps[i]` steps: the
//! greatest common divisor of them; a consumer whose period is not a whole number of
//! steps (a rate that does not divide 1/T) needs every step. With no consumer, or a
//! divisor above it, at most `max_every` steps, so that the publisher still sees a
//! reset and live input soon.
long long PublishGrid(const std::vector<double>& steps, long long max_every);

//! The longest gap of simulated time between published records [s] (PublishGrid's max_every).
inline constexpr double kMaxPublishGapS = 0.01;

class Publisher {
 public:
  Publisher(Experiments& experiments, const ServerConfig& config, FoxgloveHub& foxglove)
      : experiments_(experiments), config_(config), foxglove_(foxglove) {}
  ~Publisher() {
    Stop();
    CloseFiles();
  }
  Publisher(const Publisher&) = delete;
  Publisher& operator=(const Publisher&) = delete;

  void Start();
  //! Stops and joins the thread (idempotent); then call PublishOnce for the last records.
  void Stop();
  //! One pass over every experiment (the thread's body; also the final drain).
  void PublishOnce(std::int64_t now_ns);
  //! Writes and closes every recording file and stops the writer thread (shutdown,
  //! after the final PublishOnce).
  void CloseFiles();

 private:
  void Publish(ExperimentEntry& e, std::vector<std::shared_ptr<Subscriber>>& subs, std::int64_t now_ns);

  Experiments& experiments_;
  const ServerConfig& config_;
  FoxgloveHub& foxglove_;                  //!< Foxglove clients: channels, messageData, status
  std::map<std::string, std::int64_t> foxglove_status_ns_;  //!< publisher-only: next status per experiment
  std::vector<RtRecord> batch_;            //!< publisher-only scratch
  std::vector<TelemetryRecord> records_;   //!< publisher-only scratch
  bool foxglove_flush_now_ = false;        //!< publisher-only: records showed new live input
  std::vector<TelemetryRecord> on_grid_;   //!< publisher-only scratch: the rows for the file
  std::vector<double> grid_steps_, rates_;  //!< publisher-only scratch: the consumers' grids
  //! Recording files by experiment id (recording.dir; none when it is ""), with the
  //! recording generation each last saw.
  struct FileState {
    std::shared_ptr<RecordingSink> sink;
    long long generation = 0;
  };
  std::map<std::string, FileState> files_;
  RecordingWriter writer_;  //!< the files' thread
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace haptics::server
