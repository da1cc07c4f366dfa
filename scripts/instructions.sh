#!/usr/bin/env bash
# Instruction counts of whole renders, for judging a change to the tracer on a shared machine:
# valgrind's callgrind counts the instructions a render executes, which do not move with the
# machine's load the way its time does. Needs `apt-get install valgrind`.
#
#   scripts/instructions.sh [BINARY...]    # default: target/release/rayq, built first
#
# For each binary, one line of millions of instructions, one thread, EXR output (no PNG
# compression counted):
# - balls4: the SPD sphereflake of size 4 (7,381 spheres, 3 lights) at 512x512;
# - f1e3, f1e6: fields of 1,000 and 1,000,000 random spheres at 480x270 and 320x180 (the
#   latter mostly its BVH build);
# - model1: scenes/model1.scene at 480x270.
# With several binaries (say, built from two commits), it then says whether their images are
# byte-identical, which a change meant only to be faster must keep.
set -euo pipefail
cd "$(dirname "$0")/.."
command -v valgrind >/dev/null || {
  echo "needs valgrind: apt-get install valgrind" >&2
  exit 2
}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
cargo build --release --quiet --example gen_sphereflake --example gen_spheres
if [ $# -eq 0 ]; then
  cargo build --release --quiet
  set -- target/release/rayq
fi
target/release/examples/gen_sphereflake 4 >"$out/balls4.nff"
target/release/examples/gen_spheres 1000 >"$out/f1e3.scene"
target/release/examples/gen_spheres 1000000 >"$out/f1e6.scene"
cp scenes/model1.scene "$out/model1.scene"

scenes=(
  "balls4 balls4.nff 512 512"
  "f1e3 f1e3.scene 480 270"
  "f1e6 f1e6.scene 320 180"
  "model1 model1.scene 480 270"
)
# Millions of instructions of one render; its image goes to $out/$2.exr.
count() {
  local bin=$1 image=$2 scene=$3 w=$4 h=$5
  RAYON_NUM_THREADS=1 valgrind --tool=callgrind --callgrind-out-file="$out/callgrind.out" \
    "$bin" render "$out/$scene" --width "$w" --height "$h" --threads 1 --quiet \
    -o "$out/$image.exr" 2>&1 |
    sed -n 's/.*Collected : \([0-9]*\).*/\1/p' | awk '{printf "%.1f", $1 / 1e6}'
}
i=0
for bin in "$@"; do
  line="$bin:"
  for s in "${scenes[@]}"; do
    set -- $s
    line="$line $1=$(count "$bin" "$i-$1" "$2" "$3" "$4")M"
  done
  echo "$line"
  i=$((i + 1))
done
for ((b = 1; b < i; b++)); do
  for s in "${scenes[@]}"; do
    set -- $s
    if cmp -s "$out/0-$1.exr" "$out/$b-$1.exr"; then
      echo "binary $b against binary 0, $1: the same image"
    else
      echo "binary $b against binary 0, $1: images differ"
    fi
  done
done
