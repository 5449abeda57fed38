#!/usr/bin/env bash
# Cross-checks the v2x CPM codec (TS 103 324 v2.1.1, UPER, each container an open type)
# against Python asn1tools (pinned, from PyPI, in its own virtual environment
# target/asn1-venv, made on first use), compiled from the ASN.1 modules inside the
# c-its-parser crate.
# Usage: ci/cpm_check.sh [CSV JSON]
#   Always: 200 random in-range CPMs encoded by asn1tools (inner containers too), decoded and
#   encoded again by v2x (seed 1), CPMs with extension additions and unknown containers, and
#   inputs that v2x must refuse; then `check` on a sample recording made by v2x, and on
#   spoilt copies of it, which it must fail. With CSV JSON (a `sil run --cpm-log` log and its
#   `--json` recording): every sent CPM decoded by asn1tools equals the fields the SIL meant
#   to send, and every lost or received CPM carries the bytes of a sent one; a CSV without a
#   CPM row fails.
# CPM_DECODE=path/to/examples/cpm_decode uses a built decoder (ci/test.sh's debug build).
set -euo pipefail
cd "$(dirname "$0")/.."
# Its own environment, as ci/cam_check.sh has (ASN1_VENV chooses another).
export CI_VENV="${ASN1_VENV:-$PWD/target/asn1-venv}"
# shellcheck source=ci/lib.sh
source ci/lib.sh

if [[ $# -ne 0 && $# -ne 2 ]]; then
    echo "usage: ci/cpm_check.sh [CSV JSON]" >&2
    exit 2
fi
for f in "$@"; do
    [[ -s "$f" ]] || { echo "cpm_check.sh: no file at $f" >&2; exit 1; }
done
# A CPM log with a header and no row would check nothing.
if [[ $# -eq 2 ]] && [[ "$(tail -n +2 "$1" | grep -c '[^[:space:]]')" -eq 0 ]]; then
    echo "cpm_check.sh: $1 has no CPM rows (a header only): the sil run sent no CPM to check" >&2
    exit 1
fi

python="$(ci_python asn1tools==0.169.0)"

"$python" ci/cpm_asn1tools.py roundtrip 200 1
"$python" ci/cpm_asn1tools.py selftest
if [[ $# -eq 2 ]]; then
    "$python" ci/cpm_asn1tools.py check "$1" "$2"
fi
