"""Runs a shipped scenario in closed loop and plots the contact forces and kappa (the paper's
Fig. 10) with matplotlib, from the arrays `stancekit.simulate` returns.

    python examples/simulate_scenario.py [SCENARIO] [--output DIR]

Writes DIR/<name>.mcap (the run's log, for Foxglove or the mcap reader) and DIR/<name>_forces.png.
Forces in N (normal to each contact), time in s.
"""

from __future__ import annotations

import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import stancekit as sk  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "scenario",
        nargs="?",
        type=pathlib.Path,
        default=ROOT / "assets/scenarios/fig9_lift_right_foot.toml",
    )
    ap.add_argument("--output", type=pathlib.Path, default=pathlib.Path("."))
    args = ap.parse_args()
    args.output.mkdir(parents=True, exist_ok=True)

    run = sk.simulate(args.scenario, args.output / f"{args.scenario.stem}.mcap")
    if run.failure:
        print(f"{run.name}: stopped early: {run.failure}")
    fig, (top, bottom) = plt.subplots(
        2, 1, sharex=True, figsize=(9, 6), gridspec_kw={"height_ratios": [3, 1]}
    )
    for i, name in enumerate(run.contacts):
        line = top.plot(run.t, run.measured[:, i].clip(min=0), label=f"{name} (simulated)")[0]
        top.plot(
            run.t,
            run.commanded[:, i].clip(min=0),
            color=line.get_color(),
            alpha=0.4,
            lw=1,
            label=f"{name} (controller)",
        )
    top.set_ylabel("normal force (N)")
    top.legend(fontsize="small")
    bottom.plot(run.t, run.kappa, color="k")
    bottom.set_ylabel("kappa")
    bottom.set_xlabel("time (s)")
    fig.suptitle(f"{run.name}: {run.real_time_factor:.1f}x real time")
    out = args.output / f"{args.scenario.stem}_forces.png"
    fig.savefig(out, dpi=120)
    for contact, t, measured, commanded, _ in run.removals:
        print(
            f"{contact}: {measured:.1f} N measured, {commanded:.1f} N commanded"
            f" at kappa = 1 (t = {t:.2f} s)"
        )
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
