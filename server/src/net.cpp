#include "net.h"

#include <spdlog/spdlog.h>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <deque>
#include <optional>

#include "app.h"

namespace haptics::server {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

namespace {

std::chrono::milliseconds Seconds(double s) { return std::chrono::milliseconds(static_cast<long long>(s * 1000)); }

http::response<http::string_body> ToBeast(const HttpResponse& r, unsigned version, bool keep_alive, bool head) {
  http::response<http::string_body> res{static_cast<http::status>(r.status), version};
  res.set(http::field::server, "haptic-server");
  if (!r.content_type.empty()) res.set(http::field::content_type, r.content_type);
  res.set(http::field::cache_control, "no-store");
  for (const auto& [k, v] : r.headers) res.set(k, v);
  res.keep_alive(keep_alive);
  if (head) {
    res.content_length(r.body.size());
  } else {
    res.body() = r.body;
    res.prepare_payload();
  }
  return res;
}

// ---------------------------------------------------------------------------

class WebsocketSession : public std::enable_shared_from_this<WebsocketSession> {
 public:
  WebsocketSession(tcp::socket&& socket, App& app, std::string id, bool may_operate)
      : ws_(std::move(socket)), app_(app), id_(std::move(id)), may_operate_(may_operate) {
    app_.AddConnection(1);
  }
  ~WebsocketSession() { app_.AddConnection(-1); }

  void Run(http::request<http::string_body> req) {
    const Limits& L = app_.config().limits;
    websocket::stream_base::timeout t{};
    t.handshake_timeout = std::chrono::seconds(10);
    t.idle_timeout = Seconds(L.ws_idle_timeout_s);
    t.keep_alive_pings = true;
    ws_.set_option(t);
    ws_.read_message_max(L.ws_message_bytes);
    ws_.auto_fragment(false);  // one frame per message; permessage-deflate stays off (default)
    ws_.set_option(websocket::stream_base::decorator(
        [](websocket::response_type& res) { res.set(http::field::server, "haptic-server"); }));
    beast::get_lowest_layer(ws_).expires_never();
    ws_.async_accept(req, beast::bind_front_handler(&WebsocketSession::OnAccept, shared_from_this()));
  }

  //! On the I/O thread: queue one frame; drop the oldest queued telemetry when full.
  void Send(std::shared_ptr<const std::string> frame, bool telemetry, int rows) {
    sub_->posted -= 1;
    if (closed_) return;
    if (static_cast<int>(queue_.size()) >= sub_->queue_limit) {
      // queue_[0] is in flight; drop the oldest telemetry after it.
      for (auto it = queue_.begin() + 1; it != queue_.end(); ++it) {
        if (it->telemetry) {
          sub_->dropped_frames += 1;
          sub_->dropped_rows += it->rows;
          queue_.erase(it);
          break;
        }
      }
      if (static_cast<int>(queue_.size()) >= sub_->queue_limit) {  // nothing droppable: drop this one
        if (telemetry) {
          sub_->dropped_frames += 1;
          sub_->dropped_rows += rows;
        }
        return;
      }
    }
    queue_.push_back({std::move(frame), telemetry, rows});
    if (queue_.size() == 1) DoWrite();
  }

  void Close() {
    if (closed_) return;
    closed_ = true;
    ws_.async_close(websocket::close_code::going_away, [self = shared_from_this()](beast::error_code) {});
  }

 private:
  struct Item {
    std::shared_ptr<const std::string> frame;
    bool telemetry;
    int rows;
  };

  void OnAccept(beast::error_code ec) {
    if (ec) return;
    sub_ = std::make_shared<Subscriber>();
    std::weak_ptr<WebsocketSession> weak = shared_from_this();
    auto executor = ws_.get_executor();
    sub_->send = [weak, executor](std::shared_ptr<const std::string> f, bool telemetry, int rows) {
      net::post(executor, [weak, f = std::move(f), telemetry, rows]() mutable {
        if (auto s = weak.lock()) s->Send(std::move(f), telemetry, rows);
      });
    };
    sub_->close = [weak, executor] {
      net::post(executor, [weak] {
        if (auto s = weak.lock()) s->Close();
      });
    };
    if (!app_.Subscribe(id_, sub_)) {
      closed_ = true;
      return;
    }
    subscribed_ = true;
    DoRead();
  }

