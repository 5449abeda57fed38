#!/usr/bin/env bash
# Cross-checks the points of `sil ncap` (the Euro NCAP CCCscp grid) with an independent
# calculator: the euroncap-rating-2026 package (PyPI, pinned below, Apache-2.0, in its own
# virtual environment target/ncap-venv, made on first use) scores each configuration's grid
# from its own spreadsheet template, filled with the SIL's results by openpyxl
# (ci/ncap_check.py). Exits non-zero when any configuration's points differ; prints both.
# Usage: ci/ncap_check.sh [NCAP.json]   (default: runs `$SIL ncap --json` into target/)
set -euo pipefail
cd "$(dirname "$0")/.."
export CI_VENV="${NCAP_VENV:-$PWD/target/ncap-venv}"
# shellcheck source=ci/lib.sh
source ci/lib.sh

PACKAGE="euroncap-rating-2026==5.4.9"

if [[ $# -gt 1 ]]; then
    echo "usage: ci/ncap_check.sh [NCAP.json]" >&2
    exit 2
fi
if [[ $# -eq 1 ]]; then
    json="$1"
    [[ -s "$json" ]] || { echo "ncap_check.sh: no file at $json" >&2; exit 1; }
else
    ci_sil
    mkdir -p target
    json=target/ncap.json
    "$SIL" ncap --json "$json"
fi

python="$(ci_python "$PACKAGE")"
"$python" ci/ncap_check.py "$json" "${PACKAGE#*==}"
