#!/usr/bin/env bash
# The main job on a fresh Debian 12 machine: installs what is missing and renders the main
# sample's image. Extra arguments go to the sample (default: --out triangle.png).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash scripts/setup.sh >/dev/null
source scripts/env.sh
[ $# -gt 0 ] || set -- --out triangle.png
cargo run --release -p samples --bin triangle -- "$@"
