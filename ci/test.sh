#!/usr/bin/env bash
# The whole test suite, from a clean checkout. Installs what it needs; safe to run again.
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*"; }

step "toolchain components and targets"
rustup component add rustfmt clippy >/dev/null 2>&1 || true
rustup target list --installed | grep -qx thumbv7em-none-eabihf || rustup target add thumbv7em-none-eabihf

step "cargo fmt --check"
cargo fmt --all -- --check

step "cargo clippy"
cargo clippy --workspace --all-targets -- -D warnings
cargo clippy -p controller --all-targets --features fixed,defmt -- -D warnings

step "controller for thumbv7em-none-eabihf (release, no std)"
# The target has no std at all: these builds link only if nothing in the tree needs it.
cargo build -p controller --release --target thumbv7em-none-eabihf
cargo build -p controller --release --target thumbv7em-none-eabihf --features fixed,defmt
cargo build -p brake-can-codec -p brake-can-bridge --release --target thumbv7em-none-eabihf --no-default-features

step "cargo test"
cargo test --workspace --release
cargo test -p controller --release --features fixed

step "cantools cross-check (a sil run --candump log, and the crossing example's)"
ci/cantools.sh

step "processor in the loop on QEMU: SIL frames replayed on the target, bit for bit, budgets"
ci/pil.sh
