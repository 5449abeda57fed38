#!/usr/bin/env bash
# The report in a real browser: makes the studies' inputs (small configurations for the slow
# ones), writes `sil report`, opens its index and one case page in headless Chromium over the
# DevTools protocol (ci/report_check.py, Python's standard library only) and fails on any
# console error, uncaught exception, failed load or request to anything but the page's own
# files, and when the tables and figures did not render (DOM: Table V's rows, SVGs with
# paths, case links that resolve, a case page's slider). Screenshots go to
# target/report-check/.
#
# usage: ci/report_check.sh            (SIL=path/to/sil to use a built binary)
# Installs Debian's `chromium` when it is missing (with ci/lib.sh's ci_apt).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
cd "$ci_root"

ci_apt chromium chromium
chromium_bin="$(command -v chromium)"
python="$(command -v python3)" || { ci_apt_install python3 && python="$(command -v python3)"; }

if [ -n "${SIL:-}" ]; then
    sil=("$SIL")
else
    sil=(cargo run --quiet --release -p sil --)
fi

work="$ci_root/target/report-check"
inputs="$work/inputs"
rm -rf "$work"
mkdir -p "$inputs"
start=$SECONDS
step() { # step NAME COMMAND…: run it quietly, say how long it took
    local name="$1" t0=$SECONDS
    shift
    "$@" >"$work/$name.log" 2>&1 || { ci_say "$name failed:"; tail -n 30 "$work/$name.log" >&2; exit 1; }
    ci_say "$name: $((SECONDS - t0)) s"
}

# Small configurations for the slow studies: two scenarios, one speed pair, a few faults.
cat >"$work/families_small.toml" <<'EOF'
[variations.car]
opp_kph = [30.0]
ego_kph = [30.0, 50.0]
impact_pct = [25.0, 50.0]

[variations.bicycle]
opp_kph = [15.0]
ego_kph = [40.0]
impact_pct = [50.0]

[families]
scenarios = [2, 21]
car = { ego_kph = [40.0], opp_kph = [30.0] }
bicycle = { ego_kph = [40.0], opp_kph = [15.0] }

[families.gap]
pet_s = [-1.0, 1.0]

[families.yield]
decel_mps2 = [3.5]
stop_gap_m = [0.5]
impact_pct = [50.0]
EOF
{
    cat "$work/families_small.toml"
    cat <<'EOF'

[faults]
seed = 2026
sensor_sets = ["mid"]
drop_p = [0.1]
delay_p = []
delay_max_cycles = 3
duplicate_p = []
bit_flip_p = [0.1]
silence_ms = [500]
silence_messages = ["sensor_list"]
frozen_counter = []
frozen_speed = false
actuator_dead = true
EOF
} >"$work/faults_small.toml"

step curves "${sil[@]}" sweep --config sil/config/sweep_v2x_test.toml --out "$work/sweep.csv" \
    --plot "$inputs/curves.svg"
step false_activations "${sil[@]}" false-activations --config "$work/families_small.toml" \
    --json "$inputs/false_activations.json" --plot "$inputs/false_activations.svg"
step faults "${sil[@]}" faults --config "$work/faults_small.toml" --json "$inputs/faults.json"
# Table V (with its worst crashes), the urban profile and the NCAP grid are left to `sil
# report`, which runs them when they are missing (and so is checked doing it): its figures
# are Table V's, the attribution's and the NCAP grid's, beside the two given here.
step report "${sil[@]}" report --out "$work/report" --inputs "$inputs"
for made in reproduce.json reproduce.svg reproduce_urban.json ncap.json ncap.svg; do
    [ -f "$work/report/inputs/$made" ] || { ci_say "sil report did not make inputs/$made"; exit 1; }
done
t0=$SECONDS
"$python" ci/report_check.py --chromium "$chromium_bin" --report "$work/report" --shots "$work" \
    --table-v-rows 12 --min-svgs 5 --min-case-links 1 \
    --require attribution --require curves --require falseActivations --require faults --require ncap
ci_say "browser check: $((SECONDS - t0)) s; screenshots in target/report-check/{index,case}.png"
ci_say "report check: $((SECONDS - start)) s in all"
