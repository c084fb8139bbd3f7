#!/usr/bin/env python3
"""Parameter sweeps through the REST API (POST /api/v1/sweeps, a job).

A sweep job's result equals `hapticsim sweep --out FILE.json` of the same grid and
configuration; its view reports progress; DELETE cancels it; bad grids are refused
with 422 naming the field before any job exists; the grid is capped; two sweeps at
nice 19 on both cores leave the live experiment's real-time loop on time.

usage: sweep_test.py SERVER_BINARY HAPTICSIM_BINARY
"""
import json
import os
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from server_test import Server, log, loop_windows, median_skipped_share, problem  # noqa: E402


def wait_job(s, location, until, timeout=60.0):
    deadline = time.time() + timeout
    seen = []
    while time.time() < deadline:
        job = s.json("GET", location)
        seen.append(job)
        if until(job):
            return job, seen
        time.sleep(0.05)
    raise AssertionError(f"job {location} never reached the state: {seen[-1]}")


def main(server, hapticsim):
    s = Server(server, realtime=True)  # the RT workers as the demo runs them
    try:
        default = s.json("GET", "/api/v1/config/default")
        config = json.loads(json.dumps(default))
        config["environment"]["name"] = "sponge"
        body = {"grid": [{"path": "estimator.smnn.alpha", "values": [1, 2.8, 5]}, {"path": "seed", "range": [1, 3]}],
                "config": config, "duration": 0.8}
        status, headers, data = s.req("POST", "/api/v1/sweeps", body, token="s3cret-token")
        assert status == 202, (status, data)
        job = json.loads(data)
        assert job["kind"] == "sweep" and job["points"] == 9 and job["state"] in ("queued", "running"), job
        location = headers["Location"]
        assert location == "/api/v1/jobs/" + job["id"]
        job, seen = wait_job(s, location, lambda j: j["state"] not in ("queued", "running"))
        assert job["state"] == "done" and job["done"] == 9 and job["progress"] == 1.0, job
        dones = [j["done"] for j in seen]
        assert dones == sorted(dones), dones  # progress never goes back
        result = s.json("GET", job["result"])
        assert [r["point"] for r in result["rows"]] == list(range(9))
        # The same document as the CLI's, for the same base configuration.
        with tempfile.TemporaryDirectory() as tmp:
            out = os.path.join(tmp, "cli.json")
            subprocess.run([hapticsim, "sweep", "--grid", "estimator.smnn.alpha=[1,2.8,5]", "--grid", "seed=1..3",
                            "--set", "environment.name=sponge", "--duration", "0.8", "--quiet", "--out", out],
                           check=True, timeout=120)
            cli = json.load(open(out))
        assert result == cli, "REST sweep result differs from hapticsim sweep --out FILE.json"
        log(f"sweep job: 9 points done, progress seen {sorted(set(dones))}; result equals the CLI's JSON")

        # Bad grids: 422 naming the field, and no job is made.
        def bad(body, field, words):
            p = problem(*s.req("POST", "/api/v1/sweeps", body, token="s3cret-token"), 422, field)
            assert words in p["detail"], (words, p)
        grid = [{"path": "seed", "values": [1, 2]}]
        bad({"grid": [{"path": "estimator.smnn.alfa", "values": [1, 2]}], "duration": 1},
            "estimator.smnn.alfa", "unknown key")
        bad({"grid": [{"path": "seed", "range": [5, 1]}], "duration": 1}, "grid[0].range", "is empty")
        bad({"grid": [{"path": "seed", "range": [1, 2.5]}], "duration": 1}, "grid[0].range[1]", "not an integer")
        bad({"grid": [{"path": "seed", "values": []}], "duration": 1}, "grid[0].values", "empty")
        bad({"grid": [{"path": "estimator.smnn.alpha", "values": [1, -3]}], "duration": 1},
            "estimator.smnn.alpha", "grid point 1")
        bad({"grid": [{"path": "estimator.smnn.alpha", "values": ["fast"]}], "duration": 1},
            "estimator.smnn.alpha", "expected a number")
        bad({"grid": grid + [{"path": "seed", "values": [3]}], "duration": 1}, "grid[1]", "given twice")
        bad({"grid": [{"path": "seed", "values": [1, 2], "range": [1, 2]}], "duration": 1}, "grid[0]", "either")
        bad({"grid": [{"values": [1]}], "duration": 1}, "grid[0].path", "required")
        bad({"grid": [], "duration": 1}, "grid", "at least one")
        bad({"duration": 1}, "grid", "required")
        bad({"grid": grid}, "duration", "required")
        bad({"grid": grid, "duration": 61}, "duration", "range")
        bad({"grid": grid, "duration": 1, "colour": "red"}, "colour", "unknown key")
        bad({"grid": [{"path": "seed", "range": [1, 20]}, {"path": "estimator.smnn.alpha", "range": [1, 21]}],
             "duration": 1}, "grid[1]", "exceed 400 points")
        bad({"grid": [{"path": f"plant.mass{i}", "values": [1]} for i in range(9)], "duration": 1}, "grid", "at most 8 axes")
        bad({"grid": [{"path": "seed", "range": [1, 100]}], "duration": 30}, "duration", "exceed 2400 simulated seconds")
        status, _, data = s.req("POST", "/api/v1/sweeps", raw=b'{"grid": [{"path": "seed", "values": [1e999]}], "duration": 1}',
                                token="s3cret-token")
        assert status == 422 and json.loads(data)["field"] == "grid[0].values[0]", (status, data)  # overflows a double
        status, _, _ = s.req("POST", "/api/v1/sweeps", body, token=None)
        assert status == 401, status  # mutating: the token is required
        problem(*s.req("GET", "/api/v1/jobs/job-2"), 404, "id")  # no job was made by the refusals

        # Cancel: a long sweep stops after the point in progress. Sweeps share the job
        # pool's limit (limits.max_jobs = 2 here): a third is refused while two run.
        # The largest sweep the limits allow (400 points, 2400 simulated seconds), at a
        # quarter of Table I's sample time so that it has four times the steps: a sweep
        # at T = 0.1 ms took about 4 s of a core, and ended inside the windows below.
        long_body = {"grid": [{"path": "seed", "range": [1, 400]}], "config": {"sample_time": 2.5e-5}, "duration": 6}
        first = s.json("POST", "/api/v1/sweeps", long_body, expect=202)
        second = s.json("POST", "/api/v1/sweeps", long_body, expect=202)
        problem(*s.req("POST", "/api/v1/sweeps", long_body, token="s3cret-token"), 429)
        problem(*s.req("GET", f"/api/v1/jobs/{first['id']}/result"), 409, "id")
        wait_job(s, f"/api/v1/jobs/{first['id']}", lambda j: j["done"] >= 1)
        # The points run at the lowest priority: threads named haptics-sweep at nice 19.
        nices = []
        for tid in os.listdir(f"/proc/{s.proc.pid}/task"):
            try:
                stat = open(f"/proc/{s.proc.pid}/task/{tid}/stat").read()
            except OSError:
                continue
            name, rest = stat[stat.index("(") + 1:stat.rindex(")")], stat[stat.rindex(")") + 2:].split()
            if name == "haptics-sweep":
                nices.append(int(rest[16]))  # field 19 of stat: nice
        assert nices and all(n == 19 for n in nices), nices
        # The two sweeps keep both cores busy; the live default experiment must not be
        # delayed: the median 1 s window skips at most 0.1 % of its steps (sim/wall >= 0.999,
        # the load bench's budget), read from the loop's own counters, the sweeps running
        # through every window.
        windows = loop_windows(s, "default", count=5)
        busy = s.json("GET", f"/api/v1/jobs/{second['id']}")
        assert busy["state"] == "running", busy  # both sweeps ran through the span
        share = median_skipped_share(windows)
        log(f"beside two sweeps at nice 19: default per 1 s window steps {[w[0] for w in windows]}, "
            f"skipped {[w[1] for w in windows]}, median window skipped {100 * share:.3f} %")
        assert share <= 0.001 and all(steps > 9000 for steps, _ in windows), windows
        s.json("DELETE", f"/api/v1/jobs/{first['id']}")
        s.json("DELETE", f"/api/v1/jobs/{second['id']}")
        for j in (first, second):
            job, _ = wait_job(s, f"/api/v1/jobs/{j['id']}", lambda j: j["state"] != "running", timeout=30)
            assert job["state"] == "cancelled" and job["done"] < 400 and "result" not in job, job
            problem(*s.req("GET", f"/api/v1/jobs/{j['id']}/result"), 404, "id")
        log(f"cancelled after {job['done']} of 400 points")
    finally:
        s.stop()
    print("sweep: all passed")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