  void DoRead() { ws_.async_read(buffer_, beast::bind_front_handler(&WebsocketSession::OnRead, shared_from_this())); }

  void OnRead(beast::error_code ec, std::size_t) {
    if (ec) {
      Finish();
      return;
    }
    const std::string text = beast::buffers_to_string(buffer_.data());
    buffer_.consume(buffer_.size());
    const std::string reply = app_.OnClientMessage(id_, *sub_, may_operate_, text);
    if (!reply.empty()) {
      sub_->posted += 1;
      Send(std::make_shared<const std::string>(reply), false, 0);
    }
    DoRead();
  }

  void DoWrite() {
    ws_.text(true);
    ws_.async_write(net::buffer(*queue_.front().frame),
                    beast::bind_front_handler(&WebsocketSession::OnWrite, shared_from_this()));
  }

  void OnWrite(beast::error_code ec, std::size_t) {
    if (ec) {
      Finish();
      return;
    }
    sub_->sent_frames += 1;
    queue_.pop_front();
    if (!queue_.empty() && !closed_) DoWrite();
  }

  void Finish() {
    closed_ = true;
    if (subscribed_) {
      subscribed_ = false;
      app_.Unsubscribe(id_, sub_.get());
    }
  }

  websocket::stream<beast::tcp_stream> ws_;
  beast::flat_buffer buffer_;
  App& app_;
  std::string id_;
  bool may_operate_;
  std::shared_ptr<Subscriber> sub_;
  std::deque<Item> queue_;
  bool closed_ = false, subscribed_ = false;
};

// ---------------------------------------------------------------------------

class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket&& socket, App& app) : stream_(std::move(socket)), app_(app) { app_.AddConnection(1); }
  ~HttpSession() { app_.AddConnection(-1); }

  void Run() { DoRead(); }
  void Refuse(const HttpResponse& r) {
    keep_alive_ = false;
    Write(ToBeast(r, 11, false, false));
  }

 private:
  void DoRead() {
    const Limits& L = app_.config().limits;
    parser_.emplace();
    parser_->header_limit(static_cast<std::uint32_t>(L.header_bytes));
    parser_->body_limit(std::max(L.body_bytes, L.upload_bytes));
    stream_.expires_after(Seconds(L.read_timeout_s));
    http::async_read_header(stream_, buffer_, *parser_,
                            beast::bind_front_handler(&HttpSession::OnHeader, shared_from_this()));
  }

  void OnHeader(beast::error_code ec, std::size_t) {
    if (ec == http::error::body_limit) return Error(Problem(413, "too-large", "the body is too large"));
    if (ec) return Fail(ec);
    const auto& req = parser_->get();
    const std::size_t limit = app_.BodyLimit(std::string(req.method_string()), std::string(req.target()));
    if (parser_->content_length() && *parser_->content_length() > limit) {
      return Error(Problem(413, "too-large", "the body is larger than " + std::to_string(limit) + " bytes"));
    }
    parser_->body_limit(limit);
    http::async_read(stream_, buffer_, *parser_, beast::bind_front_handler(&HttpSession::OnRead, shared_from_this()));
  }

  void OnRead(beast::error_code ec, std::size_t) {
    if (ec == http::error::body_limit) return Error(Problem(413, "too-large", "the body is too large"));
    if (ec) return Fail(ec);
    http::request<http::string_body> req = parser_->release();
    if (websocket::is_upgrade(req)) {
      HttpRequest r{std::string(req.method_string()), std::string(req.target()), "", std::string(req[http::field::authorization])};
      std::string id;
      bool may_operate = false;
      if (auto refusal = app_.CheckStream(r, std::string(req[http::field::origin]), std::string(req[http::field::host]), id,
                                          may_operate)) {
        app_.CountStatus(refusal->status);
        return Refuse(*refusal);
      }
      app_.CountStatus(101);
      stream_.expires_never();
      std::make_shared<WebsocketSession>(stream_.release_socket(), app_, id, may_operate)->Run(std::move(req));
      return;
    }
    HttpRequest r{std::string(req.method_string()), std::string(req.target()), std::move(req.body()),
                  std::string(req[http::field::authorization])};
    const HttpResponse res = app_.Handle(r);
    app_.CountStatus(res.status);
    keep_alive_ = req.keep_alive();
    Write(ToBeast(res, req.version(), keep_alive_, req.method() == http::verb::head));
  }

