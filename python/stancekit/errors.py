"""Exceptions of stancekit: every error the library raises on purpose is a ``StancekitError``.

Wrong array shapes and non-finite numbers raise ``ValueError`` naming the argument and the
expected shape; bad files, fields and settings raise ``InputError``, which is also a
``ValueError``.
"""

from __future__ import annotations

from collections.abc import Sequence

__all__ = [
    "StancekitError",
    "InputError",
    "NoEquilibriumError",
    "UnboundedError",
    "SolverError",
]


class StancekitError(Exception):
    """Base of every stancekit error."""


class InputError(StancekitError, ValueError):
    """A file, a field of a stance or motion, or a setting is wrong. The message names the file,
    the line where the format gives one, the field path and what was wrong."""


class NoEquilibriumError(StancekitError):
    """No CoM position can be held in static equilibrium by the contacts."""


class UnboundedError(StancekitError):
    """The stability region has no end in some direction: add a ``com_bounds`` entry (circle or
    box) or force/torque limits.

    Attributes
    ----------
    direction : list of float or None
        Unit direction (world xy) in which the region is unbounded.
    """

    def __init__(self, message: str, direction: Sequence[float] | None = None) -> None:
        super().__init__(message)
        self.direction = None if direction is None else list(direction)


class SolverError(StancekitError):
    """A support SOCP stopped short.

    Attributes
    ----------
    direction : list of float or None
        Unit search direction (world xy) of the failed solve.
    status : str or None
        Why the solver stopped.
    """

    def __init__(
        self,
        message: str,
        direction: Sequence[float] | None = None,
        status: str | None = None,
    ) -> None:
        super().__init__(message)
        self.direction = None if direction is None else list(direction)
        self.status = status
