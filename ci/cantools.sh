#!/usr/bin/env bash
# Cross-checks the can_dbc codec against Python cantools (installed from PyPI if missing).
# Usage: ci/cantools.sh [CANDUMP_LOG]
#   Without an argument the log comes from the can_dbc `crossing` example (a synthetic
#   crossing driven over CAN). Pass a log written by `sil run --candump F` to check that.
set -euo pipefail
cd "$(dirname "$0")/.."

python3 -c 'import cantools' 2>/dev/null || python3 -m pip install --quiet cantools

target_dir="${CARGO_TARGET_DIR:-target}"
# Release, as `cargo test --release` in ci/test.sh has already built it.
cargo build --quiet --release -p can_dbc --example crossing
decoder="$target_dir/release/examples/crossing"

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
log="${1:-}"
if [[ -z "$log" ]]; then
    log="$work/crossing.log"
    "$decoder" --candump "$log"
fi
[[ -s "$log" ]] || { echo "cantools.sh: no candump log at $log" >&2; exit 1; }
python3 can_dbc/tests/cantools_check.py can_dbc/brake_controller.dbc "$log" "$decoder"
