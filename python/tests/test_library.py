"""Stance libraries: read_library on a file the CLI wrote (through ``python -m stancekit``),
checked against the mcap package's own reader and against polygons computed from Python."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
import stancekit as sk
from conftest import ASSETS

MOTION = ASSETS / "motions" / "three_contacts_removal.toml"


@pytest.fixture(scope="module")
def cli_library(tmp_path_factory):
    out = tmp_path_factory.mktemp("lib") / "three.mcap"
    r = subprocess.run(
        [sys.executable, "-m", "stancekit", "precompute", str(MOTION), "--quiet", "-o", str(out)],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    return out


def test_read_library_matches_the_motion(cli_library):
    lib = sk.read_library(cli_library)
    motion = sk.Motion.from_file(MOTION)
    assert lib.name == motion.name
    assert lib.stances == motion.stances
    own = [p for p in lib.polygons if p.kind == "stance"]
    assert len(own) == len(motion)
    for p in own:
        direct = sk.stability_polygon(
            motion.stances[p.stance], precision=motion.settings["precision"]
        )
        np.testing.assert_allclose(p.vertices, direct.vertices, atol=1e-12)
        assert p.area == pytest.approx(direct.area, abs=1e-12)
        assert p.vertices.shape[1] == 2 and p.outer_area >= p.area
    assert MOTION.name in lib.attachments
    assert lib.attachments[MOTION.name] == MOTION.read_bytes()
    assert lib.metadata["generator"] == "stancekit"


def test_saved_morphs_evaluate(cli_library):
    lib = sk.read_library(cli_library)
    assert lib.morphs
    by_stance = {(p.stance, p.kind, p.contact): p for p in lib.polygons}
    for lm in lib.morphs:
        m = lm.to_morph()
        assert len(m) == len(lm.start_points) and m.cost == lm.cost
        np.testing.assert_array_equal(m.pairs, lm.pairs)
        if lm.kind == "removal":
            start = by_stance[(lm.stance, "stance", "")]
            assert m.area_at(0.0) == pytest.approx(start.area, rel=1e-9)
            end = by_stance[(lm.stance, "without_contact", lm.contact)]
            assert m.area_at(1.0) == pytest.approx(end.area, rel=1e-9)
        e = m.edges(0.5, 1.0)
        assert np.isfinite(e.delta_dot).all()


def test_python_precompute_writes_the_same_file(cli_library, tmp_path):
    out = tmp_path / "py.mcap"
    counts = sk.precompute(MOTION, out)
    assert counts["stances"] == len(sk.Motion.from_file(MOTION))
    assert out.read_bytes() == cli_library.read_bytes()
    # Overrides, and the file the mcap reader validates.
    out2 = tmp_path / "sub" / "coarse.mcap"
    counts = sk.precompute(MOTION, out2, precision=5e-3, outputs=["transitions"])
    assert counts["polygons"] == counts["stances"]
    mcap_reader = pytest.importorskip("mcap.reader")
    with open(out2, "rb") as f:
        reader = mcap_reader.make_reader(f, validate_crcs=True)
        topics = {c.topic for c in reader.get_summary().channels.values()}
    assert any("polygon" in t for t in topics)
    with pytest.raises(ValueError, match="outputs"):
        sk.precompute(MOTION, out2, outputs=["everything"])
    with pytest.raises(sk.InputError, match="nonexistent"):
        sk.precompute(ASSETS / "nonexistent.toml", out2)


def test_read_library_errors(tmp_path):
    p = tmp_path / "not.mcap"
    p.write_bytes(b"not an mcap file")
    with pytest.raises(sk.InputError, match="not.mcap"):
        sk.read_library(p)


def test_python_m_stancekit_is_the_cli(tmp_path):
    def run(*a):
        return subprocess.run(
            [sys.executable, "-m", "stancekit", *a], capture_output=True, text=True
        )

    r = run("--version")
    assert r.returncode == 0 and r.stdout.startswith("stancekit ")
    r = run("polygon", str(ASSETS / "stances" / "two_flat_feet.toml"), "--format", "json")
    assert r.returncode == 0
    import json

    assert json.loads(r.stdout)["area"] > 0
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 'x'\nmass = -1.0\ncontacts = []\n")
    r = run("polygon", str(bad))
    assert r.returncode == 2 and "bad.toml" in r.stderr
    assert run("no-such-command").returncode == 2


def test_python_m_stancekit_without_the_program_says_how_to_get_it(tmp_path):
    env = dict(os.environ, STANCEKIT_CLI=str(tmp_path / "missing"))
    r = subprocess.run(
        [sys.executable, "-m", "stancekit", "--version"], capture_output=True, text=True, env=env
    )
    assert r.returncode == 2 and "cargo install --path cli" in r.stderr
