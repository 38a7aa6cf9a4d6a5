"""A stancekit robot in MuJoCo, and the state converted between the two conventions.

MuJoCo (``pip install mujoco``, an optional dependency) reads the URDF itself; this module keeps
every link (``fusestatic="false"``, so MuJoCo's bodies are the URDF's links by name), adds a free
joint on the root link, a ground plane at z = 0 and one motor per actuated joint with its torque
clamped to the URDF's effort limit. The robot collides with the world, not with itself (as in
stancekit's own simulation).

Conventions
-----------
stancekit (Pinocchio's): ``q`` = [base position (m, world), base quaternion x y z w, joint
positions], ``v`` = [base linear velocity, base angular velocity, both in the base frame, joint
velocities], joints in ``Robot.joint_names`` order.

MuJoCo: ``qpos`` = [base position, base quaternion w x y z, joints in MuJoCo's order],
``qvel`` = [base linear velocity in the world frame, base angular velocity in the base frame,
joints]. :class:`StateMap` converts one into the other.
"""

from __future__ import annotations

import re
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import stancekit as sk


def _rotation_xyzw(quat: np.ndarray) -> np.ndarray:
    """Rotation matrix of a unit quaternion (x, y, z, w)."""
    x, y, z, w = quat / np.linalg.norm(quat)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _quat_wxyz_of_rpy(rpy) -> np.ndarray:
    """Quaternion (w, x, y, z) of roll, pitch, yaw (R = Rz(yaw) Ry(pitch) Rx(roll))."""
    r, p, y = (0.5 * a for a in rpy)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array(
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ]
    )


def _actuated(robot) -> list[str]:
    """The robot's joints past its floating base (the base is MuJoCo's free joint)."""
    return [name for name in robot.joint_names if robot.v_index(name) >= 6]


