#!/usr/bin/env bash
# End-to-end checks of hapticsim sweep and sweep-merge: outputs, determinism across job
# counts, shards merged byte for byte, and bad grids refused before any run.
# usage: sweep_cli_test.sh HAPTICSIM
set -uo pipefail
sim=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0
pass() { echo "ok   $1"; }
fail() { echo "FAIL $1"; failures=$((failures + 1)); }

# expect_error NAME PATTERN CMD...: exit code 2, one line of stderr matching PATTERN and no
# output file. --progress is on, so a run that had started would have printed a bar.
expect_error() {
  local name=$1 pattern=$2
  shift 2
  rm -f "$tmp/bad.csv"
  "$@" --progress --out "$tmp/bad.csv" >"$tmp/out" 2>"$tmp/err"
  local rc=$?
  if [ "$rc" -eq 2 ] && [ "$(wc -l <"$tmp/err")" -eq 1 ] && grep -qE -- "$pattern" "$tmp/err" \
     && ! grep -q "points" "$tmp/err" && [ ! -e "$tmp/bad.csv" ]; then
    pass "$name"
  else
    fail "$name (rc=$rc, stderr: $(cat "$tmp/err"))"
  fi
}

grid=(--grid 'estimator.smnn.alpha=[1,2.8,5]' --grid seed=1..3 --set environment.name=sponge --duration 0.8)

# A 3 x 3 grid: one row per point in grid order (alpha outermost), parameters and figures.
if "$sim" sweep "${grid[@]}" --jobs 1 --quiet --out "$tmp/j1.csv"; then
  python3 - "$tmp/j1.csv" <<'PY' && pass "sweep CSV rows and columns" || fail "sweep CSV rows and columns"
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
assert len(rows) == 9, len(rows)
assert [r["point"] for r in rows] == [str(i) for i in range(9)]
assert [(r["estimator.smnn.alpha"], r["seed"]) for r in rows] == [(a, s) for a in ("1", "2.8", "5") for s in ("1", "2", "3")]
assert all(r["grid_size"] == "9" for r in rows)
for name in ("smnn.k_err_p50", "smnn.k_err_p90", "smnn.coverage", "smnn.wrong_share", "smnn.t_identify_s",
             "rls.k_err_p50", "rls.k_err_p90", "rls.coverage", "rls.wrong_share", "rls.t_identify_s",
             "force_rmse", "max_pos_err", "max_force_err", "diverged_at_s"):
    assert name in rows[0], name
assert all(0 <= float(r["rls.coverage"]) <= 1 and int(r["rls.contact"]) > 0 for r in rows)
assert len({r["force_rmse"] for r in rows}) > 1  # the points differ
PY
else
  fail "sweep exit code"
fi

# The same file whatever the job count.
for jobs in 2 4; do
  "$sim" sweep "${grid[@]}" --jobs "$jobs" --quiet --out "$tmp/j$jobs.csv"
  cmp -s "$tmp/j1.csv" "$tmp/j$jobs.csv" && pass "--jobs $jobs = --jobs 1" || fail "--jobs $jobs differs from --jobs 1"
done

# The progress bar: on stderr with --progress (not a TTY here), absent without it.
"$sim" sweep "${grid[@]}" --jobs 2 --progress --out "$tmp/p.csv" 2>"$tmp/progress"
grep -q "9/9 points" "$tmp/progress" && pass "--progress bar" || fail "--progress bar: $(cat "$tmp/progress")"
"$sim" sweep "${grid[@]}" --jobs 2 --out "$tmp/p.csv" 2>"$tmp/progress"
[ ! -s "$tmp/progress" ] && pass "no bar off a TTY" || fail "bar off a TTY: $(cat "$tmp/progress")"
"$sim" sweep "${grid[@]}" --jobs 2 --progress --quiet --out "$tmp/p.csv" 2>"$tmp/progress"
[ ! -s "$tmp/progress" ] && pass "--quiet over --progress" || fail "--quiet --progress: $(cat "$tmp/progress")"
# On a terminal (script(1), util-linux, gives the command a pseudo-terminal) it is on by default.
script -qec "$(printf '%q ' "$sim" sweep "${grid[@]}" --jobs 2 --out "$tmp/p.csv")" /dev/null >"$tmp/tty" </dev/null
grep -q "sweep: \[#*\] 9/9 points" "$tmp/tty" && pass "bar on a TTY" || fail "bar on a TTY: $(cat "$tmp/tty")"

# Shards I/N merged give the unsharded file byte for byte, CSV and JSON, N below, at and
# above the grid's 9 points; --shard-from-env reads the Indexed Job's variables.
"$sim" sweep "${grid[@]}" --quiet --out "$tmp/all.json"
for n in 1 2 4 9 12; do
  for ext in csv json; do
    parts=()
    for ((i = 0; i < n; i++)); do
      "$sim" sweep "${grid[@]}" --quiet --shard "$i/$n" --out "$tmp/s$i.$ext"
      parts+=("$tmp/s$i.$ext")
    done
    want="$tmp/j1.csv"
    [ "$ext" = json ] && want="$tmp/all.json"
    "$sim" sweep-merge "$tmp/merged.$ext" "${parts[@]}" && cmp -s "$want" "$tmp/merged.$ext" \
      && pass "sweep-merge of $n shards ($ext)" || fail "sweep-merge of $n shards ($ext)"
  done
