#!/usr/bin/env python3
"""random_cases.py: the same seed draws the same cases and prints the same figures; each
case's figures are the worst over run seeds 1-3 of `hapticsim score` on that case
(recomputed here, independently); the summary counts its lines.

  random_cases_test.py HAPTICSIM
"""
import json
import re
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).with_name("random_cases.py")
LINE = re.compile(r"^\s*(\d+) coverage\s+([0-9.]+) %  p90\s+([0-9.]+ %|n/a  )  wrong\s+([0-9.]+) %(  WRONG > 1 %)?  "
                  r"(\{.*\}) \| (\{.*\}) \| mass ([0-9.]+)$")


def run(sim):
    return subprocess.run([sys.executable, str(SCRIPT), sim, "--seed", "3", "--cases", "4", "--duration", "2"],
                          check=True, capture_output=True, text=True).stdout


def main(sim):
    out = run(sim)
    print(out, end="")
    assert out == run(sim), "the same seed must draw the same cases and figures"
    lines = [LINE.match(l) for l in out.splitlines()[:-1]]
    scored = [m for m in lines if m]
    assert scored, "no case was scored"
    for m in scored:
        env, prof, mass = m.group(6), m.group(7), m.group(8)
        worst_wrong, worst_cov = 0.0, 1.0
        for seed in (1, 2, 3):
            w = json.loads(subprocess.run(
                [sim, "score", "--duration", "2", "--json", "--set", f"seed={seed}", "--set", "environment=" + env,
                 "--set", "operator.profile=" + prof, "--set", f"plant.mass={mass}"],
                check=True, capture_output=True, text=True).stdout)["windows"][0]["smnn"]
            worst_wrong, worst_cov = max(worst_wrong, w["wrong_share"]), min(worst_cov, w["coverage"])
        assert abs(float(m.group(4)) - 100 * worst_wrong) <= 0.005, (m.group(0), worst_wrong)
        assert abs(float(m.group(2)) - 100 * worst_cov) <= 0.05, (m.group(0), worst_cov)
        assert bool(m.group(5)) == (worst_wrong > 0.01), m.group(0)
    summary = re.search(r"wrong share above 1 % in (\d+), at most 1 % in (\d+), not scored \(unstable\) (\d+)",
                        out.splitlines()[-1])
    assert summary, out
    flagged, held, unstable = map(int, summary.groups())
    assert flagged == sum(bool(m.group(5)) for m in scored) and held == len(scored) - flagged, summary.group(0)
    assert unstable == len(lines) - len(scored) and flagged + held + unstable == 4, summary.group(0)
    print(f"{len(scored)} cases match hapticsim score")


if __name__ == "__main__":
    main(sys.argv[1])
