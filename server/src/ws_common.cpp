#include "ws_common.h"

#include <algorithm>

namespace haptics::server {

namespace beast = boost::beast;
namespace websocket = beast::websocket;

void ConfigureStream(websocket::stream<beast::tcp_stream>& ws, const Limits& limits, std::string_view subprotocol) {
  websocket::stream_base::timeout t{};
  t.handshake_timeout = std::chrono::seconds(10);
  t.idle_timeout = std::chrono::milliseconds(static_cast<long long>(limits.ws_idle_timeout_s * 1000));
  t.keep_alive_pings = true;
  ws.set_option(t);
  ws.read_message_max(limits.ws_message_bytes);
  ws.auto_fragment(false);  // one frame per message; permessage-deflate stays off (default)
  ws.set_option(websocket::stream_base::decorator([subprotocol = std::string(subprotocol)](websocket::response_type& res) {
    res.set(beast::http::field::server, "haptic-server");
    if (!subprotocol.empty()) res.set(beast::http::field::sec_websocket_protocol, subprotocol);
  }));
  beast::get_lowest_layer(ws).expires_never();
  // Telemetry is latency-bound: without TCP_NODELAY a frame written while the previous
  // one is not yet acknowledged waits for the peer's delayed ACK (Nagle).
  beast::error_code ignored;
  beast::get_lowest_layer(ws).socket().set_option(boost::asio::ip::tcp::no_delay(true), ignored);
}

UseWatch::UseWatch(const boost::asio::any_io_executor& executor, double timeout_s)
    : timer_(executor),
      timeout_(std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s))),
      // Checked four times per timeout: a session of no use goes within 1.25 timeouts.
      period_(std::max<Clock::duration>(timeout_ / 4, std::chrono::milliseconds(50))) {}

void UseWatch::Start(std::weak_ptr<void> owner, std::function<bool()> wanted, std::function<void(Unused)> on_unused) {
  owner_ = std::move(owner);
  wanted_ = std::move(wanted);
  on_unused_ = std::move(on_unused);
  wanted_at_ = progress_at_ = Clock::now();
  Arm();
}

void UseWatch::Stop() {
  stopped_ = true;
  timer_.cancel();
}

void UseWatch::Progress(bool queue_empty) {
  progress_at_ = Clock::now();
  writing_ = !queue_empty;
}

void UseWatch::Arm() {
  timer_.expires_after(period_);
  // The owner holds this watch: alive while the owner is (a wait that completed just
  // before the session ended still runs, and finds it gone).
  timer_.async_wait([this, owner = owner_](beast::error_code ec) {
    const auto alive = owner.lock();
    if (!ec && alive && !stopped_) Check();
  });
}

void UseWatch::Check() {
  const auto now = Clock::now();
  if (writing_ && now - progress_at_ >= timeout_) return on_unused_(Unused::kDoesNotRead);  // the last call
  if (wanted_()) wanted_at_ = now;
  if (!told_wants_nothing_ && now - wanted_at_ >= timeout_) {
    told_wants_nothing_ = true;
    on_unused_(Unused::kWantsNothing);  // the session closes politely; a client that does not read that either is
  }                                     // still closed as kDoesNotRead
  Arm();
}

}  // namespace haptics::server
