#!/usr/bin/env bash
# Processor-in-the-loop: the firmware on the ECU's core and on cores without an FPU replays the
# CAN frames the SIL recorded for the cases of firmware/pil/cases.txt; its BrakeRequest and
# ControllerStatus frames must equal the reference bit for bit on every cycle, and its cost
# on the target must stay within its table of ci/budgets.toml. Target images (core-scalar):
#
#   m4f-f32    QEMU mps2-an386, Cortex-M4F (thumbv7em-none-eabihf), f32 on the FPU: the ECU
#   m3-f32     QEMU mps2-an385, Cortex-M3  (thumbv7m-none-eabi), f32 in software
#   m3-fixed   the same core, Q32.32 fixed point (controller::scalar::Fixed)
#   m0-fixed   QEMU microbit (nRF51, 16 KiB RAM), Cortex-M0 (thumbv6m-none-eabi), Q32.32
#   m4f-fixed  the M4F in Q32.32, for comparison
#   m4f-f32-improved  the M4F in f32 with the controller's improved mode built in (`stop-aware`)
#
# Every case is recorded twice by the SIL: in f32 (target/pil/sil) and in fixed point
# (`sil run --scalar fixed`, target/pil/fixed/sil). The f32 images replay the f32 recording,
# the fixed-point images the fixed-point one; each image's frames must equal its recording's
# bit for bit, and a host run of the same fw_app code over the same frames (pil-host check).
# For the fixed-point images the difference from an f32 run over their frames is reported.
# The improved image replays its own list (firmware/pil/cases_improved.txt), recorded once, in
# f32, with the improved mode on (`sil run --config firmware/pil/improved.toml`, target/pil/
# improved/sil), against its own golden summary (firmware/pil/golden_summary_improved.txt).
#
#   ci/pil.sh           the whole PIL; writes target/pil/<image>/summary.json for every image
#                       and target/pil/summary.json (the m4f-f32 one, as before)
#   ci/pil.sh --bless   the same, but rewrites the golden summaries from this run (all three:
#                       golden_summary{,_fixed,_improved}.txt)
#
# Also runs ci/panic_never.sh: the ECU image (firmware/ecu, f32 and fixed point) must link with
# a panic handler that cannot exist.
#
# Each image is built once and replays all cases in one QEMU session; the QEMU runs go two at a
# time. Installs what it needs (qemu-system-arm, the three rust targets, defmt-print); safe to
# rerun.
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=ci/lib.sh
source ci/lib.sh
root=$(pwd)
start=$(date +%s)
bless=false
[ "${1:-}" = "--bless" ] && bless=true


pil="$root/target/pil"
cases="$root/firmware/pil/cases.txt"
# The improved image's cases, recorded with the improved mode on (its config), fewer than the
# paper list's (the mix wants at least this many; the rest of the mix as for the paper list).
cases_improved="$root/firmware/pil/cases_improved.txt"
config_improved="$root/firmware/pil/improved.toml"
min_cases_improved=20
# The SIL is a host-workspace crate: its own target directory (default: the workspace's).
sil_target="${SIL_TARGET_DIR:-$root/target}"
# The firmware workspace keeps its own target directory whatever the caller set.
export CARGO_TARGET_DIR="$root/firmware/target"
images="$CARGO_TARGET_DIR/pil-images"

# image  rust target  QEMU board  cargo features  golden summary
variants=(
  "m4f-f32   thumbv7em-none-eabihf an386    -       golden_summary.txt"
  "m3-f32    thumbv7m-none-eabi    an385    -       golden_summary.txt"
  "m3-fixed  thumbv7m-none-eabi    an385    fixed   golden_summary_fixed.txt"
  "m0-fixed  thumbv6m-none-eabi    microbit fixed   golden_summary_fixed.txt"
  "m4f-fixed thumbv7em-none-eabihf an386    fixed   golden_summary_fixed.txt"
  # The improved controller, the ECU candidate, on the ECU's core.
  "m4f-f32-improved thumbv7em-none-eabihf an386 stop-aware golden_summary_improved.txt"
)

