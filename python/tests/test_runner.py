"""stancekit.ScenarioRunner (a scenario's controller side for any plant) and MuJoCo as a plant:
the state conversion against MuJoCo's own kinematics and dynamics, then Fig. 9 and section VII
under torque control on MuJoCo's soft contacts."""

from __future__ import annotations

import math
import pathlib

import numpy as np
import pytest
import stancekit as sk

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "assets" / "scenarios"
URDF = ROOT / "assets" / "robots" / "stancekit_humanoid.urdf"


def test_runner_runs_the_settling_from_its_initial_posture():
    runner = sk.ScenarioRunner(SCENARIOS / "fig9_lift_right_foot.toml", state="measured")
    robot = runner.robot
    q = runner.initial_configuration()
    assert q.shape == (robot.nq,) and abs(np.linalg.norm(q[3:7]) - 1.0) < 1e-12
    for frame in runner.contact_frames:
        assert abs(robot.frame_placement(q, frame)[0][2]) < 1e-9, frame
    assert runner.contact_links == ["l_foot", "r_foot"]
    cmd = runner.step(
        0.0, q, np.zeros(robot.nv), {"l_foot": [0, 0, 280.0], "r_foot": [0, 0, 290.0]}
    )
    assert cmd.tau.shape == (robot.nv,) and np.all(np.abs(cmd.tau[:6]) < 1e-6)
    assert cmd.q_des.shape == (robot.nq,) and cmd.v_des.shape == (robot.nv,)
    assert cmd.measured == pytest.approx([280.0, 290.0])
    # The commanded forces hold the robot's weight.
    assert sum(cmd.commanded) == pytest.approx(robot.mass * 9.81, rel=0.05)
    assert cmd.fell is None and cmd.phase == 0 and cmd.active == [True, True]


def test_runner_rejects_bad_measurements_with_clear_errors():
    runner = sk.ScenarioRunner(SCENARIOS / "fig9_lift_right_foot.toml")
    q = runner.initial_configuration()
    v = np.zeros(runner.robot.nv)
    with pytest.raises(ValueError, match="q"):
        runner.step(0.0, q[:-1], v)
    with pytest.raises(ValueError, match="no link or joint"):
        runner.step(0.0, q, v, {"nowhere": [0.0, 0.0, 1.0]})
    with pytest.raises(ValueError, match=r"\(3,\)"):
        runner.step(0.0, q, v, {"l_foot": [0.0, 1.0]})
    bad = q.copy()
    bad[9] = math.nan
    with pytest.raises(ValueError, match="not finite"):
        runner.step(0.0, bad, v)
    with pytest.raises(sk.InputError, match="state"):
        sk.ScenarioRunner(SCENARIOS / "fig9_lift_right_foot.toml", state="sideways")


mujoco = pytest.importorskip("mujoco")
from stancekit.mujoco_plant import MujocoRobot, run_scenario  # noqa: E402


def test_state_map_agrees_with_mujocos_kinematics_and_dynamics():
    robot = sk.Robot.from_urdf(URDF)
    plant = MujocoRobot(URDF, robot, np.full(robot.nv, np.inf))
    m, d = plant.model, plant.data
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = np.array(robot.neutral())
        q[:3] = rng.normal(size=3)
        quat = rng.normal(size=4)
        q[3:7] = quat / np.linalg.norm(quat)
        q[7:] = rng.uniform(-0.5, 0.5, size=robot.nq - 7)
        v = rng.normal(size=robot.nv)
        plant.map.to_mujoco(q, v, d.qpos, d.qvel)
        mujoco.mj_forward(m, d)
        q2, v2 = plant.state()
        assert np.abs(q2 - q).max() < 1e-14 and np.abs(v2 - v).max() < 1e-13
        for link in ("l_foot", "r_wrist_p_link", "head", "l_forearm", "pelvis"):
            b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, link)
            t, rot = robot.frame_placement(q, link)
            assert np.abs(t - d.xpos[b]).max() < 1e-12
            assert np.abs(rot - d.xmat[b].reshape(3, 3)).max() < 1e-12
            # MuJoCo's body velocity is [angular; linear at the body's CoM], world frame.
            twist = robot.frame_jacobian(q, link) @ v
            linear = twist[:3] + np.cross(twist[3:], d.xipos[b] - d.xpos[b])
            ours = np.zeros(6)
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, b, ours, 0)
            assert np.abs(ours[:3] - twist[3:]).max() < 1e-12
            assert np.abs(ours[3:] - linear).max() < 1e-12
        full = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, full)
        dofs = plant.map.dof_of
        assert np.abs(full[np.ix_(dofs, dofs)] - robot.mass_matrix(q)[6:, 6:]).max() < 1e-12


# MuJoCo's advice against slip: with pyramidal cones at impratio 1 its soft friction lets a contact
# under a steady tangential load creep (several centimetres over these runs).
ANTI_SLIP = {"impratio": 10.0, "cone": "elliptic"}


def test_fig9_in_mujoco_under_torque_control_at_default_contacts():
    out = run_scenario(SCENARIOS / "fig9_lift_right_foot.toml", "torque", 0.001)
    assert out["failure"] is None, out["failure"]
    # The removal's polygon was computed when its phase started.
    assert [p["phase"] for p in out["polygon_times"]] == [1], out["polygon_times"]
    assert out["polygon_times"][0]["solves"] >= 4 and not out["polygon_times"][0]["measured"]
    assert out["removed_at_kappa_1"]["right_foot"] < 0.05, out
    assert max(out["largest_slip"].values()) < 0.005, out


def test_section7_in_mujoco_under_torque_control():
    # MuJoCo's soft friction lets a contact under a steady tangential load creep (at impratio 1
    # the feet creep several centimetres in 14 s here); elliptic cones with impratio 10, as
    # MuJoCo's documentation advises against slip, hold them. Contact stiffness is the default.
    out = run_scenario(
        SCENARIOS / "section7_three_contacts.toml",
        "torque",
        0.001,
        options=ANTI_SLIP,
    )
    assert out["failure"] is None, out["failure"]
    assert out["removed_at_kappa_1"]["right_foot"] < 0.05, out
    slip = out["largest_slip"]
    assert slip["right_foot"] < 0.005 and slip["left_foot"] < 0.005, out


@pytest.mark.parametrize("options", [{}, ANTI_SLIP], ids=["defaults", "anti-slip"])
def test_section5_in_mujoco_under_torque_control(options):
    # The stairs with the handrail at MuJoCo's pure defaults and with elliptic cones and
    # impratio 10. The scenario regularises the tangential forces (tangential_weight): without
    # it, at impratio 1, the palm creeps 6 cm along the rail and the swing fails.
    out = run_scenario(
        SCENARIOS / "section5_stairs_handrail.toml",
        "torque",
        0.001,
        options=options,
    )
    assert out["failure"] is None, out["failure"]
    assert set(out["removed_at_kappa_1"]) == {"left_foot_0", "right_foot_0"}, out
    assert all(f < 0.05 for f in out["removed_at_kappa_1"].values()), out
    feet = {c: s for c, s in out["largest_slip"].items() if "foot" in c}
    assert max(feet.values()) < 0.005, out
    assert out["largest_slip"]["hand_0"] < 0.02, out
    # The press reaches its objective (30 N) before the hand becomes a contact.
    assert abs(out["pressed"]["hand_0"] - 30.0) < 5.0, out
