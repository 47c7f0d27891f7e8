#!/usr/bin/env bash
# Ours against the peer (Sascha Willems' Vulkan samples, C++), on the peer's own scenes,
# one after the other on one driver and at one size: the peer's benchmark mode (through
# ../shared/tools/peer-bench, under Xvfb) and our matching samples' --bench, headless and
# windowed (under Xvfb, as the peer runs). Prints one table: frame time mean and median,
# ours / peer, and our GPU time per pass. Needs no network: it takes the peer's sources
# as git dirs (a `fetch` of each repository gives them). Frame times are wall time per
# frame: the peer's per-frame times (-bt), and ours 1000 / fps of --bench.
#
# Usage: scripts/bench.sh SAMPLES_GITDIR ASSETS_GITDIR
#   (SaschaWillems/Vulkan and SaschaWillems/Vulkan-Assets)
# Env: DRIVER (lavapipe-22, the system's, which the peer also gets by default;
#      lavapipe-25 or swiftshader), FRAMES (our --bench frames, default 30),
#      WIDTH/HEIGHT (1280x720), PEER_DIR (the peer's build, default /tmp/peer),
#      BENCH_DIR (logs, default /tmp/bench).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
source scripts/env.sh
[ $# -eq 2 ] || { echo "usage: scripts/bench.sh SAMPLES_GITDIR ASSETS_GITDIR" >&2; exit 2; }
samples_git=$1 assets_git=$2
driver=${DRIVER:-lavapipe-22}
frames=${FRAMES:-30}
w=${WIDTH:-1280} h=${HEIGHT:-720}
peer=${PEER_DIR:-/tmp/peer}
out=${BENCH_DIR:-/tmp/bench}
mkdir -p "$out"
line=$(grep -P "^$driver\tok\t" .cache/drivers/drivers.tsv || true)
[ -n "$line" ] || { echo "bench: driver $driver is not available (.cache/drivers/drivers.tsv)" >&2; exit 2; }
icd=$(cut -f3 <<<"$line")
ld=$(cut -f4 <<<"$line")
cargo build --release -p samples --bins >/dev/null 2>&1
bin="$CARGO_TARGET_DIR/release"

# The peer, on the same driver alone (its loader sees only that ICD).
VK_DRIVER_FILES=$icd LD_LIBRARY_PATH=${ld:-${LD_LIBRARY_PATH:-}} PEER_DIR=$peer WIDTH=$w HEIGHT=$h \
  PEER_ARGS="-b -bw 2 -br 15 -bt" \
  bash ../shared/tools/peer-bench "$samples_git" "$assets_git" \
  shadowmapping shadowmappingomni multisampling >"$out/peer.txt"
models=$peer/src/assets/models

# Ours: the peer's sample, our sample and its arguments (the peer's settings, named).
rows=(
  "shadowmapping|shadow_mapping|--msaa 1 --model $models/vulkanscene_shadow.gltf|2048² D16 shadow map, 3x3 PCF (linear), 1 light, 1x"
  "shadowmappingomni|shadow_omni|--msaa 1 --model $models/shadowscene_fire.gltf|6 x 1024² cube shadow, 1 point light, 1x"
  "multisampling|gltf_viewer|--msaa 4 --model $models/voyager.gltf|4x MSAA, resolve, 1 light"
)
for r in "${rows[@]}"; do
  IFS='|' read -r p s args _ <<<"$r"
  # shellcheck disable=SC2086 # the arguments are split on spaces on purpose
  "$bin/$s" $args --device "$driver" --width "$w" --height "$h" --bench "$frames" \
    --out "$out/$s.png" >"$out/$s.headless.txt" 2>&1 || echo "bench: $s (headless) failed: $(tail -1 "$out/$s.headless.txt")"
  # shellcheck disable=SC2086
  xvfb-run -a -s "-screen 0 ${w}x${h}x24" "$bin/$s" $args --device "$driver" --width "$w" --height "$h" \
    --bench "$frames" --window >"$out/$s.window.txt" 2>&1 || echo "bench: $s (window) failed: $(tail -1 "$out/$s.window.txt")"
done

python3 - "$out" "$peer" "$driver" "$w" "$h" "$frames" "${rows[@]}" <<'PY'
import csv, re, statistics, sys
out, peer, driver, w, h, frames, *rows = sys.argv[1:]
def ours(path):
    # Wall time per frame (1000 / fps, what the peer's frame times measure), the GPU
    # frame time's median (sum of the passes' timestamps), and the per-pass line.
    try:
        t = open(path).read()
    except OSError:
        return None, None, "n/a"
    fps = re.search(r"^fps: ([\d.]+)", t, re.M)
    gpu = re.search(r"gpu frame ms: mean [\d.]+ median ([\d.]+)", t)
    passes = re.search(r"gpu pass ms: (.*)", t)
    wall = 1000.0 / float(fps.group(1)) if fps and float(fps.group(1)) > 0 else None
    return wall, (float(gpu.group(1)) if gpu else None), (passes.group(1) if passes else "n/a")
def peer_times(name):
    # The peer's -bf CSV with -bt: a summary row, then `frame,ms` and one row per frame.
    try:
        rows = list(csv.reader(open(f"{peer}/{name}.csv")))
    except OSError:
        return None
    if ["frame", "ms"] not in rows:
        return None
    vals = [float(r[1]) for r in rows[rows.index(["frame", "ms"]) + 1:] if len(r) == 2]
    return (statistics.mean(vals), statistics.median(vals)) if vals else None
fmt = lambda v: "-" if v is None else f"{v:.1f}"
print(f"bench: {w}x{h}, driver {driver}, our --bench {frames} frames, the peer's -b (15 s)")
print("| scene (peer sample) | settings | peer ms/frame mean / median | ours headless ms/frame (GPU median) | ours window ms/frame (GPU median) | ours / peer (window / peer mean) |")
print("|---|---|---|---|---|---|")
passes = []
for r in rows:
    p, s, args, settings = r.split("|")
    pt = peer_times(p)
    hw, hg, gp = ours(f"{out}/{s}.headless.txt")
    ww, wg, _ = ours(f"{out}/{s}.window.txt")
    ratio = "-" if not (pt and ww) else f"{ww / pt[0]:.2f}"
    peer_cell = "-" if not pt else f"{pt[0]:.1f} / {pt[1]:.1f}"
    print(f"| {p} (`{s}`) | {settings} | {peer_cell} | {fmt(hw)} ({fmt(hg)}) | {fmt(ww)} ({fmt(wg)}) | {ratio} |")
    passes.append((s, gp))
print()
for s, gp in passes:
    print(f"{s} GPU ms per pass (mean/median, headless): {gp}")
PY
