#!/usr/bin/env python3
"""Attacks on haptic-server, each a regression test: a crash, a cross-site request, a
stall, memory growth, a denial of service, a job flood. Loopback only (127.0.0.1, and
127.0.0.2 as a second client address), every loop bounded.

usage: hardening_test.py SERVER_BINARY TEST
  TEST: depth | crosssite | stall | memory | slowloris | websockets | subscriptions | jobs | token | http
"""
import base64
import json
import os
import selectors
import socket
import struct
import sys
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from server_test import TOKEN, Server, WebSocket, log, loop_windows, median_skipped_share, problem  # noqa: E402


def raw(port, request, timeout=10):
    """Sends raw bytes; returns (status, head text, body bytes)."""
    with socket.create_connection(("127.0.0.1", port), timeout=timeout) as c:
        c.sendall(request)
        data = b""
        while True:
            try:
                chunk = c.recv(65536)
            except (ConnectionResetError, socket.timeout):
                break
            if not chunk:
                break
            data += chunk
    head, _, body = data.partition(b"\r\n\r\n")
    status = int(head.split(b" ")[1]) if head.startswith(b"HTTP/") else 0
    return status, head.decode(errors="replace"), body


def request(port, method, path, body=b"", host=None, headers=None):
    host = host or f"127.0.0.1:{port}"
    extra = "".join(f"{k}: {v}\r\n" for k, v in (headers or {}).items())
    head = f"{method} {path} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\nContent-Length: {len(body)}\r\n{extra}\r\n"
    return raw(port, head.encode() + body)


def deep(n, open_="[", close="]", inner="0"):
    return open_ * n + inner + close * n


# ---------------------------------------------------------------------------

def test_depth(binary):
    s = Server(binary)
    try:
        cases = [
            ("POST", "/api/v1/experiments", '{"config": ' + deep(150000) + "}", "config"),
            ("PATCH", "/api/v1/experiments/default", '{"environment": ' + deep(100, '{"a":', "}", "1") + "}", "environment"),
            ("PUT", "/api/v1/experiments/default/model", '{"format": "haptics-smnn", "metadata": ' + deep(150000) + "}",
             "metadata"),
        ]
        for method, path, body, field in cases:
            st, hd, data = s.req(method, path, raw=body.encode(), token=TOKEN)
            p = problem(st, hd, data, 422)
            assert "64" in p["detail"] and p["field"].startswith(field), p
            log(f"depth: {method} {path} ({len(body)} bytes) -> 422 {p['field'][:40]}…: {p['detail']}")
        # A layered environment nested 240 deep (the crash of the issue): JSON depth
        # refuses it; a layer that is itself layered (shallow JSON) is refused by the core.
        layered = {"type": "preset", "name": "gel"}
        for _ in range(240):
            layered = {"type": "layered", "layers": [{"surface": 0.001, "environment": layered}]}
        st, hd, data = s.req("PATCH", "/api/v1/experiments/default", {"environment": layered}, TOKEN)
        p = problem(st, hd, data, 422)
        assert "64" in p["detail"], p
        two = {"type": "layered", "layers": [{"surface": 0.001, "environment": {
            "type": "layered", "layers": [{"surface": 0.001, "environment": {"type": "preset", "name": "gel"}}]}}]}
        st, hd, data = s.req("POST", "/api/v1/experiments", {"config": {"environment": two}}, TOKEN)
        p = problem(st, hd, data, 422)
        assert p["field"].startswith("config.environment.layers[0].environment"), p
        log(f"depth: layered 240 deep -> 422 ({p['detail'][:60]}); layered in layered -> 422 at {p['field']}")
        assert s.json("GET", "/api/v1/health")["status"] == "ok"
    finally:
        s.stop()


