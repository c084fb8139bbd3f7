#!/usr/bin/env python3
"""Recordings stream to disk while they run: after a SIGKILL of the server the file
holds every row up to the last flush; memory stays flat over a long accelerated run.

usage: recording_file_test.py SERVER_BINARY (kill [WALL_S [SPEED]] | rss)   (standard library only)
  kill runs WALL_S seconds of wall time (default 4) at SPEED times real time (default 10).
"""
import os
import signal
import sys
import time

from server_test import FIELDS, TOKEN, Server, log, read_recording

FLUSH_S = 0.25  # RecordingFile::kFlushInterval (server/README.md, "Recordings")


def csv_values(lines):
    """recording.csv's rows as tuples of floats (shortest round-trip text: exact)."""
    return [tuple(float(x) for x in line.split(",")) for line in lines]


def test_kill(binary, wall_s=4.0, speed=10.0):
    s = Server(binary, "--token", TOKEN, realtime=True)
    path = os.path.join(s.rec_dir, "default.rec")
    try:
        s.json("PATCH", "/api/v1/experiments/default", {"speed": speed, "recording": {"sample_hz": 1000}})
        s.json("POST", "/api/v1/experiments/default/reset")
        time.sleep(wall_s)
        download = s.req("GET", "/api/v1/experiments/default/recording.csv")[2].decode().splitlines()
        t_before = s.json("GET", "/api/v1/experiments/default")["t"]
    finally:
        s.proc.send_signal(signal.SIGKILL)
        s.proc.wait(10)
    rows, cut = read_recording(path)
    ts = [r[0] for r in rows]
    # Every sample of the run, on the 1 ms grid, from the first millisecond, no gap, no repeat.
    steps = [round((b - a) * 1e3) for a, b in zip(ts, ts[1:])]
    assert ts[0] <= 0.001 + 1e-9 and all(d == 1 for d in steps), (ts[:3], sorted(set(steps))[:5])
    # Up to the last flush: what the server had stepped before the kill, less at most
    # one flush interval (and the publisher's 2 ms pass, and the GET) of simulated time.
    lag = t_before - ts[-1]
    assert lag <= speed * (FLUSH_S + 0.15), (t_before, ts[-1])
    # The download (read back from the file while the server ran) is the file's rows,
    # value for value.
    assert download[0].split(",") == FIELDS
    common = min(len(download) - 1, len(rows))
    assert common > 10000 and csv_values(download[1:common + 1]) == rows[:common], common
    log(f"kill: {len(rows)} rows on disk after SIGKILL (t 0 .. {ts[-1]:.3f} s, every 1 ms), the server had reached "
        f"t = {t_before:.3f} s ({lag:.3f} s of simulated time = {lag / speed:.3f} s of wall time earlier); "
        f"bytes past the last whole row: {cut}; the first {common} rows equal recording.csv")
    s2 = Server(binary, "--token", TOKEN, rec_dir=s.rec_dir)  # a restart keeps the old file
    try:
        # The new server opens the experiment's file (and moves the old one aside) when its
        # publisher first records, which can come after "listening": wait for it, bounded.
        deadline = time.monotonic() + 10
        while True:
            kept = sorted(os.listdir(s.rec_dir))
            if ("default.1.rec" in kept and "default.rec" in kept) or time.monotonic() > deadline:
                break
            time.sleep(0.05)
        assert "default.1.rec" in kept and "default.rec" in kept, kept
        assert read_recording(os.path.join(s.rec_dir, "default.1.rec"))[0] == rows
    finally:
        s2.stop()
    log(f"kill: after a restart the crashed run is kept as default.1.rec ({kept})")


def test_rss(binary):
    s = Server(binary, "--token", TOKEN, realtime=True)
    speed = 10
    try:
        s.json("PATCH", "/api/v1/experiments/default", {"speed": speed, "recording": {"sample_hz": 1000, "max_rows": 20000}})
        s.json("POST", "/api/v1/experiments/default/reset")
        time.sleep(3)  # the recording is full (20000 rows = 20 s simulated)
        rss = []
        for _ in range(8):
            time.sleep(2)
            rss.append(s.rss_kb())
        view = s.json("GET", "/api/v1/experiments/default")
        download = s.req("GET", "/api/v1/experiments/default/recording.csv")[2].decode()
    finally:
        s.stop()
    f = view["recording"]["file"]
    log(f"rss: {view['t']:.1f} s simulated at x{speed}; RSS {rss} kB; recording rows served {view['recording']['rows']} "
        f"(on disk: {view['recording']['on_disk']}), in the file {f['rows']} ({f['bytes']} bytes); memory bound {view['memory']}")
    assert view["recording"]["full"] and view["recording"]["rows"] == 20000
    assert f["rows"] >= 0.95 * view["t"] * 1000 and f["error"] is None, f
    # Flat: over the last 14 s RSS grows by less than half of what the rows beyond the
    # recording's cap would take in memory (184 B each; measured: one step of ~6 MB, an
    # allocator arena, then flat, while that is ~30 MB).
    beyond_kb = (f["rows"] - view["recording"]["rows"]) * 184 / 1024
    assert beyond_kb > 20000 and rss[-1] - rss[0] < beyond_kb / 2, (rss, beyond_kb)
    # The rows live in the file: none in memory, and the bound says so.
    assert view["recording"]["on_disk"] and view["recording"]["memory_bytes"] == 0, view["recording"]
    assert view["memory"]["recording_bytes"] == 0 and view["memory"]["bound_bytes"] >= view["memory"]["file_buffer_bytes"] > 0
    # What is served is the file's first 20000 rows, character for character.
    served = download.splitlines()
    rows, _ = read_recording(os.path.join(s.rec_dir, "default.rec"))
    assert served[0].split(",") == FIELDS and csv_values(served[1:]) == rows[:20000] and len(rows) > 20000, \
        (len(served), len(rows))


if __name__ == "__main__":
    {"kill": test_kill, "rss": test_rss}[sys.argv[2]](sys.argv[1], *map(float, sys.argv[3:]))
    log(f"{sys.argv[2]}: OK")
