"""Array conversions: lists, ints, any memory order in; C-ordered float64 arrays of the documented
shapes out; wrong shapes and non-finite values are ValueError naming the argument."""

from __future__ import annotations

import numpy as np
import pytest
import stancekit as sk

SQUARE = [[0, 0], [1, 0], [1, 1], [0, 1]]
TRIANGLE = [[0.2, 0.1], [0.8, 0.2], [0.5, 0.9]]


def test_lists_ints_and_fortran_order_give_the_same_morph():
    ref = sk.Morph(np.array(SQUARE, dtype=float), np.array(TRIANGLE))
    from_lists = sk.Morph(SQUARE, TRIANGLE)
    fortran = sk.Morph(
        np.asfortranarray(np.array(SQUARE, dtype=np.int32)), np.asfortranarray(TRIANGLE)
    )
    strided = sk.Morph(np.repeat(np.array(SQUARE, dtype=float), 2, axis=0)[::2], np.array(TRIANGLE))
    for m in (from_lists, fortran, strided):
        np.testing.assert_array_equal(m.start_points, ref.start_points)
        np.testing.assert_array_equal(m.target_points, ref.target_points)
        np.testing.assert_array_equal(m.pairs, ref.pairs)
        assert m.cost == ref.cost


def test_outputs_have_documented_dtypes_and_shapes(feet):
    p = sk.stability_polygon(feet)
    for a in (p.vertices, p.outer_vertices, p.support_points, p.support_directions):
        assert a.dtype == np.float64 and a.ndim == 2 and a.shape[1] == 2
        assert a.flags["C_CONTIGUOUS"]
    m = sk.Morph(SQUARE, TRIANGLE)
    assert m.pairs.dtype == np.int64 and m.pairs.shape == (3, 2)
    assert m.at(0.3).shape[1] == 2
    e = m.edges(0.3)
    assert e.unit_normal.shape == (len(e), 2) and e.delta.shape == (len(e),)
    assert e.indices.dtype == np.int64


@pytest.mark.parametrize(
    "start, message",
    [
        ([0, 1, 2], "start_vertices: expected an array of shape (N, 2), got shape (3,)"),
        (
            [[0, 0, 0], [1, 0, 0], [0, 1, 0]],
            "start_vertices: expected an array of shape (N, 2), got shape (3, 3)",
        ),
        ([[0, 0], [1, np.nan], [0, 1]], "start_vertices: element 3 (in C order) is not finite"),
        ([[0, 0], [1, np.inf], [0, 1]], "start_vertices: element 3 (in C order) is not finite"),
    ],
)
def test_bad_arrays_are_value_errors_naming_the_argument(start, message):
    with pytest.raises(ValueError) as e:
        sk.Morph(start, TRIANGLE)
    assert str(e.value) == message
    assert not isinstance(e.value, sk.StancekitError)


def test_non_numeric_input_is_a_value_error():
    with pytest.raises(ValueError, match="target_vertices"):
        sk.Morph(SQUARE, [["a", "b"], ["c", "d"], ["e", "f"]])


def test_robot_vectors_are_checked_for_length_and_finiteness():
    r = sk.Robot.from_urdf(sk_humanoid())
    q = r.neutral()
    with pytest.raises(
        ValueError, match=r"^q: expected an array of shape \(39,\), got shape \(38,\)$"
    ):
        r.com(q[:-1])
    v = np.zeros(r.nv)
    v[3] = np.nan
    with pytest.raises(ValueError, match="^v: element 3"):
        r.com_drift(q, v)
    # Lists and ints are fine; the quaternion is checked by the dynamics.
    assert np.allclose(r.com(list(q)), r.com(q))
    bad_quat = q.copy()
    bad_quat[3:7] = [0, 0, 0, 0]
    with pytest.raises(ValueError, match="zero quaternion"):
        r.com(bad_quat)


def test_kappa_profiles_take_floats_ints_and_arrays():
    p = sk.KappaProfile.trapezoidal(2.0, 0.25)
    k, kd, kdd = p(1)
    assert (k, kd, kdd) == p(1.0) and k == pytest.approx(0.5)
    t = np.linspace(-1.0, 3.0, 41).reshape(41, 1)
    ks, kds, kdds = p(t)
    assert ks.shape == t.shape and kds.shape == t.shape and kdds.shape == t.shape
    assert ks.min() == 0.0 and ks.max() == 1.0
    with pytest.raises(ValueError, match="^t: "):
        p(float("nan"))
    with pytest.raises(ValueError):
        sk.KappaProfile.linear(-1.0)


def sk_humanoid():
    from conftest import ASSETS

    return ASSETS / "robots" / "stancekit_humanoid.urdf"
