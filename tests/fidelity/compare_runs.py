#!/usr/bin/env python3
"""Pointwise claims of `hapticsim run`, per seed, and where a second run agrees.

The README's Fidelity figures that are not rows of `fidelity --full` come from here:
where a case's wrong claims lie (share on the release, penetration range, median
k_nn/k_true), the agreement check measured as a lead (claim k only where a second
network, of another seed or another setting, agrees within a band), and which of the
first run's claims a second setting withholds (how many, how many wrong, how many within
10 %). The estimate does
not feed back into the loop, so both runs follow the same trajectory.

  compare_runs.py HAPTICSIM [--seeds 1-10 | 2,5,8] [--duration 10] [--set P=V ...]
                  [--second-set P=V ...] [--second-seed-offset N] [--band 0.15]
                  [--first-ok-only]

Scoring as `hapticsim score`: contact is p > 0 after the first 0.5 s, a claim has
k_ok = 1, a wrong claim |k_nn/k_true - 1| > 25 %. Standard library only.
"""
import argparse
import csv
import os
import statistics
import subprocess
import sys
import tempfile


def seeds_of(text):
    if "-" in text:
        lo, hi = text.split("-")
        return list(range(int(lo), int(hi) + 1))
    return [int(s) for s in text.split(",")]


def run(sim, seed, duration, sets, path):
    cmd = [sim, "run", "--quiet", "--duration", str(duration), "--set", f"seed={seed}", "--out", path]
    for s in sets:
        cmd += ["--set", s]
    subprocess.run(cmd, check=True)
    with open(path, newline="") as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


def percentile(values, q):
    v = sorted(values)
    return v[min(len(v) - 1, int(q * (len(v) - 1) + 0.5))] if v else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("hapticsim")
    ap.add_argument("--seeds", default="1-10")
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--second-set", action="append", default=[])
    ap.add_argument("--second-seed-offset", type=int, default=0)
    ap.add_argument("--band", type=float, default=0.15)
    ap.add_argument("--first-ok-only", action="store_true", help="agreement without the second run's own k_ok")
    a = ap.parse_args()
    second = bool(a.second_set) or a.second_seed_offset != 0
    worst = {"coverage": 1.0, "wrong": 0.0, "agree_coverage": 1.0, "agree_wrong": 0.0}
    with tempfile.TemporaryDirectory() as tmp:
        for seed in seeds_of(a.seeds):
            rows = run(a.hapticsim, seed, a.duration, a.set, os.path.join(tmp, "a.csv"))
            contact = [i for i, r in enumerate(rows) if r["t"] >= 0.5 and r["p"] > 0.0]
            claims = [i for i in contact if rows[i]["k_ok"] > 0.5]
            ratio = {i: rows[i]["k_nn"] / rows[i]["k_true"] for i in claims}
            wrong = [i for i in claims if abs(ratio[i] - 1.0) > 0.25]
            coverage = len(claims) / max(1, len(contact))
            share = len(wrong) / max(1, len(claims))
            line = f"seed {seed}: coverage {100 * coverage:.1f} %, wrong {100 * share:.2f} %"
            if wrong:
                release = sum(rows[i]["v_s"] < 0.0 for i in wrong) / len(wrong)
                p = [rows[i]["p"] * 1e3 for i in wrong]
                line += (f" (of them {100 * release:.0f} % on the release, p {percentile(p, 0.05):.3f}-"
                         f"{percentile(p, 0.95):.3f} mm, median k_nn/k_true {statistics.median(ratio[i] for i in wrong):.2f})")
            worst["coverage"] = min(worst["coverage"], coverage)
            worst["wrong"] = max(worst["wrong"], share)
            if second:
                other = run(a.hapticsim, seed + a.second_seed_offset, a.duration, a.set + a.second_set,
                            os.path.join(tmp, "b.csv"))
                agree = [i for i in claims if (a.first_ok_only or other[i]["k_ok"] > 0.5)
                         and abs(rows[i]["k_nn"] - other[i]["k_nn"]) <= a.band * abs(other[i]["k_nn"])]
                agree_wrong = sum(abs(ratio[i] - 1.0) > 0.25 for i in agree) / max(1, len(agree))
                agree_coverage = len(agree) / max(1, len(contact))
                line += (f"; agreeing within {100 * a.band:.0f} %: coverage {100 * agree_coverage:.1f} %, "
                         f"wrong {100 * agree_wrong:.2f} %")
                # The first run's claims the second does not make: how many, and how right.
                withheld = [i for i in claims if other[i]["k_ok"] <= 0.5]
                line += (f"; withheld by the second: {len(withheld)}, of them wrong "
                         f"{sum(abs(ratio[i] - 1.0) > 0.25 for i in withheld)}, within 10 % "
                         f"{sum(abs(ratio[i] - 1.0) <= 0.10 for i in withheld)}")
                worst["agree_coverage"] = min(worst["agree_coverage"], agree_coverage)
                worst["agree_wrong"] = max(worst["agree_wrong"], agree_wrong)
            print(line, flush=True)
    out = f"worst over seeds: coverage {100 * worst['coverage']:.1f} %, wrong {100 * worst['wrong']:.2f} %"
    if second:
        out += (f"; agreeing: coverage {100 * worst['agree_coverage']:.1f} %, "
                f"wrong {100 * worst['agree_wrong']:.2f} %")
    print(out)


if __name__ == "__main__":
    sys.exit(main())