def test_crosssite(binary):
    s = Server(binary)
    try:
        p = s.port
        body = json.dumps({"id": "evil"}).encode()
        # A cross-site form or fetch can send text/plain without a preflight.
        for headers, expect in ((({"Content-Type": "text/plain"}), 401),
                                ({"Content-Type": "text/plain", "Authorization": f"Bearer {TOKEN}"}, 415),
                                ({"Content-Type": "application/json", "Authorization": f"Bearer {TOKEN}",
                                  "Origin": "http://evil.example"}, 403)):
            st, head, _ = request(p, "POST", "/api/v1/experiments", body, headers=headers)
            assert st == expect, (headers, st, head)
        assert s.req("GET", "/api/v1/experiments/evil")[0] == 404
        # Host must name this server (DNS rebinding).
        for host, expect in ((f"evil.example:{p}", 421), (f"127.0.0.1:{p + 1}", 421), ("", 400),
                             (f"127.0.0.1:{p}", 200), (f"localhost:{p}", 200), ("LOCALHOST", 200)):
            st, head, _ = request(p, "GET", "/api/v1/health", host=host if host else " ")
            assert st == expect, (host, st, head[:200])
        # The stream's Origin check does not trust Host.
        for origin, host, expect in (("http://evil:1234", "evil:1234", 421),
                                     ("http://evil:1234", f"127.0.0.1:{p}", 403),
                                     (f"http://127.0.0.1:{p}", f"127.0.0.1:{p}", 101),
                                     (f"http://localhost:{p}", f"127.0.0.1:{p}", 101)):
            ws = WebSocket(p, "/api/v1/experiments/default/stream", headers={"Origin": origin, "Host": host})
            assert ws.status == expect, (origin, host, ws.status)
            ws.close()
        log("crosssite: text/plain POST 401/415, foreign Origin 403, foreign Host 421, rebinding upgrade refused")
    finally:
        s.stop()


def steps_ratio(s, eid, seconds):
    a = s.json("GET", f"/api/v1/experiments/{eid}")
    t0 = time.monotonic()
    time.sleep(seconds)
    b = s.json("GET", f"/api/v1/experiments/{eid}")
    wall = time.monotonic() - t0
    return (b["t"] - a["t"]) / (wall * b["speed"]), b


STALL = {"config": {"sample_time": 1e-6, "plant": {"substeps": 100}}, "speed": 10}


def test_stall(binary):
    s = Server(binary, realtime=True)
    try:
        p = problem(*s.req("POST", "/api/v1/experiments", dict(STALL, id="stall"), TOKEN), 422, "speed")
        log(f"stall: refused: {p['detail']}")
        assert "steps/s" in p["detail"]
        assert s.req("GET", "/api/v1/experiments/stall")[0] == 404
    finally:
        s.stop()
    # Admission control off, and one real-time worker, so that both experiments share it
    # (with one per core, placement would put them on different workers): the tick budget
    # alone must keep the other experiment on time.
    s = Server(binary, realtime=True, config={"realtime": {"max_load": 0, "workers": 1}})
    try:
        s.json("POST", "/api/v1/experiments", dict(STALL, id="stall"), expect=201)
        time.sleep(1.5)
        # The default experiment beside the stalling one, admitted with no load limit: the
        # median 1 s window skips at most 0.1 % of its steps (sim/wall >= 0.999, the load
        # bench's budget), from the loop's own counters; the stall runs through every window.
        windows = loop_windows(s, "default", count=5)
        share = median_skipped_share(windows)
        stall_ratio, stall = steps_ratio(s, "stall", 2.0)
        log(f"stall: admitted with max_load 0: default per 1 s window steps {[w[0] for w in windows]}, "
            f"skipped {[w[1] for w in windows]}, median window skipped {100 * share:.3f} %; the stall experiment "
            f"{stall_ratio:.4f} of real time (overruns {stall['stats']['overruns']})")
        assert share <= 0.001 and all(steps > 9000 for steps, _ in windows), windows
        assert stall_ratio < 0.5 and stall["stats"]["overruns"] > 0, stall["stats"]
    finally:
        s.stop()


def rss_kb(s):
    return s.rss_kb()


