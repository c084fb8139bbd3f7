#!/usr/bin/env python3
"""API, stream, slow-client, traversal and shutdown tests for haptic-server.

Each test starts the real server binary on an ephemeral loopback port, runs bounded
loops, and stops it. Standard library only (urllib, socket): a minimal WebSocket
client is below.

usage: server_test.py SERVER_BINARY TEST   (TEST: api | stream | slow | traversal | sigterm)
"""
import base64
import csv
import json
import os
import re
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request

def core_fields():
    """The telemetry field names from the core's table (kTelemetryFieldInfo), in order."""
    header = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "core", "include", "haptics",
                          "telemetry.h")
    text = open(header).read()
    table = text[text.index("kTelemetryFieldInfo"):]
    table = table[:table.index("}};")]
    return re.findall(r'\{"([A-Za-z_0-9]+)", "', table)


FIELDS = core_fields()
TOKEN = "s3cret-token"


def read_recording(path):
    """A recording file (server/README.md, "Recordings and memory"): two header lines,
    then rows of len(FIELDS) little-endian float64. Returns (rows as tuples, the bytes
    past the last whole row: a write cut short)."""
    with open(path, "rb") as f:
        data = f.read()
    first = data.index(b"\n")
    second = data.index(b"\n", first + 1)
    assert data[:first].decode() == f"haptics-recording 1 float64le {len(FIELDS)}", data[:first]
    assert data[first + 1:second].decode().split(",") == FIELDS, data[first + 1:second]
    body = data[second + 1:]
    row = struct.Struct("<%dd" % len(FIELDS))
    whole = len(body) // row.size
    return [row.unpack_from(body, i * row.size) for i in range(whole)], len(body) - whole * row.size


def log(*a):
    print(*a, flush=True)


