"""Plots the stability polygon of a shipped stance and the morph that removes one of its contacts.

    python examples/plot_polygon_and_morph.py [STANCE] [--contact NAME] [--output DIR]

Writes DIR/polygon.png (inner and outer polygons, support points, contact points projected) and
DIR/morph.png (the polygon at kappa = 0, 0.25, ..., 1 while the contact is removed, with the
inward normals of the polygon at kappa = 0.5). Coordinates in metres, world xy.
"""

from __future__ import annotations

import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import stancekit as sk  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]


def closed(v: np.ndarray) -> np.ndarray:
    return np.vstack([v, v[:1]])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "stance", nargs="?", type=pathlib.Path, default=ROOT / "assets/stances/stairs_handrail.toml"
    )
    ap.add_argument("--contact", help="contact to remove (default: the last one)")
    ap.add_argument("--output", type=pathlib.Path, default=pathlib.Path("."))
    args = ap.parse_args()
    args.output.mkdir(parents=True, exist_ok=True)

    stance = sk.Stance.from_file(args.stance)
    contact = args.contact or stance.contact_names[-1]
    polygon = sk.stability_polygon(stance)
    without = sk.stability_polygon(stance.without_contact(contact))
    morph = sk.Morph(polygon.vertices, without.vertices)

    fig, ax = plt.subplots(figsize=(6, 6))
    for c in stance.to_dict()["contacts"]:
        pts = np.asarray(c["points"])
        ax.scatter(pts[:, 0], pts[:, 1], s=12, label=f"{c['name']} points")
    ax.plot(
        *closed(polygon.outer_vertices).T,
        "--",
        color="grey",
        label=f"outer ({polygon.outer_area:.3f} m²)",
    )
    ax.fill(
        *polygon.vertices.T, alpha=0.3, color="tab:blue", label=f"inner ({polygon.area:.3f} m²)"
    )
    ax.plot(*polygon.support_points.T, ".", color="tab:blue", markersize=3)
    ax.set(
        title=f"{stance.name}: {polygon.solves} SOCPs",
        xlabel="x (m)",
        ylabel="y (m)",
        aspect="equal",
    )
    ax.legend(fontsize=7)
    fig.savefig(args.output / "polygon.png", dpi=120, bbox_inches="tight")

    fig, ax = plt.subplots(figsize=(6, 6))
    for kappa, color in zip(np.linspace(0.0, 1.0, 5), plt.cm.viridis(np.linspace(0, 1, 5))):
        ax.plot(*closed(morph.at(kappa)).T, color=color, label=f"κ = {kappa:.2f}")
    edges = morph.edges(0.5, kappa_dot=1.0)
    mid = 0.5 * (edges.start + edges.end)
    ax.quiver(*mid.T, *edges.unit_normal.T, angles="xy", scale=25, width=0.003, color="tab:red")
    ax.plot(*morph.start_points.T, ".", markersize=3, color="black")
    ax.set(
        title=f"removing {contact}: {len(morph)} correspondences, cost {morph.cost:.2f} m",
        xlabel="x (m)",
        ylabel="y (m)",
        aspect="equal",
    )
    ax.legend(fontsize=7)
    fig.savefig(args.output / "morph.png", dpi=120, bbox_inches="tight")
    print(f"wrote {args.output / 'polygon.png'} and {args.output / 'morph.png'}")


if __name__ == "__main__":
    main()
