"""Type stubs of the extension module ``stancekit._stancekit`` (see ``stancekit``)."""

from collections.abc import Callable, Mapping, Sequence
from os import PathLike
from typing import Any, Literal, Union, overload

import numpy as np
import numpy.typing as npt

_Path = Union[str, "PathLike[str]"]
_F64 = npt.NDArray[np.float64]
_I64 = npt.NDArray[np.int64]
_ArrayLike = npt.ArrayLike

__version__: str

class Stance:
    """A multi-contact stance (SI units, world frame z up, gravity along -z)."""

    @staticmethod
    def from_file(path: _Path) -> Stance: ...
    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> Stance: ...
    def to_dict(self) -> dict[str, Any]: ...
    def to_file(self, path: _Path) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def mass(self) -> float: ...
    @property
    def gravity(self) -> float: ...
    @property
    def weight(self) -> float: ...
    @property
    def contact_names(self) -> list[str]: ...
    def without_contact(self, name: str) -> Stance: ...
    def with_force_limit(self, name: str, gamma: float) -> Stance: ...
    def translated(self, offset: _ArrayLike) -> Stance: ...
    def __len__(self) -> int: ...
    def __eq__(self, other: object) -> bool: ...

class Motion:
    """Stances in order (consecutive ones differ by one contact) and precompute settings."""

    @staticmethod
    def from_file(path: _Path) -> Motion: ...
    @property
    def name(self) -> str: ...
    @property
    def stances(self) -> list[Stance]: ...
    @property
    def robot(self) -> str | None: ...
    @property
    def settings(self) -> dict[str, Any]: ...
    def __len__(self) -> int: ...

class Polygon:
    """A static stability polygon.

    The true region lies between ``vertices`` and ``outer_vertices``.
    """

    @property
    def vertices(self) -> _F64: ...
    @property
    def outer_vertices(self) -> _F64: ...
    @property
    def area(self) -> float: ...
    @property
    def outer_area(self) -> float: ...
    @property
    def iterations(self) -> int: ...
    @property
    def solves(self) -> int:
        """Support problems solved, one per direction."""
    @property
    def fallbacks(self) -> int:
        """Solves Clarabel answered although the dual solver had the stance."""
    @property
    def newton_solves(self) -> int:
        """Solves the dual solver answered by Newton's method from a neighbouring direction."""
    @property
    def handoff_solves(self) -> int:
        """Solves answered by Newton's method from a paused interior-point iterate."""
    @property
    def closed_form_solves(self) -> int:
        """Solves answered in closed form, without a solver: solver "auto" on a stance whose
        points lie on one horizontal plane (world z up), with no force or torque limits and box
        CoM bounds only, where the region is the hull of the points clipped by the boxes (m,
        world xy). Either all the solves or none."""
    @property
    def converged(self) -> bool: ...
    @property
    def max_gap_distance(self) -> float: ...
    @property
    def support_directions(self) -> _F64: ...
    @property
    def support_points(self) -> _F64: ...
    def contains(self, point: _ArrayLike) -> bool: ...
    def __len__(self) -> int: ...

class KappaGamma:
    """The kappa-gamma relation of one contact (paper Fig. 4)."""

    @property
    def contact(self) -> str: ...
    @property
    def p_s(self) -> Polygon: ...
    @property
    def p_d(self) -> Polygon: ...
    @property
    def morph(self) -> Morph: ...
    @property
    def gammas(self) -> _F64: ...
    @property
    def kappas(self) -> _F64: ...
    @property
    def restricted_areas(self) -> _F64: ...
    @property
    def morph_areas(self) -> _F64: ...
    @property
    def restricted(self) -> list[_F64]: ...

