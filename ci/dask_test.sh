#!/usr/bin/env bash
# Sharded sweeps on Dask: 8 shards on a LocalCluster of 2 workers, one shard made to fail on
# its first attempt, and the merged CSV compared byte for byte with the single-process sweep;
# then, without retries, the same failure must fail the sweep.
# Sets up target/dask-venv (dask, distributed from PyPI) on first use.
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=ci/lib.sh
source ci/lib.sh
config=sil/config/sweep_shard_test.toml
work=target/dask-test
rm -rf "$work" && mkdir -p "$work"

# The release sil: the one ci/test.sh built, or built here when this script runs alone.
ci_sil
"$SIL" sweep --config "$config" --out "$work/single.csv"
SIL_SHARD_FAIL_ONCE=3 ci/dask-sweep --sil "$SIL" --config "$config" --out "$work/dask.csv" --shards 8 \
    --workers 2 --threads 1 2>&1 | tee "$work/dask.log"

grep -q 'shard 3 failed on its first attempt on purpose .* and succeeded on a retry' "$work/dask.log" ||
    { echo "dask_test: shard 3 was not made to fail and retried" >&2; exit 1; }
[ "$(grep -c '^dask-sweep: shard [0-9]*/8 done' "$work/dask.log")" -eq 8 ] ||
    { echo "dask_test: not all 8 shards finished" >&2; exit 1; }
cmp "$work/single.csv" "$work/dask.csv"
# Without retries the injected failure must fail the sweep and leave no merged file.
if SIL_SHARD_FAIL_ONCE=3 ci/dask-sweep --sil "$SIL" --config "$config" --out "$work/no-retry.csv" --shards 8 \
    --workers 2 --threads 1 --retries 0 >"$work/no-retry.log" 2>&1; then
    echo "dask_test: with --retries 0 the failing shard did not fail the sweep" >&2; exit 1
fi
grep -q 'injected failure (SIL_SHARD_FAIL_ONCE=3)' "$work/no-retry.log" && [ ! -e "$work/no-retry.csv" ] ||
    { echo "dask_test: the sweep without retries failed for another reason" >&2; exit 1; }
echo "dask_test: $(($(wc -l <"$work/single.csv") - 1)) rows, merged shards byte-identical to the single-process sweep"
