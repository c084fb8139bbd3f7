// What every hapticsim command shares: its options, files and the configuration JSON.
#pragma once

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "haptics/config.h"

namespace hapticsim {

//! Command-line options: repeated flags (--set, --data, --grid) keep every value in order.
struct Args {
  std::string command;
  std::map<std::string, std::vector<std::string>> values;
  std::map<std::string, bool> flags;

  bool Has(const std::string& name) const { return values.count(name) > 0; }
  //! The last value of --name; ParamError "is required" when absent.
  const std::string& Get(const std::string& name) const;
  //! Every value of a repeated --name, in order (empty when absent).
  const std::vector<std::string>& All(const std::string& name) const;
  //! A finite number in [lo, hi], or `fallback` when absent.
  double Number(const std::string& name, double fallback, double lo, double hi) const;
  //! A non-negative integer of the full 64-bit range (a seed).
  std::uint64_t Unsigned(const std::string& name, std::uint64_t fallback) const;
  //! An integer in [lo, hi], or `fallback` when absent.
  long long Integer(const std::string& name, long long fallback, long long lo, long long hi) const;
};

//! Parses argv[2...] of command argv[1]; `known` maps option names to whether they take a value.
Args Parse(int argc, char** argv, const std::map<std::string, bool>& known);

//! The whole file; ParamError naming `path` when it cannot be read.
std::string ReadFile(const std::string& path);

//! Network environments whose `model` is a file name load that file.
haptics::LoadOptions FileModels();

//! The configuration JSON: --config FILE (or the built-in default) with every --set applied.
nlohmann::json ConfigJson(const Args& args);

}  // namespace hapticsim
