#!/usr/bin/env bash
# The whole test suite on a fresh Debian 12 machine: installs what is missing, builds,
# runs every test with the validation layer, then checks each sample's command line.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash scripts/setup.sh >/dev/null
source scripts/env.sh
command -v cargo >/dev/null || { echo "cargo not found: install Rust (rustup) first" >&2; exit 2; }
cargo build --release --workspace --all-targets
cargo test --release --workspace --no-fail-fast
if [ -x ../shared/tools/check-samples ]; then
  ../shared/tools/check-samples "$CARGO_TARGET_DIR/release"
else
  echo "note: ../shared/tools/check-samples not found; sample contract check skipped"
fi
