"""Hostile values at the wheel's boundary: every array argument, count and dict either gives a
finite answer or raises a StancekitError or ValueError naming the argument; never a crash, a
PanicException, a silently dropped imaginary part or a NaN returned as a number.

The property tests draw from a fixed seed (``derandomize``) with a budget that keeps CI short;
``STANCEKIT_HYPOTHESIS_EXAMPLES=5000 pytest python/tests/test_hostile.py`` runs a longer search.
"""

from __future__ import annotations

import copy
import os
import warnings

import numpy as np
import pytest
import stancekit as sk
from conftest import ASSETS, flat_feet_dict
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

EXAMPLES = int(os.environ.get("STANCEKIT_HYPOTHESIS_EXAMPLES", "200"))
FUZZ = settings(
    max_examples=EXAMPLES,
    derandomize=True,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)


@pytest.fixture(scope="module")
def robot():
    return sk.Robot.from_urdf(ASSETS / "robots" / "stancekit_humanoid.urdf")


# Any dtype a user could hand over, any shape near the right one, values from tiny to absurd.
DTYPES = st.sampled_from(
    [np.float64, np.float32, np.float16, np.int64, np.int8, np.uint16, np.complex128, np.bool_]
)
VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.sampled_from([0.0, 1.0, -1.0, 1e-300, 1e200, -1e308, 1e308]),
)


def cast(a, dtype):
    """`a` (float64) as `dtype`, integers clipped to their range (no warnings on the way)."""
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if np.issubdtype(dtype, np.integer):
            info = np.iinfo(dtype)
            a = np.clip(np.nan_to_num(a), info.min, info.max)
        return a.astype(dtype)


def arrays(length, shapes=None):
    shapes = (
        shapes
        if shapes is not None
        else st.sampled_from([(length,), (length - 1,), (length + 1,), (length, 1), (0,), ()])
    )
    return st.builds(
        cast, shapes.flatmap(lambda s: hnp.arrays(np.float64, s, elements=VALUES)), DTYPES
    )


def outcome(call):
    """The call's result, checked finite, or the exception's class if it is an accepted one."""
    try:
        out = call()
    except (sk.StancekitError, ValueError) as e:
        assert str(e), "an error says what was wrong"
        return type(e)
    for a in out if isinstance(out, tuple) else (out,):
        a = np.asarray(a)
        assert np.issubdtype(a.dtype, np.floating) and np.all(np.isfinite(a)), out
    return None


@FUZZ
@given(q=arrays(39), v=arrays(38))
def test_robot_arrays(robot, q, v):
    assert robot.nq == 39 and robot.nv == 38
    refused = [np.iscomplexobj(a) or a.dtype == np.bool_ for a in (q, v)]
    for uses_v, call in (
        (False, lambda: robot.com(q)),
        (False, lambda: robot.mass_matrix(q)),
        (True, lambda: robot.rnea(q, v, v)),
        (True, lambda: robot.nonlinear_effects(q, v)),
        (True, lambda: robot.com_drift(q, v)),
        (True, lambda: robot.frame_drift(q, v, "l_sole")),
        (True, lambda: robot.integrate(q, v, 0.01)),
        (False, lambda: robot.frame_placement(q, "r_sole")),
    ):
        kind = outcome(call)
        if refused[0] or (uses_v and refused[1]):
            assert kind is not None, "complex and boolean arrays are refused"


@FUZZ
@given(
    points=st.integers(0, 6).flatmap(lambda n: arrays(0, st.sampled_from([(n, 2), (n, 3), (n,)]))),
    kappa=VALUES,
)
def test_morph_and_polygon_arrays(points, kappa):
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    kind = outcome(lambda: sk.Morph(square, points).at(0.5))
    if points.ndim != 2 or points.shape[1] != 2 or np.iscomplexobj(points):
        assert kind is not None
    m = sk.Morph(square, square * 0.5)
    outcome(lambda: m.at(kappa))
    fields = [n for n in dir(sk.Edges) if not n.startswith("_") and n not in ("indices",)]

    def every_field(e):
        return tuple(np.asarray(getattr(e, n), dtype=float) for n in fields)

    outcome(lambda: every_field(m.edges(0.5, kappa_dot=kappa, kappa_ddot=kappa)))
    outcome(lambda: every_field(m.edges(0.5, kappa_dot=kappa)))
    feet = sk.Stance.from_dict(flat_feet_dict())
    try:
        feet.translated(points[:1].ravel()[:3] if points.size else points)
    except (sk.StancekitError, ValueError):
        pass


@FUZZ
@given(value=st.one_of(VALUES, st.booleans(), st.text(max_size=3), st.none(), st.integers()))
def test_stance_dicts_with_any_value_in_any_number_field(value):
    for edit in (
        lambda d: d.update(mass=value),
        lambda d: d["contacts"][0].update(friction=value),
        lambda d: d["contacts"][1]["points"][2].__setitem__(0, value),
        lambda d: d["contacts"][0].update(normal=[0.0, 0.0, value]),
    ):
        d = copy.deepcopy(flat_feet_dict())
        edit(d)
        try:
            s = sk.Stance.from_dict(d)
        except sk.InputError as e:
            assert str(e).startswith("<dict>: "), str(e)
            continue
        assert not isinstance(value, bool), "a boolean is never taken as a number"
        try:
            p = sk.stability_polygon(s)
        except sk.StancekitError as e:
            # A valid stance may have no equilibrium or an unbounded region: said so.
            assert str(e)
            continue
        assert np.all(np.isfinite(p.vertices)) and p.area > 0


