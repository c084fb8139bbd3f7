// The telemetry stream's session: one write in flight, a queue bounded in frames and
// bytes (the oldest queued telemetry is dropped), client messages handed to the
// protocol (ws_protocol.h) through the App.
#include <boost/asio/post.hpp>
#include <boost/beast/websocket.hpp>
#include <deque>

#include "sessions.h"
#include "ws_common.h"

namespace haptics::server {

namespace websocket = beast::websocket;
namespace net = boost::asio;

namespace {

class WebsocketSession : public std::enable_shared_from_this<WebsocketSession> {
 public:
  WebsocketSession(tcp::socket&& socket, App& app, ws_protocol::Grant grant, std::shared_ptr<void> slot)
      : ws_(std::move(socket)),
        app_(app),
        grant_(std::move(grant)),
        slot_(std::move(slot)),
        use_(ws_.get_executor(), app.config().limits.ws_unused_timeout_s) {
    app_.counters().connections += 1;
  }
  ~WebsocketSession() { app_.counters().connections -= 1; }

  void Run(http::request<http::string_body> req) {
    ConfigureStream(ws_, app_.config().limits, "");
    ws_.async_accept(req, beast::bind_front_handler(&WebsocketSession::OnAccept, shared_from_this()));
  }

  //! On the I/O thread: queue one frame; when the queue is full (frames or bytes),
  //! drop the oldest queued telemetry frame, else this one.
  void Send(std::shared_ptr<const std::string> frame, bool telemetry, int rows, bool from_publisher) {
    if (from_publisher) {
      sub_->transit_frames -= 1;
      sub_->transit_bytes -= static_cast<std::int64_t>(frame->size());
    }
    if (closed_) return;
    const auto full = [&] {
      return static_cast<int>(queue_.size()) >= sub_->queue_frames ||
             (queued_bytes_ + frame->size() > sub_->queue_bytes && queue_.size() > 1);
    };
    while (full()) {
      auto it = queue_.begin() + 1;  // queue_[0] is in flight
      while (it != queue_.end() && !it->telemetry) ++it;
      if (it == queue_.end()) break;
      sub_->dropped_frames += 1;
      sub_->dropped_rows += it->rows;
      queued_bytes_ -= it->frame->size();
      queue_.erase(it);
    }
    if (full()) {  // nothing droppable: drop this one
      if (telemetry) sub_->dropped_frames += 1, sub_->dropped_rows += rows;
      return;
    }
    queued_bytes_ += frame->size();
    queue_.push_back({std::move(frame), telemetry, rows});
    if (queue_.size() == 1) {
      use_.Progress(false);
      DoWrite();
    }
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
    sub_->frame = TelemetryFrameBuilder(grant_.format);
    std::weak_ptr<WebsocketSession> weak = shared_from_this();
    auto executor = ws_.get_executor();
    sub_->send = [weak, executor](std::shared_ptr<const std::string> f, bool telemetry, int rows) {
      net::post(executor, [weak, f = std::move(f), telemetry, rows]() mutable {
        if (auto s = weak.lock()) s->Send(std::move(f), telemetry, rows, true);
      });
    };
    sub_->close = [weak, executor] {
      net::post(executor, [weak] {
        if (auto s = weak.lock()) s->Close();
      });
    };
    if (!app_.Subscribe(grant_.experiment, sub_)) {
      closed_ = true;
      return;
    }
    subscribed_ = true;
    // Subscribed from the start: the client is of use as long as it reads its frames.
    use_.Start(
        weak_from_this(), [] { return true; },
        [this](UseWatch::Unused) {
          closed_ = true;
          beast::get_lowest_layer(ws_).close();  // no close frame: it would wait behind the write that never ends
        });
    Send(std::make_shared<const std::string>(HelloFrame(grant_.experiment, grant_.format)), false, 0, false);
    DoRead();
  }

  void DoRead() { ws_.async_read(buffer_, beast::bind_front_handler(&WebsocketSession::OnRead, shared_from_this())); }

  void OnRead(beast::error_code ec, std::size_t) {
    if (ec) return Finish();
    const std::string text = beast::buffers_to_string(buffer_.data());
    buffer_.consume(buffer_.size());
    const std::string reply = app_.OnClientMessage(grant_.experiment, *sub_, grant_.may_operate, text);
    if (!reply.empty()) Send(std::make_shared<const std::string>(reply), false, 0, false);
    DoRead();
  }

  void DoWrite() {
    // Telemetry in the client's format; hello, status, subscribed and errors are JSON text.
    ws_.binary(queue_.front().telemetry && grant_.format != TelemetryFormat::kJson);
    ws_.async_write(net::buffer(*queue_.front().frame),
                    beast::bind_front_handler(&WebsocketSession::OnWrite, shared_from_this()));
  }

  void OnWrite(beast::error_code ec, std::size_t) {
    if (ec) return Finish();
    sub_->sent_frames += 1;
    queued_bytes_ -= queue_.front().frame->size();
    queue_.pop_front();
    use_.Progress(queue_.empty());
    if (!queue_.empty() && !closed_) DoWrite();
  }

  void Finish() {
    closed_ = true;
    use_.Stop();
    if (subscribed_) {
      subscribed_ = false;
      app_.Unsubscribe(grant_.experiment, sub_.get());
    }
  }

  websocket::stream<beast::tcp_stream> ws_;
  beast::flat_buffer buffer_;
  App& app_;
  ws_protocol::Grant grant_;
  std::shared_ptr<void> slot_;
  std::shared_ptr<Subscriber> sub_;
  std::deque<Item> queue_;
  std::size_t queued_bytes_ = 0;
  bool closed_ = false, subscribed_ = false;
  UseWatch use_;
};

}  // namespace

void RunWebsocketSession(tcp::socket&& socket, App& app, ws_protocol::Grant grant, http::request<http::string_body> req,
                         std::shared_ptr<void> slot) {
  std::make_shared<WebsocketSession>(std::move(socket), app, std::move(grant), std::move(slot))->Run(std::move(req));
}

}  // namespace haptics::server
