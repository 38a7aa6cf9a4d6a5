#!/usr/bin/env python3
"""Every shipped scenario in every loop, side by side: rapier under torque control and under
position control (stancekit.simulate), MuJoCo under torque control at its default contacts and
at a 5 ms contact time constant (stancekit.mujoco_plant.run_scenario, as
examples/mujoco_scenario.py), and at the default contacts with elliptic cones and impratio 10
(MuJoCo's advice against slip). Prints, per run: the removed contacts' measured normal forces at
kappa = 1 (% of m g; * marks a removal with the force law), the largest CoM slack (m/s), the
smallest CoM margin to the polygon (m), the largest period-to-period change of a commanded
normal force (N) and the controller's time per step.

    python3 scripts/loop_report.py [SCENARIO ...]

Needs the wheel and `pip install mujoco`. Timings are wall-clock on this machine.
"""

from __future__ import annotations

import os
import pathlib
import re
import sys
import tempfile

import numpy as np
import stancekit as sk
from stancekit.mujoco_plant import run_scenario

ROOT = pathlib.Path(__file__).resolve().parents[1]


def force_law(path: pathlib.Path) -> set[str]:
    text = path.read_text()
    out = set()
    for block in text.split("[[phases]]")[1:]:
        if re.search(r"force_law\s*=\s*true", block):
            m = re.search(r'contact\s*=\s*"([^"]+)"', block)
            if m:
                out.add(m.group(1))
    return out


def rapier(path: pathlib.Path, control: str) -> dict:
    text = path.read_text()
    if re.search(r"(?m)^control\s*=", text):
        text = re.sub(r"(?m)^control\s*=.*$", f'control = "{control}"', text)
    else:
        text = text.replace("[simulation]\n", f'[simulation]\ncontrol = "{control}"\n', 1)
    fd, tmp = tempfile.mkstemp(suffix=".toml", dir=path.parent)
    with os.fdopen(fd, "w") as f:
        f.write(text)
    try:
        run = sk.simulate(tmp)
    finally:
        os.remove(tmp)
    commanded = np.asarray(run.commanded)
    phase = np.asarray(run.phase)
    periods = max(len(run.t), 1)
    return {
        "failure": run.failure,
        "removed": {r[0]: r[2] for r in run.removals},
        "slack": float(np.max(run.slack)) if len(run.slack) else 0.0,
        "margin": float(np.min(np.asarray(run.depth)[phase > 0])) if np.any(phase > 0) else np.inf,
        "jump": float(np.max(np.abs(np.diff(commanded, axis=0)))) if len(commanded) > 1 else 0.0,
        "step_s": (run.timing[1] + run.timing[2] + run.timing[3]) / periods,
    }


def mujoco(path: pathlib.Path, solref, options=None) -> dict:
    out = run_scenario(path, "torque", 0.001, solref, options=options)
    return {
        "failure": out["failure"],
        "removed": out["removed_at_kappa_1"],
        "slack": out["largest_slack"],
        "margin": out["smallest_margin"],
        "jump": out["largest_force_change"],
        "step_s": out["median_step_s"],
        "fractions": True,
    }


def main() -> None:
    paths = [pathlib.Path(p) for p in sys.argv[1:]] or sorted(
        (ROOT / "assets" / "scenarios").glob("*.toml")
    )
    print(
        "| scenario | loop | removed at kappa = 1 (% m g) | max slack (m/s) | min margin (m) "
        "| max force change (N) | step (us) | end |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for path in paths:
        law = force_law(path)
        mg = sk.ScenarioRunner(path).robot.mass * 9.81
        runs = [
            ("rapier torque", lambda p=path: rapier(p, "torque")),
            ("rapier position", lambda p=path: rapier(p, "position")),
            ("MuJoCo torque, default contacts", lambda p=path: mujoco(p, None)),
            ("MuJoCo torque, 5 ms contacts", lambda p=path: mujoco(p, (0.005, 1.0))),
            (
                "MuJoCo torque, default contacts, elliptic cones, impratio 10",
                lambda p=path: mujoco(p, None, {"impratio": 10.0, "cone": "elliptic"}),
            ),
        ]
        for name, go in runs:
            r = go()
            scale = 100.0 if r.get("fractions") else 100.0 / mg
            removed = ", ".join(
                f"{c}{'*' if c in law else ''} {f * scale:.2f}" for c, f in r["removed"].items()
            )
            end = "complete" if r["failure"] is None else f"stopped: {r['failure']}"
            print(
                f"| {path.stem} | {name} | {removed} | {r['slack']:.4f} | {r['margin']:.4f} "
                f"| {r['jump']:.1f} | {r['step_s'] * 1e6:.0f} | {end} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
