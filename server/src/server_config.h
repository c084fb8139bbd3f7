// Server settings (config/server.json), validated on load; command-line overrides
// are applied by main before validation.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace haptics::server {

struct Limits {
  int max_experiments = 40;              //!< live experiments, `default` included
  std::size_t body_bytes = 64 * 1024;    //!< request body limit [bytes]
  std::size_t upload_bytes = 4 << 20;    //!< body limit of uploads (model PUT, experiment POST) [bytes]
  std::size_t header_bytes = 8 * 1024;   //!< request header limit [bytes]
  int connections = 256;                 //!< open HTTP + WebSocket connections
  int connections_per_client = 32;       //!< of those, from one client address
  double header_timeout_s = 10;          //!< to receive a request header, idle keep-alive included [s]
  double read_timeout_s = 30;            //!< to receive a request body [s]
  std::size_t ws_message_bytes = 4096;   //!< largest client WebSocket message [bytes]
  int ws_queue_frames = 32;              //!< per-client send queue; the oldest telemetry is dropped
  std::size_t ws_queue_bytes = 4 << 20;  //!< per-client send queue [bytes], the same way
  int ws_frame_rows = 1000;              //!< a telemetry frame is sent once it holds this many rows
  double ws_rows_per_s = 20000;          //!< telemetry rows per wall-clock second per client, at most
  double ws_idle_timeout_s = 30;         //!< WebSocket idle (ping unanswered) timeout [s]
  //! A WebSocket that asks for nothing (a Foxglove client without a subscription) or
  //! does not read what it asked for (no write completes) this long is closed [s].
  double ws_unused_timeout_s = 60;
  double ws_subscriptions_per_s = 20;    //!< subscription changes one WebSocket client may send per second
  int max_jobs = 2;                      //!< jobs (memorize, sweep) queued or running at once (worker threads)
  int kept_jobs = 64;                    //!< finished jobs kept for GET /jobs/{id}
};

struct RealtimeSettings {
  int tick_us = 1000;          //!< loop period [µs]
  int workers = 0;             //!< real-time worker threads; 0 = one per core
  int catchup_ticks = 20;      //!< catch-up bound [ticks]: a host stall this long is caught up in full
  bool sched_fifo = true;
  int priority = 80;
  bool lock_memory = true;
  bool keep_cpus_awake = false;  //!< spin a SCHED_IDLE thread per core (RtOptions::keep_cpus_awake)
  int ring_records = 8192;     //!< telemetry ring per experiment [records]
  int command_queue = 4096;    //!< command queue [commands]
  double tick_budget = 0.8;    //!< share of each tick that stepping may use, per worker [-]
  //! Admission control: the loop time per wall second that the paced experiments of one
  //! worker may need together, measured per step at creation [-]; 0 turns it off.
  double max_load = 0.5;
};

struct TelemetrySettings {
  double sample_hz = 1000;  //!< default rows per simulated second sent to clients [Hz]
  double frame_hz = 30;     //!< default frames per wall-clock second [Hz]
  double status_hz = 1;     //!< status frames per second [Hz]
};

struct RecordingSettings {
  bool enabled = true;
  double sample_hz = 1000;  //!< rows per simulated second [Hz]
  long long max_rows = 30000;
  std::string dir = "recordings";  //!< where recordings stream to (and their rows live); "" = in memory only
};

struct ServerConfig {
  std::string bind = "127.0.0.1";
  int port = 8080;
  std::string web_root = "web";
  //! Required on every request that changes something. "auto": generated at start and
  //! printed in the dashboard URL (as Jupyter does); "": none (any local page may mutate).
  std::string token = "auto";
  //! Host names the server answers to besides the bind address (and the loopback names
  //! when bound to loopback); "*" = any.
  std::vector<std::string> allowed_hosts;
  //! Origins that may open streams and send requests besides the server's own
  //! (http://<allowed host>:<port>); "*" = any.
  std::vector<std::string> allowed_origins;
  Limits limits;
  RealtimeSettings realtime;
  TelemetrySettings telemetry;
  RecordingSettings recording;
};

//! Parses and validates; throws haptics::ParamError naming the JSON path.
ServerConfig LoadServerConfig(const nlohmann::json& j);

//! The host names of the Host check: allowed_hosts, the bind address, and the loopback
//! names (127.0.0.1, localhost, [::1]) when bound to a loopback address.
std::vector<std::string> SiteHosts(const ServerConfig& c);

}  // namespace haptics::server
