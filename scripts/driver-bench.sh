#!/usr/bin/env bash
# Frame time of every technique sample on every driver scripts/drivers.sh made available,
# side by side in one run: `--bench N` (median CPU frame time after warm-up, 2 frames in
# flight), the drivers alternating within each round so that drift in the machine's load
# falls on all of them alike. The table shows each driver's median over the rounds and
# its ratio to lavapipe-22.
#
#   scripts/driver-bench.sh [--frames N] [--rounds R] [--width W --height H]
#
# Needs the release binaries (cargo build --release -p samples).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
source scripts/env.sh
frames=12 rounds=3 width=1280 height=720
while [ $# -gt 0 ]; do
  case $1 in
    --frames) frames=$2; shift 2 ;;
    --rounds) rounds=$2; shift 2 ;;
    --width) width=$2; shift 2 ;;
    --height) height=$2; shift 2 ;;
    *) echo "usage: $0 [--frames N] [--rounds R] [--width W --height H]" >&2; exit 2 ;;
  esac
done
list=.cache/drivers/drivers.tsv
[ -f "$list" ] || { echo "no $list: run scripts/setup.sh" >&2; exit 2; }
mapfile -t drivers < <(awk -F'\t' '$2 == "ok" { print $1 }' "$list")
bin="$CARGO_TARGET_DIR/release"
samples="shadow_mapping shadow_omni skybox normal_mapping cubemap_reflection sphere_mapping render_to_texture msaa lightmap gltf_viewer showcase"
model="../shared/fixtures/gltf/CesiumMan/glTF-Binary/CesiumMan.glb"
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
cpu=$("$bin/host-info" | awk -F'\t' '$1 == "cpu" { print $2 }')
echo "driver bench: ${width}x${height}, --bench $frames, $rounds rounds, drivers alternating; CPU: $cpu"
printf '%-20s' sample
for d in "${drivers[@]}"; do printf ' %14s' "$d"; done
for d in "${drivers[@]:1}"; do printf ' %10s' "/${drivers[0]}"; done
echo
for s in $samples; do
  extra=()
  [ "$s" = gltf_viewer ] && extra=(--model "$model")
  [ "$s" = lightmap ] && extra=(--no-cache)
  for r in $(seq "$rounds"); do
    for d in "${drivers[@]}"; do
      out=$("$bin/$s" --device "$d" --bench "$frames" --width "$width" --height "$height" \
        --out "$scratch/$s.png" "${extra[@]}" 2>&1) || { echo "$s on $d failed: $(tail -n 1 <<<"$out")" >&2; continue; }
      awk '/^cpu frame ms:/ { for (i = 1; i <= NF; i++) if ($i == "median") print $(i + 1) }' <<<"$out" >>"$scratch/$s.$d"
    done
  done
  printf '%-20s' "$s"
  medians=()
  for d in "${drivers[@]}"; do
    m=$(sort -n "$scratch/$s.$d" 2>/dev/null | awk '{ a[NR] = $1 } END { if (NR) print a[int((NR + 1) / 2)]; else print "-" }')
    medians+=("$m")
    printf ' %11s ms' "$m"
  done
  for m in "${medians[@]:1}"; do
    awk -v a="$m" -v b="${medians[0]}" 'BEGIN { if (a == "-" || b == "-" || b == 0) printf " %10s", "-"; else printf " %10.2f", a / b }'
  done
  echo
done
