"""Precompute scaled out: stancekit.distributed on a Dask LocalCluster of two workers, and the
Slurm array script run with its array variables set by hand. Each is compared byte for byte with
the library one process writes for the same generated long walk (100 stances over stairs and
ramps with a handrail, the robot attached)."""

from __future__ import annotations

import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import threading
import time

import pytest
import stancekit as sk
from conftest import ASSETS, REPO

distributed = pytest.importorskip("distributed")
import stancekit.distributed as skd  # noqa: E402

sys.path.insert(0, str(ASSETS / "motions"))
from generate_motions import long_walk  # noqa: E402

STANCES = 100


@pytest.fixture(scope="module")
def walk(tmp_path_factory):
    """A generated walk of STANCES stances beside a copy of the robot, and its library from one
    process."""
    d = tmp_path_factory.mktemp("walk")
    (d / "robots").mkdir()
    shutil.copy(ASSETS / "robots" / "stancekit_humanoid.urdf", d / "robots")
    motion = d / "motions" / f"long_walk_{STANCES}.toml"
    motion.parent.mkdir()
    motion.write_text(long_walk(STANCES, robot="../robots/stancekit_humanoid.urdf"))
    reference = d / "reference.mcap"
    sk.precompute(motion, reference)
    return motion, reference.read_bytes()


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        env=skd.WORKER_ENV,
        dashboard_address=None,
    )
    with cluster, distributed.Client(cluster) as c:
        yield c


def test_the_generated_walk_changes_one_contact_at_a_time_over_stairs_and_ramps(walk):
    motion, _ = walk
    m = sk.Motion.from_file(motion)
    assert len(m) == STANCES and m.robot == "../robots/stancekit_humanoid.urdf"
    names = [set(s.contact_names) for s in m.stances]
    for a, b in zip(names, names[1:]):
        assert len(a ^ b) == 1, (a, b)
    heights, slopes = set(), set()
    for s in m.stances:
        for c in s.to_dict()["contacts"]:
            heights.add(round(c["points"][0][2], 3))
            normal = c["normal"] if "normal" in c else c["normals"][0]
            slopes.add(round(normal[0], 3))
    assert len(heights) > 5, "stairs and ramps change the ground's height"
    assert len(slopes) > 1, "ramps tilt the soles"
    assert any(n.startswith("H") for s in names for n in s), "the hand holds the rail"
    for n in (3, 7, 401):
        assert len(long_walk(n).split("[[stances]]")) - 1 == n


def test_a_two_worker_cluster_writes_the_single_process_bytes(walk, client, tmp_path, capsys):
    motion, reference = walk
    [out] = skd.precompute(motion, tmp_path / "libs", client=client, shards=6)
    assert out == tmp_path / "libs" / f"long_walk_{STANCES}.mcap"
    assert out.read_bytes() == reference
    assert "6/6 shards" in capsys.readouterr().err, "progress is shown"


def test_a_worker_killed_mid_run_still_gives_the_whole_library(walk, client, tmp_path):
    motion, reference = walk
    result, error = {}, {}

    def run():
        try:
            result["out"] = skd.precompute(
                motion, tmp_path, client=client, shards=8, progress=False
            )
        except BaseException as e:  # reported below
            error["e"] = e

    before = set(client.scheduler_info()["workers"])
    t = threading.Thread(target=run)
    t.start()
    # Wait until a worker is computing a shard, then end its process abruptly.
    victim = None
    deadline = time.monotonic() + 60
    while victim is None and time.monotonic() < deadline:
        busy = [w for w, tasks in client.processing().items() if tasks]
        victim = busy[0] if busy else None
        time.sleep(0.05)
    assert victim is not None, "no shard started"
    pid = client.run(os.getpid, workers=[victim])[victim]
    tmp = pathlib.Path(client.run(tempfile.gettempdir, workers=[victim])[victim])
    try:
        client.run(os._exit, 1, workers=[victim])
    except Exception:
        pass  # the worker died during the call, as it should
    t.join(timeout=300)
    assert not t.is_alive()
    assert not error, error
    assert result["out"][0].read_bytes() == reference
    # The scheduler let the dead worker go (a bounded wait: its nanny reports the death).
    deadline = time.monotonic() + 30
    while victim in client.scheduler_info()["workers"] and time.monotonic() < deadline:
        time.sleep(0.1)
    after = set(client.scheduler_info()["workers"])
    assert victim not in after and before != after, "the killed worker is gone"
    # Its shard folder went with the next shard to start (its retry, at least).
    assert not list(tmp.glob(f"{skd.SHARD_PREFIX}{pid}-*")), "the dead worker's folder is swept"


