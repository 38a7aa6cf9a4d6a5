"""Morph from Python: the matching against scipy's linear_sum_assignment, the endpoints, the edge
kinematics against finite differences, saved correspondences."""

from __future__ import annotations

import numpy as np
import pytest
import stancekit as sk
from scipy.optimize import linear_sum_assignment
from scipy.spatial import ConvexHull


def random_polygon(rng, n, scale=1.0, center=(0.0, 0.0)):
    pts = rng.normal(size=(max(n, 3) * 3, 2)) * scale + np.asarray(center)
    hull = ConvexHull(pts)
    return pts[hull.vertices]  # counter-clockwise


def test_matching_is_scipys_optimum():
    rng = np.random.default_rng(7)
    for _ in range(200):
        s = random_polygon(rng, int(rng.integers(3, 12)))
        t = random_polygon(
            rng, int(rng.integers(3, 12)), scale=0.7, center=rng.normal(size=2) * 0.3
        )
        m = sk.Morph(s, t)
        # Every target vertex matched to a distinct start point (after subdivision).
        cost = np.linalg.norm(t[:, None, :] - m.start_points[None, :, :], axis=2)
        rows, cols = linear_sum_assignment(cost)
        assert m.cost == pytest.approx(cost[rows, cols].sum(), rel=1e-12, abs=1e-12)
        pairs = m.pairs
        assert len(pairs) == len(t) and len(set(pairs[:, 0])) == len(t)
        np.testing.assert_allclose(cost[pairs[:, 1], pairs[:, 0]].sum(), m.cost, rtol=1e-12)
        # Matched start points go to their target vertex.
        np.testing.assert_array_equal(m.target_points[pairs[:, 0]], t[pairs[:, 1]])


def test_endpoints_are_the_polygons():
    rng = np.random.default_rng(3)
    s, t = random_polygon(rng, 9), random_polygon(rng, 5, 0.5)
    m = sk.Morph(s, t)
    assert ConvexHull(m.at(0.0)).volume == pytest.approx(ConvexHull(s).volume, rel=1e-12)
    assert ConvexHull(m.at(1.0)).volume == pytest.approx(ConvexHull(t).volume, rel=1e-12)
    assert m.area_at(0.5) == pytest.approx(ConvexHull(m.at(0.5)).volume, rel=1e-12)
    np.testing.assert_allclose(m.start_vertices, s)
    np.testing.assert_allclose(m.target_vertices, t)


def test_edge_kinematics_match_finite_differences():
    rng = np.random.default_rng(11)
    s, t = random_polygon(rng, 8), random_polygon(rng, 6, 0.6)
    m = sk.Morph(s, t)
    profile = sk.KappaProfile.trapezoidal(3.0, 0.3)
    c = np.array([0.05, -0.02])
    h = 1e-5
    for time in [0.4, 1.5, 2.7]:
        k, kd, kdd = profile(time)
        e = m.edges(k, kd, kdd, c)
        before, after = [m.edges(*profile(time + dt), c) for dt in (-h, h)]
        if (
            before.indices.tolist() != e.indices.tolist()
            or after.indices.tolist() != e.indices.tolist()
        ):
            continue  # the hull changes within the step
        for name in ["start", "end", "normal", "unit_normal", "delta"]:
            fd = (getattr(after, name) - getattr(before, name)) / (2 * h)
            np.testing.assert_allclose(getattr(e, name + "_dot"), fd, atol=1e-6, err_msg=name)
            fd2 = (getattr(after, name + "_dot") - getattr(before, name + "_dot")) / (2 * h)
            np.testing.assert_allclose(getattr(e, name + "_ddot"), fd2, atol=1e-5, err_msg=name)
        # delta is the signed distance to each edge's line, positive inside.
        d = np.einsum("ij,ij->i", e.unit_normal, c - e.start)
        np.testing.assert_allclose(e.delta, d, atol=1e-12)
        assert np.allclose(np.linalg.norm(e.unit_normal, axis=1), 1.0)


def test_saved_correspondences_rebuild_the_morph():
    rng = np.random.default_rng(5)
    m = sk.Morph(random_polygon(rng, 7), random_polygon(rng, 10, 0.8))
    saved = sk.Morph.from_correspondences(
        m.start_points, m.target_points, [tuple(p) for p in m.pairs], m.cost
    )
    for kappa in [0.0, 0.25, 0.9, 1.0]:
        np.testing.assert_array_equal(saved.at(kappa), m.at(kappa))
    with pytest.raises(sk.InputError, match="correspondences"):
        sk.Morph.from_correspondences(m.start_points, m.target_points[:-1], [], 0.0)


def test_kappa_profiles_derivatives():
    for p in [sk.KappaProfile.linear(2.0), sk.KappaProfile.trapezoidal(2.0, 0.2)]:
        t = np.linspace(0.05, 1.95, 97)
        k, kd, kdd = p(t)
        h = 1e-6
        kp, _, _ = p(t + h)
        km, _, _ = p(t - h)
        np.testing.assert_allclose(kd, (kp - km) / (2 * h), atol=1e-5)
        assert p(0.0) == (0.0, 0.0, 0.0) and p(p.duration)[0] == 1.0
