# Sourced by the scripts: one fixed target directory outside the clone, so CI on the same
# machine reuses compiled dependencies between runs (override with CARGO_TARGET_DIR).
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/vkengine/target}"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp}"
