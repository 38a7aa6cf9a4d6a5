"""The controller from Python: static balance on the humanoid's feet, a contact removal with the
kappa force law, errors and GIL release."""

from __future__ import annotations

import numpy as np
import pytest
import stancekit as sk
from conftest import ASSETS

FOOT = [[0.12, 0.07, 0.0], [-0.12, 0.07, 0.0], [-0.12, -0.07, 0.0], [0.12, -0.07, 0.0]]


@pytest.fixture
def setup():
    robot = sk.Robot.from_urdf(ASSETS / "robots" / "stancekit_humanoid.urdf")
    q = robot.neutral()
    names = robot.joint_names
    for side in "lr":
        for joint, value in [("hip_p", -0.25), ("knee_p", 0.5), ("ankle_p", -0.25)]:
            q[7 + names.index(f"{side}_{joint}") - 1] = value
    q[2] -= robot.frame_placement(q, "l_sole")[0][2]
    contacts = [
        {"name": f, "frame": f, "points": FOOT, "normal": [0, 0, 1], "friction": 0.7}
        for f in ("l_sole", "r_sole")
    ]
    corners = []
    for f in ("l_sole", "r_sole"):
        t, r = robot.frame_placement(q, f)
        corners += [(r @ p + t)[:2] for p in np.array(FOOT)]
    return robot, q, contacts, np.array(corners)


def hull(points):
    from scipy.spatial import ConvexHull

    return points[ConvexHull(points).vertices]


def test_static_balance(setup):
    robot, q, contacts, corners = setup
    poly = hull(corners)
    ctl = sk.Controller(robot, contacts)
    ctl.set_posture(q)
    ctl.set_support_polygon(poly)
    cmd = ctl.step(q, np.zeros(robot.nv), 0.0)
    weight = robot.mass * 9.81
    cdd = robot.com_jacobian(q) @ cmd.qdd
    np.testing.assert_allclose(
        cmd.contact_forces.sum(axis=0), robot.mass * (cdd + [0, 0, 9.81]), atol=1e-6 * weight
    )
    assert cmd.point_forces.shape == (8, 3) and cmd.lambda_.shape == (32,)
    tangential = np.linalg.norm(cmd.point_forces[:, :2], axis=1)
    assert (tangential <= 0.7 * cmd.point_forces[:, 2] + 1e-9).all()
    # τ from Pinocchio's conventions: the inverse dynamics minus the contact forces' Jᵀ f.
    tau = robot.rnea(q, np.zeros(robot.nv), cmd.qdd)
    for c, f in zip(("l_sole", "r_sole"), (cmd.point_forces[:4], cmd.point_forces[4:])):
        t, r = robot.frame_placement(q, c)
        j = robot.frame_jacobian(q, c)
        for p, fp in zip(np.array(FOOT), f):
            tau -= j[:3].T @ fp + j[3:].T @ np.cross(r @ p, fp)
    np.testing.assert_allclose(cmd.tau, tau, atol=1e-6 * weight)


def test_a_known_external_force_is_pushed_against(setup):
    # 40 N up on the right palm (N, world frame): momentum balance and tau include it.
    robot, q, contacts, corners = setup
    ctl = sk.Controller(robot, contacts)
    ctl.set_posture(q)
    ctl.set_support_polygon(hull(corners))
    push = np.array([10.0, 0.0, 40.0])
    ctl.set_external_force("r_palm", push)
    cmd = ctl.step(q, np.zeros(robot.nv), 0.0)
    weight = robot.mass * 9.81
    cdd = robot.com_jacobian(q) @ cmd.qdd
    np.testing.assert_allclose(
        cmd.contact_forces.sum(axis=0) + push,
        robot.mass * (cdd + [0, 0, 9.81]),
        atol=1e-6 * weight,
    )
    tau = (
        robot.rnea(q, np.zeros(robot.nv), cmd.qdd) - robot.frame_jacobian(q, "r_palm")[:3].T @ push
    )
    for c, f in zip(("l_sole", "r_sole"), (cmd.point_forces[:4], cmd.point_forces[4:])):
        t, r = robot.frame_placement(q, c)
        j = robot.frame_jacobian(q, c)
        for p, fp in zip(np.array(FOOT), f):
            tau -= j[:3].T @ fp + j[3:].T @ np.cross(r @ p, fp)
    np.testing.assert_allclose(cmd.tau, tau, atol=1e-6 * weight)
    with pytest.raises(ValueError, match="force"):
        ctl.set_external_force("r_palm", [1.0, 2.0])
    ctl.set_external_force("r_palm", None)


