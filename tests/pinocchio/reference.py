#!/usr/bin/env python3
"""Writes Pinocchio reference values for crates/rbd's comparison test.

    python tests/pinocchio/reference.py OUT_DIR [--samples N]

For each robot (the project's humanoid, and Talos from the `example-robot-data` package when it is
installed) it writes OUT_DIR/<robot>.json: the URDF path, the joint layout by name, and at N random
configurations (fixed seed) q, v, a with Pinocchio's mass, CoM, CoM Jacobian and drift, mass
matrix, nonlinear effects, gravity, RNEA torques, the centroidal momentum matrix and (floating
base) drift, and for a few frames the placement, the LOCAL_WORLD_ALIGNED Jacobian and the classical
acceleration at a = 0. Needs `pin` (and optionally `example-robot-data`) from PyPI.
"""

import argparse
import json
import pathlib
import site
import sys

import numpy as np
import pinocchio as pin

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "support"))
from pinocchio_state import random_state  # noqa: E402


def find_robot(relative):
    """A URDF of the example-robot-data package, by its path inside the package's robots folder."""
    for base in site.getsitepackages() + [site.getusersitepackages()]:
        for path in pathlib.Path(base).glob(f"**/example-robot-data/robots/{relative}"):
            return path
    return None


def reference(name, urdf, frames, samples, rng, floating=True):
    model = (
        pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer())
        if floating
        else pin.buildModelFromUrdf(str(urdf))
    )
    data = model.createData()
    joints = [
        {
            "name": model.names[j],
            "idx_q": model.joints[j].idx_q,
            "idx_v": model.joints[j].idx_v,
            "nq": model.joints[j].nq,
            "nv": model.joints[j].nv,
        }
        for j in range(1, model.njoints)
    ]
    out = {
        "robot": name,
        "urdf": str(urdf),
        "floating_base": floating,
        "pinocchio": pin.__version__,
        "mass": pin.computeTotalMass(model),
        "joints": joints,
        "frames": frames,
        "samples": [],
    }
    for _ in range(samples):
        q, v, a = random_state(model, rng)
        s = {"q": q.tolist(), "v": v.tolist(), "a": a.tolist()}
        s["com"] = pin.centerOfMass(model, data, q).tolist()
        s["com_jacobian"] = pin.jacobianCenterOfMass(model, data, q).tolist()
        pin.centerOfMass(model, data, q, v, np.zeros(model.nv))
        s["com_drift"] = data.acom[0].tolist()
        mm = pin.crba(model, data, q)
        s["mass_matrix"] = (np.triu(mm) + np.triu(mm, 1).T).tolist()
        s["nonlinear_effects"] = pin.nonLinearEffects(model, data, q, v).tolist()
        s["gravity"] = pin.computeGeneralizedGravity(model, data, q).tolist()
        s["rnea"] = pin.rnea(model, data, q, v, a).tolist()
        s["centroidal_map"] = np.array(pin.ccrba(model, data, q, v)).tolist()
        if floating:
            pin.computeCentroidalMomentumTimeVariation(model, data, q, v, np.zeros(model.nv))
            s["centroidal_drift"] = np.concatenate([data.dhg.linear, data.dhg.angular]).tolist()
        s["frames"] = {}
        for f in frames:
            fid = model.getFrameId(f)
            pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
            pin.updateFramePlacements(model, data)
            placement = data.oMf[fid]
            drift = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
            jac = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
            s["frames"][f] = {
                "translation": placement.translation.tolist(),
                "rotation": placement.rotation.tolist(),
                "jacobian": jac.tolist(),
                "drift": np.concatenate([drift.linear, drift.angular]).tolist(),
            }
        out["samples"].append(s)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out", type=pathlib.Path)
    ap.add_argument("--samples", type=int, default=25)
    ap.add_argument("--no-talos", action="store_true", help="only the project's humanoid")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(20161115)
    robots = [
        (
            "stancekit_humanoid",
            ROOT / "assets/robots/stancekit_humanoid.urdf",
            ["l_sole", "r_sole", "l_gripper_frame", "r_palm", "head"],
            True,
        )
    ]
    if not args.no_talos:
        # Real robots: Talos (floating base), and two fixed-base arms (UR5; Panda, whose fingers
        # are prismatic).
        for name, rel, frames, floating in [
            (
                "talos_reduced",
                "talos_data/robots/talos_reduced.urdf",
                ["left_sole_link", "right_sole_link", "gripper_left_base_link", "head_2_link"],
                True,
            ),
            ("ur5", "ur_description/urdf/ur5_robot.urdf", ["tool0", "wrist_2_link"], False),
            (
                "panda",
                "panda_description/urdf/panda.urdf",
                ["panda_hand", "panda_leftfinger"],
                False,
            ),
        ]:
            path = find_robot(rel)
            if path is None:
                sys.exit(
                    f"example-robot-data is not installed ({rel} not found):"
                    " pip install example-robot-data, or pass --no-talos"
                )
            robots.append((name, path, frames, floating))
    for name, urdf, frames, floating in robots:
        data = reference(name, urdf, frames, args.samples, rng, floating)
        if name == "stancekit_humanoid":
            data["urdf"] = "assets/robots/stancekit_humanoid.urdf"
        path = args.out / f"{name}.json"
        tmp = path.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(data))
        tmp.replace(path)
        print(f"wrote {path}: {len(data['samples'])} configurations, {len(data['joints'])} joints")


if __name__ == "__main__":
    main()
