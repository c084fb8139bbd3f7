#include "foxglove_hub.h"

#include <algorithm>

#include "haptics/telemetry_mcap.h"

namespace haptics::server {

void FoxgloveLink::SetSubscriptions(const std::map<std::uint32_t, foxglove::Subscription>& subs) {
  std::lock_guard lock(mu);
  subscriptions = subs;
  ++version;
}

void FoxgloveLink::Post(std::shared_ptr<const FoxgloveBatch> batch) {
  const auto size = static_cast<std::int64_t>(batch->bytes);
  if (!send || transit_batches.load() >= queue_frames ||
      transit_bytes.load() + size > static_cast<std::int64_t>(queue_bytes)) {
    dropped_batches += 1;
    dropped_messages += batch->messages;
    return;
  }
  transit_batches += 1;
  transit_bytes += size;
  send(std::move(batch));
}

void FoxgloveHub::SyncExperiments(const std::vector<std::string>& ids) {
  std::vector<std::shared_ptr<FoxgloveLink>> notify;
  {
    std::lock_guard lock(mu_);
    bool changed = false;
    for (auto it = channels_.begin(); it != channels_.end();) {
      if (!std::binary_search(ids.begin(), ids.end(), it->first)) {
        it = channels_.erase(it);
        changed = true;
      } else {
        ++it;
      }
    }
    for (const std::string& id : ids) {
      if (channels_.count(id)) continue;
      channels_[id] = {next_channel_, next_channel_ + 1};
      next_channel_ += 2;
      changed = true;
    }
    if (changed) notify = links_;
  }
  for (const auto& link : notify) {
    if (link->channels_changed) link->channels_changed();
  }
}

std::vector<foxglove::Channel> FoxgloveHub::Channels() const {
  std::lock_guard lock(mu_);
  std::vector<foxglove::Channel> out;
  for (const auto& [id, c] : channels_) {
    out.push_back({c.telemetry, id, foxglove::Channel::Kind::kTelemetry});
    out.push_back({c.status, id, foxglove::Channel::Kind::kStatus});
  }
  return out;
}

void FoxgloveHub::Attach(const std::shared_ptr<FoxgloveLink>& link) {
  std::lock_guard lock(mu_);
  links_.push_back(link);
}

void FoxgloveHub::Detach(const FoxgloveLink* link) {
  std::lock_guard lock(mu_);
  links_.erase(std::remove_if(links_.begin(), links_.end(), [link](const auto& l) { return l.get() == link; }),
               links_.end());
}

std::size_t FoxgloveHub::clients() const {
  std::lock_guard lock(mu_);
  return links_.size();
}

void FoxgloveHub::CloseAll() {
  for (const auto& link : Links()) {
    if (link->close) link->close();
  }
}

std::vector<std::shared_ptr<FoxgloveLink>> FoxgloveHub::Links() const {
  std::lock_guard lock(mu_);
  return links_;
}

// Publisher: picks up changed subscriptions, keeping the sampling grid of those that stay.
void FoxgloveHub::Sync(FoxgloveLink& link) {
  std::lock_guard lock(link.mu);
  if (link.seen_version == link.version) return;
  link.seen_version = link.version;
  std::map<std::uint32_t, FoxgloveLink::Decimation> next;
  for (const auto& [id, s] : link.subscriptions) {
    FoxgloveLink::Decimation d;
    const auto old = link.decimation.find(id);
    if (old != link.decimation.end() && old->second.channel == s.channel) d = old->second;
    d.channel = s.channel;
    d.sample_hz = s.sample_hz;
    next[id] = d;
  }
  link.decimation = std::move(next);
}

std::uint32_t FoxgloveHub::ChannelLinks(const std::string& experiment, bool status,
                                        std::vector<std::shared_ptr<FoxgloveLink>>& links) {
  std::lock_guard lock(mu_);
  const auto it = channels_.find(experiment);
  if (it == channels_.end() || links_.empty()) return 0;
  links = links_;
  return status ? it->second.status : it->second.telemetry;
}

void FoxgloveHub::SampleRates(const std::string& experiment, std::vector<double>& out) {
  std::vector<std::shared_ptr<FoxgloveLink>> links;
  const std::uint32_t channel = ChannelLinks(experiment, false, links);
  if (channel == 0) return;
  for (const auto& link : links) {
    Sync(*link);
    for (const auto& [id, d] : link->decimation) {
      if (d.channel == channel) out.push_back(d.sample_hz);
    }
  }
}

void FoxgloveHub::Publish(const std::string& experiment, const std::vector<TelemetryRecord>& records, double dt,
                          std::int64_t now_ns) {
  std::vector<std::shared_ptr<FoxgloveLink>> links;
  const std::uint32_t channel = ChannelLinks(experiment, false, links);
  if (channel == 0) return;
  // The (link, subscription) pairs on this channel.
  struct Target {
    FoxgloveLink* link;
    std::uint32_t subscription;
    FoxgloveLink::Decimation* d;
  };
  std::vector<Target> targets;
  for (const auto& link : links) {
    Sync(*link);
    if (now_ns - link->budget_ns >= 0) {  // refill the budget, at most one second's worth
      link->budget = std::min(link->messages_per_s,
                              link->budget + link->messages_per_s * static_cast<double>(now_ns - link->budget_ns) * 1e-9);
      link->budget_ns = now_ns;
    }
    for (auto& [id, d] : link->decimation) {
      if (d.channel == channel) targets.push_back({link.get(), id, &d});
    }
  }
  if (targets.empty()) return;
  for (const TelemetryRecord& r : records) {
    payload_.clear();
    const std::uint64_t ns = TimeToNs(r.t);
    for (Target& target : targets) {
      FoxgloveLink::Decimation& d = *target.d;
      if (r.t < d.last_t) d.next_sample_t = 0;  // reset: a new run begins
      d.last_t = r.t;
      // The own stream's rule: rows on a grid of simulated time.
      if (r.t + 0.5 * dt < d.next_sample_t) continue;
      const double period = 1.0 / d.sample_hz;
      d.next_sample_t += period;
      if (d.next_sample_t < r.t || d.next_sample_t > r.t + 2 * period) d.next_sample_t = r.t + period;
      FoxgloveLink& link = *target.link;
      if (link.budget < 1) {
        link.dropped_messages += 1;
        continue;
      }
      link.budget -= 1;
      if (payload_.empty()) AppendJsonObject(payload_, r);
      link.pending.frames.push_back({foxglove::MessageData(target.subscription, ns, payload_), true});
      link.pending.bytes += link.pending.frames.back().bytes.size();
      link.pending.messages += 1;
      link.pending.telemetry = true;
      link.pending_time_ns = std::max(link.pending_time_ns, ns);
      link.has_time = true;
      if (link.pending.messages >= FoxgloveLink::kBatchMessages) {
        link.pending.frames.push_back({foxglove::Time(link.pending_time_ns), true});
        link.Post(std::make_shared<const FoxgloveBatch>(std::move(link.pending)));
        link.pending = {};
      }
    }
  }
}

void FoxgloveHub::PublishStatus(const std::string& experiment, const nlohmann::json& status, double t) {
  std::vector<std::shared_ptr<FoxgloveLink>> links;
  const std::uint32_t channel = ChannelLinks(experiment, true, links);
  if (channel == 0) return;
  for (const auto& link : links) {
    Sync(*link);
    for (const auto& [id, d] : link->decimation) {
      if (d.channel != channel) continue;
      nlohmann::json s = status;
      s["drops"] = {{"batches", link->dropped_batches.load()}, {"messages", link->dropped_messages.load()}};
      FoxgloveBatch b;
      b.frames.push_back({foxglove::MessageData(id, TimeToNs(t), s.dump()), true});
      b.bytes = b.frames.back().bytes.size();
      b.messages = 1;
      link->Post(std::make_shared<const FoxgloveBatch>(std::move(b)));
    }
  }
}

void FoxgloveHub::Flush(std::int64_t now_ns, bool force) {
  for (const auto& link : Links()) {
    if (link->pending.messages == 0 || (!force && now_ns < link->next_flush_ns)) continue;
    const auto period = static_cast<std::int64_t>(1e9 / link->frame_hz);
    link->next_flush_ns += period;
    if (link->next_flush_ns < now_ns) link->next_flush_ns = now_ns + period;
    // The time message last: Foxglove's clock is the experiment's simulated time.
    link->pending.frames.push_back({foxglove::Time(link->pending_time_ns), true});
    link->pending.bytes += 9;
    link->Post(std::make_shared<const FoxgloveBatch>(std::move(link->pending)));
    link->pending = {};
  }
}

}  // namespace haptics::server
