#!/usr/bin/env python3
"""Stances per second of precompute on generated long walks (stairs, ramps, a handrail): one
process (the library's own threads), and stancekit.distributed on a Dask LocalCluster of 1 and 2
single-threaded workers, for walks of 100, 200 and 400 stances. Every distributed library is
checked byte-identical to the single-process one. By hand (needs the wheel and dask):

    python3 scripts/bench_distributed.py [--stances 100,200,400] [--workers 1,2]
"""

from __future__ import annotations

import argparse
import pathlib
import shutil
import sys
import tempfile
import time

import stancekit as sk
import stancekit.distributed as skd

REPO = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "assets" / "motions"))
from generate_motions import long_walk  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stances", default="100,200,400")
    parser.add_argument("--workers", default="1,2")
    args = parser.parse_args()
    sizes = [int(x) for x in args.stances.split(",")]
    workers = [int(x) for x in args.workers.split(",")]
    from distributed import Client, LocalCluster

    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        (tmp / "robots").mkdir()
        shutil.copy(REPO / "assets" / "robots" / "stancekit_humanoid.urdf", tmp / "robots")
        (tmp / "motions").mkdir()
        rows = []
        for n in sizes:
            motion = tmp / "motions" / f"long_walk_{n}.toml"
            motion.write_text(long_walk(n, robot="../robots/stancekit_humanoid.urdf"))
            ref = tmp / f"ref_{n}.mcap"
            t0 = time.perf_counter()
            sk.precompute(motion, ref)
            rows.append((n, "one process (all cores)", time.perf_counter() - t0, True))
            for w in workers:
                cluster = LocalCluster(
                    n_workers=w, threads_per_worker=1, env=skd.WORKER_ENV, dashboard_address=None
                )
                with cluster, Client(cluster) as client:
                    t0 = time.perf_counter()
                    [out] = skd.precompute(
                        motion, tmp / f"dask_{w}", client=client, shards=4 * w, progress=False
                    )
                    seconds = time.perf_counter() - t0
                rows.append(
                    (n, f"Dask, {w} worker(s)", seconds, out.read_bytes() == ref.read_bytes())
                )
        print("| stances | run | seconds | stances/s | identical |")
        print("|---|---|---|---|---|")
        for n, what, seconds, same in rows:
            print(
                f"| {n} | {what} | {seconds:.2f} | {n / seconds:.1f} | {'yes' if same else 'NO'} |"
            )


if __name__ == "__main__":
    main()