def test_memory(binary):
    s = Server(binary, realtime=True, config={"recording": {"sample_hz": 10000, "max_rows": 200000}})
    clients = []
    try:
        s.json("POST", "/api/v1/experiments/default/reset")
        time.sleep(1.0)
        rss0 = rss_kb(s)
        for _ in range(4):
            ws = WebSocket(s.port, f"/api/v1/experiments/default/stream?token={TOKEN}", rcvbuf=4096)
            assert ws.status == 101
            ws.send({"type": "subscribe", "sample_hz": 1e5, "frame_hz": 0.1})  # the worst allowed
            clients.append(ws)
        peak = rss0
        for _ in range(12):  # never read
            time.sleep(1.0)
            peak = max(peak, rss_kb(s))
        e = s.json("GET", "/api/v1/experiments/default")
        status, _, data = s.req("GET", "/api/v1/experiments/default/recording.csv")
        lines = data.decode().splitlines()[1:]
        ts = [float(line.split(",", 1)[0]) for line in lines]
        gaps = sum(1 for a, b in zip(ts, ts[1:]) if abs((b - a) - 1e-4) > 1e-7)
        log(f"memory: 4 never-reading clients at sample_hz 1e5, frame_hz 0.1: RSS {rss0} kB -> peak {peak} kB "
            f"(+{(peak - rss0) / 1024:.1f} MB); drops {e['drops']}; recording {len(ts)} rows, {gaps} gaps, "
            f"ring drops {e['stats']['ring_drops']}")
        assert peak - rss0 < 64 * 1024, (rss0, peak)
        assert gaps == 0 and e["stats"]["ring_drops"] == 0 and len(ts) > 100000, (gaps, len(ts))
    finally:
        for ws in clients:
            ws.close()
        s.stop()


def test_slowloris(binary):
    s = Server(binary)
    attackers = []
    try:
        # 128 idle and 128 slowloris sockets from one client (127.0.0.2).
        for i in range(256):
            c = socket.socket()
            c.settimeout(5)
            c.bind(("127.0.0.2", 0))
            try:
                c.connect(("127.0.0.1", s.port))
            except OSError:
                c.close()
                continue
            if i % 2:
                c.send(b"GET /api/v1/health HTTP/1.1\r\nHost: 127.0.0.1\r\n")
            attackers.append(c)
        for _ in range(3):  # keep the slowloris ones trickling
            for c in attackers[1::2]:
                try:
                    c.send(b"X-a: b\r\n")
                except OSError:
                    pass
            time.sleep(0.2)
        t0 = time.monotonic()
        status, _, _ = request(s.port, "GET", "/api/v1/health")
        took = time.monotonic() - t0
        m = s.req("GET", "/metrics")[2].decode()
        open_conns = [line for line in m.splitlines() if line.startswith("haptics_http_connections ")]
        log(f"slowloris: 256 sockets from 127.0.0.2 ({len(attackers)} connected); a second client served "
            f"{status} in {took * 1000:.0f} ms; {open_conns}")
        assert status == 200 and took < 1.0, (status, took)
    finally:
        for c in attackers:
            c.close()
        s.stop()


# Raw WebSocket clients driven by one thread, for many connections at once.
FOXGLOVE = "foxglove.websocket.v1"


def ws_frame(payload, opcode):
    """A masked client frame."""
    mask = os.urandom(4)
    n = len(payload)
    head = bytes([0x80 | opcode]) + (bytes([0x80 | n]) if n < 126 else bytes([0x80 | 126]) + struct.pack("!H", n))
    return head + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(payload))


def ws_parse(buf):
    """(opcode, payload, bytes used) of the first whole server frame in buf, or None."""
    if len(buf) < 2:
        return None
    n, at = buf[1] & 0x7F, 2
    if n == 126:
        if len(buf) < 4:
            return None
        n, at = struct.unpack("!H", buf[2:4])[0], 4
    elif n == 127:
        if len(buf) < 10:
            return None
        n, at = struct.unpack("!Q", buf[2:10])[0], 10
    if len(buf) < at + n:
        return None
    return buf[0] & 0x0F, buf[at:at + n], at + n


