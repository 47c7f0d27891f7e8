#!/usr/bin/env bash
# Renders every image the READMEs show (listed in docs/gallery.tsv) on lavapipe, so the
# committed pictures are what the samples draw. samples/tests/gallery.rs checks them.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
source scripts/env.sh
cargo build --release -p samples
while IFS=$'\t' read -r path sample args; do
  case "$path" in ''|'#'*) continue ;; esac
  # shellcheck disable=SC2086 # the arguments column is split on spaces on purpose
  "$CARGO_TARGET_DIR/release/$sample" --device llvmpipe $args --out "$path" >/dev/null
  echo "rendered $path"
done < docs/gallery.tsv
