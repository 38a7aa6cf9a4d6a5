"""Shared fixtures of the binding's tests: the repository's assets and small stances."""

from __future__ import annotations

import pathlib

import numpy as np
import pytest
import stancekit as sk

REPO = pathlib.Path(__file__).resolve().parents[2]
ASSETS = REPO / "assets"


def flat_feet_dict(separation=0.2, length=0.2, width=0.1, friction=0.6, mass=60.0):
    """Two level rectangular feet, as a stance-file dict (m, kg)."""
    contacts = []
    for name, y in [("left_foot", separation / 2), ("right_foot", -separation / 2)]:
        corners = [
            [sx * length / 2, y + sy * width / 2, 0.0]
            for sx, sy in [(1, 1), (-1, 1), (-1, -1), (1, -1)]
        ]
        contacts.append(
            {"name": name, "friction": friction, "points": corners, "normal": [0.0, 0.0, 1.0]}
        )
    return {"name": "flat_feet", "mass": mass, "contacts": contacts}


@pytest.fixture
def feet():
    return sk.Stance.from_dict(flat_feet_dict())


@pytest.fixture
def stairs():
    return sk.Stance.from_file(ASSETS / "stances" / "stairs_handrail.toml")


def random_state(model, rng):
    """A random (q, v, a) of a Pinocchio model: unit quaternion, joints within +-1 rad."""
    import pinocchio as pin

    q = pin.neutral(model)
    for j in range(1, model.njoints):
        jm = model.joints[j]
        iq = jm.idx_q
        if jm.nq == 7:
            q[iq : iq + 3] = rng.uniform(-1.0, 1.0, 3)
            quat = rng.normal(size=4)
            q[iq + 3 : iq + 7] = quat / np.linalg.norm(quat)
        elif jm.nq == 1:
            q[iq] = rng.uniform(-1.0, 1.0)
    v = rng.uniform(-1.0, 1.0, model.nv)
    a = rng.uniform(-1.0, 1.0, model.nv)
    return q, v, a
