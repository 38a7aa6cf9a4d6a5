"""stancekit: stability polygons, their morphing and rigid-body dynamics for smooth
multi-contact transitions of humanoid robots (Audren, Kheddar and Gergondet, Humanoids 2016).

Units are SI; the world frame has z up and gravity along -z. Points are float64 numpy arrays of
shape (N, 2) (m, world xy). Robot configurations follow Pinocchio: q = [base position, base
quaternion x y z w, joint positions], v = [base linear and angular velocity in the base frame,
joint velocities].
"""

from __future__ import annotations

from . import errors
from ._stancekit import (
    Command,
    ConstraintId,
    Controller,
    Edges,
    KappaGamma,
    KappaProfile,
    Library,
    LibraryKappaGamma,
    LibraryMorph,
    LibraryPolygon,
    Morph,
    Motion,
    Polygon,
    Robot,
    ScenarioCommand,
    ScenarioRunner,
    Simulation,
    SimulationRun,
    Stance,
    TaskId,
    __version__,
    force_limited_polygons,
    kappa_gamma,
    merge,
    precompute,
    read_library,
    simulate,
    stability_polygon,
)
from .errors import (
    InputError,
    NoEquilibriumError,
    SolverError,
    StancekitError,
    UnboundedError,
)

__all__ = [
    "Command",
    "ConstraintId",
    "Controller",
    "Edges",
    "InputError",
    "KappaGamma",
    "KappaProfile",
    "Library",
    "LibraryKappaGamma",
    "LibraryMorph",
    "LibraryPolygon",
    "Morph",
    "Motion",
    "NoEquilibriumError",
    "Polygon",
    "Robot",
    "ScenarioCommand",
    "ScenarioRunner",
    "Simulation",
    "SimulationRun",
    "SolverError",
    "Stance",
    "StancekitError",
    "TaskId",
    "UnboundedError",
    "__version__",
    "errors",
    "force_limited_polygons",
    "kappa_gamma",
    "merge",
    "precompute",
    "read_library",
    "simulate",
    "stability_polygon",
]
