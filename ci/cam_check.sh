#!/usr/bin/env bash
# Cross-checks the v2x CAM codec (EN 302 637-2 v1.4.1, UPER) against Python asn1tools (from
# PyPI, in its own virtual environment target/asn1-venv, made on first use), compiled from the
# ASN.1 modules inside the c-its-parser crate.
# Usage: ci/cam_check.sh [CSV JSON]
#   Always: 200 random in-range CAMs encoded by asn1tools, decoded and encoded again by v2x
#   (seed 1), and inputs that v2x must refuse. With CSV JSON (a `sil run` CAM log and its
#   `--json` recording): every sent CAM decoded by asn1tools equals the fields the SIL meant
#   to send, and every lost or received CAM carries the bytes of a sent one; a CSV without a
#   CAM row fails.
set -euo pipefail
cd "$(dirname "$0")/.."
# Its own environment, as ci/dask-sweep has (ASN1_VENV chooses another).
export CI_VENV="${ASN1_VENV:-$PWD/target/asn1-venv}"
# shellcheck source=ci/lib.sh
source ci/lib.sh

if [[ $# -ne 0 && $# -ne 2 ]]; then
    echo "usage: ci/cam_check.sh [CSV JSON]" >&2
    exit 2
fi
for f in "$@"; do
    [[ -s "$f" ]] || { echo "cam_check.sh: no file at $f" >&2; exit 1; }
done
# A CAM log with a header and no row would pass the check below without checking anything.
if [[ $# -eq 2 ]] && [[ "$(tail -n +2 "$1" | grep -c '[^[:space:]]')" -eq 0 ]]; then
    echo "cam_check.sh: $1 has no CAM rows (a header only): the sil run sent no CAM to check" >&2
    exit 1
fi

python="$(ci_python asn1tools)"

"$python" ci/cam_asn1tools.py roundtrip 200 1
if [[ $# -eq 2 ]]; then
    "$python" ci/cam_asn1tools.py check "$1" "$2"
fi
