#include "args.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include "haptics/check.h"
#include "haptics/json_reader.h"

namespace hapticsim {

using haptics::ParamError;
using nlohmann::json;

const std::string& Args::Get(const std::string& name) const {
  const auto it = values.find(name);
  if (it == values.end()) throw ParamError("--" + name, "is required");
  return it->second.back();
}

const std::vector<std::string>& Args::All(const std::string& name) const {
  static const std::vector<std::string> kNone;
  const auto it = values.find(name);
  return it == values.end() ? kNone : it->second;
}

double Args::Number(const std::string& name, double fallback, double lo, double hi) const {
  if (!Has(name)) return fallback;
  const std::string& text = Get(name);
  std::size_t used = 0;
  double value = 0.0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size()) throw ParamError("--" + name, "\"" + text + "\" is not a number");
  haptics::CheckRange("--" + name, value, lo, hi);
  return value;
}

std::uint64_t Args::Unsigned(const std::string& name, std::uint64_t fallback) const {
  if (!Has(name)) return fallback;
  const std::string& text = Get(name);
  std::uint64_t value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size()) {
    throw ParamError("--" + name, "\"" + text + "\" is not an integer in [0, 18446744073709551615]");
  }
  return value;
}

long long Args::Integer(const std::string& name, long long fallback, long long lo, long long hi) const {
  const double value = Number(name, static_cast<double>(fallback), static_cast<double>(lo), static_cast<double>(hi));
  if (value != std::floor(value)) throw ParamError("--" + name, "must be an integer");
  return static_cast<long long>(value);
}

Args Parse(int argc, char** argv, const std::map<std::string, bool>& known) {
  Args args;
  args.command = argv[1];
  for (int i = 2; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg.rfind("--", 0) != 0) throw ParamError(arg, "unexpected argument");
    const std::string name = arg.substr(2);
    const auto it = known.find(name);
    if (it == known.end()) throw ParamError(arg, "unknown option for " + args.command);
    if (!it->second) {
      args.flags[name] = true;
      continue;
    }
    if (i + 1 >= argc) throw ParamError(arg, "needs a value");
    args.values[name].push_back(argv[++i]);
  }
  return args;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ParamError(path, "cannot open file");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

haptics::LoadOptions FileModels() {
  return {[](const std::string& name) { return haptics::ParseJson(ReadFile(name), name); }};
}

json ConfigJson(const Args& args) {
  json j = args.Has("config") ? haptics::ParseJson(ReadFile(args.Get("config")), args.Get("config"))
                              : haptics::DefaultConfigJson();
  for (const std::string& assignment : args.All("set")) {
    const std::size_t eq = assignment.find('=');
    if (eq == std::string::npos) throw ParamError("--set " + assignment, "expected path=value");
    haptics::SetByPath(j, assignment.substr(0, eq), assignment.substr(eq + 1));
  }
  return j;
}

}  // namespace hapticsim
