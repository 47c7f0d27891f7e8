#!/usr/bin/env bash
# The main job on a fresh Debian 12 machine: installs what is missing and renders the main
# sample's image: the showcase (every technique in one render graph), 1280x720. Extra
# arguments go to the sample (default: --out showcase.png).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash scripts/setup.sh >/dev/null
source scripts/env.sh
[ $# -gt 0 ] || set -- --out showcase.png
cargo run --release -p samples --bin showcase -- "$@"
