#!/usr/bin/env bash
# Peak resident memory (and time) of large renders, which go band by band so the frame is never
# held whole, and of merging a large frame from parts. A one-sphere scene, PNG out:
#   render 8192² and 16384² (and 32768² with --huge);
#   render 16384² as 8 EXR parts (`--tile I/8`), then `rayq merge` them into a PNG.
# Needs GNU time (`apt-get install time`).
#
#   scripts/bench-memory.sh [--huge]
set -euo pipefail
cd "$(dirname "$0")/.."
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
cargo build --release --quiet
rayq=target/release/rayq
cat >"$out/one.scene" <<'SCENE'
camera { eye: (0, 0, -5), look_at: (0, 0, 0) }
light point { position: (5, 5, -5) }
sphere { center: (0, 0, 0), radius: 1 }
SCENE

# Runs a command under GNU time; prints "peak MB, seconds".
measure() {
  /usr/bin/time -f '%M %e' -o "$out/time.txt" "$@" >/dev/null 2>&1
  awk '{printf "peak %.0f MB, %s s", $1 / 1024, $2}' "$out/time.txt"
}

sizes="8192 16384"
[[ ${1:-} == --huge ]] && sizes="$sizes 32768"
for n in $sizes; do
  echo "render ${n}x${n} PNG: $(measure $rayq render "$out/one.scene" -o "$out/big.png" --width "$n" --height "$n" --quiet)"
  rm -f "$out/big.png"
done

n=16384
peak=0
for i in $(seq 0 7); do
  m=$(measure $rayq render "$out/one.scene" -o "$out/part$i.exr" --width $n --height $n --tile "$i/8" --quiet)
  p=$(awk '{print $2}' <<<"$m")
  ((p > peak)) && peak=$p
done
echo "render ${n}x${n} as 8 EXR parts: the largest part's peak $peak MB"
echo "merge the 8 parts into a PNG: $(measure $rayq merge "$out"/part*.exr -o "$out/merged.png")"