class RawClient:
    """One WebSocket client from `source`. reads=True: reads every frame and answers pings
    (what a browser does); reads=False: never reads, sends an unsolicited pong every
    0.3 s (which keeps a ping-based idle timeout satisfied)."""

    def __init__(self, port, path, source, subprotocol=None, reads=True, rcvbuf=None):
        self.reads, self.messages, self.pings, self.texts = reads, 0, 0, []
        self.closed_at, self.close_reason, self.last_pong = None, None, 0.0
        self.sock = socket.socket()
        if rcvbuf:
            self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
        self.sock.settimeout(5)
        self.sock.bind((source, 0))
        self.status, self.buf, self.opened_at = 0, b"", None
        try:
            self.sock.connect(("127.0.0.1", port))
            key = base64.b64encode(os.urandom(16)).decode()
            proto = f"Sec-WebSocket-Protocol: {subprotocol}\r\n" if subprotocol else ""
            self.sock.sendall((f"GET {path} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\n"
                               f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
                               f"{proto}\r\n").encode())
            resp = b""
            while b"\r\n\r\n" not in resp and len(resp) < 65536:
                chunk = self.sock.recv(4096)
                if not chunk:
                    break
                resp += chunk
            head, _, self.buf = resp.partition(b"\r\n\r\n")
            self.status = int(head.split(b" ")[1]) if head.startswith(b"HTTP/") else 0
            self.opened_at = time.monotonic()
        except OSError:
            pass
        if self.status != 101:
            self.sock.close()
            self.closed_at = time.monotonic()
        else:
            self.sock.setblocking(False)

    def send_text(self, obj):
        self.sock.sendall(ws_frame(json.dumps(obj).encode(), 1))

    def on_readable(self):
        try:
            chunk = self.sock.recv(1 << 20)
        except BlockingIOError:
            return
        except OSError:
            chunk = b""
        if not chunk:
            return self.finish()
        self.buf += chunk
        while (f := ws_parse(self.buf)) is not None:
            op, payload, used = f
            self.buf = self.buf[used:]
            self.messages += 1
            if op == 9:
                self.pings += 1
                try:
                    self.sock.sendall(ws_frame(payload, 10))
                except OSError:
                    return self.finish()
            elif op == 8:
                self.close_reason = payload[2:].decode(errors="replace")
                return self.finish()
            elif op == 1 and len(self.texts) < 50:
                self.texts.append(json.loads(payload))

    def tick(self, now):
        if not self.reads and self.closed_at is None and now - self.last_pong > 0.3:
            self.last_pong = now
            try:
                self.sock.send(ws_frame(b"", 10))
            except BlockingIOError:
                pass
            except OSError:
                self.finish()

    def finish(self):
        if self.closed_at is None:
            self.closed_at = time.monotonic()
            self.sock.close()


class Driver(threading.Thread):
    """Runs the clients' I/O until stopped (bounded by `limit` seconds)."""

    def __init__(self, clients, limit=60):
        super().__init__(daemon=True)
        self.clients, self.limit, self.halt = [c for c in clients if c.closed_at is None], limit, threading.Event()
        self.lock = threading.Lock()

    def run(self):
        sel = selectors.DefaultSelector()
        for c in self.clients:
            # A client that does not read is watched for the end of the connection only
            # through its sends failing (tick), like a peer whose window stays shut.
            if c.reads:
                sel.register(c.sock, selectors.EVENT_READ, c)
        t_end = time.monotonic() + self.limit
        while not self.halt.is_set() and time.monotonic() < t_end:
            for key, _ in sel.select(timeout=0.05):
                with self.lock:
                    key.data.on_readable()
                if key.data.closed_at is not None:
                    sel.unregister(key.fileobj)
            now = time.monotonic()
            with self.lock:
                for c in self.clients:
                    c.tick(now)
        sel.close()

    def stop(self):
        self.halt.set()
        self.join(10)


def open_clients(port, n, source, kinds, **kw):
    """n clients from `source`, cycling through kinds: "stream" or "foxglove"."""
    out = []
    for i in range(n):
        kind = kinds[i % len(kinds)]
        if kind == "foxglove":
            out.append(RawClient(port, "/api/v1/foxglove", source, subprotocol=FOXGLOVE, **kw))
        else:
            out.append(RawClient(port, f"/api/v1/experiments/default/stream?token={TOKEN}", source, **kw))
    return out


def shut_down(s, driver, clients):
    if driver:
        driver.stop()
    for c in clients:
        c.finish()
    s.stop()


def connections(s):
    m = s.req("GET", "/metrics")[2].decode()
    return int(next(line.split()[1] for line in m.splitlines() if line.startswith("haptics_http_connections ")))


