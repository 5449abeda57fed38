#!/usr/bin/env bash
# Processor-in-the-loop: the firmware on the ECU's core (QEMU MPS2 AN386, Cortex-M4F) replays
# the CAN frames the SIL recorded for the cases of firmware/pil/cases.txt; its BrakeRequest
# and ControllerStatus frames must equal the SIL's bit for bit, and its cost on the target
# must stay within ci/budgets.toml.
#
#   ci/pil.sh           the whole PIL; writes target/pil/summary.json
#   ci/pil.sh --bless   the same, but rewrites the golden summary from this run
#
# Also runs ci/panic_never.sh: the ECU image (firmware/ecu, f32 and fixed point) must link with
# a panic handler that cannot exist.
#
# Installs what it needs (qemu-system-arm, the thumbv7em target, defmt-print); safe to rerun.
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=ci/lib.sh
source ci/lib.sh
root=$(pwd)
start=$(date +%s)
bless=false
[ "${1:-}" = "--bless" ] && bless=true


pil="$root/target/pil"
golden="$root/firmware/pil/golden_summary.txt"
cases="$root/firmware/pil/cases.txt"
# The SIL is a host-workspace crate: its own target directory (default: the workspace's).
sil_target="${SIL_TARGET_DIR:-$root/target}"
# The firmware workspace keeps its own target directory whatever the caller set.
export CARGO_TARGET_DIR="$root/firmware/target"
elf="$CARGO_TARGET_DIR/thumbv7em-none-eabihf/release/board"

ci_step "tools: qemu-system-arm, thumbv7em-none-eabihf, defmt-print"
ci_apt qemu-system-arm qemu-system-arm
ci_rust_target thumbv7em-none-eabihf
command -v defmt-print >/dev/null || { ci_say "installing defmt-print (cargo install)"; cargo install --locked defmt-print; }
qemu-system-arm --version | head -n 1

ci_step "firmware: fmt, clippy, host tests"
# Without --all: that would also reach the host workspace through the controller path dependency.
(cd firmware && cargo fmt -- --check)
(cd firmware && cargo clippy --all-targets -- -D warnings)
(cd firmware/board && cargo clippy --release -- -D warnings)
(cd firmware && cargo test --release)
# The task in fixed point (the ECU image's second variant) on the host.
(cd firmware && cargo clippy -p fw-app --features fixed --all-targets -- -D warnings)
(cd firmware && cargo test --release -p fw-app --features fixed --tests) # doc tests: run above

ci_step "build the firmware (release, thumbv7em-none-eabihf)"
(cd firmware/board && cargo build --release)

ci_step "panic-never: the ECU images, f32 and fixed (ci/panic_never.sh)"
ci/panic_never.sh

ci_step "record the cases with the SIL (sil run --candump --json)"
rm -rf "$pil" && mkdir -p "$pil/sil"
CARGO_TARGET_DIR="$sil_target" cargo build -q --release -p sil
n=0
while read -r args; do
  n=$((n + 1))
  id=$(printf '%03d' "$n")
  # shellcheck disable=SC2086 # one line holds the case's arguments
  "$sil_target/release/sil" run $args --candump "$pil/sil/case-$id.log" --json "$pil/sil/case-$id.json" >/dev/null
done < <(sed -e 's/#.*//' -e '/^[[:space:]]*$/d' "$cases")
echo "$n cases recorded"

ci_step "traces from the SIL's logs"
(cd firmware && cargo run -q --release -p pil-host -- record "$pil" --cases "$cases")

ci_step "run the firmware on QEMU (mps2-an386, -icount)"
(cd firmware/board && PIL_DIR="$pil" cargo run -q --release) | tee "$pil/firmware.log"

ci_step "summary against the golden file"
grep '^summary: ' "$pil/firmware.log" > "$pil/firmware_summary.txt"
if $bless; then
  cp "$pil/firmware_summary.txt" "$golden"
  echo "blessed $golden"
fi
diff -u "$golden" "$pil/firmware_summary.txt"

ci_step "back to back against the host, budgets"
(cd firmware && cargo run -q --release -p pil-host -- check "$pil" --elf "$elf" --budgets "$root/ci/budgets.toml")
cat "$pil/summary.json"

ci_summary
echo "PIL passed in $(( $(date +%s) - start )) s"
