#!/usr/bin/env bash
# Processor-in-the-loop: the controller on the ECU's core (QEMU MPS2 AN386, Cortex-M4F)
# against the host, bit for bit, plus its cost on the target against ci/budgets.toml.
#
#   ci/pil.sh           the whole PIL; writes target/pil/summary.json
#   ci/pil.sh --bless   the same, but rewrites the golden summary from this run
#
# Installs what it needs (qemu-system-arm, the thumbv7em target, defmt-print); safe to rerun.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
start=$(date +%s)
bless=false
[ "${1:-}" = "--bless" ] && bless=true

step() { printf '\n==> %s\n' "$*"; }

pil="$root/target/pil"
golden="$root/firmware/pil/golden_summary.txt"
# The firmware workspace keeps its own target directory whatever the caller set.
export CARGO_TARGET_DIR="$root/firmware/target"
elf="$CARGO_TARGET_DIR/thumbv7em-none-eabihf/release/board"

step "tools: qemu-system-arm, thumbv7em-none-eabihf, defmt-print"
if ! command -v qemu-system-arm >/dev/null; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y qemu-system-arm >/dev/null || { apt-get update >/dev/null && apt-get install -y qemu-system-arm >/dev/null; }
fi
rustup target list --installed | grep -qx thumbv7em-none-eabihf || rustup target add thumbv7em-none-eabihf
command -v defmt-print >/dev/null || cargo install --locked defmt-print
qemu-system-arm --version | head -n 1

step "firmware: fmt, clippy, host tests"
# Without --all: that would also reach the host workspace through the controller path dependency.
(cd firmware && cargo fmt -- --check)
(cd firmware && cargo clippy --all-targets -- -D warnings)
(cd firmware/board && cargo clippy --release -- -D warnings)
(cd firmware && cargo test --release)

step "build the firmware (release, thumbv7em-none-eabihf)"
(cd firmware/board && cargo build --release)

step "record the traces"
rm -rf "$pil" && mkdir -p "$pil"
(cd firmware && cargo run -q --release -p pil-host -- record "$pil")

step "run the firmware on QEMU (mps2-an386, -icount)"
(cd firmware/board && PIL_DIR="$pil" cargo run -q --release) | tee "$pil/firmware.log"

step "summary against the golden file"
grep '^summary: ' "$pil/firmware.log" > "$pil/firmware_summary.txt"
if $bless; then
  cp "$pil/firmware_summary.txt" "$golden"
  echo "blessed $golden"
fi
diff -u "$golden" "$pil/firmware_summary.txt"

step "back to back against the host, budgets"
(cd firmware && cargo run -q --release -p pil-host -- check "$pil" --elf "$elf" --budgets "$root/ci/budgets.toml")
cat "$pil/summary.json"

echo "PIL passed in $(( $(date +%s) - start )) s"
