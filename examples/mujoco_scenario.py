"""Runs a shipped scenario in MuJoCo, the controller in stancekit's ScenarioRunner.

    python examples/mujoco_scenario.py assets/scenarios/fig9_lift_right_foot.toml
    python examples/mujoco_scenario.py SCENARIO --loop position --solref 0.005 1

MuJoCo builds the robot from the scenario's URDF (fixed links kept, a free joint on the root,
one motor per joint clamped to the URDF's effort limit) and the scenario's solids. Each control
period the measured state is converted to stancekit's conventions (quaternion x y z w, base
velocities in the base frame, the robot's joint order; ``stancekit.mujoco_plant.StateMap``), the
runner returns the command, and MuJoCo steps ``control_dt / timestep`` times. ``--loop torque``
(default) applies the controller's torques on the measured state; ``--loop position`` runs the
controller on its own reference and adds joint PD servos towards q_des, v_des.

Prints, for the run: each removed contact's measured normal force at kappa = 1 (fraction of m g),
the largest CoM slack (m/s), the smallest CoM margin to the polygon (m), the largest
period-to-period change of a commanded contact force (N), the largest horizontal slip of a
contact while it is held (m) and the controller's median step time.
Needs ``pip install mujoco`` (4.0.0 tested).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from stancekit.mujoco_plant import run_scenario


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("scenario", type=Path)
    parser.add_argument("--loop", choices=("torque", "position"), default="torque")
    parser.add_argument("--timestep", type=float, default=0.001, help="physics step (s)")
    parser.add_argument(
        "--solref", type=float, nargs=2, default=None, help="contact time constant (s), damping"
    )
    parser.add_argument("--impratio", type=float, default=None, help="MuJoCo's impratio")
    parser.add_argument("--elliptic", action="store_true", help="elliptic friction cones")
    args = parser.parse_args()
    options = {}
    if args.impratio is not None:
        options["impratio"] = args.impratio
    if args.elliptic:
        options["cone"] = "elliptic"
    out = run_scenario(args.scenario, args.loop, args.timestep, args.solref, options=options)
    for key, value in out.items():
        if key != "events":
            print(f"{key:>22}: {value}")
    for t, text in out["events"]:
        print(f"  {t:7.3f} s  {text}")


if __name__ == "__main__":
    main()
