// The telemetry stream's protocol (GET /api/v1/experiments/{id}/stream, WebSocket):
// pure functions from what the client sent to what the server answers, testable and
// fuzzable without sockets. The session (ws_session.cpp) applies the effects.
//
// The upgrade's query: `token` (operator input), `format` = json (default) | binary32 |
// binary64: telemetry as JSON text or as binary frames (telemetry_frame.h); anything
// else is refused (422, field "format").
//
// Server → client, text frames unless noted:
//   {"type":"hello","experiment","format","value_bytes","field_list","field_lists":{...}}  first, once
//   {"type":"telemetry","experiment","seq","mono_ns":[first,last],"fields":[...],"rows":[[...],...]}
//   or, for format=binary32|binary64, one binary frame per telemetry frame (telemetry_frame.h)
//   {"type":"status", ...StatusJson, "drops":{"frames","rows"}}
//   {"type":"subscribed","sample_hz","frame_hz"}
//   {"type":"error","status","detail","field"}
// Client → server:
//   {"type":"subscribe","sample_hz":1000,"frame_hz":30}   rows per simulated second, frames per wall second
//                                                         (at most limits.ws_subscriptions_per_s a second; beyond, 429)
//   {"type":"operator","f_h":2.5}                           live force [N]; needs the token
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "http_message.h"
#include "rate_budget.h"
#include "router.h"
#include "telemetry_frame.h"

namespace haptics::server::ws_protocol {

//! Bounds of a subscription.
inline constexpr double kMinSampleHz = 0.1, kMaxSampleHz = 1e5;
inline constexpr double kMinFrameHz = 0.1, kMaxFrameHz = 1000;
//! Bound of operator input [N].
inline constexpr double kMaxLiveForce = 1000;

struct Rates {
  double sample_hz = 1000;
  double frame_hz = 30;
};

//! What one client message asks for.
struct Outcome {
  std::string reply;                 //!< a frame to send back ("" = none)
  std::optional<Rates> subscribe;    //!< new rates to apply
  std::optional<double> live_force;  //!< operator input to apply [N]
};

//! Parses and validates one text message, received at `now_ns` (monotonic [ns]). A
//! subscription beyond the `changes` budget is refused (429) and changes nothing.
//! Never throws.
Outcome HandleClientMessage(std::string_view text, bool may_operate, const Rates& current, RateBudget& changes,
                            std::int64_t now_ns);

//! An error frame.
std::string ErrorFrame(int status, std::string_view detail, std::string_view field);

//! A permitted stream upgrade.
struct Grant {
  std::string experiment;
  bool may_operate = false;  //!< the client presented the token (or none is needed)
  TelemetryFormat format = TelemetryFormat::kJson;  //!< `format` of the query
};

//! Checks an upgrade request: the route, Host and Origin (both against the site
//! policy, independently), the token for operator input and the format. Throws HttpError.
//! Whether the experiment exists is the caller's check.
Grant CheckUpgrade(const HttpRequest& req, const RouterOptions& options);

}  // namespace haptics::server::ws_protocol