class Server:
    def __init__(self, binary, *extra, web_root=None, rec_dir=None, realtime=False, token=TOKEN, config=None):
        self.tmp = tempfile.TemporaryDirectory()
        self.web_root = web_root or os.path.join(self.tmp.name, "web")
        os.makedirs(self.web_root, exist_ok=True)
        self.rec_dir = rec_dir or os.path.join(self.tmp.name, "recordings")
        self.extra_config = config or {}
        if token is not None and "--token" not in extra:
            extra = ("--token", token) + tuple(extra)
        args = [binary, "--config", self._config(), "--port", "0",
                "--web-root", self.web_root, "--recording-dir", self.rec_dir, *([] if realtime else ["--no-realtime"]),
                *extra]
        self.proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        deadline = time.time() + 20
        self.port = None
        while time.time() < deadline:
            line = self.proc.stdout.readline()
            if not line:
                break
            if line.startswith("listening on "):
                self.port = int(line.strip().rsplit(":", 1)[1].strip("/"))
                break
        self.dashboard_url = None
        if self.port is not None and token is None:  # the generated token comes on the next line
            line = self.proc.stdout.readline()
            if line.startswith("dashboard: "):
                self.dashboard_url = line.split(" ", 1)[1].strip()
        if self.port is None:
            self.proc.kill()
            raise RuntimeError("server did not start: " + self.proc.stderr.read())
        self.base = f"http://127.0.0.1:{self.port}"

    def _config(self):
        path = os.path.join(self.tmp.name, "server.json")
        config = {"limits": {"max_experiments": 4, "body_bytes": 65536, "upload_bytes": 1048576}}
        for section, values in self.extra_config.items():
            config.setdefault(section, {}).update(values)
        with open(path, "w") as f:
            json.dump(config, f)
        return path

    def stop(self, sig=signal.SIGTERM, timeout=15):
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
                raise AssertionError("server did not stop within %ss" % timeout)
        return self.proc.returncode

    def rss_kb(self):
        with open(f"/proc/{self.proc.pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
        return 0

    def req(self, method, path, body=None, token=None, raw=None, headers=None):
        data = raw if raw is not None else (json.dumps(body).encode() if body is not None else None)
        r = urllib.request.Request(self.base + path, method=method, data=data)
        if data is not None:
            r.add_header("Content-Type", "application/json")
        if token:
            r.add_header("Authorization", "Bearer " + token)
        for k, v in (headers or {}).items():
            r.add_header(k, v)
        opener = urllib.request.build_opener(urllib.request.ProxyHandler({}))
        try:
            with opener.open(r, timeout=30) as f:
                return f.status, dict(f.headers), f.read()
        except urllib.error.HTTPError as e:
            return e.code, dict(e.headers), e.read()

    def json(self, method, path, body=None, token=TOKEN, expect=200, raw=None):
        status, headers, data = self.req(method, path, body, token, raw)
        assert status == expect, f"{method} {path}: expected {expect}, got {status}: {data[:400]!r}"
        return json.loads(data) if data else None


class WebSocket:
    """Minimal RFC 6455 client (text and binary messages, masking, ping/pong)."""

    def __init__(self, port, path, headers=None, rcvbuf=None):
        self.sock = socket.create_connection(("127.0.0.1", port), timeout=10)
        if rcvbuf:
            self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
        key = base64.b64encode(os.urandom(16)).decode()
        headers = dict(headers or {})
        host = headers.pop("Host", f"127.0.0.1:{port}")
        extra = "".join(f"{k}: {v}\r\n" for k, v in headers.items())
        self.sock.sendall((f"GET {path} HTTP/1.1\r\nHost: {host}\r\nUpgrade: websocket\r\n"
                           f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
                           f"{extra}\r\n").encode())
        resp = b""
        while b"\r\n\r\n" not in resp:
            chunk = self.sock.recv(4096)
            if not chunk:
                break
            resp += chunk
        head, _, self.buf = resp.partition(b"\r\n\r\n")
        self.status = int(head.split(b" ")[1]) if head else 0

    def _recv_exact(self, n):
        while len(self.buf) < n:
            chunk = self.sock.recv(65536)
            if not chunk:
                raise ConnectionError("closed")
            self.buf += chunk
        out, self.buf = self.buf[:n], self.buf[n:]
        return out

    def send(self, obj, opcode=1):
        payload = json.dumps(obj).encode() if not isinstance(obj, bytes) else obj
        mask = os.urandom(4)
        n = len(payload)
        head = bytes([0x80 | opcode])
        if n < 126:
            head += bytes([0x80 | n])
        elif n < 65536:
            head += bytes([0x80 | 126]) + struct.pack("!H", n)
        else:
            head += bytes([0x80 | 127]) + struct.pack("!Q", n)
        masked = bytes(b ^ mask[i % 4] for i, b in enumerate(payload))
        self.sock.sendall(head + mask + masked)

    def recv(self):
        """Next text message as JSON (answers pings, skips binary messages); None on close."""
        while True:
            m = self.recv_message()
            if not isinstance(m, bytes):
                return m

    def recv_message(self):
        """Next message: a text message as JSON, a binary one as bytes (answers pings); None on close."""
        while True:
            b0, b1 = self._recv_exact(2)
            n = b1 & 0x7F
            if n == 126:
                n = struct.unpack("!H", self._recv_exact(2))[0]
            elif n == 127:
                n = struct.unpack("!Q", self._recv_exact(8))[0]
            payload = self._recv_exact(n)
            self.last_size = n
            op = b0 & 0x0F
            if op == 9:
                self.send(payload, opcode=10)
            elif op == 8:
                return None
            elif op == 1:
                return json.loads(payload)
            elif op == 2:
                return payload

    def close(self):
        try:
            self.sock.close()
        except OSError:
            pass


def problem(status, headers, data, expect_status, field=None):
    assert status == expect_status, f"expected {expect_status}, got {status}: {data[:300]!r}"
    ctype = headers.get("Content-Type", "")
    assert ctype.startswith("application/problem+json"), f"content type {ctype}"
    p = json.loads(data)
    assert p["status"] == expect_status
    if field is not None:
        assert p.get("field") == field, f"field {p.get('field')!r}, expected {field!r}: {p}"
    return p


def snapshot(s, eid):
    v = s.json("GET", f"/api/v1/experiments/{eid}")
    return {k: v[k] for k in ("config", "speed", "fast", "state")} | {
        "rec": {k: v["recording"][k] for k in ("enabled", "max_rows", "sample_hz")}, "model": v["model"]}


def loop_windows(s, eid, count=6, seconds=1.0):
    """(steps, skipped steps) of `count` consecutive windows of about `seconds` each, from
    the loop's own counters: counted on the real-time thread, exact, free of request latency."""
    windows, prev = [], s.json("GET", f"/api/v1/experiments/{eid}")["stats"]
    for _ in range(count):
        time.sleep(seconds)
        now = s.json("GET", f"/api/v1/experiments/{eid}")["stats"]
        windows.append((now["steps"] - prev["steps"], now["skipped_steps"] - prev["skipped_steps"]))
        prev = now
    return windows


def median_skipped_share(windows):
    """The median window's skipped steps over its due steps. The claims it holds are that
    something persistent (a stalled client, a busy sweep, a stalling experiment) does not
    hold the loop: a loop it held would skip in every window. A shared host can take the CPU
    away once for tens of milliseconds (seen in CI: two stalls, 517 steps in 6 s), which
    catch-up skips by design beyond its bound and counts; one such window is not the claim."""
    # A window in which the loop counted nothing at all (held throughout) counts as all skipped.
    shares = sorted(skipped / (steps + skipped) if steps + skipped else 1.0 for steps, skipped in windows)
    mid = len(shares) // 2
    return shares[mid] if len(shares) % 2 else (shares[mid - 1] + shares[mid]) / 2


# ---------------------------------------------------------------------------

def test_api(binary):
    s = Server(binary, "--token", TOKEN)
    try:
        # Read-only routes.
        h = s.json("GET", "/api/v1/health")
        assert h["status"] == "ok"
        m = s.json("GET", "/api/v1/materials")
        assert [p["name"] for p in m["presets"]] == ["gel", "sponge", "steel"]
        assert any(p["type"] == "live" for p in s.json("GET", "/api/v1/profiles")["profiles"])
        assert s.json("GET", "/api/v1/config/default")["sample_time"] == 0.0001
        lst = s.json("GET", "/api/v1/experiments")
        assert [e["id"] for e in lst["experiments"]] == ["default"]

        # 401 without the token on every mutating route; nothing changes.
        before = snapshot(s, "default")
        for method, path, body in [("POST", "/api/v1/experiments", {}), ("PATCH", "/api/v1/experiments/default", {"speed": 2}),
                                   ("DELETE", "/api/v1/experiments/default", None),
                                   ("POST", "/api/v1/experiments/default/pause", None),
                                   ("PUT", "/api/v1/experiments/default/model", {})]:
            problem(*s.req(method, path, body), 401, "Authorization")
            problem(*s.req(method, path, body, token="wrong"), 401, "Authorization")
        assert snapshot(s, "default") == before
        assert len(s.json("GET", "/api/v1/experiments")["experiments"]) == 1

        # Create, with a Location header.
        st, hd, data = s.req("POST", "/api/v1/experiments", {"id": "kv", "config": {"environment": {"type": "kelvin_voigt", "k": 12345}}}, TOKEN)
        assert st == 201 and hd["Location"] == "/api/v1/experiments/kv", (st, data)
        e = s.json("GET", "/api/v1/experiments/kv")
        assert e["state"] == "running" and e["config"]["environment"]["k"] == 12345

        # Error classes on PATCH, with the state unchanged after each.
        before = snapshot(s, "kv")
        problem(*s.req("PATCH", "/api/v1/experiments/kv", raw=b'{"speed": ', token=TOKEN), 400)
        problem(*s.req("PATCH", "/api/v1/experiments/kv", raw=b'not json', token=TOKEN), 400)
        problem(*s.req("PATCH", "/api/v1/experiments/kv", {"speed": 50}, TOKEN), 422, "speed")
        problem(*s.req("PATCH", "/api/v1/experiments/kv", raw=b'{"speed": 1e999}', token=TOKEN), 422, "speed")
        problem(*s.req("PATCH", "/api/v1/experiments/kv", {"environment": {"type": "kelvin_voigt", "k": -5}}, TOKEN), 422, "environment.k")
        # Valid material with an invalid speed: neither applies.
        problem(*s.req("PATCH", "/api/v1/experiments/kv", {"environment": {"type": "preset", "name": "steel"}, "speed": 0}, TOKEN), 422, "speed")
        problem(*s.req("PATCH", "/api/v1/experiments/kv", {"operator": {"profile": {"type": "nope"}}}, TOKEN), 422, "operator.profile.type")
        problem(*s.req("PATCH", "/api/v1/experiments/kv", {"estimator": {"smnn": {"alpha": -1}}}, TOKEN), 422, "estimator.smnn.alpha")
        problem(*s.req("PATCH", "/api/v1/experiments/kv", {"colour": "red"}, TOKEN), 422, "colour")
        problem(*s.req("PATCH", "/api/v1/experiments/kv", {"recording": {"max_rows": 0}}, TOKEN), 422, "recording.max_rows")
        problem(*s.req("PATCH", "/api/v1/experiments/kv", raw=b'[1,2]', token=TOKEN), 422)
        big = json.dumps({"speed": 1, "pad": "x" * 2_000_000}).encode()
        problem(*s.req("PATCH", "/api/v1/experiments/kv", raw=big, token=TOKEN), 413)
        big_small_route = json.dumps({"epochs": 1, "pad": "x" * 100_000}).encode()
        problem(*s.req("POST", "/api/v1/experiments/kv/memorize", raw=big_small_route, token=TOKEN), 413)
        problem(*s.req("GET", "/api/v1/nothing-here"), 404)
        problem(*s.req("GET", "/api/v1/experiments/nope"), 404, "id")
        problem(*s.req("PATCH", "/api/v1/experiments/nope", {"speed": 2}, TOKEN), 404, "id")
        st, hd, data = s.req("PUT", "/api/v1/experiments/kv", {"speed": 2}, TOKEN)
        problem(st, hd, data, 405)
        assert "PATCH" in hd["Allow"]
        problem(*s.req("DELETE", "/api/v1/health", token=TOKEN), 405)
        problem(*s.req("POST", "/index.html", token=TOKEN), 405)
        problem(*s.req("POST", "/api/v1/experiments", {"config": {"plant": {"mass": -1}}}, TOKEN), 422, "config.plant.mass")
        problem(*s.req("POST", "/api/v1/experiments", {"id": "kv"}, TOKEN), 409, "id")
        problem(*s.req("POST", "/api/v1/experiments", {"id": "../x"}, TOKEN), 422, "id")
        problem(*s.req("GET", "/api/v1/experiments/kv/stiffness-curve"), 404)  # no model yet
        problem(*s.req("GET", "/api/v1/experiments/kv/model"), 404)
        problem(*s.req("PUT", "/api/v1/experiments/kv/model", {"format": "haptics-smnn", "version": 99}, TOKEN), 422)
        problem(*s.req("POST", "/api/v1/experiments/kv/memorize", {"epochs": 0}, TOKEN), 422, "epochs")
        problem(*s.req("GET", "/api/v1/jobs/job-404"), 404, "id")
        assert snapshot(s, "kv") == before, (snapshot(s, "kv"), before)

        # The experiment limit (4 in this test's config): a clear 409, nothing created.
        s.json("POST", "/api/v1/experiments", {"id": "e3"}, expect=201)
        s.json("POST", "/api/v1/experiments", {"id": "e4", "start": False}, expect=201)
        p = problem(*s.req("POST", "/api/v1/experiments", {"id": "e5"}, TOKEN), 409)
        assert "at most 4" in p["detail"]
        assert len(s.json("GET", "/api/v1/experiments")["experiments"]) == 4
        s.json("DELETE", "/api/v1/experiments/e4", expect=204)
        problem(*s.req("GET", "/api/v1/experiments/e4"), 404)

        # Controls.
        assert s.json("POST", "/api/v1/experiments/kv/pause")["state"] == "paused"
        t1 = s.json("GET", "/api/v1/experiments/kv")["t"]
        time.sleep(0.3)
        assert s.json("GET", "/api/v1/experiments/kv")["t"] == t1
        assert s.json("POST", "/api/v1/experiments/kv/start")["state"] == "running"
        s.json("POST", "/api/v1/experiments/kv/reset")
        assert s.json("GET", "/api/v1/experiments/kv")["t"] < t1 + 0.2
        v = s.json("PATCH", "/api/v1/experiments/kv", {"speed": 2, "operator": {"profile": {"type": "live"}}})
        assert v["speed"] == 2 and v["config"]["operator"]["profile"]["type"] == "live"
        s.json("PATCH", "/api/v1/experiments/kv", {"speed": 1, "operator": {}, "estimator": {"smnn": {"neurons": 8}}})

        # Loop statistics in the experiment and /metrics.
        time.sleep(1.5)
        stats = s.json("GET", "/api/v1/experiments/default")["stats"]
        for k in ("steps", "overruns", "max_lag_s", "step_ns", "sim_wall_ratio", "ring_drops"):
            assert k in stats, k
        assert stats["steps"] > 0 and stats["step_ns"]["p50"] > 0
        log("default stats:", json.dumps(stats))
        st, hd, data = s.req("GET", "/metrics")
        text = data.decode()
        assert st == 200 and hd["Content-Type"].startswith("text/plain")
        for name in ("haptics_loop_overruns_total", 'haptics_experiment_steps_total{experiment="default"}',
                     'haptics_experiment_step_seconds{experiment="default",quantile="0.99"}',
                     'haptics_experiment_sim_wall_ratio{experiment="kv"}', 'haptics_http_requests_total{status="422"}',
                     'haptics_http_requests_total{status="401"}', "haptics_ws_clients"):
            assert name in text, name

        # Recording CSV.
        st, hd, data = s.req("GET", "/api/v1/experiments/default/recording.csv")
        rows = list(csv.reader(data.decode().splitlines()))
        assert st == 200 and rows[0] == FIELDS and len(rows) > 100, (st, rows[:2])

        # Memorize job → model → stiffness curve → PUT model.
        st, hd, data = s.req("POST", "/api/v1/experiments/default/memorize", {"epochs": 3, "target": "f_e"}, TOKEN)
        assert st == 202, data
        job = json.loads(data)
        deadline = time.time() + 120
        while time.time() < deadline:
            job = s.json("GET", hd["Location"])
            if job["state"] in ("done", "failed"):
                break
            time.sleep(0.2)
        assert job["state"] == "done", job
        assert job["progress"] == 1.0 and job["epoch"] == 3
        model = s.json("GET", "/api/v1/experiments/default/model")
        assert model["format"] == "haptics-smnn"
        curve = s.json("GET", "/api/v1/experiments/default/stiffness-curve?from=0.001&to=0.002&points=11")
        assert len(curve["points"]) == 11
        problem(*s.req("GET", "/api/v1/experiments/default/stiffness-curve?points=abc"), 422, "points")
        problem(*s.req("GET", "/api/v1/experiments/default/stiffness-curve?from=0.003&to=0.001"), 422, "to")
        s.json("PUT", "/api/v1/experiments/kv/model", model)
        assert s.json("GET", "/api/v1/experiments/kv")["model"] is True
        # Imitation: the memorized network as the material.
        s.json("PATCH", "/api/v1/experiments/kv", {"environment": {"type": "network", "model": "default"}})
        problem(*s.req("PATCH", "/api/v1/experiments/kv", {"environment": {"type": "network", "model": "nope"}}, TOKEN), 422, "environment.model")

        # OpenAPI: every documented operation is served (not 404 no-route, not 405).
        doc = s.json("GET", "/api/v1/openapi.json")
        assert doc["openapi"].startswith("3.1")
        count = 0
        for path, ops in doc["paths"].items():
            for method in ops:
                p = path.replace("{id}", "kv" if "jobs" not in path else job["id"]).replace("{path}", "index.html")
                body = {} if method in ("post", "patch") else (model if method == "put" else None)
                if path.endswith("{id}") and method == "delete":
                    p = "/api/v1/experiments/e3"
                st, hd, data = s.req(method.upper(), p, body, TOKEN)
                assert st != 405, (method, path, st)
                if st == 404:
                    assert json.loads(data)["type"] != "urn:haptics:problem:no-route", (method, path)
                count += 1
        log(f"openapi: {count} documented operations, all served")
        problem(*s.req("GET", "/api/v1/experiments/kv/stream"), 426)
    finally:
        s.stop()


def rows_of(frame):
    return [dict(zip(frame["fields"], r)) for r in frame["rows"]]


def collect(ws, seconds):
    frames, t0 = [], time.time()
    while time.time() - t0 < seconds:
        m = ws.recv()
        if m is None:
            break
        if m["type"] == "telemetry":
            frames.append((time.time(), m))
    return frames


def test_stream(binary):
    s = Server(binary, "--token", TOKEN)
    try:
        # Rates: the defaults and a requested pair, within 10 %.
        for sample_hz, frame_hz in ((None, None), (250, 20)):
            ws = WebSocket(s.port, "/api/v1/experiments/default/stream")
            assert ws.status == 101
            if sample_hz:
                ws.send({"type": "subscribe", "sample_hz": sample_hz, "frame_hz": frame_hz})
            collect(ws, 0.5)  # settle
            frames = collect(ws, 3.0)
            ws.close()
            assert frames and frames[0][1]["fields"] == FIELDS
            wall = frames[-1][0] - frames[0][0]
            fps = (len(frames) - 1) / wall
            rows = [r for _, f in frames for r in rows_of(f)]
            sim = rows[-1]["t"] - rows[0]["t"]
            rate = (len(rows) - 1) / sim
            want_rate, want_fps = sample_hz or 1000, frame_hz or 30
            log(f"stream: requested {want_rate} Hz / {want_fps} fps, got {rate:.1f} rows/s (sim), {fps:.2f} frames/s")
            assert abs(rate - want_rate) <= 0.1 * want_rate, rate
            assert abs(fps - want_fps) <= 0.1 * want_fps, fps
            assert abs(sim / wall - 1) < 0.1, (sim, wall)

        # Operator input changes f_h within 50 ms (live profile); needs the token.
        s.json("POST", "/api/v1/experiments", {"id": "live", "config": {"operator": {"profile": {"type": "live"}, "hand": {"damping": 0}}}}, expect=201)
        ws = WebSocket(s.port, "/api/v1/experiments/live/stream")
        ws.send({"type": "operator", "f_h": 1.0})
        m = ws.recv()
        while m["type"] != "error":
            m = ws.recv()
        assert m["status"] == 401, m
        ws.close()
        ws = WebSocket(s.port, f"/api/v1/experiments/live/stream?token={TOKEN}")
        collect(ws, 0.3)
        latencies = []
        for i, value in enumerate((2.5, 4.0, 1.5, 3.25, 0.75)):
            t_send = time.time()
            ws.send({"type": "operator", "f_h": value})
            while True:
                m = ws.recv()
                if m["type"] == "telemetry" and any(abs(r["f_h"] - value) < 1e-9 for r in rows_of(m)):
                    latencies.append(time.time() - t_send)
                    break
                assert time.time() - t_send < 2, "operator force never arrived"
        ws.close()
        log("operator → f_h latency [ms]:", [round(x * 1000, 1) for x in latencies])
        # Each value arrives in the next frame (30 fps: ≤ 33 ms + pipeline). The median
        # must be under 50 ms; a single late sample on a loaded CI host is allowed 100 ms.
        assert sorted(latencies)[len(latencies) // 2] < 0.050, latencies
        assert max(latencies) < 0.100, latencies

        # PATCHing the material changes k_true.
        s.json("POST", "/api/v1/experiments", {"id": "mat", "config": {"environment": {"type": "kelvin_voigt", "k": 12345}}}, expect=201)
        ws = WebSocket(s.port, "/api/v1/experiments/mat/stream")
        def k_values(seconds):
            ks = set()
            for _, f in collect(ws, seconds):
                ks.update(r["k_true"] for r in rows_of(f) if r["p"] > 0)
            return ks
        before = k_values(2.0)
        assert before == {12345}, before
        s.json("PATCH", "/api/v1/experiments/mat", {"environment": {"type": "kelvin_voigt", "k": 23456}})
        collect(ws, 0.1)
        after = k_values(2.0)
        ws.close()
        log(f"k_true in contact before PATCH {sorted(before)}, after {sorted(after)}")
        assert after == {23456}, after

        # Origin allowlist.
        ws = WebSocket(s.port, "/api/v1/experiments/default/stream", headers={"Origin": "http://evil.example"})
        assert ws.status == 403, ws.status
        ws.close()
        ws = WebSocket(s.port, "/api/v1/experiments/default/stream", headers={"Origin": f"http://127.0.0.1:{s.port}"})
        assert ws.status == 101, ws.status
        # Message size limit: the server closes on an oversized message.
        ws.send({"type": "subscribe", "pad": "x" * 10000})
        closed = False
        try:
            for _ in range(200):
                if ws.recv() is None:
                    closed = True
                    break
        except (ConnectionError, OSError):
            closed = True
        assert closed
        ws.close()
    finally:
        s.stop()


def test_slow(binary):
    # The server's defaults: it tries SCHED_FIFO for its loop (and carries on without).
    s = Server(binary, realtime=True)
    try:
        ws = WebSocket(s.port, "/api/v1/experiments/default/stream", rcvbuf=4096)
        assert ws.status == 101
        ws.send({"type": "subscribe", "sample_hz": 10000, "frame_hz": 60})
        time.sleep(2)
        rss0 = s.rss_kb()
        steps0, w0 = s.json("GET", "/api/v1/experiments/default")["stats"]["steps"], time.monotonic()
        time.sleep(8)  # never read
        e = s.json("GET", "/api/v1/experiments/default")
        steps1, w1 = e["stats"]["steps"], time.monotonic()
        rss1 = s.rss_kb()
        ratio = (steps1 - steps0) * 1e-4 / (w1 - w0)
        health = s.json("GET", "/api/v1/health")
        log(f"slow client: drops {e['drops']}, sim/wall over 8 s {ratio:.4f} (overall {e['stats']['sim_wall_ratio']:.4f}, "
            f"overruns {e['stats']['overruns']}), RSS {rss0} kB -> {rss1} kB, realtime {health['realtime']}")
        assert e["drops"]["frames"] > 0, e["drops"]
        assert ratio >= 0.95, ratio
        assert rss1 - rss0 < 20000, (rss0, rss1)
        metrics = s.req("GET", "/metrics")[2].decode()
        assert 'haptics_ws_dropped_frames_total{experiment="default"}' in metrics
        ws.close()
    finally:
        s.stop()


def raw_get(port, target):
    with socket.create_connection(("127.0.0.1", port), timeout=10) as c:
        c.sendall(b"GET " + target + b" HTTP/1.1\r\nHost: 127.0.0.1:%d\r\nConnection: close\r\n\r\n" % port)
        data = b""
        while True:
            chunk = c.recv(65536)
            if not chunk:
                break
            data += chunk
    head = data.split(b"\r\n", 1)[0]
    return int(head.split(b" ")[1]) if head.startswith(b"HTTP/") else 0, data


def test_traversal(binary):
    tmp = tempfile.TemporaryDirectory()
    root = os.path.join(tmp.name, "web")
    os.makedirs(os.path.join(root, "sub"))
    with open(os.path.join(root, "index.html"), "w") as f:
        f.write("<!doctype html><title>lab</title>")
    with open(os.path.join(root, "app.js"), "w") as f:
        f.write("console.log(1)")
    with open(os.path.join(root, "sub", "x.css"), "w") as f:
        f.write("body{}")
    with open(os.path.join(tmp.name, "secret.txt"), "w") as f:
        f.write("TOP-SECRET")
    os.symlink(os.path.join(tmp.name, "secret.txt"), os.path.join(root, "link.txt"))
    s = Server(binary, web_root=root)
    try:
        st, data = raw_get(s.port, b"/")
        assert st == 200 and b"text/html" in data and b"<title>lab</title>" in data
        st, data = raw_get(s.port, b"/app.js")
        assert st == 200 and b"text/javascript" in data
        st, data = raw_get(s.port, b"/sub/x.css")
        assert st == 200 and b"text/css" in data
        st, data = raw_get(s.port, b"/sub/%78.css")  # percent-decoded
        assert st == 200
        attacks = [b"/../secret.txt", b"/sub/../../secret.txt", b"/%2e%2e/secret.txt", b"/%2E%2E/secret.txt",
                   b"/sub/%2e%2e/%2e%2e/secret.txt", b"/..%2fsecret.txt", b"/%2e%2e%2fsecret.txt", b"/..%5csecret.txt",
                   b"/..\\secret.txt", b"/sub\\..\\..\\secret.txt", b"/%00", b"/index.html%00.txt", b"/secret.txt%00",
                   b"/%252e%252e/secret.txt", b"//../secret.txt", b"/./../secret.txt", b"/link.txt", b"/.%2e/secret.txt",
                   b"/%c0%ae%c0%ae/secret.txt", b"/" + tmp.name.encode() + b"/secret.txt", b"/sub/..", b"/%"]
        for a in attacks:
            st, data = raw_get(s.port, a)
            assert b"TOP-SECRET" not in data, a
            assert st in (400, 404), (a, st)
        log(f"traversal: {len(attacks)} attempts, none escaped the web root")
    finally:
        s.stop()
    # Without index.html, "/" is a 404.
    s = Server(binary)
    try:
        assert raw_get(s.port, b"/")[0] == 404
    finally:
        s.stop()


def test_sigterm(binary):
    s = Server(binary)
    try:
        s.json("PATCH", "/api/v1/experiments/default", {"recording": {"sample_hz": 10000}})
        time.sleep(2.0)
    finally:
        t0 = time.time()
        code = s.stop(signal.SIGTERM)
    log(f"sigterm: exit code {code} after {time.time() - t0:.2f} s")
    assert code == 0, s.proc.stderr.read()
    path = os.path.join(s.rec_dir, "default.rec")
    values, left_over = read_recording(path)
    assert left_over == 0, left_over  # closed cleanly: whole rows only
    ts = [r[0] for r in values]
    assert all(b > a for a, b in zip(ts, ts[1:])), "t not increasing"
    assert len(values) > 10000, len(values)
    log(f"sigterm: {path}: {len(values)} rows, t from {ts[0]} to {ts[-1]} s, {len(FIELDS)} columns each")
    assert not os.path.exists(path + ".tmp")


def awake_threads(pid):
    """(policy, allowed cores) of each haptics-awake thread of the process."""
    found = []
    for tid in os.listdir(f"/proc/{pid}/task"):
        try:
            stat = open(f"/proc/{pid}/task/{tid}/stat").read()
            status = open(f"/proc/{pid}/task/{tid}/status").read()
        except OSError:
            continue
        if stat[stat.index("(") + 1:stat.rindex(")")].startswith("haptics-awake"):
            policy = int(stat[stat.rindex(")") + 2:].split()[38])  # field 41 of stat: policy
            found.append((policy, re.search(r"^Cpus_allowed_list:\s*(\S+)", status, re.M).group(1)))
    return sorted(found, key=lambda f: f[1])


def test_awake(binary):
    # realtime.keep_cpus_awake: one thread per core, pinned to it, at SCHED_IDLE (policy 5),
    # so that it runs only when nothing else wants the core; reported by /api/v1/health;
    # none by default. The loop keeps its time beside them.
    s = Server(binary, realtime=True)
    try:
        assert s.json("GET", "/api/v1/health")["realtime"]["cpus_kept_awake"] == 0
        assert awake_threads(s.proc.pid) == []
    finally:
        s.stop()
    s = Server(binary, realtime=True, config={"realtime": {"keep_cpus_awake": True}})
    try:
        cores = os.cpu_count()  # the server's std::thread::hardware_concurrency()
        health = s.json("GET", "/api/v1/health")
        threads = awake_threads(s.proc.pid)
        windows = loop_windows(s, "default", count=3)
        log(f"awake: {health['realtime']['cpus_kept_awake']} cores kept awake, threads {threads}, "
            f"default per 1 s window {windows}")
        assert health["realtime"]["cpus_kept_awake"] == cores, health
        assert threads == [(5, str(core)) for core in range(cores)], threads
        assert median_skipped_share(windows) <= 0.001 and all(steps > 9000 for steps, _ in windows), windows
    finally:
        s.stop()
    # A value of the wrong type is refused, naming the field.
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "server.json")
        with open(path, "w") as f:
            json.dump({"realtime": {"keep_cpus_awake": 1}}, f)
        r = subprocess.run([binary, "--config", path, "--port", "0", "--no-realtime"], capture_output=True,
                           text=True, timeout=20)
    log(f"awake: bad value -> exit {r.returncode}: {r.stderr.strip().splitlines()[-1] if r.stderr else ''}")
    assert r.returncode != 0 and "realtime.keep_cpus_awake" in r.stderr, r.stderr


if __name__ == "__main__":
    binary, test = sys.argv[1], sys.argv[2]
    {"api": test_api, "stream": test_stream, "slow": test_slow, "traversal": test_traversal,
     "sigterm": test_sigterm, "awake": test_awake}[test](binary)
    log(f"{test}: OK")
