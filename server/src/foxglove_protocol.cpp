// The Foxglove client-message handler (foxglove_protocol.h): every message answered or
// ignored, bad ones with a status error, nothing changed by a message that fails.
#include "foxglove_protocol.h"

#include <cmath>
#include <limits>
#include <set>

#include "haptics/check.h"

namespace haptics::server::foxglove {

using nlohmann::json;

namespace {

std::optional<std::uint32_t> AsU32(const json& v) {
  if (v.is_number_unsigned()) {
    const auto u = v.get<std::uint64_t>();
    if (u <= std::numeric_limits<std::uint32_t>::max()) return static_cast<std::uint32_t>(u);
  } else if (v.is_number_integer()) {
    const auto i = v.get<std::int64_t>();
    if (i >= 0 && i <= static_cast<std::int64_t>(std::numeric_limits<std::uint32_t>::max())) {
      return static_cast<std::uint32_t>(i);
    }
  }
  return std::nullopt;
}

bool IsOperatorTopic(const std::string& topic, std::string& experiment) {
  static const std::string prefix = "/experiments/", suffix = "/operator";
  if (topic.size() <= prefix.size() + suffix.size() || topic.rfind(prefix, 0) != 0 ||
      topic.compare(topic.size() - suffix.size(), suffix.size(), suffix) != 0) {
    return false;
  }
  experiment = topic.substr(prefix.size(), topic.size() - prefix.size() - suffix.size());
  return experiment.find('/') == std::string::npos;
}

class Handler {
 public:
  Handler(SessionState& state, Backend& backend, std::int64_t now_ns) : state_(state), backend_(backend), now_ns_(now_ns) {}

  Reply Run(std::string_view message, bool binary) {
    if (binary) {
      Binary(message);
    } else {
      const json m = json::parse(message, nullptr, false);
      if (m.is_discarded()) {
        Error("malformed JSON message");
      } else if (!m.is_object() || !m.contains("op") || !m["op"].is_string()) {
        Error("expected a JSON object with a string \"op\"");
      } else {
        Text(m["op"].get<std::string>(), m);
      }
    }
    return std::move(reply_);
  }

 private:
  void Send(std::string text) { reply_.frames.push_back({std::move(text), false}); }
  void Error(const std::string& message) {
    Send(Status(Level::kError, message));
    if (++state_.errors >= kMaxProtocolErrors && reply_.close_reason.empty()) {
      reply_.close_reason = "too many protocol errors";
    }
  }
  bool NeedToken(const std::string& what) {
    if (state_.may_operate) return true;
    Error(what + " needs the token (?token=<token> or Authorization: Bearer <token>)");
    return false;
  }

  void Binary(std::string_view m) {
    if (m.empty()) return Error("empty binary message");
    const auto op = static_cast<unsigned char>(m[0]);
    if (op == 0x02) return Error("service calls are not supported (capabilities: " + CapabilityList() + ")");
    if (op != 0x01) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02x", op);
      return Error(std::string("unknown binary opcode ") + hex + " (client message data is 0x01)");
    }
    if (m.size() < 5) {
      return Error("client message data needs at least 5 bytes (opcode, u32 channel id), got " + std::to_string(m.size()));
    }
    std::uint32_t channel = 0;
    for (int i = 0; i < 4; ++i) channel |= static_cast<std::uint32_t>(static_cast<unsigned char>(m[1 + i])) << (8 * i);
    const auto it = state_.client_channels.find(channel);
    if (it == state_.client_channels.end()) {
      return Error("unknown client channel " + std::to_string(channel) + "; advertise it first");
    }
    if (!NeedToken("publishing")) return;
    const json payload = json::parse(m.substr(5), nullptr, false);
    if (payload.is_discarded() || !payload.is_object() || !payload.contains("f_h") || !payload["f_h"].is_number() ||
        !std::isfinite(payload["f_h"].get<double>()) || std::abs(payload["f_h"].get<double>()) > kMaxLiveForce) {
      return Error("operator message: expected {\"f_h\": N} with f_h a finite number in [-1000, 1000] N");
    }
    const std::string failure = backend_.SetLiveForce(it->second, payload["f_h"].get<double>());
    if (!failure.empty()) Error("operator message: " + failure);
  }

