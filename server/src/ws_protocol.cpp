#include "ws_protocol.h"

#include "haptics/check.h"
#include "haptics/json_reader.h"
#include "problem.h"
#include "request.h"

namespace haptics::server::ws_protocol {

using nlohmann::json;

std::string ErrorFrame(int status, std::string_view detail, std::string_view field) {
  return json{{"type", "error"}, {"status", status}, {"detail", detail}, {"field", field}}.dump(
      -1, ' ', false, json::error_handler_t::replace);
}

Outcome HandleClientMessage(std::string_view text, bool may_operate, const Rates& current, RateBudget& changes,
                            std::int64_t now_ns) {
  Outcome out;
  try {
    const json m = ParseJson(text, "(message)");
    ObjectReader r(m, "");
    std::string type;
    r.String("type", type);
    if (type == "operator") {
      if (!may_operate) {
        out.reply = ErrorFrame(401, "operator input needs the token (Authorization header or ?token=)", "token");
        return out;
      }
      if (!r.Has("f_h")) throw ParamError("f_h", "required: the operator force [N]");
      double f = 0;
      r.Number("f_h", f, -kMaxLiveForce, kMaxLiveForce);
      r.RejectUnknown();
      out.live_force = f;
    } else if (type == "subscribe") {
      Rates next = current;
      r.Number("sample_hz", next.sample_hz, kMinSampleHz, kMaxSampleHz);
      r.Number("frame_hz", next.frame_hz, kMinFrameHz, kMaxFrameHz);
      r.RejectUnknown();
      if (!changes.Take(now_ns)) {
        out.reply = ErrorFrame(429,
                               "at most " + FormatNumber(changes.per_s()) +
                                   " subscriptions per second (limits.ws_subscriptions_per_s); this one changed nothing",
                               "type");
        return out;
      }
      out.subscribe = next;
      out.reply = json{{"type", "subscribed"}, {"sample_hz", next.sample_hz}, {"frame_hz", next.frame_hz}}.dump();
    } else {
      out.reply = ErrorFrame(422, "unknown message type \"" + type.substr(0, 64) + "\" (operator, subscribe)", "type");
    }
  } catch (const ParamError& e) {
    const bool malformed = e.path() == "(message)" || e.path().empty();  // not JSON, or not an object
    out = Outcome{};
    out.reply = ErrorFrame(malformed ? 400 : 422, malformed ? "expected a JSON object with a string \"type\"" : e.what(),
                           malformed ? "type" : e.path());
  } catch (const std::exception& e) {
    out = Outcome{};
    out.reply = ErrorFrame(400, e.what(), "type");
  }
  return out;
}

Grant CheckUpgrade(const HttpRequest& req, const RouterOptions& options) {
  CheckSite(req, options.site);
  const Target t = ParseTarget(req.target);
  const auto& s = t.segments;
  if (s.size() != 5 || s[0] != "api" || s[1] != "v1" || s[2] != "experiments" || s[4] != "stream" || s[3].empty()) {
    throw HttpError(404, "no-route", "no WebSocket route " + t.encoded_path);
  }
  if (!req.origin.empty() && !OriginAllowed(req.origin, options.site)) {
    throw HttpError(403, "origin", "Origin " + req.origin.substr(0, 128) + " is not allowed", "Origin");
  }
  TelemetryFormat format = TelemetryFormat::kJson;
  if (const auto it = t.query.find("format"); it != t.query.end()) {
    const auto parsed = ParseFormat(it->second);
    if (!parsed) {
      throw HttpError(422, "validation",
                      "format must be one of " + std::string(FormatNames()) + " (got \"" + it->second.substr(0, 32) + "\")",
                      "format");
    }
    format = *parsed;
  }
  return Grant{s[3], options.token.empty() || RequestHasToken(req, t, options.token), format};
}

}  // namespace haptics::server::ws_protocol