def test_failed_shards_are_reported_by_shard_and_nothing_is_written(walk, client, tmp_path):
    motion, _ = walk
    with pytest.raises(skd.ShardError) as e:
        skd.precompute(motion, tmp_path, client=client, shards=3, retries=0, precision=1e-9)
    assert sorted(k for (_, k, _) in e.value.failures) == [0, 1, 2]
    assert "shard 1/3" in str(e.value) and "smallest accepted" in str(e.value)
    assert not list(tmp_path.iterdir())
    # Outputs are checked before any task: a link where the library would go is refused at once.
    (tmp_path / f"long_walk_{STANCES}.mcap").symlink_to(motion)
    with pytest.raises(sk.InputError, match="link"):
        skd.precompute(motion, tmp_path, client=client, shards=2, progress=False)
    assert motion.read_text().startswith("# Generated")
    assert isinstance(e.value, sk.StancekitError)


def test_the_slurm_recipe_run_by_hand(walk, tmp_path):
    motion, reference = walk
    cli = os.environ.get("STANCEKIT_CLI") or shutil.which("stancekit")
    if cli is None:
        pytest.skip("no stancekit program (set STANCEKIT_CLI)")
    script = REPO / "scripts" / "slurm_precompute.sh"
    n = 4
    env = dict(os.environ, STANCEKIT=cli)
    for k in range(n):
        r = subprocess.run(
            ["bash", str(script), "shard", str(motion), str(n), str(tmp_path / "shards")],
            env=dict(env, SLURM_ARRAY_TASK_ID=str(k), SLURM_ARRAY_TASK_COUNT=str(n)),
            capture_output=True,
            text=True,
        )
        assert r.returncode == 0, r.stderr
    out = tmp_path / "lib.mcap"
    r = subprocess.run(
        ["bash", str(script), "merge", str(tmp_path / "shards"), str(n), str(out)],
        env=env,
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    assert out.read_bytes() == reference
    # Without the array variable, or with an array of another size, a shard refuses to run.
    r = subprocess.run(
        ["bash", str(script), "shard", str(motion), str(n), str(tmp_path / "x")],
        env={k: v for k, v in env.items() if not k.startswith("SLURM_")},
        capture_output=True,
        text=True,
    )
    assert r.returncode != 0 and "SLURM_ARRAY_TASK_ID" in r.stderr
    r = subprocess.run(
        ["bash", str(script), "shard", str(motion), str(n), str(tmp_path / "x")],
        env=dict(env, SLURM_ARRAY_TASK_ID="0", SLURM_ARRAY_TASK_COUNT="3"),
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and "not N = 4" in r.stderr
    # `submit` hands both jobs to sbatch, the merge after the array (a stand-in sbatch records).
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    fake = bin_dir / "sbatch"
    fake.write_text('#!/bin/sh\necho "$@" >> "$SBATCH_LOG"\necho 4242\n')
    fake.chmod(0o755)
    log = tmp_path / "sbatch.log"
    r = subprocess.run(
        ["bash", str(script), "submit", str(motion), str(n), str(tmp_path / "sub.mcap")],
        env=dict(env, PATH=f"{bin_dir}:{env['PATH']}", SBATCH_LOG=str(log)),
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    array, merge = log.read_text().splitlines()
    assert array.startswith(f"--parsable --array=0-{n - 1} ") and " shard " in array
    assert merge.startswith("--parsable --dependency=afterok:4242 ") and " merge " in merge
    assert pathlib.Path(array.split()[2]).name == "slurm_precompute.sh"
