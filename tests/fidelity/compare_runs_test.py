#!/usr/bin/env python3
"""compare_runs.py against the C++ scorer: its coverage and wrong share for a run equal
`hapticsim score`'s (windows[0].smnn, computed independently), and a run compared with an
identical second run agrees with itself everywhere (the agreeing figures equal the run's,
and it withholds none of the first run's claims).

  compare_runs_test.py HAPTICSIM
"""
import json
import re
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).with_name("compare_runs.py")
FAST = 'operator.profile={"type":"sinusoid","amplitude":6.5,"omega":20,"phase":-1.5707963267948966,"offset":6.5}'


def main(sim):
    out = subprocess.run([sys.executable, str(SCRIPT), sim, "--seeds", "2", "--set", FAST,
                          "--second-set", "estimator.smnn.forgetting=0.9995"],  # the default: the same run
                         check=True, capture_output=True, text=True).stdout
    print(out, end="")
    m = re.search(r"worst over seeds: coverage ([0-9.]+) %, wrong ([0-9.]+) %; agreeing: coverage ([0-9.]+) %, "
                  r"wrong ([0-9.]+) %", out)
    assert m, out
    coverage, wrong, agree_coverage, agree_wrong = map(float, m.groups())
    assert (coverage, wrong) == (agree_coverage, agree_wrong), "a run must agree with itself everywhere"
    withheld = re.search(r"withheld by the second: (\d+), of them wrong (\d+), within 10 % (\d+)", out)
    assert withheld and withheld.groups() == ("0", "0", "0"), "an identical second run withholds nothing"
    assert wrong > 0.0, "the case must have wrong claims for the comparison to mean anything"
    score = json.loads(subprocess.run([sim, "score", "--duration", "10", "--set", "seed=2", "--set", FAST, "--json"],
                                      check=True, capture_output=True, text=True).stdout)["windows"][0]["smnn"]
    assert abs(coverage - 100 * score["coverage"]) <= 0.05, (coverage, score["coverage"])
    assert abs(wrong - 100 * score["wrong_share"]) <= 0.005, (wrong, score["wrong_share"])
    print(f"matches hapticsim score: coverage {100 * score['coverage']:.2f} %, wrong {100 * score['wrong_share']:.3f} %")


if __name__ == "__main__":
    main(sys.argv[1])