class Morph:
    """A morph between two convex polygons (paper Algorithm 1)."""

    def __init__(self, start_vertices: _ArrayLike, target_vertices: _ArrayLike) -> None: ...
    @staticmethod
    def from_correspondences(
        start_points: _ArrayLike,
        target_points: _ArrayLike,
        pairs: _ArrayLike,
        cost: float,
    ) -> Morph: ...
    @property
    def pairs(self) -> _I64: ...
    @property
    def cost(self) -> float: ...
    @property
    def start_points(self) -> _F64: ...
    @property
    def target_points(self) -> _F64: ...
    @property
    def start_vertices(self) -> _F64: ...
    @property
    def target_vertices(self) -> _F64: ...
    def at(self, kappa: float) -> _F64: ...
    def area_at(self, kappa: float) -> float: ...
    def edges(
        self,
        kappa: float,
        kappa_dot: float = 0.0,
        kappa_ddot: float = 0.0,
        point: _ArrayLike | None = None,
    ) -> Edges: ...
    def __len__(self) -> int: ...

class Edges:
    """Edge kinematics of a morphing polygon at one kappa (paper eqs. 5 to 8), one row per edge."""

    @property
    def point(self) -> _F64: ...
    @property
    def indices(self) -> _I64: ...
    @property
    def points(self) -> _F64: ...
    @property
    def start(self) -> _F64: ...
    @property
    def start_dot(self) -> _F64: ...
    @property
    def start_ddot(self) -> _F64: ...
    @property
    def end(self) -> _F64: ...
    @property
    def end_dot(self) -> _F64: ...
    @property
    def end_ddot(self) -> _F64: ...
    @property
    def normal(self) -> _F64: ...
    @property
    def normal_dot(self) -> _F64: ...
    @property
    def normal_ddot(self) -> _F64: ...
    @property
    def unit_normal(self) -> _F64: ...
    @property
    def unit_normal_dot(self) -> _F64: ...
    @property
    def unit_normal_ddot(self) -> _F64: ...
    @property
    def closest(self) -> _F64: ...
    @property
    def closest_dot(self) -> _F64: ...
    @property
    def closest_ddot(self) -> _F64: ...
    @property
    def alpha(self) -> _F64: ...
    @property
    def alpha_dot(self) -> _F64: ...
    @property
    def alpha_ddot(self) -> _F64: ...
    @property
    def delta(self) -> _F64: ...
    @property
    def delta_dot(self) -> _F64: ...
    @property
    def delta_ddot(self) -> _F64: ...
    def __len__(self) -> int: ...

class KappaProfile:
    """kappa(t) from 0 at t = 0 to 1 at t = duration (s)."""

    @staticmethod
    def linear(duration: float) -> KappaProfile: ...
    @staticmethod
    def trapezoidal(duration: float, accel_fraction: float = 0.2) -> KappaProfile: ...
    @property
    def duration(self) -> float: ...
    @overload
    def __call__(self, t: float) -> tuple[float, float, float]: ...
    @overload
    def __call__(self, t: _ArrayLike) -> tuple[_F64, _F64, _F64]: ...

class Robot:
    """Rigid-body dynamics from a URDF, with Pinocchio's conventions for q and v."""

    @staticmethod
    def from_urdf(path: _Path, floating_base: bool = True) -> Robot: ...
    @staticmethod
    def from_urdf_string(
        text: str, floating_base: bool = True, source: str = "<string>"
    ) -> Robot: ...
    @property
    def name(self) -> str: ...
    @property
    def nq(self) -> int: ...
    @property
    def nv(self) -> int: ...
    @property
    def mass(self) -> float: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def frame_names(self) -> list[str]: ...
    def q_index(self, joint: str) -> int: ...
    def v_index(self, joint: str) -> int: ...
    def neutral(self) -> _F64: ...
    def com(self, q: _ArrayLike) -> _F64: ...
    def com_jacobian(self, q: _ArrayLike) -> _F64: ...
    def com_drift(self, q: _ArrayLike, v: _ArrayLike) -> _F64: ...
    def mass_matrix(self, q: _ArrayLike) -> _F64: ...
    def nonlinear_effects(self, q: _ArrayLike, v: _ArrayLike) -> _F64: ...
    def gravity(self, q: _ArrayLike) -> _F64: ...
    def rnea(self, q: _ArrayLike, v: _ArrayLike, a: _ArrayLike) -> _F64: ...
    def forward_dynamics(self, q: _ArrayLike, v: _ArrayLike, tau: _ArrayLike) -> _F64: ...
    def integrate(self, q: _ArrayLike, v: _ArrayLike, dt: float) -> _F64: ...
    def frame_placement(self, q: _ArrayLike, name: str) -> tuple[_F64, _F64]: ...
    def frame_jacobian(self, q: _ArrayLike, name: str) -> _F64: ...
    def frame_drift(self, q: _ArrayLike, v: _ArrayLike, name: str) -> _F64: ...

