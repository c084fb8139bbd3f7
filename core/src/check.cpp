#include "haptics/check.h"

#include <charconv>
#include <cmath>

#include "haptics/bilateral.h"
#include "haptics/plant.h"

namespace haptics {

std::string JoinPath(std::string_view prefix, std::string_view key) {
  if (prefix.empty()) return std::string(key);
  std::string out(prefix);
  if (!key.empty() && key.front() != '[') out += '.';
  out += key;
  return out;
}

std::string FormatNumber(double value) {
  char buffer[32];
  auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  return ec == std::errc() ? std::string(buffer, end) : std::string("?");
}

void CheckRange(std::string_view path, double value, double lo, double hi) {
  if (!std::isfinite(value) || value < lo || value > hi) {
    throw ParamError(std::string(path), FormatNumber(value) + " is out of range: must be a finite number in [" +
                                            FormatNumber(lo) + ", " + FormatNumber(hi) + "]");
  }
}

void CheckPositive(std::string_view path, double value, double hi) {
  if (!std::isfinite(value) || value <= 0.0 || value > hi) {
    throw ParamError(std::string(path), FormatNumber(value) + " is out of range: must be a finite number in (0, " +
                                            FormatNumber(hi) + "]");
  }
}

void CheckCount(std::string_view path, long long value, long long lo, long long hi) {
  if (value < lo || value > hi) {
    throw ParamError(std::string(path), std::to_string(value) + " is out of range: must be an integer in [" +
                                            std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
}

void MotorParams::Validate(std::string_view path) const {
  CheckPositive(JoinPath(path, "mass"), mass, 1e3);
  CheckPositive(JoinPath(path, "mass_nominal"), mass_nominal, 1e3);
  CheckPositive(JoinPath(path, "kt"), kt, 1e4);
  CheckPositive(JoinPath(path, "kt_nominal"), kt_nominal, 1e4);
  CheckRange(JoinPath(path, "viscous"), viscous, 0.0, 1e4);
  CheckRange(JoinPath(path, "coulomb"), coulomb, 0.0, 1e3);
  CheckPositive(JoinPath(path, "coulomb_velocity"), coulomb_velocity, 1.0);
  CheckCount(JoinPath(path, "substeps"), substeps, 1, 100);
}

void ControllerParams::Validate(std::string_view path) const {
  CheckRange(JoinPath(path, "kp"), kp, 0.0, 1e8);
  CheckRange(JoinPath(path, "kv"), kv, 0.0, 1e5);
  CheckRange(JoinPath(path, "kf"), kf, 0.0, 1e3);
}

}  // namespace haptics
