#!/usr/bin/env bash
# rayq against POV-Ray 3.7 as scenes grow: the SPD sphereflake (balls) at sizes 4 and 5 at
# 1024x1024, and fields of 10 to 1,000,000 random spheres at 640x360, side by side in one run
# (ratios are what count; absolute times move with the machine). Needs `apt-get install povray`.
#
#   scripts/bench-scale.sh [runs]      # default 3; writes target/bench-scale.tsv
#   cargo run --release --features report --example plot_scale   # docs/scale.png from it
#
# For each scene the two programs run in turn, `runs` times after one warm-up each, 2 threads,
# no anti-aliasing; every figure is a median. Columns:
# - render: rayq's prepare (BVH build) + trace from --stats; POV-Ray's bounding + trace times;
# - trace: rayq's trace alone (and its Mrays/s, all rays counted); POV-Ray's trace time;
# - end to end: the whole command, reading the file and writing the PNG included.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-3}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
cargo build --release --quiet --example gen_sphereflake --example gen_spheres
cargo build --release --quiet
tsv=target/bench-scale.tsv

median() { sort -g | awk '{a[NR]=$0} END {print a[int((NR+1)/2)]}'; }
ratio() { awk -v a="$1" -v b="$2" 'BEGIN {printf "%.1f", a / b}'; }
wall_ms() {
  local t0 t1
  t0=$(date +%s%N)
  "$@" >"$out/last.log" 2>&1
  t1=$(date +%s%N)
  echo $(((t1 - t0) / 1000000))
}

for size in 4 5; do
  target/release/examples/gen_sphereflake "$size" >"$out/balls$size.nff"
  target/release/examples/gen_sphereflake "$size" pov >"$out/balls$size.pov"
done
for n in 10 100 1000 10000 100000 1000000; do
  target/release/examples/gen_spheres "$n" >"$out/field$n.scene"
  target/release/examples/gen_spheres "$n" --pov >"$out/field$n.pov"
done

# One scene: name, objects, rayq's input, POV-Ray's input, width, height.
bench() {
  local name=$1 objects=$2 rq_in=$3 pv_in=$4 w=$5 h=$6
  rq() { target/release/rayq render "$rq_in" -o "$out/rq.png" --width "$w" --height "$h" --threads 2 --quiet --stats; }
  pv() { (cd "$out" && povray -D -V "+I$pv_in" +Opv.png "+W$w" "+H$h" -A +WT2); }
  wall_ms rq >/dev/null
  wall_ms pv >/dev/null
  : >"$out/runs.txt"
  for _ in $(seq "$runs"); do
    local ms
    ms=$(wall_ms rq)
    sed -n 's/.*prepare \([0-9.]*\) s, trace \([0-9.]*\) s (\([0-9.]*\) Mrays.*/\1 \2 \3/p' "$out/last.log" |
      awk -v ms="$ms" '{printf "rayq %.4f %.4f %s %s\n", $1 + $2, $2, $3, ms}' >>"$out/runs.txt"
    ms=$(wall_ms pv)
    awk -v ms="$ms" '
      /Bounding Time/ { gsub(/[()]/, "", $(NF-1)); b = $(NF-1) }
      /Trace Time/ { gsub(/[()]/, "", $(NF-1)); t = $(NF-1) }
      END { printf "povray %.4f %.4f 0 %s\n", b + t, t, ms }' "$out/last.log" >>"$out/runs.txt"
  done
  col() { awk -v who="$1" -v c="$2" '$1 == who { print $c }' "$out/runs.txt" | median; }
  local rr rt rm re pr pt pe
  rr=$(col rayq 2) rt=$(col rayq 3) rm=$(col rayq 4) re=$(col rayq 5)
  pr=$(col povray 2) pt=$(col povray 3) pe=$(col povray 5)
  printf '| %s | %s | %.3f s | %.3f s (%s Mrays/s) | %.3f s | %.3f s | %sx | %sx | %s ms | %s ms | %sx |\n' \
    "$name" "$objects" "$rr" "$rt" "$rm" "$pr" "$pt" "$(ratio "$pt" "$rr")" "$(ratio "$pr" "$rr")" \
    "$re" "$pe" "$(ratio "$pe" "$re")"
  printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$name" "$objects" "$rr" "$rt" "$rm" "$pr" "$pt" "$re" "$pe" >>"$tsv"
}

mkdir -p target
printf 'scene\tobjects\trayq_render_s\trayq_trace_s\trayq_trace_mrays\tpov_bound_trace_s\tpov_trace_s\trayq_e2e_ms\tpov_e2e_ms\n' >"$tsv"
echo "rayq against POV-Ray 3.7: medians of $runs, the programs alternating, 2 threads, $(nproc) cores"
echo
echo '| scene | objects | rayq render (prepare + trace) | rayq trace | POV-Ray bounding + trace | POV-Ray trace | trace / render | bounding + trace / render | rayq end to end | POV-Ray end to end | ratio |'
echo '|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|'
bench "SPD balls 4, 1024²" 7382 "$out/balls4.nff" balls4.pov 1024 1024
bench "SPD balls 5, 1024²" 66431 "$out/balls5.nff" balls5.pov 1024 1024
for n in 10 100 1000 10000 100000 1000000; do
  bench "random spheres, 640×360" "$n" "$out/field$n.scene" "field$n.pov" 640 360
done
echo
echo "wrote $tsv"
