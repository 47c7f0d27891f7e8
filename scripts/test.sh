#!/usr/bin/env bash
# The whole test suite on a fresh Debian 12 machine: installs what is missing, checks
# formatting, lints and rustdoc, builds, runs every test with the validation layer, checks bit-exactness of the reference
# rasteriser against its committed digest (FMA and portable paths), then checks each
# sample's command line. Skipped checks are counted and printed, never hidden.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash scripts/setup.sh >/dev/null
source scripts/env.sh
command -v cargo >/dev/null || { echo "cargo not found: install Rust (rustup) first" >&2; exit 2; }

# Tests that cannot run a check append one line to this file (probekit::skip).
export ENGINE_SKIP_LOG
ENGINE_SKIP_LOG=$(mktemp)
scratch=$(mktemp -d)
trap 'rm -rf "$ENGINE_SKIP_LOG" "$scratch"' EXIT
skip() { echo "SKIPPED: $1" | tee -a "$ENGINE_SKIP_LOG"; }
passed=0 failed=0

# Project hygiene first: the cheapest to fail. Formatting, lints and rustdoc are errors.
cargo fmt --all -- --check
cargo clippy --release --workspace --all-targets -- -D warnings
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --quiet
# Everything but the engine (and the reference's CPU intrinsics) records through the
# engine's safe types: no `unsafe` at all, and every crate root forbids it.
safe_crates="samples techniques app lightmap probekit tests driver_report"
if grep -rn unsafe $safe_crates | grep -v '#!\[forbid(unsafe_code)\]'; then
  echo "error: $safe_crates must not contain unsafe (record through engine::commands or Context::one_shot)" >&2
  exit 1
fi
roots=0
for root in $(ls -d $(for c in $safe_crates; do echo "$c/src/lib.rs $c/src/main.rs $c/src/bin/*.rs $c/tests/*.rs $c/benches/*.rs $c/examples/*.rs"; done) 2>/dev/null); do
  grep -qx '#!\[forbid(unsafe_code)\]' "$root" || { echo "error: $root: a crate root without #![forbid(unsafe_code)]" >&2; exit 1; }
  roots=$((roots + 1))
done
echo "unsafe: none in $safe_crates; $roots crate roots forbid it"

cargo build --release --workspace --all-targets
# Where the tests run: exactness against lavapipe is claimed per CPU family (its rsqrtps
# signature), so the CPU, the signature and the driver and layer versions come first.
echo "== host"
"$CARGO_TARGET_DIR/release/host-info" | sed 's/^/  /'
for p in mesa-vulkan-drivers vulkan-validationlayers; do
  echo "  package $p $(dpkg-query -W -f='${Version}' "$p" 2>/dev/null || echo 'not installed')"
done
# The drivers and layers scripts/drivers.sh made available (name, status, version).
for f in .cache/drivers/drivers.tsv .cache/drivers/layers.tsv; do
  if [ -f "$f" ]; then awk -F'\t' '{ printf "  %s %s %s\n", $1, $2, ($1 ~ /^validation/ ? $4 : $5) }' "$f"; fi
done
# The window test (tests/tests/window.rs) needs an X display: without one, give it a
# virtual one (setup.sh installs xvfb). Without xvfb-run it records its cases as skipped.
display_run=()
if [ -z "${DISPLAY:-}" ] && command -v xvfb-run >/dev/null; then display_run=(xvfb-run -a); fi
"${display_run[@]}" cargo test --release --workspace --no-fail-fast
# The driver matrix's table (samples/tests/driver_matrix.rs), with the count of drivers.
matrix="$CARGO_TARGET_DIR/tmp/driver_matrix/table.txt"
if [ -s "$matrix" ]; then echo "== driver matrix"; sed 's/^/  /' "$matrix"; fi

# Bit-exactness: the digest of every case family through every pipeline variant must
# equal the committed baseline, on the FMA path and on the portable path alike.
digest="$CARGO_TARGET_DIR/release/examples/digest"
check_digest() { # label, then environment assignments
  local label=$1; shift
  if env "$@" "$digest" >"$scratch/digest.txt" && diff -u tests/digest-baseline.txt "$scratch/digest.txt" >"$scratch/digest.diff"; then
    echo "digest ($label): identical to tests/digest-baseline.txt"
    passed=$((passed + 1))
  else
    echo "digest ($label): differs from tests/digest-baseline.txt:"
    head -n 40 "$scratch/digest.diff"
    failed=$((failed + 1))
  fi
}
if grep -qw avx2 /proc/cpuinfo && grep -qw fma /proc/cpuinfo; then
  check_digest "AVX2+FMA path"
else
  skip "digest (AVX2+FMA path): this host has no AVX2+FMA, only the portable path runs"
fi
check_digest "portable path, REFERENCE_NO_FMA=1" REFERENCE_NO_FMA=1

if [ -x ../shared/tools/check-samples ]; then
  # gltf_viewer needs a model: the Khronos fixture beside the project.
  export CHECK_ARGS_gltf_viewer="--model ../shared/fixtures/gltf/CesiumMan/glTF-Binary/CesiumMan.glb"
  if ../shared/tools/check-samples "$CARGO_TARGET_DIR/release"; then
    passed=$((passed + 1))
  else
    failed=$((failed + 1))
  fi
else
  skip "check-samples: ../shared/tools/check-samples not found"
fi

skipped=$(wc -l <"$ENGINE_SKIP_LOG")
echo "skipped checks: $skipped"
[ "$skipped" -eq 0 ] || sed 's/^/  /' "$ENGINE_SKIP_LOG"
echo "scripts/test.sh checks after cargo test: $passed passed, $failed failed, $skipped skipped"
[ "$failed" -eq 0 ]