class Command:
    """The output of one control period (forces in N, world frame)."""

    qdd: _F64
    lambda_: _F64
    point_forces: _F64
    contact_forces: _F64
    tau: _F64
    com_rows: list[int]
    com_rows_active: list[int]
    slack: float
    kappa: tuple[float, float, float]
    v_des: _F64
    q_des: _F64
    com: _F64
    collision_distances: list[float]
    events: list[tuple[str, str]]
    timing: dict[str, float]

class TaskId:
    """A task's handle; stays valid whatever else is removed."""

    @property
    def index(self) -> int: ...

class ConstraintId:
    """A constraint's handle."""

    @property
    def index(self) -> int: ...

class Controller:
    """The whole-body QP controller with the CoM kept inside a morphing polygon."""

    def __init__(
        self,
        robot: Robot,
        contacts: Sequence[Mapping[str, Any]],
        dt: float = 0.005,
        generators: int = 4,
        delta_i: float = 0.06,
        delta_s: float = 0.01,
        xi: float = 0.15,
        com_stiffness: float = 3.0,
        posture_stiffness: float = 10.0,
        frame_stiffness: float = 50.0,
        weights: Mapping[str, float] | None = None,
        contact_weight: float | None = None,
    ) -> None: ...
    @property
    def com_task(self) -> TaskId: ...
    @property
    def posture_task(self) -> TaskId: ...
    @property
    def tasks(self) -> list[tuple[TaskId, str]]: ...
    @property
    def constraints(self) -> list[tuple[ConstraintId, str]]: ...
    def task_weight(self, task: TaskId) -> float: ...
    def set_task_weight(self, task: TaskId, weight: float) -> None: ...
    def remove_task(self, task: TaskId) -> None: ...
    def remove_constraint(self, constraint: ConstraintId) -> None: ...
    def set_task_gains(
        self, task: TaskId, kp: float | _ArrayLike, kd: float | _ArrayLike | None = None
    ) -> None: ...
    def add_com_task(
        self,
        weight: float,
        kp: float,
        kd: float | None = None,
        axes: _ArrayLike | None = None,
        target: _ArrayLike | None = None,
    ) -> TaskId: ...
    def add_posture_task(
        self,
        weight: float,
        kp: float,
        kd: _ArrayLike | None = None,
        weights: _ArrayLike | None = None,
        reference: _ArrayLike | None = None,
    ) -> TaskId: ...
    def add_frame_task(
        self,
        frame: str,
        weight: float,
        kp: float,
        translation: _ArrayLike,
        rotation: _ArrayLike | None = None,
        kd: _ArrayLike | None = None,
        axes: _ArrayLike | None = None,
    ) -> TaskId: ...
    def add_angular_momentum_task(
        self, weight: float, kp: float, target: _ArrayLike | None = None
    ) -> TaskId: ...
    def add_force_change_task(self, weight: float) -> TaskId: ...
    def add_contact_force_task(
        self, name: str, weight: float, reference: _ArrayLike | None = None
    ) -> TaskId: ...
    def add_cop_task(self, name: str, weight: float, target: _ArrayLike) -> TaskId: ...
    def set_contact_gains(self, name: str, kp: float = 0.0, kd: float | None = None) -> None: ...
    def set_min_normal_force(self, name: str, force: float) -> None: ...
    def last_qp(self) -> dict[str, _F64]: ...
    def set_polygon(
        self,
        morph: Morph,
        profile: KappaProfile | None = None,
        start: float = 0.0,
        removing: str | None = None,
    ) -> None: ...
    def set_support_polygon(self, points: _ArrayLike) -> None: ...
    def set_com_target(self, target: _ArrayLike | None = None) -> None: ...
    def set_posture(self, q: _ArrayLike) -> None: ...
    def set_force_limit(self, name: str, limit: float | str | None = None) -> None: ...
    def set_contact_active(self, name: str, active: bool) -> None: ...
    @property
    def contacts(self) -> list[tuple[str, bool]]: ...
    def set_frame_target(
        self,
        frame: str,
        translation: _ArrayLike | None = None,
        rotation: _ArrayLike | None = None,
    ) -> TaskId | None: ...
    def set_force_task(
        self,
        task: TaskId,
        objective: _ArrayLike,
        kp: float,
        kd: float = 0.0,
        limit_by_kappa: bool = False,
    ) -> None: ...
    def add_collision(
        self,
        frame: str,
        shape: Mapping[str, Any],
        obstacle: Mapping[str, Any],
        d_i: float = 0.05,
        d_s: float = 0.01,
        xi: float = 0.2,
    ) -> ConstraintId: ...
    def frame_target(self, task: TaskId) -> _F64: ...
    def step(
        self,
        q: _ArrayLike,
        v: _ArrayLike,
        t: float,
        measured_forces: Mapping[TaskId, _ArrayLike] | None = None,
    ) -> Command: ...

