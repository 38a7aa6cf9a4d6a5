"""Precompute stance libraries on a Dask cluster: one task per shard, merged into the same bytes
as a single-process run.

Needs ``dask.distributed`` (``pip install "stancekit[distributed]"``); the rest of stancekit does
not. Any cluster works: a ``LocalCluster`` on one machine, or a scheduler's address. The tasks
carry the motion file and its robot URDF as bytes and return each shard's library as bytes, so
the workers need the stancekit wheel but no shared file system.

    from dask.distributed import Client, LocalCluster
    import stancekit.distributed as skd

    with LocalCluster(n_workers=2, threads_per_worker=1, env=skd.WORKER_ENV) as cluster, \\
            Client(cluster) as client:
        skd.precompute(["walk.toml", "stairs.toml"], "libraries/", client=client)

Each library is written as ``<output_dir>/<motion file stem>.mcap``, atomically, after every
shard of that motion has come back; a shard that raises is retried (``retries``), a shard whose
worker dies is rescheduled by Dask, and shards that still fail are reported together, by motion
and shard, in a :class:`ShardError` (no library of that motion is written).
"""

from __future__ import annotations

import os
import pathlib
import shutil
import sys
import tempfile
import time
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from . import _stancekit
from .errors import InputError, StancekitError

#: Environment for worker processes: one thread per precompute, so that Dask's workers and
#: threads, not each task, decide how many cores are used.
WORKER_ENV = {"RAYON_NUM_THREADS": "1"}


class ShardError(StancekitError):
    """Shards that failed after their retries.

    Attributes
    ----------
    failures : dict
        ``{(motion file, k, n): message}`` for every failed shard ``k`` of ``n``.
    """

    def __init__(self, failures: Mapping[tuple[str, int, int], str]):
        self.failures = dict(failures)
        lines = [f"{m}: shard {k}/{n}: {why}" for (m, k, n), why in sorted(self.failures.items())]
        super().__init__(f"{len(lines)} shard(s) failed:\n" + "\n".join(lines))


@dataclass(frozen=True)
class MotionBytes:
    """A motion file and the robot URDF it names, as bytes (what a task ships to a worker), and
    its number of stances."""

    file_name: str
    text: bytes
    robot_path: str | None
    robot: bytes | None
    stances: int


def read_motion(path: str | os.PathLike[str]) -> MotionBytes:
    """Reads and validates a motion file (and its robot) on the client, before any task runs."""
    path = pathlib.Path(path)
    motion = _stancekit.Motion.from_file(path)
    robot = None
    if motion.robot is not None:
        robot = (path.parent / motion.robot).read_bytes()
    return MotionBytes(path.name, path.read_bytes(), motion.robot, robot, len(motion))


SHARD_PREFIX = "stancekit-shard-"


def _alive(pid: int) -> bool:
    """Whether a process ``pid`` runs on this machine (one we may not signal counts as alive)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True
    return True


def sweep_dead_shards(folder: str | None = None) -> list[pathlib.Path]:
    """Removes the shard folders (``stancekit-shard-<pid>-*`` in the temporary folder) of
    processes that no longer run, as a worker killed mid-shard leaves them; returns them."""
    swept = []
    for path in pathlib.Path(folder or tempfile.gettempdir()).glob(SHARD_PREFIX + "*-*"):
        pid = path.name[len(SHARD_PREFIX) :].split("-", 1)[0]
        if pid.isdigit() and int(pid) != os.getpid() and not _alive(int(pid)):
            shutil.rmtree(path, ignore_errors=True)
            swept.append(path)
    return swept


def run_shard(motion: MotionBytes, k: int, n: int, settings: Mapping[str, Any]) -> bytes:
    """Shard ``k`` of ``n`` of ``motion``'s library, as the bytes of its MCAP file (runs on a
    worker: the files are laid out in a private folder as they were beside each other, named
    after the worker's process, and the folders of dead workers are swept first)."""
    sweep_dead_shards()
    with tempfile.TemporaryDirectory(prefix=f"{SHARD_PREFIX}{os.getpid()}-") as tmp:
        # As many folders as the robot path climbs out of, so it lands inside `tmp`.
        ups = 0
        if motion.robot_path is not None:
            ups = pathlib.PurePosixPath(motion.robot_path).parts.count("..")
        folder = pathlib.Path(tmp, *(["m"] * (ups + 1)))
        folder.mkdir(parents=True)
        (folder / motion.file_name).write_bytes(motion.text)
        if motion.robot_path is not None and motion.robot is not None:
            robot = folder / motion.robot_path
            robot.parent.mkdir(parents=True, exist_ok=True)
            robot.write_bytes(motion.robot)
        out = pathlib.Path(tmp, "shard.mcap")
        _stancekit.precompute(folder / motion.file_name, out, shard=(k, n), **settings)
        return out.read_bytes()


def _client(client: Any) -> tuple[Any, Any]:
    """The client to use and what to close afterwards (a cluster made here, or nothing)."""
    try:
        import distributed
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            'stancekit.distributed needs dask.distributed: pip install "stancekit[distributed]"'
        ) from e
    if client is None:
        try:
            return distributed.get_client(), None
        except ValueError:
            cluster = distributed.LocalCluster(threads_per_worker=1, env=WORKER_ENV)
            made = distributed.Client(cluster)
            return made, (made, cluster)
    if isinstance(client, str):
        made = distributed.Client(client)
        return made, (made,)
    return client, None


