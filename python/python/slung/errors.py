"""The exceptions of slung's controllers: the runtime's typed errors, with the same messages.

Every exception is a :class:`SlungError`. A parameter that cannot give a working controller
raises :class:`ParamError` (also a :class:`ValueError`) when the controller is built; a state
or reference with no command raises a subclass of :class:`ControlError` at the call. The
fields of the Rust error are attributes (``name``/``value`` of a parameter, ``field`` of an
input, ``norm``, ``tolerance``, …).
"""

from __future__ import annotations

from typing import Optional


class SlungError(Exception):
    """Any error of slung's controllers."""


class ParamError(SlungError, ValueError):
    """A parameter that cannot give a working controller (``name`` says which), or a refused
    experiment of :func:`slung.simulate` (``name`` its dotted key, e.g. ``controller.k``; None
    where the library names none: an unknown key or a value of the wrong type, which the
    message names, or a controller that refuses its parameters)."""

    name: Optional[str]
    value: Optional[float]
    requirement: Optional[str]


class ControlError(SlungError, ArithmeticError):
    """No command for this state and reference (``field`` names the input at fault)."""

    field: str


class NonFiniteInput(ControlError):
    """An input is NaN or infinite (``value``)."""

    value: float


class SingularForce(ControlError):
    """‖U‖ (or ‖U_l‖) fell below ``threshold``: free fall, r* is undefined (§3.3)."""

    norm: float
    threshold: float


class NotUnit(ControlError):
    """A direction that must be a unit vector is not (``norm``, ``tolerance``)."""

    norm: float
    tolerance: float


class NotRotation(ControlError):
    """R is not a rotation (``deviation`` = max |RᵀR − I|, ``det``)."""

    deviation: float
    det: float
    tolerance: float


class NotPerpendicular(ControlError):
    """ω_l is not perpendicular to r_l (``dot`` = ω_l·r_l)."""

    dot: float
    tolerance: float


class NonFiniteOutput(ControlError):
    """The command overflowed (the state is too far from the reference for f64)."""

    value: float


__all__ = [
    "SlungError",
    "ParamError",
    "ControlError",
    "NonFiniteInput",
    "SingularForce",
    "NotUnit",
    "NotRotation",
    "NotPerpendicular",
    "NonFiniteOutput",
]