ci_step "tools: qemu-system-arm, thumbv7em/thumbv7m/thumbv6m targets, defmt-print"
ci_apt qemu-system-arm qemu-system-arm
for t in thumbv7em-none-eabihf thumbv7m-none-eabi thumbv6m-none-eabi; do ci_rust_target "$t"; done
command -v defmt-print >/dev/null || { ci_say "installing defmt-print (cargo install)"; cargo install --locked defmt-print; }
qemu-system-arm --version | head -n 1

ci_step "firmware: fmt, clippy, host tests"
# Without --all: that would also reach the host workspace through the controller path dependency.
(cd firmware && cargo fmt -- --check)
(cd firmware && cargo clippy --all-targets -- -D warnings)
(cd firmware/board && cargo clippy --release -- -D warnings)
(cd firmware/board && cargo clippy --release --target thumbv6m-none-eabi --features fixed -- -D warnings)
# The host tests in the test profile (the firmware's dev settings: opt-level "s", debug
# assertions and overflow checks on), not --release: fat LTO on every test binary made this
# step 368 s against 120 s for the same 51 + fixed-point tests and the pil-host build below
# (measured from an empty firmware target on the 2-core machine under other builds).
# Line tables only: a failing test still names its file and line, and the build is lighter.
(cd firmware && CARGO_PROFILE_DEV_DEBUG=line-tables-only cargo test)
# The task in fixed point (the ECU image's second variant) on the host.
(cd firmware && cargo clippy -p fw-app --features fixed --all-targets -- -D warnings)
(cd firmware && CARGO_PROFILE_DEV_DEBUG=line-tables-only cargo test -p fw-app --features fixed --tests) # doc tests: run above

ci_step "build the firmware images (release; once each, the targets of one feature set in one cargo call)"
mkdir -p "$images"
# One cargo call per feature set builds its targets side by side: each image's fat-LTO link
# runs on one core, so two of them fill the machine.
for set in - fixed stop-aware; do
  args=(--release)
  [ "$set" = "-" ] || args+=(--features "$set")
  for v in "${variants[@]}"; do
    read -r _ target _ features _ <<<"$v"
    [ "$features" = "$set" ] && args+=(--target "$target")
  done
  (cd firmware/board && cargo build -q "${args[@]}")
  # Copied before the next set's build writes the same paths.
  for v in "${variants[@]}"; do
    read -r name target _ features _ <<<"$v"
    [ "$features" = "$set" ] || continue
    cp "$CARGO_TARGET_DIR/$target/release/board" "$images/$name.elf"
    echo "$name: $images/$name.elf"
  done
done

ci_step "panic-never: the ECU images, f32 and fixed (ci/panic_never.sh)"
ci/panic_never.sh

ci_step "record the cases with the SIL, in f32 and in fixed point (sil run --candump --json [--scalar fixed]); the improved list in f32"
rm -rf "$pil" && mkdir -p "$pil/sil" "$pil/fixed/sil" "$pil/improved/sil"
CARGO_TARGET_DIR="$sil_target" ci_sil
n=0
while read -r args; do
  n=$((n + 1))
  id=$(printf '%03d' "$n")
  # shellcheck disable=SC2086 # one line holds the case's arguments
  "$SIL" run $args --candump "$pil/sil/case-$id.log" --json "$pil/sil/case-$id.json" >/dev/null
  # shellcheck disable=SC2086
  "$SIL" run $args --scalar fixed --candump "$pil/fixed/sil/case-$id.log" --json "$pil/fixed/sil/case-$id.json" >/dev/null
done < <(sed -e 's/#.*//' -e '/^[[:space:]]*$/d' "$cases")
echo "$n cases recorded, twice"
n=0
while read -r args; do
  n=$((n + 1))
  id=$(printf '%03d' "$n")
  # shellcheck disable=SC2086
  "$SIL" run $args --config "$config_improved" --candump "$pil/improved/sil/case-$id.log" --json "$pil/improved/sil/case-$id.json" >/dev/null
done < <(sed -e 's/#.*//' -e '/^[[:space:]]*$/d' "$cases_improved")
echo "$n cases recorded in the improved mode"

