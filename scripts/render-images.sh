#!/usr/bin/env bash
# Renders every image the READMEs show (listed in docs/gallery.tsv) on lavapipe, so the
# committed pictures are what the samples draw. samples/tests/gallery.rs checks them.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
source scripts/env.sh
cargo build --release -p samples -p integration --bins
# The CPU family these are rendered on: lavapipe's sRGB store depends on its rsqrtps,
# and the gallery test compares exactly only on the same family.
"$CARGO_TARGET_DIR/release/host-info" --gallery >docs/gallery-cpu.txt
while IFS=$'\t' read -r path sample _stores args; do
  case "$path" in ''|'#'*) continue ;; esac
  # shellcheck disable=SC2086 # the arguments column is split on spaces on purpose
  "$CARGO_TARGET_DIR/release/$sample" --device llvmpipe $args --out "$path" >/dev/null
  echo "rendered $path"
done < docs/gallery.tsv
echo "rendered on: $(grep '^cpu' docs/gallery-cpu.txt | cut -f2-)"