  void Text(const std::string& op, const json& m) {
    const bool changes_subscriptions = op == "subscribe" || op == "unsubscribe" || op == "subscribeParameterUpdates" ||
                                       op == "unsubscribeParameterUpdates";
    if (changes_subscriptions && !state_.subscription_changes.Take(now_ns_)) {
      return Error(op + ": at most " + FormatNumber(state_.subscription_changes.per_s()) +
                   " subscription changes per second (limits.ws_subscriptions_per_s); this one changed nothing");
    }
    if (op == "subscribe") return Subscribe(m);
    if (op == "unsubscribe") return Unsubscribe(m);
    if (op == "advertise") return ClientAdvertise(m);
    if (op == "unadvertise") return ClientUnadvertise(m);
    if (op == "getParameters") return GetParameters(m);
    if (op == "setParameters") return SetParameters(m);
    if (op == "subscribeParameterUpdates") return SubscribeParameters(m, true);
    if (op == "unsubscribeParameterUpdates") return SubscribeParameters(m, false);
    if (op == "subscribeConnectionGraph" || op == "unsubscribeConnectionGraph" || op == "fetchAsset") {
      return Error("op \"" + op + "\" is not supported (capabilities: " + CapabilityList() + ")");
    }
    Error("unknown op \"" + op + "\"");
  }

  // The array at `key`, or an error naming it.
  const json* Array(const json& m, const char* key, const std::string& op) {
    if (!m.contains(key) || !m[key].is_array()) {
      Error(op + ": \"" + key + "\" must be an array");
      return nullptr;
    }
    return &m[key];
  }

  void Subscribe(const json& m) {
    const json* subs = Array(m, "subscriptions", "subscribe");
    if (!subs) return;
    std::set<std::uint32_t> channels;
    for (const Channel& c : backend_.Channels()) channels.insert(c.id);
    for (std::size_t i = 0; i < subs->size(); ++i) {
      const json& s = (*subs)[i];
      const std::string where = "subscribe: subscriptions[" + std::to_string(i) + "]";
      if (!s.is_object() || !s.contains("id") || !s.contains("channelId")) {
        Error(where + " must be an object with \"id\" and \"channelId\"");
        continue;
      }
      const auto id = AsU32(s["id"]), channel = AsU32(s["channelId"]);
      if (!id || !channel) {
        Error(where + ": \"id\" and \"channelId\" must be integers in [0, 4294967295]");
        continue;
      }
      if (!channels.count(*channel)) {
        Error(where + ": unknown channel " + std::to_string(*channel));
        continue;
      }
      if (state_.subscriptions.count(*id)) {
        Error(where + ": subscription id " + std::to_string(*id) + " is in use");
        continue;
      }
      bool taken = false;
      for (const auto& [other, sub] : state_.subscriptions) taken = taken || sub.channel == *channel;
      if (taken) {
        Error(where + ": already subscribed to channel " + std::to_string(*channel));
        continue;
      }
      double hz = state_.default_sample_hz;
      if (s.contains("sampleHz")) {
        if (!s["sampleHz"].is_number() || !(s["sampleHz"].get<double>() >= 0.1 && s["sampleHz"].get<double>() <= 1e5)) {
          Error(where + ": \"sampleHz\" must be a number in [0.1, 100000] (messages per simulated second)");
          continue;
        }
        hz = s["sampleHz"].get<double>();
      }
      if (state_.subscriptions.size() >= state_.max_subscriptions) {
        Error(where + ": at most " + std::to_string(state_.max_subscriptions) + " subscriptions per client");
        continue;
      }
      state_.subscriptions[*id] = {*channel, hz};
      reply_.subscriptions_changed = true;
    }
  }

  void Unsubscribe(const json& m) {
    const json* ids = Array(m, "subscriptionIds", "unsubscribe");
    if (!ids) return;
    for (const json& v : *ids) {
      const auto id = AsU32(v);
      if (!id || !state_.subscriptions.erase(*id)) {
        Error("unsubscribe: unknown subscription " + v.dump());
        continue;
      }
      reply_.subscriptions_changed = true;
    }
  }

