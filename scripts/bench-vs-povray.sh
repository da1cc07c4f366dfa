#!/usr/bin/env bash
# Times rayq against POV-Ray 3.7 on the same scenes, side by side in one run (ratios are what
# count; absolute times move with the machine). Needs `apt-get install povray`.
#
#   scripts/bench-vs-povray.sh [runs]
#
# End to end: the whole command, PNG written, 1920x1080, no anti-aliasing, 2 threads; the two
# programs run in turn so that a slow spell of this shared machine falls on both.
# Render phase: rayq's own render time (--stats) against POV-Ray's reported "Trace Time", the
# two run in turn so that a slow spell of the machine falls on both.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-7}
peers=${PEERS:-../shared/peers}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
cargo build --release --quiet
cp "$peers"/model1.pov "$peers"/model2.pov "$out"/

for m in model1 model2; do
  echo "== $m: end to end (median of $runs, the two programs alternating, after one warm-up each)"
  wall() { local t0 t1; t0=$(date +%s%N); "$@" > /dev/null 2>&1; t1=$(date +%s%N); echo $(( (t1 - t0) / 1000000 )); }
  rq_run() { target/release/rayq render "scenes/$m.scene" -o "$out/$m-rayq.png" --threads 2 --quiet; }
  pv_run() { (cd "$out" && povray -D -V +I$m.pov +O$m-pov.png +W1920 +H1080 -A +WT2); }
  rq_run > /dev/null 2>&1
  pv_run > /dev/null 2>&1
  : > "$out/rq-e2e.txt"
  : > "$out/pv-e2e.txt"
  for _ in $(seq "$runs"); do
    wall rq_run >> "$out/rq-e2e.txt"
    wall pv_run >> "$out/pv-e2e.txt"
  done
  rq=$(sort -n "$out/rq-e2e.txt" | awk '{a[NR]=$0} END {print a[int((NR+1)/2)]}')
  pv=$(sort -n "$out/pv-e2e.txt" | awk '{a[NR]=$0} END {print a[int((NR+1)/2)]}')
  echo "medians: rayq $rq ms, POV-Ray $pv ms; ratio $(awk -v a="$pv" -v b="$rq" 'BEGIN {printf "%.2f", a / b}')x"
  echo "== $m: render phase (median of $runs, the two programs alternating)"
  : > "$out/rq.txt"
  : > "$out/pv.txt"
  for _ in $(seq "$runs"); do
    target/release/rayq render "scenes/$m.scene" -o "$out/$m-rayq.png" --threads 2 --quiet --stats 2>&1 \
      | sed -n 's/.*render \([0-9.]*\) s (\([0-9.]*\) Mrays.*/\1 \2/p' >> "$out/rq.txt"
    (cd "$out" && povray -D -V +I$m.pov +O$m-pov.png +W1920 +H1080 -A +WT2 2>&1) \
      | sed -n 's/.*Trace Time.*(\([0-9.]*\) seconds).*/\1/p' >> "$out/pv.txt"
  done
  rq=$(sort -n "$out/rq.txt" | awk '{a[NR]=$0} END {print a[int((NR+1)/2)]}')
  pv=$(sort -n "$out/pv.txt" | awk '{a[NR]=$0} END {print a[int((NR+1)/2)]}')
  set -- $rq
  echo "rayq render $1 s ($2 Mrays/s); POV-Ray trace $pv s; ratio $(awk -v a="$pv" -v b="$1" 'BEGIN {printf "%.2f", a / b}')x"
done
