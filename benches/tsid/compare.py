#!/usr/bin/env python3
"""One control step of stancekit's controller against TSID's, side by side in one process, on Talos.

    bash scripts/bench_tsid.sh        (sets up the environment, then runs this)

Both controllers get the same problem: Talos (example-robot-data, reduced, 38 dofs) standing with
bent knees, two 6D sole contacts (0.2 m x 0.13 m rectangles, mu 0.7), a CoM task and a posture
task, then the same with a third contact at the right wrist's tool frame. TSID is
`InverseDynamicsFormulationAccForce` with its eiquadprog solver (`SolverHQuadProgFast`), one step
being `computeProblemData` + `solve`; stancekit's is `Controller.step` (dynamics, assembly, QP).
Times are wall-clock per step (min and median of repeated steps at the same state), in µs.
"""

from __future__ import annotations

import argparse
import os
import pathlib
import statistics
import sys
import time

import numpy as np


def find_talos():
    import site

    for base in site.getsitepackages():
        for p in pathlib.Path(base).glob(
            "**/example-robot-data/robots/talos_data/robots/talos_reduced.urdf"
        ):
            return p
    sys.exit("talos_reduced.urdf not found: install example-robot-data")


HX, HY = 0.1, 0.065  # sole half sizes (m)
PALM = 0.03  # hand contact half size (m)
FEET = ["left_sole_link", "right_sole_link"]
HAND = "wrist_right_ft_tool_link"


def standing(robot):
    """Talos with bent knees, soles at z = 0 (stancekit's Robot: Pinocchio's q layout)."""
    q = robot.neutral()
    for side in ("left", "right"):
        for joint, value in [("3", -0.4), ("4", 0.8), ("5", -0.4)]:
            q[robot.q_index(f"leg_{side}_{joint}_joint")] = value
    q[robot.q_index("arm_right_4_joint")] = -1.2
    q[2] -= robot.frame_placement(q, FEET[0])[0][2]
    return q


def times(step, repeats):
    for _ in range(20):
        step()
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        step()
        out.append(time.perf_counter() - t0)
    return min(out) * 1e6, statistics.median(out) * 1e6


def stancekit_step(urdf, q, hand):
    import stancekit as sk

    robot = sk.Robot.from_urdf(urdf)
    rect = [[HX, HY, 0], [-HX, HY, 0], [-HX, -HY, 0], [HX, -HY, 0]]
    palm = [[PALM, PALM, 0], [-PALM, PALM, 0], [-PALM, -PALM, 0], [PALM, -PALM, 0]]
    frames = FEET + ([HAND] if hand else [])
    contacts = [
        {
            "name": f,
            "frame": f,
            "points": palm if f == HAND else rect,
            "normal": [0, 0, 1],
            "friction": 0.7,
        }
        for f in frames
    ]
    ctl = sk.Controller(robot, contacts, weights={"com": 1.0, "posture": 0.1})
    ctl.set_posture(q)
    ctl.set_com_target(robot.com(q) + [0.01, 0.0, 0.0])
    v = np.zeros(robot.nv)
    return lambda: ctl.step(q, v, 0.0)


def tsid_step(urdf, q, hand):
    import pinocchio as pin
    import tsid

    robot = tsid.RobotWrapper(str(urdf), [], pin.JointModelFreeFlyer(), False)
    model = robot.model()
    v = np.zeros(robot.nv)
    form = tsid.InverseDynamicsFormulationAccForce("tsid", robot, False)
    form.computeProblemData(0.0, q, v)
    data = form.data()
    normal = np.array([0.0, 0.0, 1.0])

    def contact(frame, hx, hy):
        pts = np.array([[hx, -hx, -hx, hx], [hy, hy, -hy, -hy], [0.0, 0.0, 0.0, 0.0]])
        c = tsid.Contact6d("contact_" + frame, robot, frame, pts, normal, 0.7, 1.0, 2000.0)
        c.setKp(10.0 * np.ones(6))
        c.setKd(2.0 * np.sqrt(10.0) * np.ones(6))
        c.setReference(robot.framePosition(data, model.getFrameId(frame)))
        form.addRigidContact(c, 1e-5)
        return c

    keep = [contact(f, HX, HY) for f in FEET]
    if hand:
        keep.append(contact(HAND, PALM, PALM))
    com = tsid.TaskComEquality("task-com", robot)
    com.setKp(3.0 * np.ones(3))
    com.setKd(2.0 * np.sqrt(3.0) * np.ones(3))
    form.addMotionTask(com, 1.0, 1, 0.0)
    posture = tsid.TaskJointPosture("task-posture", robot)
    posture.setKp(10.0 * np.ones(robot.nv - 6))
    posture.setKd(2.0 * np.sqrt(10.0) * np.ones(robot.nv - 6))
    form.addMotionTask(posture, 0.1, 1, 0.0)
    com_ref = tsid.TrajectoryEuclidianConstant("com", robot.com(data) + [0.01, 0.0, 0.0])
    com.setReference(com_ref.computeNext())
    post_ref = tsid.TrajectoryEuclidianConstant("posture", q[7:])
    posture.setReference(post_ref.computeNext())
    solver = tsid.SolverHQuadProgFast("eiquadprog")
    solver.resize(form.nVar, form.nEq, form.nIn)

    def step():
        problem = form.computeProblemData(0.0, q, v)
        sol = solver.solve(problem)
        if sol.status != 0:
            raise RuntimeError(f"TSID QP status {sol.status}")
        return form.getAccelerations(sol)

    # TSID's formulation holds its tasks and contacts by C++ reference: keep the Python objects.
    step.keep = [robot, keep, com, posture, com_ref, post_ref]
    return step


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=2000)
    args = ap.parse_args()
    if os.environ.get("OMP_NUM_THREADS") != "1":
        print("note: set OMP_NUM_THREADS=1 (libtsid uses OpenMP; threads slow a solve ~30x)")
    urdf = find_talos()
    import stancekit as sk

    q = standing(sk.Robot.from_urdf(urdf))
    print(f"Talos {urdf.name}, per step (us), {args.repeats} steps at one state")
    head = ("contacts", "stancekit min", "median", "TSID min", "median", "ratio")
    print(" ".join(f"{h:>{w}}" for h, w in zip(head, (9, 14, 8, 9, 8, 6))))
    for hand in (False, True):
        s_min, s_med = times(stancekit_step(urdf, q, hand), args.repeats)
        t_min, t_med = times(tsid_step(urdf, q, hand), args.repeats)
        print(
            f"{2 + hand:>9} {s_min:>14.1f} {s_med:>8.1f} {t_min:>9.1f} {t_med:>8.1f} "
            f"{s_med / t_med:>6.3f}"
        )


if __name__ == "__main__":
    main()