def test_removal_with_the_kappa_law(setup):
    robot, q, contacts, corners = setup
    p_s, p_d = hull(corners), hull(corners[4:])
    ctl = sk.Controller(robot, contacts)
    ctl.set_posture(q)
    ctl.set_polygon(sk.Morph(p_s, p_d), sk.KappaProfile.trapezoidal(1.5), 0.0, removing="l_sole")
    ctl.set_force_limit("l_sole", "kappa")
    ctl.set_com_target([*p_d.mean(axis=0), 0.7])
    v = np.zeros(robot.nv)
    weight = robot.mass * 9.81
    t = 0.0
    while t < 1.8:
        cmd = ctl.step(q, v, t)
        assert cmd.contact_forces[0, 2] <= weight * (1 - cmd.kappa[0]) + 1e-6 * weight
        q, v, t = cmd.q_des, cmd.v_des, t + 0.005
    assert ctl.contacts == [("l_sole", False), ("r_sole", True)]


def test_errors(setup):
    robot, q, contacts, _ = setup
    with pytest.raises(sk.InputError, match="no_such_frame"):
        sk.Controller(robot, [dict(contacts[0], frame="no_such_frame")])
    with pytest.raises(sk.InputError, match="missing"):
        sk.Controller(robot, [{"name": "x"}])
    with pytest.raises(ValueError, match=r"points"):
        sk.Controller(robot, [dict(contacts[0], points=[[0, 0]])])
    ctl = sk.Controller(robot, contacts)
    with pytest.raises(ValueError, match=r"^v: "):
        ctl.step(q, np.zeros(3), 0.0)
    with pytest.raises(ValueError, match="limit"):
        ctl.set_force_limit("l_sole", "much")


def test_collision_and_frame_task(setup):
    robot, q, contacts, corners = setup
    poly = hull(corners)
    ctl = sk.Controller(robot, contacts)
    ctl.set_posture(q)
    ctl.set_polygon(sk.Morph(poly, poly))
    t, r = robot.frame_placement(q, "r_palm")
    face = t[0] + 0.04 + 0.08
    damper = ctl.add_collision(
        "r_palm",
        {"ball": 0.04},
        {"box": [0.1, 0.3, 0.3], "translation": [face + 0.1, t[1], t[2]]},
        d_i=0.06,
        d_s=0.02,
    )
    task = ctl.set_frame_target("r_palm", [face + 0.1, t[1], t[2]], r)
    np.testing.assert_allclose(ctl.frame_target(task), [face + 0.1, t[1], t[2]])
    v = np.zeros(robot.nv)
    closest = np.inf
    for i in range(400):
        cmd = ctl.step(q, v, 0.005 * i)
        closest = min(closest, cmd.collision_distances[0])
        q, v = cmd.q_des, cmd.v_des
    assert 0.019 <= closest < 0.03
    assert (damper, 'collision damper (frame "r_palm")') in ctl.constraints
    with pytest.raises(sk.InputError, match="ball"):
        ctl.add_collision("r_palm", {"sphere": 1.0}, {"box": [1, 1, 1], "translation": [0, 0, 0]})


def test_tasks_are_objects_with_their_own_weights(setup):
    robot, q, contacts, corners = setup
    # A joint's entries by name: q and v differ by the base quaternion's extra entry.
    assert robot.q_index("l_knee_p") == robot.v_index("l_knee_p") + 1
    with pytest.raises(sk.InputError, match="no joint"):
        robot.q_index("nope")
    ctl = sk.Controller(robot, contacts, weights={"com": 100.0})
    assert ctl.task_weight(ctl.com_task) == 100.0
    with pytest.raises(sk.InputError, match="unknown key"):
        sk.Controller(robot, contacts, weights={"cmo": 1.0})
    ctl.set_posture(q)
    c = robot.com(q)
    ctl.set_com_target(c + [0.03, 0.0, -0.02])
    v = np.zeros(robot.nv)

    def residual():
        cmd = ctl.step(q, v, 0.0)
        j = robot.com_jacobian(q)
        want = 3.0 * (np.asarray(ctl_target) - c)
        return np.linalg.norm(j @ cmd.qdd + robot.com_drift(q, v) - want)

    ctl_target = c + [0.03, 0.0, -0.02]
    heavy = residual()
    ctl.set_task_weight(ctl.com_task, 0.1)
    light = residual()
    assert heavy < light
    # A frame task added with its own weight and gains, read back by id, then removed.
    t, r = robot.frame_placement(q, "r_palm")
    hand = ctl.add_frame_task("r_palm", 20.0, 30.0, t + [0.05, 0, 0], r, axes=[1, 1, 1, 0, 0, 0])
    assert (hand, "frame r_palm") in ctl.tasks
    ctl.set_task_gains(hand, [30.0] * 6, kd=[5.0] * 6)
    np.testing.assert_allclose(ctl.frame_target(hand), t + [0.05, 0, 0])
    cmd = ctl.step(q, v, 0.0)
    assert set(cmd.timing) == {"dynamics", "assembly", "qp"} and cmd.events == []
    ctl.remove_task(hand)
    with pytest.raises(sk.InputError, match="no task"):
        ctl.remove_task(hand)
    # Posture per-dof weights and a force regularisation task; the QP as arrays.
    ctl.add_posture_task(1.0, 10.0, weights=np.ones(robot.nv), reference=q)
    ctl.add_contact_force_task("l_sole", 1.0, [0.0, 0.0, 0.5 * robot.mass * 9.81])
    ctl.add_angular_momentum_task(1.0, 5.0)
    ctl.add_cop_task("r_sole", 1.0, [0.0, 0.0])
    ctl.set_contact_gains("l_sole", kp=0.0, kd=20.0)
    ctl.set_min_normal_force("r_sole", 10.0)
    ctl.step(q, v, 0.0)
    qp = ctl.last_qp()
    n = qp["g"].shape[0]
    assert qp["h"].shape == (n, n) and qp["a_eq"].shape[1] == n
    assert n == robot.nv + 8 * 4 + 1
    names = [name for _, name in ctl.constraints]
    assert names[:2] == ["non-sliding contacts", "floating-base dynamics"]
    assert [n for _, n in ctl.tasks][-4:] == [
        "posture",
        "contact force 0",
        "angular momentum",
        "cop 1",
    ]


