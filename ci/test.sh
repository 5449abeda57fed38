#!/usr/bin/env bash
# The whole test suite, from a clean checkout, as CI runs it. Safe to run again.
#
# Installs only what is missing: rustup components and targets; Debian packages through
# apt-get (root, or passwordless sudo for that call; otherwise it stops and names them);
# Python tools in a virtual environment under target/ (never a system pip install);
# defmt-print with cargo install. Every step prints its time, and the end lists them all.
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=ci/lib.sh
source ci/lib.sh

# CI never rewrites a golden file: no bless switch of the test suites reaches them (BLESS,
# CONTROLLER_BLESS, CAN_DBC_BLESS, any other *BLESS, and trybuild's TRYBUILD=overwrite).
for var in $(compgen -e); do
    if [[ "$var" = *BLESS || "$var" = TRYBUILD ]]; then
        ci_say "ignoring $var=${!var}: CI compares with the golden files, it never rewrites them"
        unset "$var"
    fi
done
echo "ci/test.sh: installs if missing: rustup rustfmt clippy + target thumbv7em-none-eabihf;" \
    "Debian qemu-system-arm (apt-get, needs root or sudo); cargo defmt-print;" \
    "Python cantools in target/ci-venv, dask + distributed in target/dask-venv," \
    "asn1tools in target/asn1-venv, euroncap-rating-2026 in target/ncap-venv," \
    "ASAM's OpenSCENARIO and OpenDRIVE checkers in target/asam-venv (PyPI); Debian chromium"

# A clean build gains nothing from incremental compilation (at opt-level 3 it only costs time
# and disk): CI builds without it.
export CARGO_INCREMENTAL=0

ci_step "toolchain components and targets"
rustup component list --installed | grep -q '^rustfmt' || rustup component add rustfmt
rustup component list --installed | grep -q '^clippy' || rustup component add clippy
ci_rust_target thumbv7em-none-eabihf

ci_step "cargo fmt --check"
cargo fmt --all -- --check

ci_step "cargo clippy"
cargo clippy --workspace --all-targets -- -D warnings
cargo clippy -p controller --all-targets --features fixed,defmt -- -D warnings

ci_step "controller for thumbv7em-none-eabihf (release, no std)"
# The target has no std at all: these builds link only if nothing in the tree needs it.
cargo build -p controller --release --target thumbv7em-none-eabihf
cargo build -p controller --release --target thumbv7em-none-eabihf --features fixed,defmt
cargo build -p brake-can-codec -p brake-can-bridge --release --target thumbv7em-none-eabihf --no-default-features

ci_step "cargo test"
# The test profile (opt-level 3, debug assertions and overflow checks on; no LTO, parallel
# codegen): measured against `--release` from an empty target directory, 563 s against 873 s
# for build and run (docs/performance.md#ci), and every test passes with the checks on.
cargo test --workspace
cargo test -p controller --features fixed

# The test suite has built `sil` (sil's integration tests need the binary) and the examples,
# in the test profile and with its own features; a `cargo build --release` of them now would
# compile every crate again, so the later steps use these (debug assertions on: stricter).
built_dir="${CARGO_TARGET_DIR:-target}"
[[ "$built_dir" = /* ]] || built_dir="$PWD/$built_dir"
export SIL="$built_dir/debug/sil" CAM_DECODE="$built_dir/debug/examples/cam_decode"
export CPM_DECODE="$built_dir/debug/examples/cpm_decode"
export CI_PREBUILT="$built_dir/debug"
for built in "$SIL" "$CAM_DECODE" "$CPM_DECODE"; do
    [[ -x "$built" ]] || { echo "ci/test.sh: cargo test did not build $built" >&2; exit 1; }
done

ci_step "cantools cross-check (a sil run --candump log, and the crossing example's)"
ci/cantools.sh

ci_step "asn1tools cross-check of the CAMs (both ways, and every CAM of a sil run --v2x urban)"
cams="target/ci-cams"
mkdir -p "$cams"
"$SIL" run --scenario 21 --ego-kph 60 --opp-kph 40 --impact-pct 25 \
    --sensor min --system two_stage --ttc 1.25 --v2x urban \
    --cam-log "$cams/urban.csv" --json "$cams/urban.json" >/dev/null
ci/cam_check.sh "$cams/urban.csv" "$cams/urban.json"

ci_step "asn1tools cross-check of the CPMs (both ways, inner containers too, and every CPM of a signed sil run --v2x rsu-only)"
"$SIL" run --scenario 21 --ego-kph 60 --opp-kph 40 --impact-pct 25 \
    --sensor mid --system two_stage --ttc 1.25 --v2x rsu-only --defence signatures \
    --cpm-log "$cams/rsu.csv" --json "$cams/rsu.json" >/dev/null
ci/cpm_check.sh "$cams/rsu.csv" "$cams/rsu.json"

ci_step "V2X security against Python cryptography + asn1tools (vectors both ways, a signed sil run's CAM log, injected forgeries and their verdicts)"
ci/security_check.sh

ci_step "OpenSCENARIO / OpenDRIVE exports against ASAM's checkers (catalogue, every encounter: no error or warning)"
ci/openscenario_check.sh

ci_step "Euro NCAP CCCscp points against euroncap-rating-2026 (its template, its scoring)"
ci/ncap_check.sh

ci_step "the report in headless Chromium (no console error, tables and figures rendered, case pages)"
ci/report_check.sh

ci_step "sharded sweep on Dask (8 shards, 2 workers, one shard failing once) = single-process sweep"
ci/dask_test.sh

ci_step "processor in the loop on QEMU: SIL frames replayed on the target, bit for bit, budgets"
ci/pil.sh

ci_summary