def test_websockets(binary):
    # 1. 256 WebSocket clients from one address (127.0.0.2) that answer pings: the
    #    per-address cap admits limits.connections_per_client of them, and a second
    #    client (127.0.0.1) is served within 1 s, HTTP and a stream.
    per_client = 32
    s = Server(binary, config={"limits": {"connections": 256, "connections_per_client": per_client,
                                          "ws_idle_timeout_s": 2}})
    attackers, driver = [], None
    try:
        attackers = open_clients(s.port, 256, "127.0.0.2", ["stream", "foxglove"])
        admitted = [c for c in attackers if c.status == 101]
        for c in admitted[::2]:  # light streams: a pong is never queued behind much telemetry
            c.send_text({"type": "subscribe", "sample_hz": 1, "frame_hz": 1})
        refused = sum(1 for c in attackers if c.status == 503)
        driver = Driver(admitted)
        driver.start()
        time.sleep(5.0)  # 2.5 idle timeouts: each admitted client has answered pings
        with driver.lock:
            alive = [c for c in admitted if c.closed_at is None]
            min_pings = min((c.pings for c in admitted), default=0)
        t0 = time.monotonic()
        status, _, _ = request(s.port, "GET", "/api/v1/health")
        ws = WebSocket(s.port, f"/api/v1/experiments/default/stream?token={TOKEN}")
        hello = ws.recv() if ws.status == 101 else None
        took = time.monotonic() - t0
        ws.close()
        log(f"websockets: 256 clients from 127.0.0.2 answering pings: {len(admitted)} admitted "
            f"({len(alive)} still open after 5 s, each answered >= {min_pings} pings), {refused} refused 503; "
            f"a second client: health {status}, stream {ws.status} with hello, in {took * 1000:.0f} ms")
        assert len(admitted) == per_client and refused == 256 - per_client, (len(admitted), refused)
        assert len(alive) == per_client and min_pings >= 1, (len(alive), min_pings)
        assert status == 200 and ws.status == 101 and hello and hello["type"] == "hello" and took < 1.0, (status, took)
    finally:
        shut_down(s, driver, attackers)

    # 2. Clients of no use are closed after limits.ws_unused_timeout_s although they keep
    #    Beast's ping timeout satisfied: Foxglove clients that answer pings and subscribe
    #    to nothing, and stream clients that never read (their writes stall) and send a
    #    pong now and then. A reading stream client and a subscribed Foxglove client stay.
    unused_s = 2.0
    s = Server(binary, realtime=True,
               config={"limits": {"ws_idle_timeout_s": 1, "ws_unused_timeout_s": unused_s, "ws_rows_per_s": 1e6}})
    clients, driver = [], None
    try:
        base = connections(s)
        idle_fox = open_clients(s.port, 4, "127.0.0.2", ["foxglove"])
        deaf = open_clients(s.port, 4, "127.0.0.2", ["stream"], reads=False, rcvbuf=4096)
        for c in deaf:  # the most it may ask: the writes stall at once
            c.send_text({"type": "subscribe", "sample_hz": 1e5, "frame_hz": 1000})
        reader = open_clients(s.port, 1, "127.0.0.1", ["stream"])[0]
        fox = open_clients(s.port, 1, "127.0.0.1", ["foxglove"])[0]
        clients = idle_fox + deaf + [reader, fox]
        assert all(c.status == 101 for c in clients), [c.status for c in clients]
        t_open = time.monotonic()
        driver = Driver(clients)
        driver.start()
        subscribed = False
        useless = idle_fox + deaf
        while time.monotonic() - t_open < 6 * unused_s + 10:
            with driver.lock:
                if not subscribed:  # the status channel of "default", from the advertisement
                    for m in fox.texts:
                        if m.get("op") == "advertise":
                            ch = next(c["id"] for c in m["channels"] if c["topic"] == "/experiments/default/status")
                            fox.send_text({"op": "subscribe", "subscriptions": [{"id": 1, "channelId": ch}]})
                            subscribed = True
                if all(c.closed_at is not None for c in useless):
                    break
            time.sleep(0.1)
        time.sleep(unused_s)  # the useful ones outlive the closing by a timeout
        with driver.lock:
            fox_closed = [round(c.closed_at - c.opened_at, 2) if c.closed_at else None for c in idle_fox]
            deaf_closed = [round(c.closed_at - c.opened_at, 2) if c.closed_at else None for c in deaf]
            reasons = {c.close_reason for c in idle_fox}
            useful_open = [c.closed_at is None for c in (reader, fox)]
            m_reader, m_fox = reader.messages, fox.messages
        after = connections(s)
        log(f"websockets: unused timeout {unused_s} s: Foxglove clients without a subscription closed after "
            f"{fox_closed} s ({reasons}); stream clients that never read closed after {deaf_closed} s; the reading "
            f"stream client and the subscribed Foxglove client open: {useful_open} ({m_reader}, {m_fox} messages); "
            f"connections {base} -> {after}")
        # The server counts from its accept, a moment before the client sees the upgrade.
        assert all(t is not None and unused_s - 0.1 <= t <= 1.25 * unused_s + 1 for t in fox_closed), fox_closed
        assert reasons == {f"no subscription for {unused_s:g} s (limits.ws_unused_timeout_s)"}, reasons
        assert all(t is not None and t >= unused_s for t in deaf_closed), deaf_closed
        assert subscribed and useful_open == [True, True] and m_reader > 10 and m_fox > 3, (useful_open, m_reader, m_fox)
        assert after == base + 2, (base, after)  # the two useful clients (the metrics request has ended)
    finally:
        shut_down(s, driver, clients)


