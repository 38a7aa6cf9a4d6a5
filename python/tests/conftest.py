"""Shared fixtures of the binding's tests: the repository's assets and small stances."""

from __future__ import annotations

import pathlib
import sys

import pytest
import stancekit as sk

REPO = pathlib.Path(__file__).resolve().parents[2]
ASSETS = REPO / "assets"
sys.path.insert(0, str(REPO / "tests" / "support"))
from pinocchio_state import random_state  # noqa: E402, F401  (used by the tests)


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