  void ClientAdvertise(const json& m) {
    const json* channels = Array(m, "channels", "advertise");
    if (!channels || !NeedToken("clientPublish")) return;
    const json sections = backend_.ParameterSections();
    for (std::size_t i = 0; i < channels->size(); ++i) {
      const json& c = (*channels)[i];
      const std::string where = "advertise: channels[" + std::to_string(i) + "]";
      if (!c.is_object() || !c.contains("id") || !c.contains("topic") || !c["topic"].is_string() ||
          !c.contains("encoding") || !c["encoding"].is_string()) {
        Error(where + " must be an object with \"id\", \"topic\" and \"encoding\"");
        continue;
      }
      const auto id = AsU32(c["id"]);
      std::string experiment;
      if (!id) {
        Error(where + ": \"id\" must be an integer in [0, 4294967295]");
      } else if (c["encoding"].get<std::string>() != "json") {
        Error(where + ": encoding must be \"json\"");
      } else if (!IsOperatorTopic(c["topic"].get<std::string>(), experiment) || !sections.contains(experiment)) {
        Error(where + ": a client channel must be /experiments/{id}/operator of an existing experiment");
      } else if (state_.client_channels.count(*id)) {
        Error(where + ": client channel id " + std::to_string(*id) + " is in use");
      } else if (state_.client_channels.size() >= state_.max_client_channels) {
        Error(where + ": at most " + std::to_string(state_.max_client_channels) + " client channels per client");
      } else {
        state_.client_channels[*id] = experiment;
      }
    }
  }

  void ClientUnadvertise(const json& m) {
    const json* ids = Array(m, "channelIds", "unadvertise");
    if (!ids) return;
    for (const json& v : *ids) {
      const auto id = AsU32(v);
      if (!id || !state_.client_channels.erase(*id)) Error("unadvertise: unknown client channel " + v.dump());
    }
  }

  // The names of a get/subscribe request (absent = empty = all); nullopt after an error.
  std::optional<std::vector<std::string>> Names(const json& m, const std::string& op) {
    std::vector<std::string> names;
    if (!m.contains("parameterNames")) return names;
    if (!m["parameterNames"].is_array()) {
      Error(op + ": \"parameterNames\" must be an array of strings");
      return std::nullopt;
    }
    if (m["parameterNames"].size() > state_.max_parameter_subscriptions) {
      Error(op + ": at most " + std::to_string(state_.max_parameter_subscriptions) + " names");
      return std::nullopt;
    }
    for (const json& n : m["parameterNames"]) {
      if (!n.is_string()) {
        Error(op + ": \"parameterNames\" must be an array of strings");
        return std::nullopt;
      }
      names.push_back(n.get<std::string>());
    }
    return names;
  }

  std::optional<std::optional<std::string>> RequestId(const json& m, const std::string& op) {
    if (!m.contains("id")) return std::optional<std::string>();
    if (!m["id"].is_string()) {
      Error(op + ": \"id\" must be a string");
      return std::nullopt;
    }
    return std::optional<std::string>(m["id"].get<std::string>());
  }

  // The current values of `names` (all when empty); unknown names are left out.
  std::map<std::string, json> Values(const json& sections, const std::vector<std::string>& names,
                                     std::vector<std::string>* unknown) {
    if (names.empty()) return FlattenParameters(sections);
    std::map<std::string, json> values;
    for (const std::string& n : names) {
      json v = ParameterAt(sections, n);
      if (v.is_null()) {
        if (unknown) unknown->push_back(n);
      } else {
        values[n] = std::move(v);
      }
    }
    return values;
  }

  void GetParameters(const json& m) {
    const auto names = Names(m, "getParameters");
    const auto id = RequestId(m, "getParameters");
    if (!names || !id) return;
    std::vector<std::string> unknown;
    const auto values = Values(backend_.ParameterSections(), *names, &unknown);
    if (!unknown.empty()) {
      std::string list;
      for (const auto& n : unknown) list += (list.empty() ? "" : ", ") + n;
      Send(Status(Level::kWarning, "getParameters: unknown parameters: " + list));
    }
    Send(ParameterValues(values, *id));
  }

