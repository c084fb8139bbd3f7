// The Foxglove WebSocket session (ws://HOST:PORT/api/v1/foxglove, subprotocol
// foxglove.websocket.v1): serverInfo and advertisements on accept, client messages
// through the pure handler (foxglove_protocol.h), telemetry batches from the hub
// (foxglove_hub.h). One write in flight; the queue is bounded in batches and bytes
// like the own stream's, and the oldest queued telemetry batch is dropped and counted.
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/websocket.hpp>
#include <deque>
#include <set>

#include "foxglove_backend.h"
#include "haptics/check.h"
#include "sessions.h"
#include "ws_common.h"

namespace haptics::server {

namespace websocket = beast::websocket;
namespace net = boost::asio;

namespace {

constexpr auto kParameterPoll = std::chrono::milliseconds(100);

class FoxgloveSession : public std::enable_shared_from_this<FoxgloveSession> {
 public:
  FoxgloveSession(tcp::socket&& socket, App& app, FoxgloveGrant grant, std::shared_ptr<void> slot)
      : ws_(std::move(socket)),
        timer_(ws_.get_executor()),
        app_(app),
        backend_(app),
        grant_(std::move(grant)),
        slot_(std::move(slot)),
        use_(ws_.get_executor(), app.config().limits.ws_unused_timeout_s) {
    app_.counters().connections += 1;
    const Limits& L = app_.config().limits;
    state_.may_operate = grant_.may_operate;
    state_.default_sample_hz = grant_.sample_hz;
    state_.max_subscriptions = 2 * static_cast<std::size_t>(L.max_experiments);
    state_.subscription_changes = RateBudget(L.ws_subscriptions_per_s);
  }
  ~FoxgloveSession() { app_.counters().connections -= 1; }

  void Run(http::request<http::string_body> req) {
    ConfigureStream(ws_, app_.config().limits, foxglove::kSubprotocol);  // TCP_NODELAY: many small messages per batch
    ws_.async_accept(req, beast::bind_front_handler(&FoxgloveSession::OnAccept, shared_from_this()));
  }

  //! On the I/O thread: queue one batch; when full (batches or bytes) drop the oldest
  //! queued telemetry batch, else this one if it is telemetry.
  void Send(std::shared_ptr<const FoxgloveBatch> batch, bool from_publisher) {
    if (from_publisher) {
      link_->transit_batches -= 1;
      link_->transit_bytes -= static_cast<std::int64_t>(batch->bytes);
    }
    if (closed_) return;
    const auto full = [&] {
      return static_cast<int>(queue_.size()) >= link_->queue_frames ||
             (queued_bytes_ + batch->bytes > link_->queue_bytes && queue_.size() > 1);
    };
    while (full()) {
      auto it = queue_.begin() + 1;  // queue_[0] is being written
      while (it != queue_.end() && !(*it)->telemetry) ++it;
      if (it == queue_.end()) break;
      link_->dropped_batches += 1;
      link_->dropped_messages += (*it)->messages;
      queued_bytes_ -= (*it)->bytes;
      queue_.erase(it);
    }
    if (full() && batch->telemetry) {
      link_->dropped_batches += 1;
      link_->dropped_messages += batch->messages;
      return;
    }
    queued_bytes_ += batch->bytes;
    queue_.push_back(std::move(batch));
    if (queue_.size() == 1) {
      use_.Progress(false);
      DoWrite();
    }
  }

 private:
  void SendControl(std::vector<foxglove::Frame> frames) {
    if (frames.empty()) return;
    auto b = std::make_shared<FoxgloveBatch>();
    for (const auto& f : frames) b->bytes += f.bytes.size();
    b->frames = std::move(frames);
    Send(std::move(b), false);
  }

  void OnAccept(beast::error_code ec) {
    if (ec) return;
    link_ = std::make_shared<FoxgloveLink>();
    const Limits& L = app_.config().limits;
    link_->queue_frames = L.ws_queue_frames;
    link_->queue_bytes = L.ws_queue_bytes;
    link_->frame_hz = grant_.frame_hz;
    std::weak_ptr<FoxgloveSession> weak = shared_from_this();
    auto executor = ws_.get_executor();
    link_->send = [weak, executor](std::shared_ptr<const FoxgloveBatch> b) {
      net::post(executor, [weak, b = std::move(b)]() mutable {
        if (auto s = weak.lock()) s->Send(std::move(b), true);
      });
    };
    link_->channels_changed = [weak, executor] {
      net::post(executor, [weak] {
        if (auto s = weak.lock()) s->OnChannelsChanged();
      });
    };
    link_->close = [weak, executor] {
      net::post(executor, [weak] {
        if (auto s = weak.lock()) s->CloseWith("server shutting down", websocket::close_code::going_away);
      });
    };
    app_.foxglove().Attach(link_);
    attached_ = true;
    SendControl({{foxglove::ServerInfo("haptic-server", grant_.session_id, grant_.may_operate), false}});
    OnChannelsChanged();
    DoRead();
    PollParameters();
    // Of use while it holds a subscription (channels or parameters) or a client channel,
    // and reads what it gets.
    use_.Start(
        weak_from_this(),
        [this] {
          return !state_.subscriptions.empty() || !state_.parameter_subscriptions.empty() ||
                 !state_.client_channels.empty();
        },
        [this](UseWatch::Unused why) {
          if (why == UseWatch::Unused::kWantsNothing) {
            return CloseWith("no subscription for " + FormatNumber(app_.config().limits.ws_unused_timeout_s) +
                             " s (limits.ws_unused_timeout_s)");
          }
          closed_ = true;
          beast::get_lowest_layer(ws_).close();  // no close frame: it would wait behind the write that never ends
        });
  }

