#!/usr/bin/env bash
# The speed-up of `hapticsim sweep` on this machine (README, Sweeps): a grid a user
# would run with --jobs 1 and --jobs 2, interleaved run by run by hyperfine (Debian
# package hyperfine), then the
# median wall time of each and their ratio, from this one run. The two outputs must be
# the same file. Also the CPU time (user + system) of each: what the pool costs beyond
# the work itself. The load average is printed before and after: on a shared machine
# the wall-time ratio measures the scheduler's share as much as the pool.
#
# Two grids, 20 s a point by default:
#   study      10 seeds x 5 learning rates x gel, sponge, steel (150 points): the study
#              the sweep was asked for, ~7.5 s on one thread;
#   materials  10 seeds x gel, sponge, steel (30 points), ~1.6 s on one thread: each
#              point is 2 % of a thread's work, so the last point's tail shows.
#
#   bench/sweep_speedup.sh [path/to/hapticsim] [rounds, default 10] [duration, default 20]
#                          [study | materials, default study]
set -euo pipefail
bin=$(realpath "${1:-build/cli/hapticsim}")
rounds=${2:-10}
duration=${3:-20}
grid_name=${4:-study}
case $grid_name in
  study) grid="--grid seed=1..10 --grid 'estimator.smnn.alpha=[1,2,2.8,4,5]' --grid 'environment.name=[\"gel\",\"sponge\",\"steel\"]'"
         grid_text="seed=1..10 x estimator.smnn.alpha=[1,2,2.8,4,5] x environment.name=[gel,sponge,steel] (150 points)" ;;
  materials) grid="--grid seed=1..10 --grid 'environment.name=[\"gel\",\"sponge\",\"steel\"]'"
         grid_text="seed=1..10 x environment.name=[gel,sponge,steel] (30 points)" ;;
  *) echo "sweep_speedup: grid must be study or materials, not '$grid_name'" >&2; exit 2 ;;
esac
command -v hyperfine >/dev/null || { echo "sweep_speedup: needs hyperfine (apt-get install hyperfine)" >&2; exit 2; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)"
# -L jobs first: hyperfine varies the first list fastest, so the runs alternate 1, 2, 1, 2, ...
hyperfine -N --style none --runs 1 -L jobs 1,2 -L round "$(seq -s, 1 "$rounds")" --export-json "$out/runs.json" \
  "$bin sweep $grid --duration $duration --out $out/sweep-{jobs}.csv --quiet --jobs {jobs}"
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
cmp "$out/sweep-1.csv" "$out/sweep-2.csv" && echo "outputs of --jobs 1 and --jobs 2: identical"
python3 - "$out/runs.json" "$duration" "$grid_text" <<'PY'
import json, statistics, sys
runs = json.load(open(sys.argv[1]))["results"]
def of(j, key):
    return [r[key][0] if isinstance(r[key], list) else r[key] for r in runs if r["parameters"]["jobs"] == j]
wall = {j: of(j, "times") for j in ("1", "2")}
cpu = {j: [u + s for u, s in zip(of(j, "user"), of(j, "system"))] for j in ("1", "2")}
med = {j: statistics.median(t) for j, t in wall.items()}
cmed = {j: statistics.median(t) for j, t in cpu.items()}
print(f"grid: {sys.argv[3]}, --duration {sys.argv[2]}, {len(wall['1'])} runs each, interleaved")
print("| --jobs | median wall [s] | min | max | median CPU, user + system [s] |")
print("|---|---|---|---|---|")
for j in ("1", "2"):
    print(f"| {j} | {med[j]:.3f} | {min(wall[j]):.3f} | {max(wall[j]):.3f} | {cmed[j]:.3f} |")
print(f"speed-up (ratio of median wall times): {med['1'] / med['2']:.2f}x")
print(f"CPU time on two threads / on one: {cmed['2'] / cmed['1']:.3f} (two idle cores would allow at most {2 * cmed['1'] / cmed['2']:.2f}x)")
PY