ci_step "traces from the SIL's logs (f32: target/pil, fixed point: target/pil/fixed, improved: target/pil/improved)"
(cd firmware && cargo build -q --profile host-tool -p pil-host)
host="$CARGO_TARGET_DIR/host-tool/pil-host"
"$host" record "$pil" --cases "$cases"
"$host" record "$pil/fixed" --cases "$cases"
"$host" record "$pil/improved" --cases "$cases_improved" --min-cases "$min_cases_improved"

# run NAME BOARD FEATURES: the image's whole replay in one QEMU session, in target/pil/NAME
# (the m4f-f32 one in target/pil itself, as before), of the recording in its scalar; its log
# in firmware.log there.
run() {
  local name="$1" board="$2" dir="$pil/$1" rec="$pil" t0
  [ "$name" = m4f-f32 ] && dir="$pil"
  [ "$3" = fixed ] && rec="$pil/fixed"
  [ "$3" = stop-aware ] && rec="$pil/improved"
  mkdir -p "$dir"
  [ "$dir" = "$rec" ] || ln -f "$rec/traces.bin" "$rec/reference.bin" "$dir/"
  t0=$(date +%s)
  QEMU_MACHINE="$board" PIL_DIR="$dir" firmware/board/qemu-run "$images/$name.elf" >"$dir/firmware.log" 2>&1
  echo "$name: QEMU $board, $(( $(date +%s) - t0 )) s"
}

ci_step "run the images on QEMU (-icount; two at a time)"
pids=()
names=()
for v in "${variants[@]}"; do
  read -r name _ board features _ <<<"$v"
  if [ "${#pids[@]}" -ge 2 ]; then
    wait "${pids[0]}" || { cat "$pil/${names[0]}/firmware.log" "$pil/firmware.log" 2>/dev/null | tail -20; exit 1; }
    pids=("${pids[@]:1}")
    names=("${names[@]:1}")
  fi
  run "$name" "$board" "$features" &
  pids+=($!)
  names+=("$name")
done
for i in "${!pids[@]}"; do
  wait "${pids[$i]}" || { tail -20 "$pil/${names[$i]}/firmware.log" 2>/dev/null; exit 1; }
done
cat "$pil/firmware.log"

ci_step "summaries against the golden files"
# m4f-f32's whole summary is golden; the other images' without the deadline line (their
# deadline misses are their own, bounded in ci/budgets.toml): the same decisions, digest and
# counts. The fixed-point images share golden_summary_fixed.txt (blessed from m3-fixed). The
# improved image's whole summary is golden too (its own list and file).
for v in "${variants[@]}"; do
  read -r name _ _ _ golden <<<"$v"
  dir="$pil/$name"
  [ "$name" = m4f-f32 ] && dir="$pil"
  grep '^summary: ' "$dir/firmware.log" > "$dir/firmware_summary.txt"
  whole=false
  [ "$name" = m4f-f32 ] || [ "$name" = m4f-f32-improved ] && whole=true
  if $whole; then
    got="$dir/firmware_summary.txt"
    want="$root/firmware/pil/$golden"
  else
    got="$dir/firmware_summary_decisions.txt"
    grep -v 'deadline misses' "$dir/firmware_summary.txt" > "$got"
    want="$dir/golden_decisions.txt"
    if $bless && [ "$name" = m3-fixed ]; then
      cp "$got" "$root/firmware/pil/$golden"
      echo "blessed firmware/pil/$golden from $name"
    fi
    grep -v 'deadline misses' "$root/firmware/pil/$golden" > "$want"
  fi
  if $bless && $whole; then
    cp "$got" "$want"
    echo "blessed firmware/pil/$golden from $name"
  fi
  diff -u "$want" "$got"
  echo "$name: summary equals firmware/pil/$golden"
done

ci_step "back to back (the SIL's recording in the image's scalar, the host run), budgets"
for v in "${variants[@]}"; do
  read -r name _ _ _ _ <<<"$v"
  dir="$pil/$name"
  [ "$name" = m4f-f32 ] && dir="$pil"
  "$host" check "$dir" --elf "$images/$name.elf" --budgets "$root/ci/budgets.toml" --target "$name"
done
mkdir -p "$pil/m4f-f32"
cp "$pil/summary.json" "$pil/m4f-f32/summary.json"
cat "$pil/summary.json"

ci_summary
echo "PIL passed in $(( $(date +%s) - start )) s"
