"""Stability polygons from Python, against independent facts: two level feet give the convex hull
of their corners (scipy), the true region lies between inner and outer, force limits shrink it."""

from __future__ import annotations

import numpy as np
import pytest
import stancekit as sk
from conftest import ASSETS, flat_feet_dict
from scipy.spatial import ConvexHull


def ccw_convex(v):
    n = len(v)
    for i in range(n):
        a, b, c = v[i], v[(i + 1) % n], v[(i + 2) % n]
        if (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]) < -1e-12:
            return False
    return True


def test_two_level_feet_give_the_hull_of_the_corners(feet):
    p = sk.stability_polygon(feet, precision=1e-5)
    corners = np.array([c[:2] for contact in feet.to_dict()["contacts"] for c in contact["points"]])
    hull = ConvexHull(corners)
    assert p.area == pytest.approx(hull.volume, abs=1e-5)
    # Every inner vertex is on or inside the hull (solver tolerance), every hull corner near the
    # inner polygon's boundary.
    a, b = hull.equations[:, :2], hull.equations[:, 2]
    assert (p.vertices @ a.T + b <= 1e-6).all()
    for c in corners[hull.vertices]:
        assert np.min(np.linalg.norm(p.vertices - c, axis=1)) < 1e-4


@pytest.mark.parametrize("path", sorted((ASSETS / "stances").glob("*.toml")), ids=lambda p: p.stem)
def test_inner_within_outer_and_ccw(path):
    s = sk.Stance.from_file(path)
    p = sk.stability_polygon(s)
    assert p.converged and p.outer_area - p.area < 1e-3
    assert ccw_convex(p.vertices) and ccw_convex(p.outer_vertices)
    outer = ConvexHull(p.outer_vertices)
    a, b = outer.equations[:, :2], outer.equations[:, 2]
    assert (p.vertices @ a.T + b <= 1e-6).all()  # solver tolerance
    # Support points are where the support directions are extreme over the inner polygon, to the
    # accuracy each answer is certified to (a duality gap within 1e-8 m, residuals within 1e-9).
    for d, x in zip(p.support_directions, p.support_points):
        assert d @ x >= (p.vertices @ d).max() - 2e-8
    assert p.solves == len(p.support_points) and p.contains(p.vertices.mean(axis=0))
    assert not p.contains(p.outer_vertices.max(axis=0) + 1.0)


def test_force_limits_shrink_the_polygon(stairs):
    gammas = [0.0, 0.2, 0.5, 5.0]
    polys = sk.force_limited_polygons(stairs, "left_gripper", gammas)
    areas = [p.area for p in polys]
    assert all(a <= b + 1e-3 for a, b in zip(areas, areas[1:]))
    full = sk.stability_polygon(stairs)
    assert areas[-1] == pytest.approx(full.area, abs=2e-3)
    without = sk.stability_polygon(stairs.without_contact("left_gripper"))
    assert areas[0] == pytest.approx(without.area, abs=1e-9)


def test_kappa_gamma_is_consistent(stairs):
    kg = sk.kappa_gamma(stairs, "left_gripper", [0.1, 0.3, 0.6])
    assert kg.contact == "left_gripper"
    assert kg.gammas.tolist() == [0.1, 0.3, 0.6]
    assert ((kg.kappas >= 0) & (kg.kappas <= 1)).all()
    # More force allowed, closer to P_s: kappa decreases.
    assert (np.diff(kg.kappas) <= 1e-9).all()
    np.testing.assert_allclose(kg.morph_areas, kg.restricted_areas, rtol=0.02)
    assert kg.morph.area_at(0.0) == pytest.approx(kg.p_s.area, rel=1e-9)
    assert len(kg.restricted) == 3 and kg.restricted[0].shape[1] == 2


def test_mass_does_not_matter_without_force_limits():
    a = sk.stability_polygon(sk.Stance.from_dict(flat_feet_dict(mass=30.0)))
    b = sk.stability_polygon(sk.Stance.from_dict(flat_feet_dict(mass=90.0)))
    np.testing.assert_allclose(a.vertices, b.vertices, atol=1e-6)


@pytest.mark.parametrize("path", sorted((ASSETS / "stances").glob("*.toml")), ids=lambda p: p.stem)
def test_the_dual_solver_and_clarabel_give_the_same_polygon(path):
    stance = sk.Stance.from_file(path)
    dual = sk.stability_polygon(stance, solver="dual")
    clarabel = sk.stability_polygon(stance, solver="clarabel")
    assert clarabel.fallbacks == 0 and dual.fallbacks <= dual.solves
    # The dual solver's answers: Newton's from a neighbour or a paused iterate, or its
    # interior-point method's; Clarabel's run has none of them.
    assert dual.newton_solves + dual.handoff_solves + dual.fallbacks <= dual.solves
    assert dual.newton_solves + dual.handoff_solves > 0
    assert clarabel.newton_solves == 0 and clarabel.handoff_solves == 0
    # Both bracket the same region: each inner polygon lies inside the other's outer one (to the
    # solvers' tolerance, m); their refinements may pick different directions at degenerate
    # faces, so the areas agree to well within the precision (m^2), not exactly.
    for a, b in ((dual, clarabel), (clarabel, dual)):
        outer = ConvexHull(b.outer_vertices)
        assert (a.vertices @ outer.equations[:, :2].T + outer.equations[:, 2] <= 1e-6).all()
    assert abs(dual.area - clarabel.area) < 1e-4
    with pytest.raises(sk.InputError, match="solver"):
        sk.stability_polygon(stance, solver="simplex")


def test_level_feet_are_answered_in_closed_form_and_a_raised_foot_is_not():
    """On one horizontal plane "auto" needs no solver and gives the dual solver's region; a foot
    1 cm higher puts horizontal forces at two heights, and the solvers take it."""
    level = sk.Stance.from_dict(flat_feet_dict())
    auto = sk.stability_polygon(level)
    dual = sk.stability_polygon(level, solver="dual")
    assert auto.closed_form_solves == auto.solves > 0
    assert dual.closed_form_solves == 0
    assert auto.area == pytest.approx(dual.area, abs=1e-6)
    corners = np.array([p for c in flat_feet_dict()["contacts"] for p in c["points"]])[:, :2]
    assert auto.area == pytest.approx(ConvexHull(corners).volume, abs=1e-12)
    raised = flat_feet_dict()
    for p in raised["contacts"][0]["points"]:
        p[2] = 0.01
    poly = sk.stability_polygon(sk.Stance.from_dict(raised))
    assert poly.closed_form_solves == 0 and poly.newton_solves + poly.handoff_solves > 0