class LibraryPolygon:
    stance: int
    kind: str
    contact: str
    gamma: float
    vertices: _F64
    outer_vertices: _F64
    area: float
    outer_area: float
    solves: int
    converged: bool

class LibraryMorph:
    kind: str
    stance: int
    contact: str
    start_points: _F64
    target_points: _F64
    pairs: _I64
    cost: float
    def to_morph(self) -> Morph: ...

class LibraryKappaGamma:
    stance: int
    contact: str
    gammas: _F64
    kappas: list[float | None]
    areas: list[float | None]

class Library:
    name: str
    stances: list[Stance]
    polygons: list[LibraryPolygon]
    morphs: list[LibraryMorph]
    kappa_gamma: list[LibraryKappaGamma]
    metadata: dict[str, str]
    attachments: dict[str, bytes]

def stability_polygon(
    stance: Stance,
    precision: float = 1e-3,
    max_iterations: int = 200,
    distance_tolerance: float | None = None,
    solver: Literal["auto", "dual", "clarabel"] = "auto",
) -> Polygon: ...
def force_limited_polygons(
    stance: Stance,
    contact: str,
    gammas: _ArrayLike,
    precision: float = 1e-3,
    max_iterations: int = 200,
) -> list[Polygon | None]: ...
def kappa_gamma(
    stance: Stance,
    contact: str,
    gammas: _ArrayLike,
    precision: float = 1e-3,
    max_iterations: int = 200,
) -> KappaGamma: ...
def read_library(path: _Path) -> Library: ...
def merge(parts: Sequence[_Path], output: _Path) -> None: ...
def precompute(
    motion: _Path,
    output: _Path,
    precision: float | None = None,
    gammas: _ArrayLike | None = None,
    outputs: Sequence[str] | None = None,
    shard: tuple[int, int] | None = None,
) -> dict[str, int]: ...

