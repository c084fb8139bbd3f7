// A token bucket: events at `per_s` per second on average, at most one second's worth
// (and at least one) in a burst. Used to bound what one WebSocket client may ask of
// the server per second (subscription changes). Pure: the caller passes the time.
#pragma once

#include <algorithm>
#include <cstdint>

namespace haptics::server {

class RateBudget {
 public:
  RateBudget() = default;  //!< no limit
  explicit RateBudget(double per_s) : per_s_(per_s), tokens_(std::max(1.0, per_s)) {}

  //! Takes one event at `now_ns` (a monotonic clock [ns]); false (and nothing taken)
  //! when the budget is spent.
  bool Take(std::int64_t now_ns) {
    if (per_s_ <= 0) return true;
    if (seen_) {
      const double refill = per_s_ * 1e-9 * static_cast<double>(std::max<std::int64_t>(0, now_ns - last_ns_));
      tokens_ = std::min(std::max(1.0, per_s_), tokens_ + refill);
    }
    seen_ = true;
    last_ns_ = now_ns;
    if (tokens_ < 1) return false;
    tokens_ -= 1;
    return true;
  }
  double per_s() const { return per_s_; }

 private:
  double per_s_ = 0;  //!< <= 0: no limit
  double tokens_ = 0;
  std::int64_t last_ns_ = 0;
  bool seen_ = false;
};

}  // namespace haptics::server
