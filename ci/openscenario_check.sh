#!/usr/bin/env bash
# Checks `sil export`'s OpenSCENARIO XML 1.2 and OpenDRIVE 1.7 files with ASAM's own quality
# checkers (PyPI asam-qc-openscenarioxml 1.0.0 and asam-qc-opendrive 1.0.0, in their own
# virtual environment target/asam-venv, made on first use): the catalogue of all scenarios
# (each scenario file, its road network and its ParameterValueDistribution), a sample of
# single cases covering every encounter family, and the hand-written example of the tests. The checkers exit 0 even when they find
# issues, so every result file (.xqar) is parsed (ci/asam_xqar.py): the script fails on any
# issue at error or warning level, or a checker that ended in an internal error.
# Usage: ci/openscenario_check.sh [OUT_DIR]   (default target/openscenario-check)
# Uses $SIL when set, else `cargo run --release -p sil --`.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-target/openscenario-check}"
venv="${ASAM_VENV:-$PWD/target/asam-venv}"
pins=(asam-qc-baselib==1.1.0 asam-qc-openscenarioxml==1.0.0 asam-qc-opendrive==1.0.0)

say() { printf 'openscenario_check: %s\n' "$*" >&2; }

if [[ ! -x "$venv/bin/python" ]]; then
    say "creating the Python environment $venv"
    python3 -m venv "$venv"
fi
installed="$("$venv/bin/python" -m pip freeze 2>/dev/null || true)"
missing=()
for p in "${pins[@]}"; do
    grep -qx "$p" <<<"$installed" || missing+=("$p")
done
if [[ ${#missing[@]} -gt 0 || ! -x "$venv/bin/qc_openscenario" || ! -x "$venv/bin/qc_opendrive" ]]; then
    say "installing into it from PyPI: ${pins[*]}"
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check "${pins[@]}"
fi

if [[ -n "${SIL:-}" ]]; then
    sil=("$SIL")
else
    sil=(cargo run --quiet --release -p sil --)
fi

rm -rf "$out"
mkdir -p "$out/catalogue" "$out/cases" "$out/results"
out="$(cd "$out" && pwd)"
"${sil[@]}" export --catalogue "$out/catalogue" >/dev/null
# One case per encounter family, on each use case, both opponent kinds and every obstruction.
cases=(
    "2 50 30 25 paper"
    "11 40 20 100 paper"
    "21 60 60 0 paper"
    "31 30 15 50 paper"
    "35 20 50 75 paper"
    "5 50 40 50 gap:1.0"
    "14 30 30 50 gap:-0.5"
    "3 40 30 50 yield:4:1.5"
    "33 50 10 0 yield:2:0.5"
    "2 50 40 50 v2x_clutter:1.0"
    "1 50 50 50 parked_oncoming:1.0:1.0"
    "21 40 30 50 parked_oncoming:1.5:2.0"
    "35 60 40 50 parked_oncoming:1.0:0.5"
)
for c in "${cases[@]}"; do
    read -r sc ego opp pct enc <<<"$c"
    name="case_${sc}_${enc//[:.]/_}"
    "${sil[@]}" export --scenario "$sc" --ego-kph "$ego" --opp-kph "$opp" --impact-pct "$pct" \
        --encounter "$enc" --out "$out/cases/$name.xosc" >/dev/null
done

# check BUNDLE CHECKER FILE RESULT: one checker run through its configuration file.
check() {
    local bundle="$1" checker="$2" file="$3" result="$4"
    local cfg="$result.config.xml"
    cat >"$cfg" <<XML
<?xml version="1.0" encoding="UTF-8"?>
<Config>
  <Param name="InputFile" value="$file"/>
  <CheckerBundle application="$bundle">
    <Param name="resultFile" value="$result"/>
  </CheckerBundle>
</Config>
XML
    "$venv/bin/$checker" -c "$cfg" >"$result.log" 2>&1 || {
        say "$checker failed on $file (log: $result.log)"
        return 1
    }
    [[ -s "$result" ]] || { say "$checker wrote no result for $file"; return 1; }
}

# The hand-written example `sil run --xosc` reads (its test is sil/tests/openscenario.rs).
mkdir -p "$out/hand_written"
cp sil/tests/data/hand_written.xosc "$out/hand_written/"

results=()
n_xosc=0
n_xodr=0
for f in "$out"/catalogue/*.xosc "$out"/cases/*.xosc "$out"/hand_written/*.xosc; do
    r="$out/results/$(basename "$(dirname "$f")")_$(basename "$f").xqar"
    check xoscBundle qc_openscenario "$f" "$r"
    results+=("$r")
    n_xosc=$((n_xosc + 1))
done
# Road networks repeat (one per use case): each distinct content is checked once and its
# result stands for every file with that content.
declare -A checked=()
for f in "$out"/catalogue/*.xodr "$out"/cases/*.xodr; do
    r="$out/results/$(basename "$(dirname "$f")")_$(basename "$f").xqar"
    sum="$(sha256sum "$f" | cut -d' ' -f1)"
    if [[ -n "${checked[$sum]:-}" ]]; then
        cp "${checked[$sum]}" "$r"
    else
        check xodrBundle qc_opendrive "$f" "$r"
        checked[$sum]="$r"
    fi
    results+=("$r")
    n_xodr=$((n_xodr + 1))
done
say "checked $n_xosc OpenSCENARIO and $n_xodr OpenDRIVE files (${#checked[@]} distinct road networks)"

# The check must be able to fail: a scenario with an element its schema does not have, and a
# road network with an element its schema does not have, must be reported.
mkdir -p "$out/control"
sed 's|<Storyboard>|<Storyboard><NoSuchElement/>|' "$out/cases/case_2_paper.xosc" >"$out/control/bad.xosc"
sed 's|<planView>|<planView><noSuchElement/>|' "$out/cases/case_2_paper.xodr" >"$out/control/bad.xodr"
check xoscBundle qc_openscenario "$out/control/bad.xosc" "$out/control/bad.xosc.xqar"
check xodrBundle qc_opendrive "$out/control/bad.xodr" "$out/control/bad.xodr.xqar"
for r in "$out/control/bad.xosc.xqar" "$out/control/bad.xodr.xqar"; do
    if "$venv/bin/python" ci/asam_xqar.py "$r" >"$r.txt"; then
        say "negative control passed unnoticed: $r"
        exit 1
    fi
done
say "negative controls: both broken files reported"

"$venv/bin/python" ci/asam_xqar.py "${results[@]}"
