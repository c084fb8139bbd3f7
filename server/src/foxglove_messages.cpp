// The Foxglove protocol's server → client messages (foxglove_protocol.h).
#include "foxglove_protocol.h"

#include "haptics/telemetry.h"

namespace haptics::server::foxglove {

using nlohmann::json;

namespace {

// The status channel's messages: the experiment's state and loop statistics, and this
// client's drops (the server's status JSON, the same as the own stream's status frame).
const char* kStatusSchema = R"schema({"$schema":"https://json-schema.org/draft/2020-12/schema",
"title":"haptics.Status","type":"object","properties":{
"experiment":{"type":"string"},
"state":{"type":"string","description":"running, paused or fault"},
"t":{"type":"number","description":"simulated time [s]"},
"speed":{"type":"number","description":"simulated over wall time, as commanded [1]"},
"stats":{"type":"object","description":"loop statistics: steps, overruns, sim_wall_ratio, ..."},
"drops":{"type":"object","description":"this client's dropped messages"}}})schema";

void PutLe(std::string& s, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}

}  // namespace

std::string CapabilityList() {
  std::string s;
  for (const char* c : kCapabilities) s += (s.empty() ? "" : ", ") + std::string(c);
  return s;
}


std::string ChannelTopic(const Channel& c) {
  return "/experiments/" + c.experiment + (c.kind == Channel::Kind::kTelemetry ? "/telemetry" : "/status");
}

std::string ServerInfo(std::string_view name, std::string_view session_id, bool may_operate) {
  json caps = json::array();
  for (const char* c : kCapabilities) caps.push_back(c);
  return json{{"op", "serverInfo"},
              {"name", name},
              {"capabilities", caps},
              {"supportedEncodings", {"json"}},
              {"metadata", {{"time", "simulated time of the experiments [ns]"}, {"mayOperate", may_operate ? "true" : "false"}}},
              {"sessionId", session_id}}
      .dump();
}

std::string Status(Level level, std::string_view message) {
  return json{{"op", "status"}, {"level", static_cast<int>(level)}, {"message", message}}.dump();
}

std::string Advertise(const std::vector<Channel>& channels) {
  static const std::string telemetry_schema = TelemetryJsonSchema();
  json list = json::array();
  for (const Channel& c : channels) {
    const bool telemetry = c.kind == Channel::Kind::kTelemetry;
    list.push_back({{"id", c.id},
                    {"topic", ChannelTopic(c)},
                    {"encoding", "json"},
                    {"schemaName", telemetry ? "haptics.Telemetry" : "haptics.Status"},
                    {"schema", telemetry ? telemetry_schema : std::string(kStatusSchema)},
                    {"schemaEncoding", "jsonschema"}});
  }
  return json{{"op", "advertise"}, {"channels", list}}.dump();
}

std::string Unadvertise(const std::vector<std::uint32_t>& channel_ids) {
  return json{{"op", "unadvertise"}, {"channelIds", channel_ids}}.dump();
}

std::string MessageData(std::uint32_t subscription_id, std::uint64_t log_time_ns, std::string_view payload) {
  std::string s;
  s.reserve(13 + payload.size());
  s.push_back(0x01);
  PutLe(s, subscription_id, 4);
  PutLe(s, log_time_ns, 8);
  s.append(payload);
  return s;
}

std::string Time(std::uint64_t time_ns) {
  std::string s;
  s.push_back(0x02);
  PutLe(s, time_ns, 8);
  return s;
}

std::string ParameterValues(const std::map<std::string, json>& values, const std::optional<std::string>& id) {
  json list = json::array();
  for (const auto& [name, value] : values) {
    json p = {{"name", name}};
    if (!value.is_null()) p["value"] = value;
    if (value.is_number_float()) p["type"] = "float64";
    list.push_back(std::move(p));
  }
  json m = {{"op", "parameterValues"}, {"parameters", list}};
  if (id) m["id"] = *id;
  return m.dump();
}

}  // namespace haptics::server::foxglove