@dataclass
class StateMap:
    """Index maps between a stancekit ``Robot`` and a MuJoCo model of the same URDF.

    Built by :meth:`from_models`; ``qpos_of[i]`` is the MuJoCo ``qpos`` slot of stancekit's
    ``q[7 + i]``, ``dof_of[i]`` the ``qvel`` slot of ``v[6 + i]``, ``base_qpos`` and
    ``base_dof`` the first slots of the free joint.
    """

    qpos_of: np.ndarray
    dof_of: np.ndarray
    base_qpos: int
    base_dof: int
    nq: int
    nv: int

    @classmethod
    def from_models(cls, robot, model) -> StateMap:
        """Maps by joint name; the robot must have a floating base, MuJoCo's a free joint."""
        import mujoco

        free = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE]
        if len(free) != 1:
            raise ValueError(f"the MuJoCo model has {len(free)} free joints, expected 1")
        names = _actuated(robot)
        qpos_of = np.empty(robot.nq - 7, dtype=int)
        dof_of = np.empty(robot.nv - 6, dtype=int)
        for name in names:
            j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            if j < 0:
                raise ValueError(f"joint {name!r} of the robot is not in the MuJoCo model")
            qpos_of[robot.q_index(name) - 7] = model.jnt_qposadr[j]
            dof_of[robot.v_index(name) - 6] = model.jnt_dofadr[j]
        return cls(
            qpos_of,
            dof_of,
            int(model.jnt_qposadr[free[0]]),
            int(model.jnt_dofadr[free[0]]),
            robot.nq,
            robot.nv,
        )

    def to_stancekit(self, qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q, v) in stancekit's conventions from MuJoCo's ``qpos`` and ``qvel``."""
        b, d = self.base_qpos, self.base_dof
        q = np.empty(self.nq)
        q[:3] = qpos[b : b + 3]
        w, x, y, z = qpos[b + 3 : b + 7]
        q[3:7] = (x, y, z, w)
        q[7:] = qpos[self.qpos_of]
        v = np.empty(self.nv)
        rot = _rotation_xyzw(q[3:7])
        v[:3] = rot.T @ qvel[d : d + 3]
        v[3:6] = qvel[d + 3 : d + 6]
        v[6:] = qvel[self.dof_of]
        return q, v

    def to_mujoco(
        self, q: np.ndarray, v: np.ndarray | None, qpos: np.ndarray, qvel: np.ndarray
    ) -> None:
        """Writes stancekit's (q, v) into MuJoCo's ``qpos`` and ``qvel`` (in place)."""
        q = np.asarray(q, dtype=float)
        b, d = self.base_qpos, self.base_dof
        qpos[b : b + 3] = q[:3]
        x, y, z, w = q[3:7] / np.linalg.norm(q[3:7])
        qpos[b + 3 : b + 7] = (w, x, y, z)
        qpos[self.qpos_of] = q[7:]
        if v is not None:
            v = np.asarray(v, dtype=float)
            qvel[d : d + 3] = _rotation_xyzw(q[3:7]) @ v[:3]
            qvel[d + 3 : d + 6] = v[3:6]
            qvel[self.dof_of] = v[6:]


class MujocoRobot:
    """A URDF robot on a ground plane in MuJoCo, torque-controlled through motors.

    Parameters
    ----------
    urdf : str or os.PathLike
        The robot's URDF (primitive collision shapes; meshes need their files beside it).
    robot : stancekit.Robot
        The same URDF loaded by stancekit (floating base), for the joint names and limits.
    effort_limits : array_like, shape (nv,)
        Motor limits (N m or N); the base's entries are ignored (``inf`` for none).
    environment : list of dict, optional
        Fixed solids as ``ScenarioRunner.environment`` gives them.
    timestep : float, default 0.001
        Physics step (s).
    solref : tuple of float, optional
        Contact (time constant s, damping ratio) for every geom; MuJoCo's default (0.02, 1)
        when None.
    friction : float, default 1.0
        Sliding friction of the ground plane.
    ground : bool, default True
        Adds a ground plane at z = 0 (leave it out when ``environment`` has its own floor).
    no_collision : list of str, optional
        Links whose collision shapes are off (``ScenarioRunner.no_collision``).
    """

    def __init__(
        self,
        urdf,
        robot,
        effort_limits,
        environment=(),
        timestep: float = 0.001,
        solref=None,
        friction: float = 1.0,
        ground: bool = True,
        no_collision=(),
    ):
        import mujoco

        text = open(urdf, encoding="utf-8").read()
        text = re.sub(
            r"(<robot[^>]*>)",
            r'\1<mujoco><compiler fusestatic="false" discardvisual="true"/></mujoco>',
            text,
            count=1,
        )
        spec = mujoco.MjSpec.from_string(text)
        spec.option.timestep = timestep
        root = spec.worldbody.first_body()
        root.add_freejoint()
        # The robot collides with the world only, as in stancekit's own simulation: robot geoms
        # are type 2 and see type 1, the world's are type 1 and see type 2.
        off = set(no_collision)
        for body in spec.bodies:
            for g in body.geoms:
                g.contype, g.conaffinity = (0, 0) if body.name in off else (2, 1)
        if ground:
            plane = spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[20, 20, 0.1])
            plane.friction = [friction, 0.005, 0.0001]
            plane.contype, plane.conaffinity = 1, 2
        for solid in environment:
            shape = solid["shape"]
            if shape == "box":
                kind, size = mujoco.mjtGeom.mjGEOM_BOX, [s / 2 for s in solid["size"]]
            elif shape == "cylinder":
                kind, size = mujoco.mjtGeom.mjGEOM_CYLINDER, [solid["radius"], solid["length"] / 2]
            else:
                kind, size = mujoco.mjtGeom.mjGEOM_SPHERE, [solid["radius"]]
            g = spec.worldbody.add_geom(type=kind, size=size + [0.0] * (3 - len(size)))
            g.pos = solid["position"]
            g.quat = _quat_wxyz_of_rpy(solid["rpy"])
            g.friction = [solid["friction"], 0.005, 0.0001]
            g.contype, g.conaffinity = 1, 2
        limits = np.asarray(effort_limits, dtype=float)
        for name in _actuated(robot):
            limit = limits[robot.v_index(name)]
            act = spec.add_actuator(name=name, target=name)
            act.trntype = mujoco.mjtTrn.mjTRN_JOINT
            act.gear = [1, 0, 0, 0, 0, 0]
            if np.isfinite(limit):
                act.ctrllimited = True
                act.ctrlrange = [-limit, limit]
        for g in spec.geoms:
            if solref is not None:
                g.solref = list(solref)
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self.map = StateMap.from_models(robot, self.model)
        self._mujoco = mujoco
        self._actuator_of = np.array(
            [
                mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
                for name in _actuated(robot)
            ]
        )
        self._joint_slot = np.array([robot.v_index(name) for name in _actuated(robot)])
        self._robot_bodies = set(range(1, self.model.nbody))
        self._force = np.zeros(6)

    def reset(self, q) -> None:
        """Places the robot at configuration ``q`` (stancekit's), at rest."""
        self._mujoco.mj_resetData(self.model, self.data)
        self.map.to_mujoco(q, np.zeros(self.map.nv), self.data.qpos, self.data.qvel)
        self._mujoco.mj_forward(self.model, self.data)

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """(q, v) in stancekit's conventions."""
        return self.map.to_stancekit(self.data.qpos, self.data.qvel)

    def apply(self, tau) -> None:
        """Sets the motors to ``tau`` (stancekit's v layout; the base's six are ignored)."""
        tau = np.asarray(tau, dtype=float)
        self.data.ctrl[self._actuator_of] = tau[self._joint_slot]

    def step(self, n: int = 1) -> None:
        """Advances ``n`` physics steps."""
        self._mujoco.mj_step(self.model, self.data, nstep=n)

    def link_forces(self) -> dict[str, np.ndarray]:
        """Total contact force on each robot link touching the world (N, world frame)."""
        m, d = self.model, self.data
        out: dict[str, np.ndarray] = {}
        for i in range(d.ncon):
            c = d.contact[i]
            b1, b2 = m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2]
            r1, r2 = b1 in self._robot_bodies, b2 in self._robot_bodies
            if r1 == r2:
                continue
            self._mujoco.mj_contactForce(m, d, i, self._force)
            # The contact frame's rows are its normal (from geom1 to geom2) and two tangents;
            # the force is the one geom1 exerts on geom2.
            f = c.frame.reshape(3, 3).T @ self._force[:3]
            body, sign = (b2, 1.0) if r2 else (b1, -1.0)
            name = m.body(body).name
            out[name] = out.get(name, np.zeros(3)) + sign * f
        return out