  void SetParameters(const json& m) {
    const json* params = Array(m, "parameters", "setParameters");
    const auto id = RequestId(m, "setParameters");
    if (!params || !id || !NeedToken("setParameters")) return;
    const json sections = backend_.ParameterSections();
    std::string experiment;
    json body = json::object();
    std::vector<std::string> names;
    for (std::size_t i = 0; i < params->size(); ++i) {
      const json& p = (*params)[i];
      const std::string where = "setParameters: parameters[" + std::to_string(i) + "]";
      if (!p.is_object() || !p.contains("name") || !p["name"].is_string()) {
        return Error(where + " must be an object with a string \"name\"");
      }
      const std::string name = p["name"].get<std::string>();
      const auto parsed = ParseParameterName(name);
      if (!parsed || !sections.contains(parsed->experiment)) {
        return Error("setParameters: " + name + ": no such parameter (names: /experiments/{id}/environment|operator|estimator[.path])");
      }
      if (p.contains("type") && p["type"] == "byte_array") return Error("setParameters: " + name + ": byte_array values are not supported");
      if (experiment.empty()) experiment = parsed->experiment;
      if (parsed->experiment != experiment) {
        return Error("setParameters: one request may change one experiment (" + experiment + " and " + parsed->experiment + ")");
      }
      if (!body.contains(parsed->section)) {
        const json& current = sections[experiment];
        body[parsed->section] = current.contains(parsed->section) ? current[parsed->section] : json::object();
      }
      // Walk to the parent of the leaf, creating objects as PATCH bodies would have them.
      json* node = &body[parsed->section];
      bool ok = true;
      for (std::size_t k = 0; ok && k + 1 < parsed->path.size(); ++k) {
        if (node->is_null()) *node = json::object();
        if (!node->is_object()) ok = false;
        else node = &(*node)[parsed->path[k]];
      }
      if (!ok || (!parsed->path.empty() && !node->is_null() && !node->is_object())) {
        return Error("setParameters: " + name + ": its parent is not an object");
      }
      if (parsed->path.empty()) {
        if (!p.contains("value")) return Error("setParameters: " + name + ": a section cannot be unset");
        *node = p["value"];
      } else if (!p.contains("value")) {
        if (node->is_object()) node->erase(parsed->path.back());
      } else {
        if (node->is_null()) *node = json::object();
        (*node)[parsed->path.back()] = p["value"];
      }
      names.push_back(name);
    }
    if (experiment.empty()) {
      if (*id) Send(ParameterValues({}, *id));
      return;
    }
    if (const auto failure = backend_.Patch(experiment, body)) {
      Error("setParameters: /experiments/" + experiment + "/" + failure->field + " rejected, nothing changed: " +
            failure->detail);
      if (*id) Send(ParameterValues(Values(sections, names, nullptr), *id));
      return;
    }
    if (*id) Send(ParameterValues(Values(backend_.ParameterSections(), names, nullptr), *id));
  }

  void SubscribeParameters(const json& m, bool subscribe) {
    const std::string op = subscribe ? "subscribeParameterUpdates" : "unsubscribeParameterUpdates";
    const auto names = Names(m, op);
    if (!names) return;
    if (!subscribe) {
      if (names->empty()) state_.parameter_subscriptions.clear();
      for (const std::string& n : *names) state_.parameter_subscriptions.erase(n);
      return;
    }
    const json sections = backend_.ParameterSections();
    std::vector<std::string> wanted = *names;
    if (wanted.empty()) {
      for (const auto& [n, v] : FlattenParameters(sections)) wanted.push_back(n);
    }
    for (const std::string& n : wanted) {
      if (state_.parameter_subscriptions.count(n)) continue;
      if (state_.parameter_subscriptions.size() >= state_.max_parameter_subscriptions) {
        return Error(op + ": at most " + std::to_string(state_.max_parameter_subscriptions) + " parameter subscriptions");
      }
      state_.parameter_subscriptions[n] = ParameterAt(sections, n);
    }
  }

  SessionState& state_;
  Backend& backend_;
  const std::int64_t now_ns_;
  Reply reply_;
};

}  // namespace

Reply HandleClientMessage(SessionState& state, std::string_view message, bool binary, Backend& backend,
                          std::int64_t now_ns) {
  try {
    return Handler(state, backend, now_ns).Run(message, binary);
  } catch (const std::exception& e) {  // a backend failure: report it, keep the connection
    Reply r;
    r.frames.push_back({Status(Level::kError, std::string("internal error: ") + e.what()), false});
    return r;
  }
}

}  // namespace haptics::server::foxglove
