#!/usr/bin/env bash
# Times rayq against POV-Ray 3.7 on the same scenes, side by side in one run (ratios are what
# count; absolute times move with the machine). Needs `apt-get install povray`.
#
#   scripts/bench-vs-povray.sh [runs]
#
# End to end: the whole command, PNG written, 1920x1080, no anti-aliasing, 2 threads.
# Render phase: rayq's own render time (--stats) against POV-Ray's reported "Trace Time".
# In both, the two programs run in turn, so that a slow spell of this shared machine falls on
# both; each figure is a median of `runs`.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-7}
peers=${PEERS:-../shared/peers}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
cargo build --release --quiet
cp "$peers"/model1.pov "$peers"/model2.pov "$out"/

median() { sort -n | awk '{a[NR]=$0} END {print a[int((NR+1)/2)]}'; }
ratio() { awk -v a="$1" -v b="$2" 'BEGIN {printf "%.2f", a / b}'; }
# Milliseconds the command takes, its output discarded.
wall() {
  local t0 t1
  t0=$(date +%s%N)
  "$@" >/dev/null 2>&1
  t1=$(date +%s%N)
  echo $(((t1 - t0) / 1000000))
}
# Scene $m with either program; extra arguments go to rayq.
rq_run() { target/release/rayq render "scenes/$m.scene" -o "$out/$m-rayq.png" --threads 2 --quiet "$@"; }
pv_run() { (cd "$out" && povray -D -V +I$m.pov +O$m-pov.png +W1920 +H1080 -A +WT2); }

for m in model1 model2; do
  echo "== $m: end to end (median of $runs, the two programs alternating, after one warm-up each)"
  wall rq_run >/dev/null
  wall pv_run >/dev/null
  for _ in $(seq "$runs"); do
    echo "rayq $(wall rq_run)"
    echo "povray $(wall pv_run)"
  done >"$out/e2e.txt"
  rq=$(awk '$1=="rayq"{print $2}' "$out/e2e.txt" | median)
  pv=$(awk '$1=="povray"{print $2}' "$out/e2e.txt" | median)
  echo "medians: rayq $rq ms, POV-Ray $pv ms; ratio $(ratio "$pv" "$rq")x"

  echo "== $m: render phase (median of $runs, the two programs alternating)"
  for _ in $(seq "$runs"); do
    # The render phase is preparation (the BVH) plus tracing, as POV-Ray's trace time holds both.
    rq_run --stats 2>&1 |
      sed -n 's/.*prepare \([0-9.]*\) s, trace \([0-9.]*\) s (\([0-9.]*\) Mrays.*/\1 \2 \3/p' |
      awk '{printf "rayq %.3f %s\n", $1 + $2, $3}'
    pv_run 2>&1 | sed -n 's/.*Trace Time.*(\([0-9.]*\) seconds).*/povray \1/p'
  done >"$out/render.txt"
  rq=$(awk '$1=="rayq"{print $2, $3}' "$out/render.txt" | median)
  pv=$(awk '$1=="povray"{print $2}' "$out/render.txt" | median)
  set -- $rq
  echo "rayq render $1 s ($2 Mrays/s); POV-Ray trace $pv s; ratio $(ratio "$pv" "$1")x"
done
