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


class EstimatorError(SlungError):
    """The rope estimator refused a step or a measurement, and is as it was before the call:
    an innovation covariance that is not positive definite (``sensor``), or a result that is
    not finite (``during``). Its non-finite inputs raise :class:`NonFiniteInput`, its
    parameters (and a step ``dt`` ≤ 0) :class:`ParamError`."""

    sensor: str
    during: str


class MeasurementRejected(EstimatorError):
    """A measurement too unlikely for the filter's covariance (an outlier, or a filter gone
    wrong): its NIS ``nis`` is above the ``gate``. ``sensor`` is ``"accelerometer"``,
    ``"position"``, ``"hook encoder"`` or ``"load position"``."""

    nis: float
    gate: float


class InvalidCovariance(EstimatorError, ValueError):
    """A covariance that is not symmetric positive semi-definite (``asymmetry``,
    ``smallest_eigenvalue``, both relative to its largest entry)."""

    asymmetry: float
    smallest_eigenvalue: float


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
    "EstimatorError",
    "MeasurementRejected",
    "InvalidCovariance",
]
