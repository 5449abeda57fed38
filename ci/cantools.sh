#!/usr/bin/env bash
# Cross-checks the can_dbc codec against Python cantools (from PyPI, in the ci/ tools'
# virtual environment under target/, made on first use).
# Usage: ci/cantools.sh [CANDUMP_LOG]
#   Without an argument it checks two logs: one written by `sil run --candump` for a case
#   in which both stages trigger and the ego still crashes (scenario 21, ego 60 km/h,
#   opponent 40 km/h, impact 25 %, min, two_stage, TTC 1.25 s), so that BrakeRequest and
#   ControllerStatus carry non-trivial values, and the can_dbc `crossing` example's
#   (a synthetic crossing driven over CAN). With an argument it checks that log only.
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=ci/lib.sh
source ci/lib.sh

python="$(ci_python cantools)"

target_dir="${CARGO_TARGET_DIR:-target}"
# ci/test.sh names in CI_PREBUILT the directory where `cargo test --workspace` has built the
# example (in the test profile, with the test suite's features); alone, this script builds it.
if [[ -n "${CI_PREBUILT:-}" && -x "$CI_PREBUILT/examples/crossing" ]]; then
    decoder="$CI_PREBUILT/examples/crossing"
else
    cargo build --quiet --release -p brake-can-bridge --example crossing
    decoder="$target_dir/release/examples/crossing"
fi

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

check() {
    [[ -s "$1" ]] || { echo "cantools.sh: no candump log at $1" >&2; exit 1; }
    "$python" can_dbc/tests/cantools_check.py can_dbc/brake_controller.dbc "$1" "$decoder"
}

# The SIL case over CAN; fails unless it crashed after both stages fired.
sil_log() {
    ci_sil
    "$SIL" run --scenario 21 --ego-kph 60 --opp-kph 40 --impact-pct 25 \
        --sensor min --system two_stage --ttc 1.25 --candump "$1" > "$work/sil_run.txt"
    for event in "brake request: Partial" "brake request: Emergency" "CONTACT" \
        "over CAN: .* 0 rejected, 0 lost"; do
        grep -q "$event" "$work/sil_run.txt" || {
            cat "$work/sil_run.txt" >&2
            echo "cantools.sh: sil run did not report '$event'" >&2
            exit 1
        }
    done
}

if [[ -n "${1:-}" ]]; then
    check "$1"
    exit 0
fi
sil_log "$work/sil_s21.log"
echo "sil run --candump: $(wc -l < "$work/sil_s21.log") frames"
check "$work/sil_s21.log"
"$decoder" --candump "$work/crossing.log"
check "$work/crossing.log"
