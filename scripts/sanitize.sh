#!/usr/bin/env bash
# Sanitizer runs of the tests, each in its own build directory, with Debian's clang-14
# (HAPTICS_SANITIZE_CXX overrides it):
#   scripts/sanitize.sh asan   ASan + UBSan (build-asan/): the core and MCAP unit tests,
#                              the CLI tests, and every server test (unit, Foxglove,
#                              API tests against an instrumented haptic-server)
#   scripts/sanitize.sh tsan   TSan (build-tsan/): the server tests (threads: I/O,
#                              real-time workers, publisher, jobs)
# Left out: what asserts figures an instrumented build cannot meet: the load benchmark's
# short run, the fidelity suite, RSS bounds (server_slow, server_hardening_memory and
# _jobs: ASan's quarantine keeps 256 MB of freed memory, TSan's shadow is 4-8x), no ring
# drops at speed 10 (server_imitation; under TSan also the recording file tests and the
# stall test's timing, see below: the instrumented publisher falls behind the ring),
# placement by measured step cost (Placement.RegistryPlacesByMeasuredCost); the fuzz
# replays (scripts/fuzz.sh runs the harnesses under ASan + UBSan); the browser and npm
# interop tests (they exercise the page and the npm clients).
# Further arguments go to ctest (e.g. -R '^server_' for the server's API tests alone).
# Every sanitizer report of every process (tests and the servers they start) is written
# to <build>/sanitizer-reports/; the run prints how many tests ran and passed and how
# many reports there are. Exit code 0: every test passed and there is no report.
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:-}
cxx=${HAPTICS_SANITIZE_CXX:-clang++-14}
launcher=()
if command -v ccache >/dev/null 2>&1; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
server_targets=(server_tests foxglove_protocol_tests haptic-server)
figures='NOT_BUILT|load_bench|server_slow$|server_hardening_memory|server_hardening_jobs|server_imitation|Placement.RegistryPlacesByMeasuredCost'
case "$mode" in
  asan)
    build=build-asan
    flags=address,undefined
    targets=(core_tests mcap_tests hapticsim "${server_targets[@]}")
    select=(-E "$figures|fidelity|fuzz|web|interop")
    run=()
    ;;
  tsan)
    build=build-tsan
    flags=thread
    targets=(hapticsim "${server_targets[@]}")  # server_sweep compares with hapticsim sweep
    # TSan slows the publisher and the I/O thread 5-15x: at speed 10 the publisher falls
    # behind the telemetry ring (as in server_imitation), so the recording file tests'
    # no-gap and row-count figures fail, and the stall test's client-side sim/wall
    # (HTTP latency in it) read 0.9978 while the loop's own windows read 1.0000.
    select=(-L server -E "$figures|server_recording_file_|server_hardening_stall")
    # TSan's shadow memory needs the classic address-space layout (no ASLR).
    run=(setarch "$(uname -m)" -R)
    ;;
  *)
    echo "usage: scripts/sanitize.sh asan|tsan" >&2
    exit 2
    ;;
esac
reports="$PWD/$build/sanitizer-reports"
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:abort_on_error=1:log_path=$reports/asan"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:log_path=$reports/ubsan"
export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:log_path=$reports/tsan"
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER="$cxx" \
  -DHAPTICS_SANITIZE="$flags" -DHAPTICS_BUILD_BENCHMARKS=OFF "${launcher[@]}" >/dev/null
cmake --build "$build" --parallel 2 --target "${targets[@]}"
rm -rf "$reports"
mkdir -p "$reports"
status=0
"${run[@]}" ctest --test-dir "$build" --output-on-failure --timeout 900 "${select[@]}" "${@:2}" | tee "$build/sanitize.log" ||
  status=1
found=$(find "$reports" -type f | wc -l)
for f in $(find "$reports" -type f | sort); do
  echo "=== $f"
  cat "$f"
done
echo "sanitize $mode: $(grep -E 'tests passed' "$build/sanitize.log" || echo 'no test summary'); sanitizer reports: $found"
[ "$status" -eq 0 ] && [ "$found" -eq 0 ]
