#!/usr/bin/env bash
# The front end against POV-Ray 3.7's parser on the same generated 100,000-sphere scene, side by
# side in one run (ratios are what count; absolute times move with the machine). Needs
# `apt-get install povray`.
#
#   scripts/bench-frontend-vs-povray.sh [rounds]
#
# rayq: lex + parse + check + lower, the work of `cargo bench --features bench --bench frontend`
# (examples/frontend_phases, five compiles a round). POV-Ray: the "Parse Time" it reports for the
# twin scene (examples/gen_spheres --pov: the same spheres, numbers and materials), one parse a
# round, interleaved with rayq's. Medians over all rounds.
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=${1:-7}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
cargo build --release --quiet --example gen_spheres --example frontend_phases
target/release/examples/gen_spheres 100000 >"$out/field.scene"
target/release/examples/gen_spheres 100000 --pov >"$out/field.pov"
for _ in $(seq "$rounds"); do
  target/release/examples/frontend_phases "$out/field.scene" compile 5 |
    sed -n 's/^compile: \([0-9.]*\) ms.*/rayq \1/p'
  (cd "$out" && povray -D -V +Ifield.pov +Ofield.png +W64 +H36 -A +WT2 2>&1) |
    sed -n 's/.*Parse Time.*(\([0-9.]*\) seconds).*/povray \1/p'
done >"$out/times"
median() { sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
rq=$(awk '$1=="rayq"{print $2}' "$out/times" | median)
pv=$(awk '$1=="povray"{print $2 * 1000}' "$out/times" | median)
rq_bytes=$(wc -c <"$out/field.scene")
pv_bytes=$(wc -c <"$out/field.pov")
awk -v rq="$rq" -v pv="$pv" -v rb="$rq_bytes" -v pb="$pv_bytes" 'BEGIN {
  printf "rayq front end: %.1f ms for %.1f MB (%.0f MB/s)\n", rq, rb / 1e6, rb / 1e3 / rq
  printf "POV-Ray parse:  %.0f ms for %.1f MB (%.0f MB/s)\n", pv, pb / 1e6, pb / 1e3 / pv
  printf "ratio, the same 100,000 spheres: %.1fx; per byte: %.1fx\n", pv / rq, (rb / rq) / (pb / pv)
}'
