"""slung: backstepping control of a load slung below a multicopter, for Python.

The controllers are slung's generated chains (thesis Chapters 2–5, with the disturbance
observers of docs/adaptive.md; :class:`LoadTeamController`, one load below N = 2, 3 or 4
vehicles, of docs/load_team.md), called through the Rust runtime: NumPy arrays (or sequences of
numbers) in, NumPy arrays out, the runtime's typed errors as the exceptions of
:mod:`slung.errors`. :func:`evaluate` answers one ``slung eval`` request as a dict;
:func:`simulate` runs a ``slung sim`` experiment (an :class:`Experiment`, or a dict of its TOML
file's keys) and returns its channels as NumPy arrays and its summary.

>>> import numpy as np, slung
>>> ctrl = slung.LoadController(g=9.81, m=1.0, m_l=0.3, rope_length=1.2, k_r=2.0, w_r=1.5,
...                             k_w=3.0, w_w=0.8, law=slung.Bounded(k=1.0, shaping="c3"))
>>> cmd = ctrl.control(p_l=[0.1, -0.2, 0.3], v_l=np.zeros(3), r_l=[0, 0, 1],
...                    omega_l=np.zeros(3), reference=np.zeros(3))
>>> bool(cmd.tension > 0 and not cmd.slack)
True
"""

from __future__ import annotations

import json
from typing import Any, Dict

from . import errors
from ._native import (
    INTERFACES,
    PROTOCOL,
    SHAPINGS,
    TEAM,
    TEAM_INTERFACES,
    AdaptiveLoadController,
    AdaptiveLoadQuadrotorController,
    AttitudeSmoother,
    Bounded,
    Estimate,
    Estimates,
    FlightCommand,
    Linear,
    LoadCommand,
    LoadController,
    LoadQuadrotorCommand,
    LoadQuadrotorController,
    LoadTeamCommand,
    LoadTeamController,
    LoadTeamEstimate,
    LoadTeamEstimates,
    Observer,
    Quad2dCommand,
    Quad2dController,
    Quad3dCommand,
    Quad3dController,
    RopeEstimator,
    EstimatedLoad,
    Innovation,
    Tolerances,
    evaluate_line,
    hook_direction,
)
from .errors import (
    ControlError,
    EstimatorError,
    InvalidCovariance,
    MeasurementRejected,
    NonFiniteInput,
    NonFiniteOutput,
    NotPerpendicular,
    NotRotation,
    NotUnit,
    ParamError,
    SingularForce,
    SlungError,
)
from .simulation import Experiment, Run, Simulation, simulate


def _plain(value: Any) -> Any:
    """NumPy arrays and scalars as lists and floats, for ``json.dumps``."""
    tolist = getattr(value, "tolist", None)
    if callable(tolist):
        return tolist()
    raise TypeError(f"{type(value).__name__} is not a JSON value")


def evaluate(request: Dict[str, Any], *, no_echo: bool = False) -> Dict[str, Any]:
    """The answer ``slung eval`` gives to this request object (one line of docs/eval.md).

    The request is the same object as one input line (``system``, ``law``, ``shaping``,
    ``params``, ``state``, ``reference``, …; NumPy arrays allowed); the answer is that line's
    answer: the request with ``outputs`` added, or ``error`` with the message the pipe gives
    (an unknown key, a NaN, a singular configuration: nothing is raised). With ``no_echo``
    only ``id`` and ``outputs`` or ``error``.
    """
    if not isinstance(request, dict):
        raise TypeError(f"a request is a dict, not {type(request).__name__}")
    line = json.dumps(request, allow_nan=True, default=_plain)
    answer: Dict[str, Any] = json.loads(evaluate_line(line, no_echo))
    return answer


__all__ = [
    "INTERFACES",
    "PROTOCOL",
    "SHAPINGS",
    "TEAM",
    "TEAM_INTERFACES",
    "AdaptiveLoadController",
    "AdaptiveLoadQuadrotorController",
    "AttitudeSmoother",
    "Bounded",
    "ControlError",
    "Estimate",
    "EstimatedLoad",
    "Estimates",
    "EstimatorError",
    "Experiment",
    "FlightCommand",
    "Innovation",
    "InvalidCovariance",
    "Linear",
    "LoadCommand",
    "LoadController",
    "LoadQuadrotorCommand",
    "LoadQuadrotorController",
    "LoadTeamCommand",
    "LoadTeamController",
    "LoadTeamEstimate",
    "LoadTeamEstimates",
    "MeasurementRejected",
    "NonFiniteInput",
    "NonFiniteOutput",
    "NotPerpendicular",
    "NotRotation",
    "NotUnit",
    "Observer",
    "ParamError",
    "Quad2dCommand",
    "Quad2dController",
    "Quad3dCommand",
    "Quad3dController",
    "RopeEstimator",
    "Run",
    "Simulation",
    "SingularForce",
    "SlungError",
    "Tolerances",
    "errors",
    "evaluate",
    "hook_direction",
    "evaluate_line",
    "simulate",
]
