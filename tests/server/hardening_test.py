#!/usr/bin/env python3
"""Attacks on haptic-server, each a regression test: a crash, a cross-site request, a
stall, memory growth, a denial of service, a job flood. Loopback only (127.0.0.1, and
127.0.0.2 as a second client address), every loop bounded.

usage: hardening_test.py SERVER_BINARY TEST
  TEST: depth | crosssite | stall | memory | slowloris | jobs | token | http
"""
import json
import os
import socket
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from server_test import TOKEN, Server, WebSocket, log, problem  # noqa: E402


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
    # Admission control off: the tick budget alone must keep the other experiment on time.
    s = Server(binary, realtime=True, config={"realtime": {"max_load": 0}})
    try:
        s.json("POST", "/api/v1/experiments", dict(STALL, id="stall"), expect=201)
        time.sleep(1.5)
        # The loop's own sim/wall of each ~1 s window (steps and wall time taken on the
        # real-time thread, free of HTTP latency), and the client's view over the whole span.
        # The claim is sim/wall >= 0.999 over the span. A single ~1 s window may read lower
        # on a loaded host while catch-up repays a late tick (1 ms behind is 0.999 of a 1 s
        # window), so a window is held to 0.99. A host stall beyond the 20 ms catch-up bound
        # (a virtual machine's CPU taken away; seen once, 40 steps) skips steps by design and
        # says so; those are held to the load bench's budget of 0.1 % of the steps.
        first = s.json("GET", "/api/v1/experiments/default")
        t0 = time.monotonic()
        windows = []
        for _ in range(5):
            r, view = steps_ratio(s, "default", 1.1)
            windows.append(view["stats"]["recent_sim_wall_ratio"])
        span_s = time.monotonic() - t0
        span = (view["t"] - first["t"]) / (span_s * view["speed"])
        stall_ratio, stall = steps_ratio(s, "stall", 2.0)
        skipped = view["stats"]["skipped_steps"] - first["stats"]["skipped_steps"]
        log(f"stall: admitted with max_load 0: default sim/wall over {span_s:.1f} s {span:.5f}, "
            f"per 1 s window {[round(w, 5) for w in windows]}, {skipped} steps skipped; the stall experiment "
            f"{stall_ratio:.4f} of real time (overruns {stall['stats']['overruns']})")
        steps = view["stats"]["steps"] - first["stats"]["steps"]
        assert span >= 0.999 and min(windows) >= 0.99 and skipped <= 0.001 * steps, (span, windows, skipped, steps)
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
     "slowloris": test_slowloris, "jobs": test_jobs, "token": test_token, "http": test_http}[test](binary)
    log(f"{test}: OK")
