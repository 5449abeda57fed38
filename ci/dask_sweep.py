"""A `sil sweep` on Dask distributed: one task per shard, each running the `sil` binary.

Run through `ci/dask-sweep`, which sets up the Python environment. Every shard runs
`sil sweep --config F --out DIR/shard-K-of-N.csv --shard K/N` on some worker; a failed shard
is retried (Dask `retries`); when all are done, `sil merge` puts them together into `--out`,
byte for byte the file of the unsharded sweep.

The workers run the `sil` binary and read the configuration and write the shards at the
paths given here, so they must see the same files as this driver (a shared filesystem, or
the same container image with a shared volume for the output directory); see the README.

Test hook: with SIL_SHARD_FAIL_ONCE=K in the driver's environment, shard K fails on its
first attempt (a marker file in the shard directory remembers that it has failed once),
so the retry can be tested. It is meant for the CI test only.
"""

import argparse
import os
import subprocess
import sys
import time


def run_shard(sil, config, out, k, n, threads, fail_once_marker):
    """Runs shard k of n (on a worker) and returns its CSV path, run time and host."""
    import socket

    env = dict(os.environ)
    if threads is not None:
        env["RAYON_NUM_THREADS"] = str(threads)
    if fail_once_marker is not None and not os.path.exists(fail_once_marker):
        with open(fail_once_marker, "w") as f:
            f.write(f"shard {k}/{n} failed once on purpose (SIL_SHARD_FAIL_ONCE)\n")
        raise RuntimeError(f"shard {k}/{n}: injected failure (SIL_SHARD_FAIL_ONCE={k})")
    start = time.monotonic()
    done = subprocess.run(
        [sil, "sweep", "--config", config, "--out", out, "--shard", f"{k}/{n}"],
        capture_output=True,
        text=True,
        env=env,
    )
    if done.returncode != 0:
        raise RuntimeError(
            f"shard {k}/{n}: sil exited with {done.returncode}: {done.stderr.strip()}"
        )
    return out, time.monotonic() - start, socket.gethostname()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", required=True, help="sweep configuration (TOML)")
    ap.add_argument("--out", required=True, help="merged CSV")
    ap.add_argument("--shards", type=int, required=True, help="number of shards N")
    ap.add_argument(
        "--scheduler",
        help="address of a running scheduler (tcp://HOST:8786); "
        "without it a LocalCluster is started",
    )
    ap.add_argument(
        "--workers", type=int, default=2, help="LocalCluster workers (default 2)"
    )
    ap.add_argument(
        "--threads",
        type=int,
        default=None,
        help="threads of each shard's sil (RAYON_NUM_THREADS); default 1 on the "
        "LocalCluster (one worker per core), all cores of the worker's machine with --scheduler",
    )
    ap.add_argument("--sil", default="target/release/sil", help="the sil binary")
    ap.add_argument(
        "--shard-dir",
        help="where the shards are written (default OUT.shards/); workers must see it",
    )
    ap.add_argument(
        "--retries", type=int, default=2, help="retries of a failed shard (default 2)"
    )
    ap.add_argument(
        "--keep", action="store_true", help="keep the shard files after the merge"
    )
    args = ap.parse_args()
    if args.shards < 1:
        ap.error("--shards must be at least 1")

    from dask.distributed import Client, LocalCluster, as_completed

    sil = os.path.abspath(args.sil)
    config = os.path.abspath(args.config)
    out = os.path.abspath(args.out)
    shard_dir = os.path.abspath(args.shard_dir or out + ".shards")
    os.makedirs(shard_dir, exist_ok=True)
    for name in os.listdir(shard_dir):
        if name.startswith("shard-") or name.startswith("fail-once-"):
            os.remove(os.path.join(shard_dir, name))
    fail_once = os.environ.get("SIL_SHARD_FAIL_ONCE")
    if fail_once is not None and not fail_once.strip().isdigit():
        ap.error(f"SIL_SHARD_FAIL_ONCE must be a shard number, not {fail_once!r}")
    if args.threads is None and not args.scheduler:
        args.threads = 1
    start = time.monotonic()
    if args.scheduler:
        cluster = None
        client = Client(args.scheduler)
    else:
        cluster = LocalCluster(
            n_workers=args.workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
        )
        client = Client(cluster)
    try:
        workers = len(client.scheduler_info()["workers"])
        print(
            f"dask-sweep: {args.shards} shards on {workers} workers "
            f"({args.scheduler or 'LocalCluster'})",
            flush=True,
        )
        futures = {}
        for k in range(1, args.shards + 1):
            csv = os.path.join(shard_dir, f"shard-{k}-of-{args.shards}.csv")
            marker = None
            if fail_once is not None and int(fail_once) == k:
                marker = os.path.join(shard_dir, f"fail-once-{k}")
            f = client.submit(
                run_shard,
                sil,
                config,
                csv,
                k,
                args.shards,
                args.threads,
                marker,
                key=f"sil-shard-{k}-of-{args.shards}",
                retries=args.retries,
                pure=False,
            )
            futures[f] = k
        csvs = {}
        for f in as_completed(futures):
            k = futures[f]
            try:
                path, took, host = f.result()  # raises when every attempt failed
            except Exception as e:  # noqa: BLE001 - any failure of the task ends the sweep
                print(
                    f"dask-sweep: shard {k}/{args.shards} failed after {args.retries} "
                    f"retries: {e}; no merged file written",
                    file=sys.stderr,
                    flush=True,
                )
                client.cancel(list(futures))
                return 1
            csvs[k] = path
            print(f"dask-sweep: shard {k}/{args.shards} done in {took:.2f} s on {host}", flush=True)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    if fail_once is not None:
        marker = os.path.join(shard_dir, f"fail-once-{int(fail_once)}")
        if os.path.exists(marker):
            os.remove(marker)
            print(
                f"dask-sweep: shard {int(fail_once)} failed on its first attempt on purpose "
                "(SIL_SHARD_FAIL_ONCE) and succeeded on a retry",
                flush=True,
            )
        else:
            print(f"dask-sweep: SIL_SHARD_FAIL_ONCE={fail_once} names no shard", flush=True)
    shards = [csvs[k] for k in sorted(csvs)]
    subprocess.run([sil, "merge", "--out", out, *shards], check=True)
    print(f"dask-sweep: {out} in {time.monotonic() - start:.2f} s", flush=True)
    if not args.keep:
        for path in shards:
            os.remove(path)
            os.remove(path + ".manifest.json")
        if not os.listdir(shard_dir):
            os.rmdir(shard_dir)


if __name__ == "__main__":
    sys.exit(main())