  // A request we refuse before reading its body: answer, stop sending, and drain what
  // the client still sends for a moment so that it sees the answer, not a reset.
  void Error(const HttpResponse& r) {
    app_.CountStatus(r.status);
    keep_alive_ = false;
    draining_ = true;
    Write(ToBeast(r, 11, false, false));
  }

  void Write(http::response<http::string_body> res) {
    auto sp = std::make_shared<http::response<http::string_body>>(std::move(res));
    http::async_write(stream_, *sp, [self = shared_from_this(), sp](beast::error_code ec, std::size_t) {
      self->OnWrite(ec);
    });
  }

  void OnWrite(beast::error_code ec) {
    if (ec) return Fail(ec);
    if (draining_) {
      beast::error_code ignored;
      stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
      stream_.expires_after(std::chrono::seconds(2));
      return Drain();
    }
    if (!keep_alive_) {
      beast::error_code ignored;
      stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
      return;
    }
    DoRead();
  }

  void Drain() {
    stream_.async_read_some(net::buffer(drain_buf_), [self = shared_from_this()](beast::error_code ec, std::size_t n) {
      if (!ec && (self->drained_ += n) < (64u << 20)) self->Drain();
    });
  }

  void Fail(beast::error_code ec) {
    if (ec == http::error::header_limit) return Error(Problem(431, "header-too-large", "the request header is too large"));
    if (ec == http::error::end_of_stream || ec == beast::error::timeout || ec == net::error::operation_aborted) {
      beast::error_code ignored;
      stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
      return;
    }
    if (ec.category() == http::make_error_code(http::error::bad_target).category() && !draining_) {
      return Error(Problem(400, "bad-request", "malformed HTTP request: " + ec.message()));
    }
  }

  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  App& app_;
  bool keep_alive_ = true, draining_ = false;
  std::array<char, 16384> drain_buf_{};
  std::size_t drained_ = 0;
};

// ---------------------------------------------------------------------------

class Listener : public std::enable_shared_from_this<Listener> {
 public:
  Listener(net::io_context& ioc, App& app) : ioc_(ioc), acceptor_(net::make_strand(ioc)), app_(app) {}

  unsigned short Open(const tcp::endpoint& ep) {
    acceptor_.open(ep.protocol());
    acceptor_.set_option(net::socket_base::reuse_address(true));
    acceptor_.bind(ep);
    acceptor_.listen(net::socket_base::max_listen_connections);
    return acceptor_.local_endpoint().port();
  }
  void Run() { DoAccept(); }
  void Stop() {
    net::post(acceptor_.get_executor(), [self = shared_from_this()] {
      beast::error_code ignored;
      self->acceptor_.close(ignored);
    });
  }

 private:
  void DoAccept() {
    acceptor_.async_accept(ioc_, beast::bind_front_handler(&Listener::OnAccept, shared_from_this()));
  }
  void OnAccept(beast::error_code ec, tcp::socket socket) {
    if (ec == net::error::operation_aborted || !acceptor_.is_open()) return;
    if (!ec) {
      auto s = std::make_shared<HttpSession>(std::move(socket), app_);
      if (app_.connections() > app_.config().limits.connections) {
        app_.CountStatus(503);
        s->Refuse(Problem(503, "too-many-connections", "the server has too many open connections"));
      } else {
        s->Run();
      }
    }
    DoAccept();
  }

  net::io_context& ioc_;
  tcp::acceptor acceptor_;
  App& app_;
};

}  // namespace

unsigned short StartListener(net::io_context& ioc, App& app, std::shared_ptr<void>& out) {
  auto l = std::make_shared<Listener>(ioc, app);
  const auto addr = net::ip::make_address(app.config().bind);
  const unsigned short port = l->Open(tcp::endpoint(addr, static_cast<unsigned short>(app.config().port)));
  l->Run();
  out = l;
  return port;
}

void StopListener(const std::shared_ptr<void>& listener) {
  if (listener) std::static_pointer_cast<Listener>(listener)->Stop();
}

}  // namespace haptics::server
