#!/bin/bash
# hapticsim (the simulation link-time optimized) and hapticsim-no-lto (the same objects
# linked as usual, as the unit tests are) give byte-identical full-rate CSVs on five
# configurations: link-time optimization changes no result (core/CMakeLists.txt).
#   lto_bit_identical.sh HAPTICSIM HAPTICSIM_NO_LTO
set -euo pipefail
lto=$1 plain=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
configs=(
  ''
  'environment.name=sponge operator.profile={"type":"chirp","amplitude":4,"offset":5,"f0":0.3,"f1":2,"duration":3}'
  'environment.name=steel operator.profile={"type":"step","level":8,"at":0.5}'
  'environment={"type":"hunt_crossley","k":50000,"n":1.5,"lambda":10,"surface":0.001}'
  'environment={"type":"piecewise","points":[[0,5000],[0.001,5000],[0.002,40000]],"surface":0.0}'
)
run() {  # run BINARY OUT CONFIG [SEED]
  local args=(run --quiet --duration 3 --decimate 1 --out "$2" --set "seed=${4:-1}")
  for kv in $3; do args+=(--set "$kv"); done
  "$1" "${args[@]}"
}
for i in "${!configs[@]}"; do
  run "$lto" "$dir/lto$i.csv" "${configs[$i]}"
  run "$plain" "$dir/plain$i.csv" "${configs[$i]}"
  cmp "$dir/lto$i.csv" "$dir/plain$i.csv"
  echo "config $i (${configs[$i]:-default}): $(wc -l < "$dir/lto$i.csv") rows, byte-identical"
done
# The comparison has teeth: another seed gives other bytes.
run "$lto" "$dir/seed2.csv" "" 2
if cmp -s "$dir/lto0.csv" "$dir/seed2.csv"; then
  echo "seed 1 and seed 2 gave the same CSV: the comparison cannot see a difference" >&2
  exit 1
fi
echo "seed 2 differs from seed 1, as it must"
