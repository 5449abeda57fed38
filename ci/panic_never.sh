#!/usr/bin/env bash
# No panics, proven by the linker: the ECU image (firmware/ecu: the 10 ms CAN task, controller
# + can_dbc decoding and encoding, no semihosting, no replay, no logging) has a panic handler
# that calls a function that does not exist, so a release build (fat LTO) links only when no
# panic is reachable. Built for the M4F (thumbv7em-none-eabihf) in f32 and fixed point (Q32.32,
# `--features fixed`), and for the cores without an FPU: the Cortex-M3 (thumbv7m-none-eabi) in
# f32 and fixed point, the Cortex-M0 (thumbv6m-none-eabi) in fixed point; and the M4F in f32
# with the controller's improved mode built in (`--features stop-aware`, ecu-f32-improved.elf).
#
#   ci/panic_never.sh    clippy, the builds, the panic sites of a variant that does not link,
#                        flash and static RAM of every image (target/ecu/ecu-{f32,fixed}.elf
#                        for the M4F, ecu-{m3-f32,m3-fixed,m0-fixed,f32-improved}.elf)
#
# A variant that does not link fails the script, which then names the project functions that
# keep a panic path. Installs what it lacks (the three targets; Debian's llvm for
# llvm-objdump and llvm-addr2line, only to name panic sites); safe to rerun.
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=ci/lib.sh
source ci/lib.sh
root=$(pwd)
start=$(date +%s)
export CARGO_TARGET_DIR="$root/firmware/target"
images="$root/target/ecu"
missing=the_ecu_image_has_a_reachable_panic_path

ci_step "tools: thumbv7em-none-eabihf, thumbv7m-none-eabi, thumbv6m-none-eabi"
for t in thumbv7em-none-eabihf thumbv7m-none-eabi thumbv6m-none-eabi; do ci_rust_target "$t"; done

ci_step "ecu: clippy (f32, fixed, stop-aware)"
(cd firmware/ecu && cargo clippy -q --release -- -D warnings)
(cd firmware/ecu && cargo clippy -q --release --features fixed -- -D warnings)
(cd firmware/ecu && cargo clippy -q --release --features stop-aware -- -D warnings)

# panic_sites ELF: the project function that holds each call into the panic machinery.
panic_sites() {
    local elf="$1" addrs
    addrs=$(llvm-objdump -d -C --no-show-raw-insn "$elf" | awk '
        /^[0-9a-f]+ <.*>:$/ { fn = $0; sub(/^[0-9a-f]+ </, "", fn); sub(/>:$/, "", fn); next }
        /\tbl?(\.w)?\t/ && /<(core::panicking::|core::option::(expect|unwrap)_failed|core::result::unwrap_failed|core::slice::index::|core::str::slice_error_fail|core::cell::panic|__rustc::rust_begin_unwind)/ {
            if (fn ~ /^(core::panicking::|core::option::(expect|unwrap)_failed|core::result::unwrap_failed|core::slice::index::|core::str::|core::cell::panic|__rustc::rust_begin_unwind)/) next
            a = $1; sub(/:$/, "", a); print "0x" a
        }')
    [ -n "$addrs" ] || return 0
    local a
    for a in $addrs; do
        llvm-addr2line -f -i -C -e "$elf" "$a" |
            awk 'NR % 2 == 1 { sub(/::h[0-9a-f]+$/, ""); if ($0 ~ /^(controller|brake_can_codec|brake_can_bridge|fw_app|ecu)::/) { print; exit } }'
    done | sort -u
}

# build VARIANT TARGET [CARGO ARGS…]: the strict build; on a link failure over the missing
# handler, the same image with the symbol defined, to name the panic sites, and a failure.
build() {
    local variant="$1" target="$2"
    shift 2
    set -- --target "$target" "$@"
    local out="$CARGO_TARGET_DIR/$target/release/ecu"
    mkdir -p "$images"
    if (cd firmware/ecu && cargo build -q --release "$@" 2>"$images/link-$variant.log"); then
        cp "$out" "$images/ecu-$variant.elf"
        echo "ecu ($variant): links with the panic-never handler: no reachable panic"
        return 0
    fi
    cat "$images/link-$variant.log" >&2
    grep -q "undefined symbol: $missing" "$images/link-$variant.log" || return 1
    ci_apt llvm-objdump llvm
    ci_apt llvm-addr2line llvm
    (cd firmware/ecu && cargo rustc -q --release "$@" -- -C "link-arg=--defsym=$missing=0")
    cp "$out" "$images/ecu-$variant.elf"
    echo "ecu ($variant): does not link with the panic-never handler; panic paths kept by:" >&2
    printf '  %s\n' $(panic_sites "$images/ecu-$variant.elf") >&2
    return 1
}

# build_set FEATURES VARIANT:TARGET…: the strict build of every target of one feature set (f32:
# none, fixed, stop-aware) in one cargo call, side by side (each fat-LTO link runs on one core);
# when it fails, each variant alone through `build`, which names the panic sites.
build_set() {
    local set="$1" pair status=0
    shift
    local args=(--release)
    [ "$set" = f32 ] || args+=(--features "$set")
    for pair in "$@"; do args+=(--target "${pair#*:}"); done
    mkdir -p "$images"
    if (cd firmware/ecu && cargo build -q "${args[@]}" 2>"$images/link-$set-all.log"); then
        for pair in "$@"; do
            cp "$CARGO_TARGET_DIR/${pair#*:}/release/ecu" "$images/ecu-${pair%%:*}.elf"
            echo "ecu (${pair%%:*}): links with the panic-never handler: no reachable panic"
        done
        return 0
    fi
    for pair in "$@"; do
        if [ "$set" != f32 ]; then
            build "${pair%%:*}" "${pair#*:}" --features "$set" || status=1
        else
            build "${pair%%:*}" "${pair#*:}" || status=1
        fi
    done
    return "$status"
}

ci_step "ecu f32, M4F and M3: build (release, fat LTO), panic-never link"
build_set f32 f32:thumbv7em-none-eabihf m3-f32:thumbv7m-none-eabi

ci_step "ecu fixed, M4F, M3 and M0: build (release, fat LTO, --features fixed), panic-never link"
build_set fixed fixed:thumbv7em-none-eabihf m3-fixed:thumbv7m-none-eabi m0-fixed:thumbv6m-none-eabi

ci_step "ecu f32 with the improved mode, M4F: build (release, fat LTO, --features stop-aware), panic-never link"
build_set stop-aware f32-improved:thumbv7em-none-eabihf

ci_step "ecu images: flash and static RAM"
(cd firmware && cargo build -q --profile host-tool -p pil-host)
for v in f32 fixed m3-f32 m3-fixed m0-fixed f32-improved; do
    "$CARGO_TARGET_DIR/host-tool/pil-host" sizes "$images/ecu-$v.elf"
done

ci_summary
echo "panic-never passed in $(( $(date +%s) - start )) s"
