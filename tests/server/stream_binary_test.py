#!/usr/bin/env python3
"""Binary telemetry of the stream protocol, decoded independently (struct), against
the JSON form of the same rows; and the format negotiation under hostile input.

The decoder below follows server/README.md ("Binary telemetry frames") byte by byte,
not the server's code. Three clients of one experiment run at once (format=json,
binary64, binary32); rows are matched by their simulated time t.

usage: stream_binary_test.py SERVER_BINARY   (standard library only)
"""
import math
import os
import select
import socket
import struct
import sys
import time
import urllib.parse

from server_test import FIELDS, TOKEN, Server, WebSocket, log, problem

HEADER = struct.Struct("<4sBBHIIQqqdH")  # magic .. experiment id length: 50 bytes


def fnv1a32(text):
    h = 2166136261
    for byte in text.encode():
        h = ((h ^ byte) * 16777619) & 0xFFFFFFFF
    return h


def decode(frame, fields):
    """One binary telemetry frame → (header dict, rows as dicts of floats)."""
    magic, version, value_bytes, header_bytes, list_id, nrows, seq, first_ns, last_ns, t0, id_len = \
        HEADER.unpack_from(frame, 0)
    assert magic == b"HTEL" and version == 1, (magic, version)
    assert value_bytes in (4, 8), value_bytes
    experiment = frame[50:50 + id_len].decode("ascii")
    assert header_bytes == 8 * math.ceil((50 + id_len) / 8), (header_bytes, id_len)
    assert frame[50 + id_len:header_bytes] == b"\0" * (header_bytes - 50 - id_len), "padding not zero"
    assert len(frame) == header_bytes + len(fields) * nrows * value_bytes, (len(frame), nrows)
    code = "<%d%s" % (nrows, "f" if value_bytes == 4 else "d")
    columns = [struct.unpack_from(code, frame, header_bytes + c * nrows * value_bytes) for c in range(len(fields))]
    if value_bytes == 4:  # Float32: column t holds t - t0
        columns[0] = tuple(t0 + dt for dt in columns[0])
    rows = [{f: columns[c][i] for c, f in enumerate(fields)} for i in range(nrows)]
    head = {"value_bytes": value_bytes, "field_list": list_id, "rows": nrows, "seq": seq, "mono_ns": (first_ns, last_ns),
            "t0": t0, "experiment": experiment, "bytes": len(frame)}
    return head, rows


def to_f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]


def hello_of(ws, fmt):
    m = ws.recv_message()
    assert isinstance(m, dict) and m["type"] == "hello", m
    assert m["format"] == fmt and m["value_bytes"] == {"json": 8, "binary64": 8, "binary32": 4}[fmt], m
    fields = m["field_lists"][str(m["field_list"])]
    names = [f["name"] for f in fields]
    assert names == FIELDS, names
    # The id is FNV-1a over "name unit\n" of each field (README): a client may cache lists by id.
    assert m["field_list"] == fnv1a32("".join(f"{f['name']} {f['unit']}\n" for f in fields)), m["field_list"]
    return m


def test_values(s):
    clients = {}
    for fmt in ("json", "binary64", "binary32"):
        ws = WebSocket(s.port, f"/api/v1/experiments/default/stream?format={fmt}")
        assert ws.status == 101, (fmt, ws.status)
        clients[fmt] = (ws, hello_of(ws, fmt))
        # Every step (10 kHz): each client decimates on its own grid, so at a lower rate
        # the three would see different rows.
        ws.send({"type": "subscribe", "sample_hz": 10000, "frame_hz": 30})
    rows = {fmt: {} for fmt in clients}
    heads = {fmt: [] for fmt in clients}
    wire = {fmt: [0, 0] for fmt in clients}  # telemetry payload bytes, rows
    deadline = time.time() + 2.0
    while time.time() < deadline:  # the three streams read side by side
        ready, _, _ = select.select([ws.sock for ws, _ in clients.values() if not ws.buf], [], [], 0.05)
        for fmt, (ws, hello) in clients.items():
            if not ws.buf and ws.sock not in ready:
                continue
            m = ws.recv_message()
            assert m is not None, fmt
            if isinstance(m, bytes):
                assert fmt != "json", "a binary frame on a JSON stream"
                head, rs = decode(m, FIELDS)
                assert head["field_list"] == hello["field_list"] and head["experiment"] == "default", head
                assert rs and head["t0"] == rs[0]["t"], (head, rs[:1])
                heads[fmt].append(head)
                wire[fmt][0] += head["bytes"]
            elif m["type"] == "telemetry":
                assert fmt == "json", f"a JSON telemetry frame on a {fmt} stream"
                rs = [dict(zip(m["fields"], r)) for r in m["rows"]]
                heads[fmt].append({"seq": m["seq"], "mono_ns": tuple(m["mono_ns"])})
                wire[fmt][0] += ws.last_size
            else:
                continue
            wire[fmt][1] += len(rs)
            for r in rs:
                rows[fmt][round(r["t"] * 1e4)] = r
    for ws, _ in clients.values():
        ws.close()

    for fmt in ("binary64", "binary32"):
        seqs = [h["seq"] for h in heads[fmt]]
        assert seqs == list(range(seqs[0], seqs[0] + len(seqs))), f"{fmt}: seq gaps {seqs[:10]}"
        assert all(h["mono_ns"][0] <= h["mono_ns"][1] for h in heads[fmt])
    common = sorted(set(rows["json"]) & set(rows["binary64"]) & set(rows["binary32"]))
    assert len(common) > 5000, (len(common), {f: (min(r), max(r), len(r)) for f, r in rows.items() if r})
    exact = worst32 = 0
    for key in common:
        j, b64, b32 = rows["json"][key], rows["binary64"][key], rows["binary32"][key]
        for f in FIELDS:
            assert b64[f] == j[f], (f, b64[f], j[f])  # Float64: the same doubles
            want = j[f] + 0.0
            if f == "t":  # t0 + (t - t0 rounded to float32): well under a microsecond
                assert abs(b32[f] - want) < 1e-6, (b32[f], want)
            else:
                assert b32[f] == to_f32(want), (f, b32[f], want)
            worst32 = max(worst32, abs(b32[f] - want) / max(abs(want), 1e-300))
        exact += 1
    per_row = {fmt: w[0] / w[1] for fmt, w in wire.items()}
    log(f"values: {exact} rows in all three streams; binary64 == JSON exactly, binary32 == float32(JSON) "
        f"(worst relative {worst32:.2e}); bytes/row json {per_row['json']:.1f}, binary64 {per_row['binary64']:.1f}, "
        f"binary32 {per_row['binary32']:.1f}")


