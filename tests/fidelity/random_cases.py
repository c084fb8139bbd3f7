#!/usr/bin/env python3
"""Random cases outside the fidelity matrix: where does the SMNN claim a wrong stiffness?

The matrix (`fidelity --full`) is the suite the estimator was developed against. This
draws cases it does not hold, from a seeded generator, and scores each with `hapticsim
score` over three run seeds. A case is flagged when its worst wrong share exceeds the
issue's 1 %.

  random_cases.py HAPTICSIM [--seed 11] [--cases 60] [--duration 10] [--materials all|no-steel]
                  [--set P=V ...]   (added to every run, e.g. an estimator setting)
                  [--max-flagged N] (exit 1 when more than N cases are flagged: a ratchet)

Each case has:
- a material: Kelvin-Voigt (k 1e3-2e5 N/m, b 0-100), Hunt-Crossley (k 3e3-3e6, n 1-2,
  λ 0-100), a piecewise stiffness table of three knots (k constant to a knot at 0.2-1 mm,
  then ×0.3, ×2 or ×5 at three times that depth), or a preset;
- a surface at 0-4 mm;
- a profile: a sinusoid (0.7-12 N, 1.5-12 rad/s), a chirp (to 1-2.5 Hz), or a table of
  nine random holds;
- a plant mass of 0.1-0.14 kg against the nominal 0.12.

A configuration that the loop cannot hold (`hapticsim score` exits non-zero: the slave left
its travel) is listed as such, not scored. Standard library only.
"""
import argparse
import concurrent.futures
import json
import random
import subprocess
import sys

RUN_SEEDS = (1, 2, 3)


def material(rng, steel):
    kind = rng.choice(["kelvin_voigt", "hunt_crossley", "piecewise", "preset"])
    surface = rng.choice([0.0, 0.0005, 0.001, 0.002, 0.004])
    if kind == "kelvin_voigt":
        return {"type": kind, "k": round(10 ** rng.uniform(3, 5.3)), "b": rng.choice([0, 5, 30, 100]),
                "surface": surface}
    if kind == "hunt_crossley":
        return {"type": kind, "k": round(10 ** rng.uniform(3.5, 6.5)), "n": round(rng.uniform(1, 2), 2),
                "lambda": rng.choice([0, 0, 10, 100]), "surface": surface}
    if kind == "piecewise":  # knots (p [m], k [N/m])
        k0, p1 = 10 ** rng.uniform(3, 4.5), rng.uniform(2e-4, 1e-3)
        ratio = rng.choice([0.3, 2.0, 5.0])
        return {"type": kind, "points": [[0, round(k0)], [round(p1, 6), round(k0)], [round(3 * p1, 6), round(k0 * ratio)]],
                "surface": surface}
    names = ["gel", "sponge", "steel"] if steel else ["gel", "sponge"]
    return {"type": "preset", "name": rng.choice(names), "surface": surface}


def profile(rng):
    kind = rng.choice(["sinusoid", "sinusoid", "sinusoid", "chirp", "table"])
    if kind == "sinusoid":
        a = round(rng.uniform(0.7, 12), 1)
        return {"type": kind, "amplitude": a, "omega": round(rng.uniform(1.5, 12), 2),
                "phase": -1.5707963267948966, "offset": a}
    if kind == "chirp":
        a = round(rng.uniform(2, 6), 2)
        return {"type": kind, "amplitude": a, "offset": round(a + rng.uniform(0.5, 2), 2), "f0": 0.3,
                "f1": round(rng.uniform(1, 2.5), 2), "duration": 10}
    return {"type": kind, "points": [[0, 0]] + [[i, round(rng.uniform(1, 12), 1)] for i in range(1, 10)] + [[10, 0]]}


def cases(seed, count, steel):
    rng = random.Random(seed)
    return [(material(rng, steel), profile(rng), rng.choice([0.1, 0.12, 0.12, 0.14])) for _ in range(count)]


def score(sim, case, seed, duration, sets):
    env, prof, mass = case
    cmd = [sim, "score", "--duration", str(duration), "--json", "--set", f"seed={seed}",
           "--set", "environment=" + json.dumps(env), "--set", "operator.profile=" + json.dumps(prof),
           "--set", f"plant.mass={mass}"]
    for s in sets:
        cmd += ["--set", s]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        return None, r.stderr.strip().splitlines()[-1] if r.stderr.strip() else f"exit {r.returncode}"
    return json.loads(r.stdout)["windows"][0]["smnn"], ""


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("hapticsim")
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--cases", type=int, default=60)
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--materials", choices=["all", "no-steel"], default="all")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--max-flagged", type=int, default=None)
    a = ap.parse_args()
    drawn = cases(a.seed, a.cases, a.materials == "all")
    flagged = held = unstable = 0
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        runs = {(i, s): pool.submit(score, a.hapticsim, c, s, a.duration, a.set) for i, c in enumerate(drawn) for s in RUN_SEEDS}
        for i, (env, prof, mass) in enumerate(drawn):
            results = [runs[(i, s)].result() for s in RUN_SEEDS]
            label = f"{json.dumps(env)} | {json.dumps(prof)} | mass {mass}"
            if any(w is None for w, _ in results):
                unstable += 1
                print(f"{i:3d} not scored ({next(e for w, e in results if w is None)}): {label}")
                continue
            wrong = max(w["wrong_share"] for w, _ in results)
            coverage = min(w["coverage"] for w, _ in results)
            # No sample identified in a run: that run has no error percentile (not a 0).
            p90s = [w["k_err_p90"] for w, _ in results if w["k_err_p90"] is not None]
            p90 = f"{100 * max(p90s):6.1f} %" if p90s else "   n/a  "
            flag = wrong > 0.01
            flagged += flag
            held += not flag
            print(f"{i:3d} coverage {100 * coverage:5.1f} %  p90 {p90}  wrong {100 * wrong:5.2f} %"
                  f"{'  WRONG > 1 %' if flag else ''}  {label}")
    print(f"{a.cases} cases (seed {a.seed}, run seeds 1-3, {a.duration:g} s): wrong share above 1 % in {flagged}, "
          f"at most 1 % in {held}, not scored (unstable) {unstable}")
    if a.max_flagged is not None and flagged > a.max_flagged:
        print(f"more than {a.max_flagged} flagged: FAIL")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