def test_measured_forces_go_to_their_task(setup):
    robot, q, contacts, corners = setup
    ctl = sk.Controller(robot, contacts)
    ctl.set_posture(q)
    t, r = robot.frame_placement(q, "r_palm")
    task = ctl.set_frame_target("r_palm", t, r)
    ctl.set_force_task(task, [-10.0, 0.0, 0.0], kp=1e-4)
    ctl.step(q, np.zeros(robot.nv), 0.0, {task: [-20.0, 0.0, 0.0]})
    # Pushed harder than the objective: the target yields by kp (f - f*) = -1 mm along x.
    np.testing.assert_allclose(ctl.frame_target(task), t + [-1e-3, 0, 0], atol=1e-12)
    with pytest.raises(ValueError, match="TaskId"):
        ctl.step(q, np.zeros(robot.nv), 0.0, {0: [1.0, 0.0, 0.0]})


def test_fig9_controller_from_its_scenario_file():
    """The Fig. 9 controller built from Python with the scenario file's own settings and weights
    (the scenario crate does the same from the same file), run through its removal phase."""
    import tomllib

    path = ASSETS / "scenarios" / "fig9_lift_right_foot.toml"
    sc = tomllib.loads(path.read_text())
    robot = sk.Robot.from_urdf(path.parent / sc["robot"])
    q = robot.neutral()
    q[:3] = sc["initial"]["base"]
    for joint, value in sc["initial"]["posture"].items():
        q[robot.q_index(joint)] = value
    q[2] -= robot.frame_placement(q, "l_sole")[0][2]
    contacts = []
    for c in sc["contacts"]:
        hx, hy = c["size"][0] / 2, c["size"][1] / 2
        points = [[hx, hy, 0], [-hx, hy, 0], [-hx, -hy, 0], [hx, -hy, 0]]
        contacts.append(
            {
                "name": c["name"],
                "frame": c["frame"],
                "points": points,
                "normal": [0, 0, 1],
                "friction": c["friction"],
            }
        )
    ctrl = sc["controller"]
    ctl = sk.Controller(
        robot,
        contacts,
        dt=sc["simulation"]["control_dt"],
        com_stiffness=ctrl["com_stiffness"],
        weights={"com": ctrl["com_weight"]},
    )
    assert ctl.task_weight(ctl.com_task) == ctrl["com_weight"] == 100.0
    ctl.set_posture(q)
    corners = {}
    for c in contacts:
        t, r = robot.frame_placement(q, c["frame"])
        corners[c["name"]] = np.array([(r @ p + t)[:2] for p in np.array(c["points"])])
    both = hull(np.vstack(list(corners.values())))
    left = hull(corners["left_foot"])
    phase = sc["phases"][0]
    assert phase["action"] == "remove" and phase["force_law"]
    ctl.set_polygon(
        sk.Morph(both, left), sk.KappaProfile.linear(phase["duration"]), 0.0, phase["contact"]
    )
    ctl.set_force_limit(phase["contact"], "kappa")
    ctl.set_com_target([*left.mean(axis=0), robot.com(q)[2]])
    v = np.zeros(robot.nv)
    weight = robot.mass * 9.81
    events = []
    dt = sc["simulation"]["control_dt"]
    for i in range(int((phase["duration"] + 0.3) / dt)):
        cmd = ctl.step(q, v, i * dt)
        assert cmd.contact_forces[1, 2] <= weight * (1 - cmd.kappa[0]) + 1e-6 * weight
        events += [(i, e) for e in cmd.events]
        q, v = cmd.q_des, cmd.v_des
    assert [e for _, e in events] == [("contact_removed", "right_foot")]
    assert events[0][0] * dt >= phase["duration"] - 1e-9
