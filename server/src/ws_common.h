// What both WebSocket sessions (ws_session.cpp, foxglove_session.cpp) share: the
// stream's options from the limits, and the watch that closes a client of no use.
//
// A client that answers pings keeps Beast's idle timeout (limits.ws_idle_timeout_s)
// satisfied for ever, and so does one that sends a pong now and then without reading
// anything. The UseWatch closes, after limits.ws_unused_timeout_s, a session that
//   - asks for nothing (the session's `wanted()` is false: a Foxglove client without a
//     subscription or a client channel), or
//   - does not read what it asked for: frames are queued and none has been written out
//     in that time (its TCP window stays shut).
// The per-address connection cap (connection_limits.h) bounds the clients that do both.
#pragma once

#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <functional>
#include <memory>
#include <string_view>

#include "server_config.h"

namespace haptics::server {

//! Timeouts (handshake 10 s, idle with keep-alive pings), the message limit, one frame
//! per message, the Server header and, if not empty, the subprotocol of the answer;
//! TCP_NODELAY.
void ConfigureStream(boost::beast::websocket::stream<boost::beast::tcp_stream>& ws, const Limits& limits,
                     std::string_view subprotocol);

class UseWatch {
 public:
  using Clock = std::chrono::steady_clock;
  enum class Unused { kWantsNothing, kDoesNotRead };

  UseWatch(const boost::asio::any_io_executor& executor, double timeout_s);

  //! Starts watching the session `owner` (of which the watch is a member). `wanted` says
  //! whether the client asks for anything now; `on_unused` is called when it has been of
  //! no use for the timeout. Both run on the session's executor, while `owner`
  //! lives and Stop() has not been called; each kind at most once, and the watch stops
  //! after kDoesNotRead.
  void Start(std::weak_ptr<void> owner, std::function<bool()> wanted, std::function<void(Unused)> on_unused);
  void Stop();

  //! The session's send queue went from empty to not empty, or a write completed.
  void Progress(bool queue_empty);

 private:
  void Arm();
  void Check();

  boost::asio::steady_timer timer_;
  std::weak_ptr<void> owner_;
  Clock::duration timeout_, period_;
  std::function<bool()> wanted_;
  std::function<void(Unused)> on_unused_;
  Clock::time_point wanted_at_, progress_at_;
  bool writing_ = false, stopped_ = false, told_wants_nothing_ = false;
};

}  // namespace haptics::server