def run_scenario(
    scenario, loop="torque", timestep=0.001, solref=None, kp=3000.0, kd=30.0, options=None
):
    """Runs a scenario file in MuJoCo under stancekit's ScenarioRunner; returns its figures.

    ``loop`` "torque" applies the controller's torques on the measured state; "position" runs
    the controller on its own reference with joint PD servos (gains `kp`, `kd`, N m/rad and
    N m s/rad) towards q_des, v_des plus the torques. `timestep` is MuJoCo's (s), `solref` the
    contacts' (time constant s, damping ratio) or None for MuJoCo's default.

    Returns a dict: ``failure`` (None or why it stopped), ``t_end`` (s),
    ``removed_at_kappa_1`` (measured normal force of each removed contact at kappa = 1, as a
    fraction of m g), ``pressed`` (N, measured normal force of each contact at the end of its
    ``establish`` phase), ``largest_slack`` (m/s), ``smallest_margin`` (m, CoM to the polygon
    after the settling), ``largest_force_change`` (N, of a commanded normal force between
    periods), ``largest_slip`` (m, per contact, horizontal, while held), ``median_step_s`` and
    ``events`` and ``polygon_times`` (the phase polygons, each computed inside the control
    period its phase started in).

    `options` sets MuJoCo's global options by name (``{"impratio": 10.0, "cone": "elliptic"}``);
    `kp` and `kd` are the joint servos' gains of the position loop (N m/rad, N m s/rad).
    """
    state = "measured" if loop == "torque" else "reference"
    runner = sk.ScenarioRunner(scenario, state=state)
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
    pressed: dict[str, float] = {}
    names = runner.phase_names
    step_times = []
    failure = None
    periods = round(runner.duration / dt)
    for k in range(periods + 1):
        t = k * dt
        q, v = plant.state()
        started = time.perf_counter()
        try:
            cmd = runner.step(t, q, v, plant.link_forces())
        except sk.StancekitError as e:
            failure = str(e)
            break
        step_times.append(time.perf_counter() - started)
        slack = max(slack, cmd.slack)
        if names[cmd.phase].startswith("establish "):
            contact = names[cmd.phase].split(" ", 1)[1]
            pressed[contact] = float(cmd.measured[runner.contacts.index(contact)])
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
        "pressed": pressed,
        "largest_slack": slack,
        "smallest_margin": margin,
        "largest_force_change": jump,
        "largest_slip": {runner.contacts[i]: float(x) for i, x in enumerate(slip)},
        "median_step_s": float(np.median(step_times)) if step_times else float("nan"),
        "events": runner.events,
        "polygon_times": runner.polygon_times,
    }