class Simulation:
    """A rapier world with the robot (PD servos, URDF collision shapes) and fixed solids."""

    def __init__(
        self,
        robot: Robot,
        q0: _ArrayLike,
        dt: float = 0.002,
        gravity: float = 9.81,
        solver_iterations: int = 4,
    ) -> None: ...
    def add_box(
        self,
        position: _ArrayLike,
        size: _ArrayLike,
        rpy: _ArrayLike | None = None,
        friction: float = 0.8,
    ) -> None: ...
    def add_cylinder(
        self,
        position: _ArrayLike,
        radius: float,
        length: float,
        rpy: _ArrayLike | None = None,
        friction: float = 0.8,
    ) -> None: ...
    def set_gains(self, kp: float, kd: float, joints: Sequence[str] | None = None) -> None: ...
    def set_targets(
        self, q: _ArrayLike, v: _ArrayLike | None = None, tau: _ArrayLike | None = None
    ) -> None: ...
    def set_link_collisions(self, link: str, enabled: bool) -> None: ...
    def step(self, steps: int = 1) -> None: ...
    @property
    def time(self) -> float: ...
    def state(self) -> tuple[_F64, _F64]: ...
    def motor_torques(self) -> _F64: ...
    def contact_wrenches(self) -> dict[str, tuple[_F64, _F64]]: ...

class SimulationRun:
    """The record of a closed-loop scenario run (arrays over the control periods)."""

    name: str
    contacts: list[str]
    t: _F64
    kappa: _F64
    phase: list[int]
    phase_names: list[str]
    com: _F64
    q: _F64
    measured: _F64
    commanded: _F64
    depth: _F64
    slack: _F64
    removals: list[tuple[str, float, float, float, bool]]
    failure: str | None
    timing: tuple[float, float, float, float, float]
    real_time_factor: float

def simulate(
    scenario: str | PathLike[str],
    output: str | PathLike[str] | None = None,
    plot: str | PathLike[str] | None = None,
    log_encoding: str = "protobuf",
    progress: Callable[[float], object] | None = None,
) -> SimulationRun: ...

class ScenarioCommand:
    """One control period's command from a ScenarioRunner.

    ``tau`` (nv,) joint torques (N m or N; the base's six are zero), ``q_des`` (nq,) and ``v_des``
    (nv,) the reference for position servos (q with the base quaternion x y z w, v with the base
    velocities in the base frame), ``events`` as (t in s, text), ``fell`` the reason to stop or
    None, ``phase``, ``kappa``, ``slack`` (m/s), ``depth`` (m, CoM margin to the polygon),
    ``measured``/``commanded`` normal forces per contact (N), ``active`` per contact.
    """

    tau: _F64
    q_des: _F64
    v_des: _F64
    events: list[tuple[float, str]]
    fell: str | None
    phase: int
    kappa: float
    slack: float
    depth: float
    measured: list[float]
    commanded: list[float]
    active: list[bool]

class ScenarioRunner:
    """A scenario file's controller side for any plant (MuJoCo, a robot): the measured time,
    state (Pinocchio's q and v: base quaternion x y z w, base velocities in the base frame) and
    link contact forces (N, world) in, the command out, every control_dt seconds."""

    def __init__(self, scenario: str | PathLike[str], state: str | None = None) -> None: ...
    def initial_configuration(self) -> _F64: ...
    def effort_limits(self) -> _F64: ...
    def step(
        self,
        t: float,
        q: _ArrayLike,
        v: _ArrayLike,
        forces: dict[str, _ArrayLike] | None = None,
    ) -> ScenarioCommand: ...
    @property
    def robot(self) -> Robot: ...
    @property
    def control_dt(self) -> float: ...
    @property
    def duration(self) -> float: ...
    @property
    def contacts(self) -> list[str]: ...
    @property
    def contact_frames(self) -> list[str]: ...
    @property
    def contact_links(self) -> list[str]: ...
    @property
    def urdf(self) -> str: ...
    @property
    def no_collision(self) -> list[str]: ...
    @property
    def environment(self) -> list[dict[str, object]]: ...
    @property
    def phase_starts(self) -> list[float]: ...
    @property
    def phase_names(self) -> list[str]: ...
    @property
    def events(self) -> list[tuple[float, str]]: ...
    @property
    def removals(self) -> list[dict[str, object]]: ...
