"""Round trips through files and dicts."""

from __future__ import annotations

import numpy as np
import pytest
import stancekit as sk
from conftest import ASSETS, flat_feet_dict

STANCES = sorted((ASSETS / "stances").glob("*.toml"))


@pytest.mark.parametrize("path", STANCES, ids=lambda p: p.stem)
@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_file_round_trip(path, suffix, tmp_path):
    s = sk.Stance.from_file(path)
    out = tmp_path / f"copy{suffix}"
    s.to_file(out)
    assert sk.Stance.from_file(out) == s
    assert sk.Stance.from_dict(s.to_dict()) == s
    # No temporary file is left beside the result.
    assert [p.name for p in tmp_path.iterdir()] == [out.name]


def test_dict_accepts_numpy_arrays():
    d = flat_feet_dict()
    d["contacts"][0]["points"] = np.array(d["contacts"][0]["points"])
    d["contacts"][0]["normal"] = np.array([0.0, 0.0, 1.0])
    assert sk.Stance.from_dict(d) == sk.Stance.from_dict(flat_feet_dict())


def test_stance_properties_and_derived_stances(feet):
    assert feet.name == "flat_feet" and feet.mass == 60.0 and feet.gravity == pytest.approx(9.81)
    assert feet.weight == pytest.approx(60.0 * 9.81)
    assert feet.contact_names == ["left_foot", "right_foot"] and len(feet) == 2
    one = feet.without_contact("left_foot")
    assert one.contact_names == ["right_foot"]
    limited = feet.with_force_limit("left_foot", 0.3)
    assert limited.to_dict()["contacts"][0]["max_force"] == pytest.approx(0.3 * feet.weight)
    moved = feet.translated([1.0, 2.0, 0.5])
    p0 = np.array(feet.to_dict()["contacts"][1]["points"])
    p1 = np.array(moved.to_dict()["contacts"][1]["points"])
    np.testing.assert_allclose(p1 - p0, np.tile([1.0, 2.0, 0.5], (4, 1)), atol=1e-12)


def test_motion_from_file():
    m = sk.Motion.from_file(ASSETS / "motions" / "stairs_handrail.toml")
    assert len(m) == len(m.stances) > 2
    assert m.robot.endswith("stancekit_humanoid.urdf")
    assert m.settings["precision"] > 0
    assert set(m.settings["outputs"]) <= {"removals", "restricted", "transitions"}
    # Consecutive stances differ by one contact.
    for a, b in zip(m.stances, m.stances[1:]):
        assert len(set(a.contact_names) ^ set(b.contact_names)) == 1


def test_bad_motion_names_file_and_field(tmp_path):
    text = (ASSETS / "motions" / "three_contacts_removal.toml").read_text()
    path = tmp_path / "m.toml"
    path.write_text(text.replace("[[stances]]", "[[stances]]\nbogus = 1", 1))
    with pytest.raises(sk.InputError, match=r"m\.toml:\d+: .*bogus"):
        sk.Motion.from_file(path)
