#!/usr/bin/env bash
# libFuzzer harnesses (fuzz/), built with Debian's clang-14 in build-fuzz/ (ASan + UBSan,
# leak detection on):
#   scripts/fuzz.sh build          configure and build the harnesses
#   scripts/fuzz.sh smoke NAME     one harness for 20000 executions
#   scripts/fuzz.sh run [RUNS]     build, then every harness for RUNS executions
#                                  (default 1000000); prints each one's count and result
# Harnesses: config (experiment config loader), model (model JSON and dataset CSV),
# router (App::Handle: every route and handler, no sockets), ws (Foxglove client
# messages). Seeds come from fuzz/seeds/NAME/; findings land in build-fuzz/artifacts/.
set -euo pipefail
cd "$(dirname "$0")/.."
names=(config model router ws)
build=build-fuzz
cxx=${HAPTICS_FUZZ_CXX:-clang++-14}
launcher=()
if command -v ccache >/dev/null 2>&1; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi

do_build() {
  cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER="$cxx" \
    -DHAPTICS_FUZZ=ON -DHAPTICS_BUILD_TESTS=OFF -DHAPTICS_BUILD_BENCHMARKS=OFF "${launcher[@]}" >/dev/null
  cmake --build "$build" --parallel 2 --target "${names[@]/#/fuzz_}"
}

# fuzz NAME RUNS: runs one harness on a fresh corpus seeded from fuzz/seeds/NAME.
fuzz() {
  local name=$1 runs=$2
  local corpus="$build/corpus/$name" artifacts="$build/artifacts/$name/"
  mkdir -p "$corpus" "$artifacts"
  # -timeout: any input slower than 10 s is a finding; -rss_limit_mb bounds memory.
  ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=0 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    "$build/fuzz/fuzz_$name" -runs="$runs" -timeout=10 -rss_limit_mb=2048 -max_len=8192 -print_final_stats=1 \
    -artifact_prefix="$artifacts" "$corpus" "fuzz/seeds/$name"
}

case "${1:-}" in
  build) do_build ;;
  smoke)
    [ -n "${2:-}" ] || { echo "usage: scripts/fuzz.sh smoke NAME" >&2; exit 2; }
    fuzz "$2" 20000
    ;;
  run)
    runs=${2:-1000000}
    do_build
    status=0
    summary=()
    for name in "${names[@]}"; do
      log="$build/fuzz_$name.log"
      if fuzz "$name" "$runs" >"$log" 2>&1; then result=ok; else result=FAILED; status=1; fi
      done_line=$(grep -E '^Done [0-9]+ runs' "$log" | tail -n 1 || true)
      summary+=("fuzz_$name: $result; ${done_line:-no 'Done' line, see $log}")
    done
    printf '%s\n' "${summary[@]}"
    exit $status
    ;;
  *)
    echo "usage: scripts/fuzz.sh build | smoke NAME | run [RUNS]" >&2
    exit 2
    ;;
esac
