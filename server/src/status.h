// What the server reports: an experiment's status (also the stream's status frame),
// its full view (GET /experiments/{id}), and the Prometheus text of /metrics.
#pragma once

#include <atomic>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "experiments.h"

namespace haptics::server {

//! Server-wide counters, updated by the I/O thread.
struct ServerCounters {
  std::atomic<int> connections{0};       //!< open HTTP and WebSocket connections
  std::atomic<long long> ws_clients{0};  //!< open streams
  void CountStatus(int status);
  std::map<int, long long> statuses() const;

 private:
  mutable std::mutex mu_;
  std::map<int, long long> status_counts_;
};

//! {"type": "status", "experiment", "state", "t", "speed", "fast", "stats": {...}}.
nlohmann::json StatusJson(const ExperimentEntry& e);
//! The status plus id, config, clients, drops, recording, model and links. The caller
//! holds the registry lock (config, subs and model are guarded by it).
nlohmann::json ExperimentView(const ExperimentEntry& e);
//! The real-time workers: per worker its statistics and the experiments placed on it.
nlohmann::json WorkersJson(const RtLoop& rt);
//! /metrics.
std::string MetricsText(const RtLoop& rt, const std::vector<Experiments::Snapshot>& experiments,
                        const ServerCounters& counters);

}  // namespace haptics::server
