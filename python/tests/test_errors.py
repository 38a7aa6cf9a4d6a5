"""Exceptions: one base class, a subclass per kind of failure, messages naming the file, line,
field and problem; never a crash."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import stancekit as sk
from conftest import ASSETS, flat_feet_dict


def test_hierarchy():
    for cls in (sk.InputError, sk.NoEquilibriumError, sk.UnboundedError, sk.SolverError):
        assert issubclass(cls, sk.StancekitError)
    assert issubclass(sk.InputError, ValueError)
    assert sk.errors.StancekitError is sk.StancekitError


def test_bad_stance_file_names_file_line_and_field(tmp_path):
    text = (ASSETS / "stances" / "two_flat_feet.toml").read_text()
    bad = text.replace("friction = 0.7", "friction = -0.7", 1)
    path = tmp_path / "bad.toml"
    path.write_text(bad)
    line = bad.splitlines().index("friction = -0.7") + 1
    with pytest.raises(sk.InputError) as e:
        sk.Stance.from_file(path)
    message = str(e.value)
    assert message.startswith(f"{path}:{line}: contacts[0].friction"), message
    assert "-0.7" in message


def test_unknown_field_and_missing_file(tmp_path):
    path = tmp_path / "s.json"
    d = flat_feet_dict()
    d["contacts"][1]["frction"] = 0.5
    import json

    path.write_text(json.dumps(d))
    with pytest.raises(sk.InputError, match=r"contacts\[1\].*frction"):
        sk.Stance.from_file(path)
    with pytest.raises(sk.InputError, match="nonexistent.toml"):
        sk.Stance.from_file(tmp_path / "nonexistent.toml")
    (tmp_path / "s.yaml").write_text("name: x")
    with pytest.raises(sk.InputError, match="unknown file format"):
        sk.Stance.from_file(tmp_path / "s.yaml")


@pytest.mark.parametrize(
    "edit, field",
    [
        (lambda d: d["contacts"][0].update(normal=[0.0, 0.0, 0.0]), "contacts[0].normal"),
        (lambda d: d["contacts"][1].update(points=[]), "contacts[1].points"),
        (
            lambda d: d["contacts"][0]["points"][2].__setitem__(1, float("nan")),
            "contacts[0].points[2]",
        ),
        (lambda d: d.update(mass=float("inf")), "mass"),
        (
            lambda d: (
                d["contacts"][0].update(normals=[[0, 0, 1]], normal=None)
                or d["contacts"][0].pop("normal")
            ),
            "contacts[0]",
        ),
    ],
)
def test_bad_dicts_name_the_field(edit, field):
    d = copy.deepcopy(flat_feet_dict())
    edit(d)
    with pytest.raises(sk.InputError) as e:
        sk.Stance.from_dict(d)
    assert str(e.value).startswith(f"<dict>: {field}"), str(e.value)


def test_wrong_type_in_dict_names_the_field():
    d = flat_feet_dict()
    d["contacts"][0]["friction"] = "high"
    with pytest.raises(sk.InputError, match=r"^<dict>: contacts\[0\]\.friction: "):
        sk.Stance.from_dict(d)


def test_no_equilibrium():
    # One foot far from a vertical wall contact cannot hold the robot: only a wall, no friction.
    d = flat_feet_dict()
    d["contacts"] = [
        {
            "name": "wall",
            "friction": 0.0,
            "points": [[0, 0, 1], [0, 0.1, 1], [0, 0, 1.1]],
            "normal": [1, 0, 0],
        }
    ]
    s = sk.Stance.from_dict(d)
    with pytest.raises(sk.NoEquilibriumError, match="wall|equilibrium"):
        sk.stability_polygon(s)


def test_unbounded_names_the_direction():
    # A bilateral gripper (opposed normals) can hold the CoM anywhere along the rail's direction
    # if nothing bounds it.
    d = flat_feet_dict()
    d["contacts"] = [
        {
            "name": "gripper",
            "friction": 0.8,
            "points": [
                [0, -0.02, 1],
                [0, 0.02, 1],
                [0.1, -0.02, 1],
                [0.1, 0.02, 1],
                [0, 0, 1.02],
                [0.1, 0, 1.02],
                [0, 0, 0.98],
                [0.1, 0, 0.98],
            ],
            "normals": [
                [0, 1, 0],
                [0, -1, 0],
                [0, 1, 0],
                [0, -1, 0],
                [0, 0, -1],
                [0, 0, -1],
                [0, 0, 1],
                [0, 0, 1],
            ],
        }
    ]
    s = sk.Stance.from_dict(d)
    with pytest.raises(sk.UnboundedError) as e:
        sk.stability_polygon(s)
    assert "com_bounds" in str(e.value)
    assert len(e.value.direction) == 2 and abs(np.hypot(*e.value.direction) - 1.0) < 1e-9
    # A box bound makes it an answer.
    d["com_bounds"] = [{"shape": "box", "center": [0.0, 0.0], "half_extents": [0.5, 0.5]}]
    p = sk.stability_polygon(sk.Stance.from_dict(d))
    assert p.area > 0


def test_bad_settings_and_names(feet):
    with pytest.raises(sk.InputError, match="precision"):
        sk.stability_polygon(feet, precision=-1.0)
    with pytest.raises(sk.InputError, match="no contact"):
        sk.force_limited_polygons(feet, "nose", [0.5])
    with pytest.raises(ValueError, match="gamma"):
        sk.force_limited_polygons(feet, "left_foot", [-0.5])
    with pytest.raises(sk.InputError, match='frame "nope"'):
        sk.Robot.from_urdf(ASSETS / "robots" / "stancekit_humanoid.urdf").frame_jacobian(
            np.r_[0, 0, 0, 0, 0, 0, 1, np.zeros(32)], "nope"
        )
    with pytest.raises(sk.InputError, match="not_a_robot.urdf"):
        sk.Robot.from_urdf(ASSETS / "not_a_robot.urdf")
    with pytest.raises(sk.InputError, match="<string>"):
        sk.Robot.from_urdf_string(
            "<robot name='x'><link name='a'/><joint name='j' type='warp'/></robot>"
        )
    with pytest.raises(ValueError, match="kappa"):
        sk.Morph([[0, 0], [1, 0], [0, 1]], [[0, 0], [2, 0], [0, 2]]).at(1.5)


def test_solver_error_carries_direction_and_status():
    e = sk.SolverError("SOCP stopped", [1.0, 0.0], "MaxIterations")
    assert e.direction == [1.0, 0.0] and e.status == "MaxIterations"
    assert str(e) == "SOCP stopped"


def test_self_containing_or_very_deep_dicts_are_input_errors():
    d = flat_feet_dict()
    loop = [1.0, 2.0]
    loop.append(loop)
    d["contacts"][0]["points"] = [loop]
    with pytest.raises(sk.InputError, match="nested deeper"):
        sk.Stance.from_dict(d)
    deep = [0.0]
    for _ in range(100_000):
        deep = [deep]
    d = flat_feet_dict()
    d["contacts"][0]["points"] = deep
    with pytest.raises(sk.InputError, match="nested deeper"):
        sk.Stance.from_dict(d)