def test_subscriptions(binary):
    """A client flooding subscription changes gets at most limits.ws_subscriptions_per_s
    of them applied (a burst of one second's worth, then that rate); the rest are refused
    and change nothing. A Foxglove client that goes on is closed for its errors."""
    rate = 10
    s = Server(binary, config={"limits": {"ws_subscriptions_per_s": rate}})
    try:
        n = 300
        ws = WebSocket(s.port, f"/api/v1/experiments/default/stream?token={TOKEN}")
        assert ws.status == 101
        t0 = time.monotonic()
        for i in range(n):
            ws.send({"type": "subscribe", "sample_hz": 100 + i, "frame_hz": 10})
        granted, refused, last = [], 0, None
        deadline = time.monotonic() + 30
        while len(granted) + refused < n and time.monotonic() < deadline:
            m = ws.recv()
            if m is None:
                break
            if m["type"] == "subscribed":
                granted.append(m["sample_hz"])
            elif m["type"] == "error":
                assert m["status"] == 429 and "ws_subscriptions_per_s" in m["detail"], m
                last = m
                refused += 1
        elapsed = time.monotonic() - t0
        # A second later the budget has refilled: the next one is applied.
        time.sleep(1.0)
        ws.send({"type": "subscribe", "sample_hz": 1000, "frame_hz": 30})
        after = None
        while after is None and time.monotonic() < deadline:
            m = ws.recv()
            if m is None or m["type"] in ("subscribed", "error"):
                after = m
        log(f"subscriptions: {n} subscribe messages in {elapsed:.2f} s: {len(granted)} applied, {refused} refused "
            f"(429: {last and last['detail']})")
        assert len(granted) + refused == n, (len(granted), refused)
        assert rate <= len(granted) <= rate + rate * elapsed + 1, (len(granted), elapsed)
        assert granted == sorted(granted) and granted[:rate] == [100 + i for i in range(rate)], granted
        assert after and after["type"] == "subscribed" and after["sample_hz"] == 1000, after
        ws.close()

        fox = WebSocket(s.port, "/api/v1/foxglove", headers={"Sec-WebSocket-Protocol": FOXGLOVE})
        assert fox.status == 101
        channel = None
        while channel is None:
            m = fox.recv()
            if m.get("op") == "advertise":
                channel = next(c["id"] for c in m["channels"] if c["topic"] == "/experiments/default/telemetry")
        for i in range(n // 2):
            try:
                fox.send({"op": "subscribe", "subscriptions": [{"id": i, "channelId": channel}]})
                fox.send({"op": "unsubscribe", "subscriptionIds": [i]})
            except OSError:
                break
        limited, others, closed = 0, 0, False
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            try:
                m = fox.recv()
            except (ConnectionError, OSError):
                m = None
            if m is None:
                closed = True
                break
            if m.get("op") == "status" and m.get("level") == 2:
                if "subscription changes per second (limits.ws_subscriptions_per_s)" in m["message"]:
                    limited += 1
                else:
                    others += 1
        fox.close()
        log(f"subscriptions: Foxglove: {n} subscribe/unsubscribe messages: {limited} refused for the rate, "
            f"{others} other errors; closed: {closed}")
        assert closed and limited > 0 and limited + others >= 100, (closed, limited, others)
        assert s.json("GET", "/api/v1/health")["status"] == "ok"
    finally:
        s.stop()


def threads(s):
    return len(os.listdir(f"/proc/{s.proc.pid}/task"))


def test_jobs(binary):
    s = Server(binary, config={"limits": {"kept_jobs": 16}})
    try:
        time.sleep(1.5)
        s.json("POST", "/api/v1/experiments/default/pause")
        threads0, rss0 = threads(s), s.rss_kb()
        first, done, t0 = None, 0, time.monotonic()
        while done < 90 and time.monotonic() - t0 < 120:
            st, hd, data = s.req("POST", "/api/v1/experiments/default/memorize", {"epochs": 1}, TOKEN)
            if st == 429:
                time.sleep(0.02)
                continue
            assert st == 202, data
            job = json.loads(data)
            first = first or job["id"]
            while job["state"] in ("queued", "running"):
                time.sleep(0.01)
                job = s.json("GET", hd["Location"])
            assert job["state"] == "done", job
            done += 1
        threads1, rss1 = threads(s), s.rss_kb()
        # A long job is cancelled, and a queued one never runs.
        st, hd, data = s.req("POST", "/api/v1/experiments/default/memorize", {"epochs": 10000}, TOKEN)
        job = json.loads(data)
        time.sleep(0.2)
        s.json("DELETE", hd["Location"])
        deadline = time.time() + 10
        while job["state"] != "cancelled" and time.time() < deadline:
            time.sleep(0.05)
            job = s.json("GET", hd["Location"])
        log(f"jobs: {done} memorize jobs; threads {threads0} -> {threads1}; RSS {rss0} -> {rss1} kB; "
            f"first job pruned: {s.req('GET', '/api/v1/jobs/' + first)[0]}; cancelled: {job['state']} at epoch {job['epoch']}")
        assert done == 90 and threads1 == threads0, (done, threads0, threads1)
        assert rss1 - rss0 < 64 * 1024
        assert s.req("GET", "/api/v1/jobs/" + first)[0] == 404
        assert job["state"] == "cancelled" and job["epoch"] < 10000, job
    finally:
        s.stop()


def test_token(binary):
    s = Server(binary, token=None)  # the shipped default: a token generated at start
    try:
        url = s.dashboard_url
        assert url and "?token=" in url, url
        token = url.split("?token=", 1)[1]
        assert len(token) >= 32, token
        problem(*s.req("POST", "/api/v1/experiments/default/pause"), 401, "Authorization")
        assert s.json("POST", "/api/v1/experiments/default/pause", token=token)["state"] == "paused"
        assert s.req("GET", "/api/v1/experiments/default")[0] == 200
        log(f"token: generated and printed as {url.split('?')[0]}?token=<{len(token)} characters>; required to mutate")
    finally:
        s.stop()


def test_http(binary):
    s = Server(binary)
    try:
        p = s.port
        st, head, body = raw(p, (f"POST /api/v1/experiments HTTP/1.1\r\nHost: 127.0.0.1:{p}\r\nAuthorization: Bearer "
                                 f"{TOKEN}\r\nContent-Type: application/json\r\nTransfer-Encoding: gzip\r\n\r\n").encode())
        assert st == 501, (st, head)
        st, head, body = raw(p, (f"GET / HTTP/1.1\r\nHost: 127.0.0.1:{p}\r\nX-Big: {'a' * 20000}\r\n\r\n").encode())
        assert st == 431 and json.loads(body)["title"] == "Request Header Fields Too Large", (st, body[:200])
        # An overflowing literal is named, even when the same text appears before it as a string.
        problem(*s.req("PATCH", "/api/v1/experiments/default", raw=b'{"recording": {"enabled": true}, '
                       b'"speed": 1e999, "x": "1e999"}', token=TOKEN), 422, "speed")
        problem(*s.req("POST", "/api/v1/experiments", raw=b'{"id": "1e999", "speed": 1e999}', token=TOKEN), 422, "speed")
        many = b'{"config": {"plant": {"mass": [' + b",".join([b"1e999"] * 120000) + b"]}}}"
        t0 = time.monotonic()
        pr = problem(*s.req("POST", "/api/v1/experiments", raw=many, token=TOKEN), 422)
        took = time.monotonic() - t0
        log(f"http: gzip 501, 431 titled, overflow named; {len(many)} bytes of overflowing literals -> 422 "
            f"{pr['field']} in {took * 1000:.0f} ms")
        assert pr["field"] == "config.plant.mass[0]", pr
    finally:
        s.stop()


if __name__ == "__main__":
    binary, test = sys.argv[1], sys.argv[2]
    {"depth": test_depth, "crosssite": test_crosssite, "stall": test_stall, "memory": test_memory,
     "slowloris": test_slowloris, "websockets": test_websockets, "subscriptions": test_subscriptions,
     "jobs": test_jobs, "token": test_token, "http": test_http}[test](binary)
    log(f"{test}: OK")
