// The Foxglove WebSocket protocol, server side (subprotocol foxglove.websocket.v1):
// message encoders and the client-message handler, free of sockets and threads.
//
// What the server offers a Foxglove client:
// - channels: per experiment `/experiments/{id}/telemetry` (JSON, JSON Schema of the
//   telemetry record with units) and `/experiments/{id}/status` (JSON status once per
//   second), advertised as experiments appear and unadvertised as they go;
// - messageData with the log time in nanoseconds of *simulated* time, and time
//   messages on the same clock, so Foxglove's plots run on the experiment's clock;
// - clientPublish: a client channel `/experiments/{id}/operator` carrying
//   {"f_h": N} sets the live operator force (needs the token);
// - parameters `/experiments/{id}/environment.k`, `/experiments/{id}/operator.profile.amplitude`,
//   `/experiments/{id}/estimator.smnn.alpha`, …: the leaves of the experiment's
//   environment, operator and estimator configuration. setParameters goes through the
//   same validation as PATCH /api/v1/experiments/{id} (and needs the token): a bad
//   value gets a status error naming the parameter, and nothing changes. A section
//   name (`/experiments/{id}/environment`) takes a whole object, e.g. to change type.
//
// Every client message is answered or ignored by HandleClientMessage, which never
// throws: bad JSON, unknown ops, bad binary opcodes or lengths, unknown channels get a
// status error (level 2); after kMaxProtocolErrors of them the connection is closed
// with a reason.
#pragma once

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rate_budget.h"

namespace haptics::server::foxglove {

inline constexpr std::string_view kSubprotocol = "foxglove.websocket.v1";
inline constexpr int kMaxProtocolErrors = 100;
inline constexpr const char* kCapabilities[] = {"clientPublish", "parameters", "parametersSubscribe", "time"};
inline constexpr double kMaxLiveForce = 1000.0;  //!< |f_h| bound of live operator input [N], as the own stream

enum class Level { kInfo = 0, kWarning = 1, kError = 2 };

//! A server channel.
struct Channel {
  enum class Kind { kTelemetry, kStatus };
  std::uint32_t id = 0;
  std::string experiment;
  Kind kind = Kind::kTelemetry;
};
std::string ChannelTopic(const Channel& c);  //!< "/experiments/{id}/telemetry" or ".../status"

//! One WebSocket message to a client.
struct Frame {
  std::string bytes;
  bool binary = false;
};

// Server → client messages (foxglove_messages.cpp).
std::string CapabilityList();  //!< "clientPublish, parameters, …" for error messages
std::string ServerInfo(std::string_view name, std::string_view session_id, bool may_operate);
std::string Status(Level level, std::string_view message);
std::string Advertise(const std::vector<Channel>& channels);
std::string Unadvertise(const std::vector<std::uint32_t>& channel_ids);
//! Binary: 0x01, u32 subscription id, u64 log time [ns], payload.
std::string MessageData(std::uint32_t subscription_id, std::uint64_t log_time_ns, std::string_view payload);
//! Binary: 0x02, u64 time [ns].
std::string Time(std::uint64_t time_ns);

//! A rejected PATCH: the JSON path at fault (e.g. "environment.k") and the
//! validation message (which names the path, the value and the allowed range).
struct PatchError {
  std::string field, detail;
};

//! What the handler needs from the server; the server implements it, tests fake it.
//! Called on the connection's I/O thread.
class Backend {
 public:
  virtual ~Backend() = default;
  //! The channels that exist now.
  virtual std::vector<Channel> Channels() = 0;
  //! Sets the live operator force [N]; an empty string or the reason it failed.
  virtual std::string SetLiveForce(const std::string& experiment, double f_h) = 0;
  //! Each experiment's parameter sections:
  //! {"<id>": {"environment": {…}, "operator": {…}, "estimator": {…}}, …}.
  virtual nlohmann::json ParameterSections() = 0;
  //! PATCH `experiment` with `body` (some of environment, operator, estimator),
  //! validated and applied as the REST route does; nothing changes on error.
  virtual std::optional<PatchError> Patch(const std::string& experiment, const nlohmann::json& body) = 0;
};

struct Subscription {
  std::uint32_t channel = 0;
  double sample_hz = 1000;  //!< telemetry messages per simulated second [Hz]
};

//! One client's protocol state, owned by its connection.
struct SessionState {
  bool may_operate = false;          //!< holds the token: may publish and set parameters
  double default_sample_hz = 1000;   //!< of new subscriptions without "sampleHz" [Hz]
  std::map<std::uint32_t, Subscription> subscriptions;       //!< by subscription id
  std::map<std::uint32_t, std::string> client_channels;      //!< client channel id → experiment
  std::map<std::string, nlohmann::json> parameter_subscriptions;  //!< name → last value sent (null: none)
  int errors = 0;                    //!< status errors sent so far
  //! subscribe, unsubscribe and (un)subscribeParameterUpdates messages it may send
  //! (beyond: a status error, nothing changes); unlimited unless the session sets it.
  RateBudget subscription_changes;
  // Bounds on what one client may hold.
  std::size_t max_subscriptions = 256, max_client_channels = 64, max_parameter_subscriptions = 4096;
};

struct Reply {
  std::vector<Frame> frames;          //!< to this client, in order
  bool subscriptions_changed = false;  //!< the server must pick up `subscriptions`
  std::string close_reason;           //!< non-empty: close the connection with it
};

//! Handles one client WebSocket message (text or binary), received at `now_ns`
//! (monotonic [ns], for the subscription budget). Never throws.
Reply HandleClientMessage(SessionState& state, std::string_view message, bool binary, Backend& backend,
                          std::int64_t now_ns);

// Parameters (foxglove_parameters.cpp).

//! "/experiments/{id}/{section}[.path]" split into its parts; nullopt if it is not that
//! shape or the section is not environment, operator or estimator.
struct ParameterName {
  std::string experiment, section;
  std::vector<std::string> path;  //!< below the section
};
std::optional<ParameterName> ParseParameterName(const std::string& name);
//! The value at a parameter name in ParameterSections() (a leaf or a subtree), or null.
nlohmann::json ParameterAt(const nlohmann::json& sections, const std::string& name);
//! The flat parameter list of ParameterSections(): "/experiments/{id}/{section}.{path}" → value
//! (objects are descended, anything else is a leaf).
std::map<std::string, nlohmann::json> FlattenParameters(const nlohmann::json& sections);
//! {"op":"parameterValues","parameters":[…],"id"?}; a null value is sent without "value"
//! (the parameter is gone).
std::string ParameterValues(const std::map<std::string, nlohmann::json>& values, const std::optional<std::string>& id);
//! parameterValues of the subscribed parameters whose value changed since last sent, or
//! nothing; updates `state`.
std::optional<Frame> ParameterUpdates(SessionState& state, const nlohmann::json& sections);

}  // namespace haptics::server::foxglove
