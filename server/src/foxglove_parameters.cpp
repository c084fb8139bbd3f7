// Foxglove parameters: the leaves of each experiment's environment, operator and
// estimator configuration, by name (foxglove_protocol.h).
#include "foxglove_protocol.h"

namespace haptics::server::foxglove {

using nlohmann::json;

namespace {

constexpr const char* kSections[] = {"environment", "operator", "estimator"};

void Flatten(const json& node, const std::string& name, std::map<std::string, json>& out) {
  if (node.is_object() && !node.empty()) {
    for (const auto& [k, v] : node.items()) Flatten(v, name + "." + k, out);
  } else {
    out[name] = node;
  }
}

}  // namespace

std::optional<ParameterName> ParseParameterName(const std::string& name) {
  static const std::string prefix = "/experiments/";
  if (name.rfind(prefix, 0) != 0) return std::nullopt;
  const std::size_t slash = name.find('/', prefix.size());
  if (slash == std::string::npos || slash == prefix.size()) return std::nullopt;
  ParameterName p;
  p.experiment = name.substr(prefix.size(), slash - prefix.size());
  const std::string rest = name.substr(slash + 1);
  std::size_t start = 0;
  std::vector<std::string> parts;
  while (true) {
    const std::size_t dot = rest.find('.', start);
    parts.push_back(rest.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
    if (parts.back().empty()) return std::nullopt;
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  p.section = parts[0];
  bool known = false;
  for (const char* s : kSections) known = known || p.section == s;
  if (!known) return std::nullopt;
  p.path.assign(parts.begin() + 1, parts.end());
  return p;
}

json ParameterAt(const json& sections, const std::string& name) {
  const auto p = ParseParameterName(name);
  if (!p || !sections.is_object() || !sections.contains(p->experiment)) return nullptr;
  const json* node = &sections[p->experiment];
  if (!node->is_object() || !node->contains(p->section)) return nullptr;
  node = &(*node)[p->section];
  for (const std::string& key : p->path) {
    if (!node->is_object() || !node->contains(key)) return nullptr;
    node = &(*node)[key];
  }
  return *node;
}

std::map<std::string, json> FlattenParameters(const json& sections) {
  std::map<std::string, json> out;
  if (!sections.is_object()) return out;
  for (const auto& [id, e] : sections.items()) {
    if (!e.is_object()) continue;
    for (const char* s : kSections) {
      if (e.contains(s)) Flatten(e[s], "/experiments/" + id + "/" + s, out);
    }
  }
  return out;
}

std::optional<Frame> ParameterUpdates(SessionState& state, const json& sections) {
  std::map<std::string, json> changed;
  for (auto& [name, last] : state.parameter_subscriptions) {
    json now = ParameterAt(sections, name);
    if (now != last) {
      changed[name] = now;
      last = std::move(now);
    }
  }
  if (changed.empty()) return std::nullopt;
  return Frame{ParameterValues(changed, std::nullopt), false};
}

}  // namespace haptics::server::foxglove