def test_a_boolean_in_a_number_field_is_refused_by_name():
    d = flat_feet_dict()
    d["mass"] = True
    with pytest.raises(sk.InputError, match=r"^<dict>: mass: True is a boolean"):
        sk.Stance.from_dict(d)
    d = flat_feet_dict()
    d["contacts"][0]["points"][1][2] = np.bool_(False)
    with pytest.raises(
        sk.InputError, match=r"contacts\[0\]\.points\[1\]\[2\]: np.False_ is a boolean"
    ):
        sk.Stance.from_dict(d)


def test_complex_and_boolean_arrays_are_refused(robot):
    q = robot.neutral()
    with pytest.raises(ValueError, match=r"^q: .*dtype complex128"):
        robot.com(q.astype(complex))
    with pytest.raises(ValueError, match=r"^q: .*dtype bool"):
        robot.com(np.ones(robot.nq, dtype=bool))
    # Integers are real numbers.
    assert np.all(
        np.isfinite(robot.com(np.zeros(robot.nq, dtype=np.int32) + np.eye(robot.nq)[6].astype(int)))
    )


def test_results_too_large_for_floating_point_are_errors_naming_the_quantity(robot):
    q = robot.neutral()
    v = np.zeros(robot.nv)
    v[6] = 1e200
    for name, call in [
        ("rnea", lambda: robot.rnea(q, v, np.zeros(robot.nv))),
        ("nonlinear_effects", lambda: robot.nonlinear_effects(q, v)),
        ("com_drift", lambda: robot.com_drift(q, v)),
        ("forward_dynamics", lambda: robot.forward_dynamics(q, v, np.zeros(robot.nv))),
        ("frame_drift", lambda: robot.frame_drift(q, v, "l_sole")),
    ]:
        with pytest.raises(sk.InputError, match=f"^{name}: the result is not finite"):
            call()
    far = q.copy()
    far[0] = 1e300
    with pytest.raises(sk.InputError, match="^mass_matrix: the result is not finite"):
        robot.mass_matrix(far)


def test_negative_counts_are_value_errors_naming_the_argument(robot):
    feet = sk.Stance.from_dict(flat_feet_dict())
    with pytest.raises(ValueError, match="^max_iterations: must be >= 0, got -1"):
        sk.stability_polygon(feet, max_iterations=-1)
    contacts = [
        {
            "name": "l",
            "frame": "l_sole",
            "points": [[0, 0, 0]],
            "normal": [0, 0, 1],
            "friction": 0.5,
        }
    ]
    with pytest.raises(ValueError, match="^generators: must be >= 0, got -2"):
        sk.Controller(robot, contacts, generators=-2)
    sim = sk.Simulation(robot, robot.neutral())
    with pytest.raises(ValueError, match="^steps: must be >= 0"):
        sim.step(-1)
    with pytest.raises(sk.StancekitError, match="solver_iterations"):
        sk.Simulation(robot, robot.neutral(), solver_iterations=0)
    with pytest.raises(sk.StancekitError, match="gravity"):
        sk.Simulation(robot, robot.neutral(), gravity=-0.5)


def test_precisions_finer_than_the_solvers_resolve_are_refused():
    feet = sk.Stance.from_dict(flat_feet_dict())
    with pytest.raises(sk.InputError, match="smallest accepted is 1e-6"):
        sk.stability_polygon(feet, precision=1e-9)
    assert sk.stability_polygon(feet, precision=1e-6).converged


def test_controller_refuses_twice_named_contacts_and_a_nan_start(robot):
    contacts = [
        {"name": f, "frame": f, "points": [[0, 0, 0]], "normal": [0, 0, 1], "friction": 0.5}
        for f in ("l_sole", "r_sole")
    ]
    with pytest.raises(sk.InputError, match='contact "l_sole": a contact of that name exists'):
        sk.Controller(robot, [contacts[0], dict(contacts[1], name="l_sole")])
    ctl = sk.Controller(robot, contacts)
    square = np.array([[0.0, 0.0], [0.1, 0.0], [0.1, 0.1], [0.0, 0.1]])
    with pytest.raises(sk.InputError, match="start = NaN"):
        ctl.set_polygon(sk.Morph(square, square), start=float("nan"))


def test_saved_correspondences_round_trip_and_out_of_range_targets():
    m = sk.Morph(np.array([[0, 0], [1, 0], [0, 1.0]]), np.array([[0, 0], [2, 0], [2, 2], [0, 2.0]]))
    again = sk.Morph.from_correspondences(m.start_points, m.target_points, m.pairs, m.cost)
    assert np.array_equal(again.pairs, m.pairs)
    pairs = m.pairs.copy()
    pairs[0, 1] = 99
    with pytest.raises(sk.StancekitError, match="target vertex 99 out of range"):
        sk.Morph.from_correspondences(m.start_points, m.target_points, pairs, m.cost)
    pairs[0, 1] = -1
    with pytest.raises(ValueError, match=r"pairs\[0\]\[1\]: must be >= 0"):
        sk.Morph.from_correspondences(m.start_points, m.target_points, pairs, m.cost)


def test_a_panic_is_a_stancekit_error_not_a_crash():
    with pytest.raises(sk.StancekitError, match="internal error .*a bug.*: boom"):
        sk._stancekit._panic_for_tests("boom")
    # The interpreter carries on.
    assert sk.stability_polygon(sk.Stance.from_dict(flat_feet_dict())).area > 0