def upgrade(port, path):
    """A raw upgrade request: (status, headers, body) of a refusal."""
    with socket.create_connection(("127.0.0.1", port), timeout=10) as c:
        c.sendall((f"GET {path} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                   "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n").encode())
        data = b""
        while True:
            chunk = c.recv(65536)
            if not chunk:
                break
            data += chunk
    head, _, body = data.partition(b"\r\n\r\n")
    lines = head.decode("latin-1").split("\r\n")
    headers = dict(line.split(": ", 1) for line in lines[1:] if ": " in line)
    return int(lines[0].split(" ")[1]), headers, body


def test_negotiation(s):
    base = "/api/v1/experiments/default/stream"
    for value in ("xml", "", "BINARY64", "binary", "json ", "binary64\0", "ü" * 40, "x" * 5000, "%", "json,binary64"):
        path = base + "?format=" + urllib.parse.quote(value)
        st, headers, data = upgrade(s.port, path)
        p = problem(st, headers, data, 422, "format")
        assert "json, binary32, binary64" in p["detail"], p
        assert len(p["detail"]) < 200, p["detail"]
    # Without a format: JSON; a repeated key: the first (the query rule of every route).
    for path, fmt in ((base, "json"), (base + "?format=binary32&format=xml", "binary32"),
                      (base + f"?token={TOKEN}&format=binary64", "binary64")):
        ws = WebSocket(s.port, path)
        assert ws.status == 101, (path, ws.status)
        hello_of(ws, fmt)
        ws.close()
    # Binary streams still take JSON control messages; a client's binary message is refused.
    ws = WebSocket(s.port, base + "?format=binary32")
    hello_of(ws, "binary32")
    ws.send({"type": "subscribe", "sample_hz": 100, "frame_hz": 10})
    ws.send(b"\x00\x01garbage", opcode=2)
    replies = []
    deadline = time.time() + 3
    while time.time() < deadline and len(replies) < 2:
        m = ws.recv()
        if m is None:
            break
        if m["type"] in ("subscribed", "error"):
            replies.append(m)
    ws.close()
    assert replies and replies[0]["type"] == "subscribed", replies
    assert len(replies) == 2 and replies[1]["type"] == "error" and replies[1]["field"] == "type", replies
    s.json("GET", "/api/v1/health")
    log("negotiation: 10 hostile formats refused with 422 naming 'format'; defaults, repeats and binary input handled")


def test_documentation(s):
    """server/README.md's byte table = the one the server serves (OpenAPI) = this decoder's struct."""
    readme = open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "server", "README.md")).read()
    table = readme[readme.index("| offset | size | type | field | meaning |"):]
    lines = [line for line in table.split("\n\n")[0].splitlines()[2:]]
    documented = [[c.strip() for c in line.strip("|").split("|")] for line in lines]
    doc = s.json("GET", "/api/v1/openapi.json")
    op = doc["paths"]["/api/v1/experiments/{id}/stream"]["get"]
    served = [[str(h["offset"]), h["size"], h["type"], h["name"], h["meaning"]] for h in op["x-binary-telemetry"]["header"]]
    assert documented == served, (documented, served)
    fmt = {p["name"]: p for p in op["parameters"]}["format"]["schema"]["enum"]
    assert fmt == ["json", "binary32", "binary64"], fmt
    # The decoder's struct reads the fixed part at the documented offsets and sizes.
    codes = HEADER.format[1:]
    offset = 0
    for (off, size, *_), code in zip(served, ["4s"] + list(codes[2:])):
        assert int(off) == offset and struct.calcsize("<" + code) == int(size), (off, size, code)
        offset += int(size)
    assert offset == HEADER.size == int(served[-1][0]), (offset, HEADER.size)
    log(f"documentation: README table = served OpenAPI table ({len(served)} lines) = the decoder's struct")


if __name__ == "__main__":
    server = Server(sys.argv[1], "--token", TOKEN)
    try:
        test_values(server)
        test_negotiation(server)
        test_documentation(server)
    finally:
        server.stop()
    log("stream_binary: OK")