class _Progress:
    """Shards done, on stderr: one line redrawn on a terminal, a line per shard otherwise."""

    def __init__(self, total: int, enabled: bool):
        self.total, self.done, self.enabled = total, 0, enabled
        self.tty = sys.stderr.isatty()
        self.start = time.monotonic()

    def step(self, label: str) -> None:
        self.done += 1
        if not self.enabled:
            return
        width = 30
        filled = width * self.done // max(self.total, 1)
        line = (
            f"stancekit: [{'=' * filled}{' ' * (width - filled)}] {self.done}/{self.total} shards, "
            f"{time.monotonic() - self.start:.1f} s ({label})"
        )
        print("\r" + line if self.tty else line, end="" if self.tty else "\n", file=sys.stderr)
        if self.tty and self.done == self.total:
            print(file=sys.stderr)


def precompute(
    motions: str | os.PathLike[str] | Iterable[str | os.PathLike[str]],
    output_dir: str | os.PathLike[str] = ".",
    *,
    client: Any = None,
    shards: int | None = None,
    retries: int = 2,
    progress: bool = True,
    precision: float | None = None,
    gammas: Any = None,
    outputs: list[str] | None = None,
) -> list[pathlib.Path]:
    """Precomputes the stance library of each motion file over a Dask cluster.

    Parameters
    ----------
    motions : path or iterable of paths
        Motion files (TOML or JSON), as for :func:`stancekit.precompute`.
    output_dir : path, default "."
        Folder of the libraries, ``<motion file stem>.mcap`` each (made if missing).
    client : distributed.Client or str, optional
        The cluster: a client, a scheduler address, or None for the current client (or, with
        none, a LocalCluster of one single-threaded worker per core for this call).
    shards : int, optional
        Shards per motion; default twice the cluster's threads, at most the motion's stances.
    retries : int, default 2
        Times a shard that raises is run again before it counts as failed. A shard whose worker
        dies is rescheduled by Dask without using these.
    progress : bool, default True
        Shards done, on stderr.
    precision, gammas, outputs
        Instead of the motion file's settings, as for :func:`stancekit.precompute`.

    Returns
    -------
    list of pathlib.Path
        The libraries written, in the order of ``motions``; each is byte-identical to what
        ``stancekit precompute`` writes for its motion in one process.

    Raises
    ------
    InputError
        A bad motion or robot file, or an output that may not be written (before any task runs).
    ShardError
        Shards that failed after their retries, by motion and shard; none of those motions'
        libraries is written.
    """
    if isinstance(motions, (str, os.PathLike)):
        motions = [motions]
    paths = [pathlib.Path(m) for m in motions]
    if shards is not None and shards < 1:
        raise ValueError(f"shards: must be >= 1, got {shards}")
    if retries < 0:
        raise ValueError(f"retries: must be >= 0, got {retries}")
    out_dir = pathlib.Path(output_dir)
    inputs = [read_motion(p) for p in paths]
    targets = [out_dir / (p.stem + ".mcap") for p in paths]
    if len(set(targets)) != len(targets):
        raise InputError("motions: two motion files of one name would write one library")
    for p, m, t in zip(paths, inputs, targets):
        files = [p] + ([p.parent / m.robot_path] if m.robot_path else [])
        _stancekit._check_output(t, files)
    settings = {
        key: value
        for key, value in (("precision", precision), ("gammas", gammas), ("outputs", outputs))
        if value is not None
    }
    client, owned = _client(client)
    try:
        threads = max(1, sum(client.nthreads().values()))
        futures = {}
        for p, m in zip(paths, inputs):
            n = max(1, min(shards or 2 * threads, m.stances))
            for k in range(n):
                f = client.submit(run_shard, m, k, n, settings, retries=retries, pure=False)
                futures[f] = (str(p), k, n)
        import distributed

        bar = _Progress(len(futures), progress)
        results: dict[tuple[str, int, int], bytes] = {}
        failures: dict[tuple[str, int, int], str] = {}
        for f in distributed.as_completed(list(futures)):
            label = futures[f]
            if f.status == "finished":
                results[label] = f.result()
            else:
                e = f.exception()
                failures[label] = f"{type(e).__name__}: {e}"
            bar.step(f"{pathlib.Path(label[0]).name} {label[1]}/{label[2]}")
        if failures:
            raise ShardError(failures)
        written = []
        for p, t in zip(paths, targets):
            parts = sorted((k, data) for (m, k, _), data in results.items() if m == str(p))
            with tempfile.TemporaryDirectory(prefix="stancekit-merge-") as tmp:
                files = []
                for k, data in parts:
                    part = pathlib.Path(tmp, f"shard_{k}.mcap")
                    part.write_bytes(data)
                    files.append(part)
                _stancekit.merge(files, t)
            written.append(t)
        return written
    finally:
        for thing in owned or ():
            thing.close()