  // Advertises new channels, unadvertises gone ones, drops what referred to them.
  void OnChannelsChanged() {
    if (closed_) return;
    std::vector<foxglove::Channel> added;
    std::set<std::uint32_t> now;
    std::set<std::string> experiments;
    for (const foxglove::Channel& c : app_.foxglove().Channels()) {
      now.insert(c.id);
      experiments.insert(c.experiment);
      if (!advertised_.count(c.id)) added.push_back(c);
    }
    std::vector<std::uint32_t> removed;
    for (std::uint32_t id : advertised_) {
      if (!now.count(id)) removed.push_back(id);
    }
    advertised_ = now;
    bool subs_changed = false;
    for (auto it = state_.subscriptions.begin(); it != state_.subscriptions.end();) {
      if (!now.count(it->second.channel)) {
        it = state_.subscriptions.erase(it);
        subs_changed = true;
      } else {
        ++it;
      }
    }
    for (auto it = state_.client_channels.begin(); it != state_.client_channels.end();) {
      it = experiments.count(it->second) ? std::next(it) : state_.client_channels.erase(it);
    }
    if (subs_changed) link_->SetSubscriptions(state_.subscriptions);
    std::vector<foxglove::Frame> frames;
    if (!removed.empty()) frames.push_back({foxglove::Unadvertise(removed), false});
    if (!added.empty()) frames.push_back({foxglove::Advertise(added), false});
    SendControl(std::move(frames));
  }

  void PollParameters() {
    timer_.expires_after(kParameterPoll);
    timer_.async_wait([weak = weak_from_this()](beast::error_code ec) {
      auto s = weak.lock();
      if (ec || !s || s->closed_) return;
      if (!s->state_.parameter_subscriptions.empty()) {
        if (auto f = foxglove::ParameterUpdates(s->state_, s->backend_.ParameterSections())) s->SendControl({*f});
      }
      s->PollParameters();
    });
  }

  void DoRead() { ws_.async_read(buffer_, beast::bind_front_handler(&FoxgloveSession::OnRead, shared_from_this())); }

  void OnRead(beast::error_code ec, std::size_t) {
    if (ec) return Finish();
    const std::string message = beast::buffers_to_string(buffer_.data());
    buffer_.consume(buffer_.size());
    foxglove::Reply reply = foxglove::HandleClientMessage(state_, message, !ws_.got_text(), backend_, MonotonicNs());
    if (reply.subscriptions_changed) link_->SetSubscriptions(state_.subscriptions);
    SendControl(std::move(reply.frames));
    if (!reply.close_reason.empty()) return CloseWith(reply.close_reason);
    DoRead();
  }

  void CloseWith(const std::string& reason, websocket::close_code code = websocket::close_code::policy_error) {
    if (closing_ || closed_) return;
    closing_ = true;
    // After the queued replies: the client sees why.
    close_reason_ = reason;
    close_code_ = code;
    if (queue_.empty()) DoClose();
  }
  void DoClose() {
    closed_ = true;
    ws_.async_close(websocket::close_reason(close_code_, close_reason_),
                    [self = shared_from_this()](beast::error_code) { self->Finish(); });
  }

  void DoWrite() {
    const foxglove::Frame& f = queue_.front()->frames[frame_];
    ws_.binary(f.binary);
    ws_.async_write(net::buffer(f.bytes), beast::bind_front_handler(&FoxgloveSession::OnWrite, shared_from_this()));
  }

  void OnWrite(beast::error_code ec, std::size_t) {
    if (ec) return Finish();
    const FoxgloveBatch& b = *queue_.front();
    if (b.frames[frame_].binary) link_->sent_messages += 1;
    if (++frame_ < b.frames.size()) {
      use_.Progress(false);
      return DoWrite();
    }
    frame_ = 0;
    queued_bytes_ -= b.bytes;
    queue_.pop_front();
    use_.Progress(queue_.empty());
    if (!queue_.empty() && !closed_) return DoWrite();
    if (queue_.empty() && closing_ && !closed_) DoClose();
  }

  void Finish() {
    closed_ = true;
    timer_.cancel();
    use_.Stop();
    if (attached_) {
      attached_ = false;
      app_.foxglove().Detach(link_.get());
    }
  }

  websocket::stream<beast::tcp_stream> ws_;
  net::steady_timer timer_;
  beast::flat_buffer buffer_;
  App& app_;
  FoxgloveBackend backend_;
  FoxgloveGrant grant_;
  std::shared_ptr<void> slot_;  //!< the connection slot (connection_limits.h), held for the session's life
  foxglove::SessionState state_;
  std::shared_ptr<FoxgloveLink> link_;
  std::set<std::uint32_t> advertised_;
  std::deque<std::shared_ptr<const FoxgloveBatch>> queue_;
  std::size_t frame_ = 0;  //!< next frame of queue_.front() to write
  std::size_t queued_bytes_ = 0;
  bool closed_ = false, closing_ = false, attached_ = false;
  std::string close_reason_;
  websocket::close_code close_code_ = websocket::close_code::policy_error;
  UseWatch use_;
};

}  // namespace

void RunFoxgloveSession(tcp::socket&& socket, App& app, FoxgloveGrant grant, http::request<http::string_body> req,
                        std::shared_ptr<void> slot) {
  std::make_shared<FoxgloveSession>(std::move(socket), app, std::move(grant), std::move(slot))->Run(std::move(req));
}

}  // namespace haptics::server
