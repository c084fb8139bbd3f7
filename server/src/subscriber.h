// A WebSocket client of one experiment's telemetry, as the publisher sees it.
//
// `send` and `close` are called from the publisher or control threads and only post
// to the client's I/O thread. Memory per client is bounded twice: frames in transit
// to the session (checked here by the publisher) and frames queued in the session
// (ws_session.cpp), each by a frame count and a byte count.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "rate_budget.h"
#include "telemetry_frame.h"

namespace haptics::server {

struct Subscriber {
  //! Hands one frame to the client's queue (telemetry frames carry their row count).
  std::function<void(std::shared_ptr<const std::string> frame, bool telemetry, int rows)> send;
  std::function<void()> close;

  std::atomic<double> sample_hz{1000};  //!< rows per simulated second [Hz]
  std::atomic<double> frame_hz{30};     //!< frames per wall-clock second [Hz]

  // Limits (set at subscription, from the server config).
  int queue_frames = 32;              //!< frames queued in the session
  std::size_t queue_bytes = 4 << 20;  //!< bytes queued in the session
  int frame_rows = 1000;              //!< a frame is sent once it holds this many rows
  double rows_per_s = 20000;          //!< rows per wall-clock second, at most
  RateBudget subscription_changes;    //!< subscribe messages it may send (I/O thread only)

  // Frames handed over but not yet queued by the session.
  std::atomic<int> transit_frames{0};
  std::atomic<std::int64_t> transit_bytes{0};
  std::atomic<long long> dropped_frames{0}, dropped_rows{0}, sent_frames{0};

  // Publisher-only state.
  TelemetryFrameBuilder frame;  //!< the rows of the next frame, in the client's format
  double next_sample_t = 0;
  double row_budget = 0;  //!< rows it may still take this second
  std::int64_t next_frame_ns = 0, next_status_ns = 0, budget_ns = 0;
  long long seq = 0;
  long long live_shown = -1;  //!< live inputs its frames showed (-1: none seen yet; experiments.h LiveInputTiming)

  //! Publisher: hands a frame over unless too much is in transit (then counts the drop).
  void Post(std::shared_ptr<const std::string> frame, bool telemetry, int rows_in_frame) {
    const auto size = static_cast<std::int64_t>(frame->size());
    if (transit_frames.load() >= queue_frames || transit_bytes.load() + size > static_cast<std::int64_t>(queue_bytes) ||
        !send) {
      if (telemetry) dropped_frames += 1, dropped_rows += rows_in_frame;
      return;
    }
    transit_frames += 1;
    transit_bytes += size;
    send(std::move(frame), telemetry, rows_in_frame);
  }
};

}  // namespace haptics::server