done
for i in 0 1 2; do
  JOB_COMPLETION_INDEX=$i HAPTICS_SWEEP_SHARDS=3 "$sim" sweep "${grid[@]}" --quiet --shard-from-env --out "$tmp/e$i.csv"
  "$sim" sweep "${grid[@]}" --quiet --shard "$i/3" --out "$tmp/s$i.csv"
  cmp -s "$tmp/e$i.csv" "$tmp/s$i.csv" && pass "--shard-from-env = --shard $i/3" || fail "--shard-from-env $i/3"
done
[ "$(($(wc -l <"$tmp/s0.csv") - 1))" -eq 3 ] && pass "shard 0/3 holds 3 points" || fail "shard 0/3 rows"

# sweep-merge refuses overlapping and missing shards, naming them.
merge_error() {
  local name=$1 pattern=$2
  shift 2
  "$sim" sweep-merge "$tmp/m.csv" "$@" 2>"$tmp/err"
  local rc=$?
  [ "$rc" -eq 2 ] && grep -qE -- "$pattern" "$tmp/err" && pass "$name" || fail "$name (rc=$rc, $(cat "$tmp/err"))"
}
merge_error "merge: overlapping shards" "s1.csv.*also in.*s1.csv.*overlapping" "$tmp/s0.csv" "$tmp/s1.csv" "$tmp/s1.csv" "$tmp/s2.csv"
merge_error "merge: missing shard" "3 of the grid's 9 points are missing.*points 6-8" "$tmp/s0.csv" "$tmp/s1.csv"
"$sim" sweep --grid seed=1..9 --duration 0.8 --quiet --shard 2/3 --out "$tmp/other.csv"
merge_error "merge: another sweep" "another" "$tmp/s0.csv" "$tmp/s1.csv" "$tmp/other.csv"
merge_error "merge: CSV and JSON" "all CSV or all JSON" "$tmp/s0.csv" "$tmp/all.json"

# Bad grids exit 2 naming what is wrong, before any point runs.
expect_error "unknown path" "estimator.smnn.alfa: unknown key.*grid point 0" "$sim" sweep --grid 'estimator.smnn.alfa=[1,2]' --duration 1
expect_error "empty range" "--grid seed: the range 5..1 is empty" "$sim" sweep --grid seed=5..1 --duration 1
expect_error "empty list" "--grid seed: the list is empty" "$sim" sweep --grid 'seed=[]' --duration 1
expect_error "non-finite value" "--grid estimator.smnn.alpha.*overflow" "$sim" sweep --grid 'estimator.smnn.alpha=[1,1e999]' --duration 1
expect_error "non-number value" "estimator.smnn.alpha: expected a number" "$sim" sweep --grid 'estimator.smnn.alpha=["nan"]' --duration 1
expect_error "malformed list" "--grid seed: malformed JSON" "$sim" sweep --grid 'seed=[1,2' --duration 1
expect_error "duplicate path" "--grid seed: the path is given twice" "$sim" sweep --grid seed=1..2 --grid 'seed=[3]' --duration 1
expect_error "overlapping paths" "--grid environment.k: overlaps --grid environment" "$sim" sweep --grid 'environment=[{"type":"kelvin_voigt"}]' --grid 'environment.k=[1]' --duration 1
expect_error "--set on a grid path" "--set seed: is swept by --grid seed" "$sim" sweep --grid seed=1..2 --set seed=4 --duration 1
# Points 50-99 are out of range: nothing runs, although the first 50 points are fine.
expect_error "bad later points" "estimator.smnn.alpha: -1 is out of range.*grid point 50: estimator.smnn.alpha=-1, seed=1\)" "$sim" sweep --grid 'estimator.smnn.alpha=[2,-1]' --grid seed=1..50 --duration 60
expect_error "duration over 600 s" "--duration: 601 is out of range" "$sim" sweep --grid seed=1..2 --duration 601
expect_error "too large" "more than 100000" "$sim" sweep --grid seed=1..100001 --duration 1
expect_error "bad shard" "--shard: the shard index 3 must be in \[0, 2\]" "$sim" sweep --grid seed=1..2 --duration 1 --shard 3/3
expect_error "shard env unset" "HAPTICS_SWEEP_SHARDS: is not set" env -u HAPTICS_SWEEP_SHARDS "$sim" sweep --grid seed=1..2 --duration 1 --shard-from-env
expect_error "bad jobs" "--jobs" "$sim" sweep --grid seed=1..2 --duration 1 --jobs 0

"$sim" sweep --grid seed=1..2 --duration 1 --out "$tmp/x.txt" 2>"$tmp/err"
[ $? -eq 2 ] && grep -q -- "--out.*must end in .csv or .json" "$tmp/err" && [ ! -e "$tmp/x.txt" ] \
  && pass "bad --out" || fail "bad --out: $(cat "$tmp/err")"

[ "$failures" -eq 0 ] && echo "cli_sweep: all passed" || echo "cli_sweep: $failures failed"
exit $(( failures > 0 ))
