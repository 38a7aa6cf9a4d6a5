#!/usr/bin/env python3
"""stancekit's stability polygons against pypoman's Bretl projection, in one run.

For every stance file given (default: assets/stances/*.toml) this times, in the same process,
``stancekit.stability_polygon`` (exact friction cones; each solver: auto, dual, clarabel) and
``pypoman.project_polytope_bretl`` (pypoman 1.0, cvxopt LPs) on the same stance with the friction
cones as 16-sided pyramids inscribed in them. What LPs cannot hold exactly is approximated from
inside too: a force limit ||sum f|| <= F by the cube |sum f|_k <= F / sqrt(3), a CoM circle by
its inscribed 16-gon; torque limits and CoM boxes are exact. pypoman's projection runs until its
polygon stops growing (its own criterion); stancekit's until outer minus inner area is below the
precision (1e-3 m^2 by default). Times are medians over --repeat runs (ms); "x" is pypoman's
time over stancekit's (auto: the closed form for a stance on one horizontal plane). SI units,
world frame z up, gravity along -z.

Needs the wheel (``pip install .``) and ``pip install "pypoman==1.0.0" "pycddlib<3" cvxopt``:

    python3 scripts/bench_pypoman.py [STANCE.toml ...] [--repeat 7] [--precision 1e-3]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
SIDES = 16


def tangent_basis(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    e = np.array([0.0, 1.0, 0.0]) if abs(n[0]) > 0.9 else np.array([1.0, 0.0, 0.0])
    t1 = np.cross(n, e)
    t1 /= np.linalg.norm(t1)
    return t1, np.cross(n, t1)


def skew(r: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def polytope(stance: dict) -> tuple:
    """The static-equilibrium polytope over x = [f_1 .. f_k, c_x, c_y] (N, m) and the
    projection onto c: ((E, f), (A, b), (C, d)) as pypoman takes them."""
    points = [
        (np.array(p), np.array(n) / np.linalg.norm(n), c)
        for c in stance["contacts"]
        for p, n in zip(c["points"], c["normals"])
    ]
    k = len(points)
    nx = 3 * k + 2
    mg = stance["mass"] * stance["gravity"]
    rows, rhs = [], []
    # Inscribed pyramids: u_j . f <= mu cos(pi / N) n . f.
    for i, (_, n, c) in enumerate(points):
        t1, t2 = tangent_basis(n)
        mu = c["friction"]
        for j in range(SIDES):
            a = 2 * np.pi * j / SIDES
            u = np.cos(a) * t1 + np.sin(a) * t2
            row = np.zeros(nx)
            row[3 * i : 3 * i + 3] = u - mu * np.cos(np.pi / SIDES) * n
            rows.append(row)
            rhs.append(0.0)
        row = np.zeros(nx)
        row[3 * i : 3 * i + 3] = -n
        rows.append(row)
        rhs.append(0.0)
    first = 0
    for c in stance["contacts"]:
        idx = range(first, first + len(c["points"]))
        first += len(c["points"])
        if "max_force" in c:
            for axis in range(3):
                for sign in (1.0, -1.0):
                    row = np.zeros(nx)
                    for i in idx:
                        row[3 * i + axis] = sign
                    rows.append(row)
                    rhs.append(c["max_force"] / np.sqrt(3.0))
        if "max_torque" in c:
            pts = np.array(c["points"])
            centre = np.array(c.get("torque_point", pts.mean(axis=0)))
            for axis in range(3):
                for sign in (1.0, -1.0):
                    row = np.zeros(nx)
                    for i, p in zip(idx, pts):
                        row[3 * i : 3 * i + 3] = sign * skew(p - centre)[axis]
                    rows.append(row)
                    rhs.append(c["max_torque"][axis])
    for b in stance.get("com_bounds", []):
        centre = np.array(b["center"])
        if b["shape"] == "circle":
            for j in range(SIDES):
                a = 2 * np.pi * j / SIDES
                row = np.zeros(nx)
                row[-2:] = [np.cos(a), np.sin(a)]
                rows.append(row)
                rhs.append(b["radius"] * np.cos(np.pi / SIDES) + row[-2:] @ centre)
        else:
            half = np.array(b["half_extents"])
            for axis in range(2):
                for sign in (1.0, -1.0):
                    row = np.zeros(nx)
                    row[3 * k + axis] = sign
                    rows.append(row)
                    rhs.append(half[axis] + sign * centre[axis])
    # Equalities: sum f = m g e_z; sum p x f + m g (-c_y, c_x, 0) = 0.
    eq = np.zeros((6, nx))
    d = np.zeros(6)
    for i, (p, _, _) in enumerate(points):
        eq[0:3, 3 * i : 3 * i + 3] = np.eye(3)
        eq[3:6, 3 * i : 3 * i + 3] = skew(p)
    d[2] = mg
    eq[3, 3 * k + 1] = -mg
    eq[4, 3 * k] = mg
    proj_e = np.zeros((2, nx))
    proj_e[0, 3 * k] = 1.0
    proj_e[1, 3 * k + 1] = 1.0
    return (proj_e, np.zeros(2)), (np.array(rows), np.array(rhs)), (eq, d)


def median_ms(run, repeat: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        out = run()
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times), out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("stances", nargs="*", type=Path)
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--precision", type=float, default=1e-3)
    args = parser.parse_args()
    import pypoman
    import stancekit as sk

    paths = args.stances or sorted((ROOT / "assets" / "stances").glob("*.toml"))
    print(
        f"| stance | stancekit auto (ms) | dual (ms) | clarabel (ms) | "
        f"solves, by Clarabel, in closed form | "
        f"pypoman bretl {SIDES}-sided (ms) | pypoman vertices | x (auto) |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for path in paths:
        stance = sk.Stance.from_file(path)
        times = {}
        for solver in ("auto", "dual", "clarabel"):
            times[solver], poly = median_ms(
                lambda st=stance, s=solver: sk.stability_polygon(st, args.precision, solver=s),
                args.repeat,
            )
            if solver == "auto":
                auto = poly
        lp = polytope(stance.to_dict())
        pypoman_ms, vertices = median_ms(
            lambda lp=lp: pypoman.project_polytope_bretl(*lp), max(1, args.repeat // 2)
        )
        print(
            f"| {stance.name} | {times['auto']:.3g} | {times['dual']:.3g} "
            f"| {times['clarabel']:.3g} | {auto.solves}, {auto.fallbacks}, "
            f"{auto.closed_form_solves} | {pypoman_ms:.3g} "
            f"| {len(vertices)} | {pypoman_ms / times['auto']:.1f} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
