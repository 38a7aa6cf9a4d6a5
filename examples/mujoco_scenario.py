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
import time
from pathlib import Path

import numpy as np
import stancekit
from stancekit.mujoco_plant import MujocoRobot


def run(scenario, loop="torque", timestep=0.001, solref=None, kp=3000.0, kd=30.0, options=None):
    """Runs `scenario` in MuJoCo; returns a dict of the run's figures (see the module doc).

    `options` sets MuJoCo's global options by name (``{"impratio": 10.0, "cone": "elliptic"}``);
    `kp` and `kd` are the joint servos' gains of the position loop (N m/rad, N m s/rad).
    """
    state = "measured" if loop == "torque" else "reference"
    runner = stancekit.ScenarioRunner(scenario, state=state)
    robot = runner.robot
    plant = MujocoRobot(
        runner.urdf,
        robot,
        runner.effort_limits(),
        environment=runner.environment,
        timestep=timestep,
        solref=solref,
        ground=not runner.environment,
        no_collision=runner.no_collision,
    )
    for name, value in (options or {}).items():
        if name == "cone":
            value = {"pyramidal": 0, "elliptic": 1}[value]
        setattr(plant.model.opt, name, value)
    q0 = runner.initial_configuration()
    plant.reset(q0)
    dt = runner.control_dt
    substeps = max(1, round(dt / timestep))
    weight = robot.mass * 9.81
    frames = runner.contact_frames
    held_at: dict[int, np.ndarray] = {}
    slip = np.zeros(len(frames))
    previous = None
    jump, slack, margin = 0.0, 0.0, np.inf
    kappa_one: dict[str, float] = {}
    step_times = []
    failure = None
    periods = round(runner.duration / dt)
    for k in range(periods + 1):
        t = k * dt
        q, v = plant.state()
        started = time.perf_counter()
        try:
            cmd = runner.step(t, q, v, plant.link_forces())
        except stancekit.StancekitError as e:
            failure = str(e)
            break
        step_times.append(time.perf_counter() - started)
        slack = max(slack, cmd.slack)
        if cmd.phase > 0:
            margin = min(margin, cmd.depth)
        commanded = np.array(cmd.commanded)
        if previous is not None:
            jump = max(jump, float(np.max(np.abs(commanded - previous))))
        previous = commanded
        for i, active in enumerate(cmd.active):
            position = robot.frame_placement(q, frames[i])[0]
            if active:
                start = held_at.setdefault(i, position)
                slip[i] = max(slip[i], float(np.linalg.norm((position - start)[:2])))
            else:
                held_at.pop(i, None)
        if cmd.fell:
            failure = cmd.fell
            break
        tau = np.array(cmd.tau)
        if loop == "position":
            qd, vd = np.array(cmd.q_des), np.array(cmd.v_des)
            tau[6:] += kp * (qd[7:] - q[7:]) + kd * (vd[6:] - v[6:])
        plant.apply(tau)
        plant.step(substeps)
    for r in runner.removals:
        kappa_one[r["contact"]] = r["measured"] / weight
    return {
        "scenario": Path(scenario).stem,
        "loop": loop,
        "solref": solref,
        "failure": failure,
        "t_end": t,
        "removed_at_kappa_1": kappa_one,
        "largest_slack": slack,
        "smallest_margin": margin,
        "largest_force_change": jump,
        "largest_slip": {runner.contacts[i]: float(x) for i, x in enumerate(slip)},
        "median_step_s": float(np.median(step_times)) if step_times else float("nan"),
        "events": runner.events,
    }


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
    out = run(args.scenario, args.loop, args.timestep, args.solref, options=options)
    for key, value in out.items():
        if key != "events":
            print(f"{key:>22}: {value}")
    for t, text in out["events"]:
        print(f"  {t:7.3f} s  {text}")


if __name__ == "__main__":
    main()
