"""A ``slung sim`` experiment as a value: :class:`Experiment` describes it with the keys of the
TOML file, :func:`simulate` runs it in the same Rust code as ``slung sim`` (the same numbers,
bit for bit, as the command line's CSV and summary.json) and returns a :class:`Simulation` of
NumPy arrays.

>>> import slung
>>> e = slung.Experiment(duration=1.0, controller={"k": 1.5}, output={"plots": False})
>>> sim = slung.simulate(e)
>>> t, x = sim.channels["t"], sim.channels["p_l_x"]
>>> float(t[-1]), sim.units["p_l_x"], sim.ended_early
(1.0, 'm', False)
"""

from __future__ import annotations

from dataclasses import dataclass
import json
from typing import Any, Callable, Dict, Iterator, List, Mapping, Optional, Union

import numpy as np
import numpy.typing as npt

from ._native import check_experiment, simulate_experiment

Progress = Callable[[float, float], None]


def _copy(value: Any) -> Any:
    """Tables (any mapping) as new dicts, lists and tuples as new lists, arrays copied: an
    :class:`Experiment` owns its keys."""
    if isinstance(value, Mapping):
        return {k: _copy(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_copy(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.copy()
    return value


def _merged(base: Dict[str, Any], changes: Mapping[str, Any]) -> Dict[str, Any]:
    """``base`` with ``changes`` on top, a table merged key by key into a table."""
    out = dict(base)
    for k, v in changes.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), dict):
            out[k] = _merged(out[k], v)
        else:
            out[k] = _copy(v)
    return out


def _equal(a: Any, b: Any) -> bool:
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_equal(a[k], b[k]) for k in a)
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return bool(np.array_equal(np.asarray(a), np.asarray(b)))
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_equal(x, y) for x, y in zip(a, b))
    return bool(a == b) and type(a) is type(b)


class Experiment:
    """A ``slung sim`` experiment: keyword arguments are the TOML file's top-level keys
    (configs/sim_default.toml lists every one with its default), tables as dicts::

        slung.Experiment(system="load_quadrotor", duration=20.0,
                         physical={"m": 0.75, "m_l": 0.15},
                         trajectory={"waypoints": [[0, 0, 0, 1.5], [6, 1.5, 0, 2], ...]})

    Values are bools, ints, floats (NaN and infinities too), strs, lists or tuples, NumPy
    arrays and scalars. It is checked at once, as ``slung sim`` checks a file before it runs:
    a key it does not know, a value out of range or of the wrong type raises
    :class:`slung.ParamError` (``name`` the dotted key, the message naming it too), a value with no TOML form (a complex number, an object) a
    :class:`TypeError` naming the dotted key. A relative ``trajectory.waypoints_file`` is read
    from the working directory; ``out`` is accepted and unused (nothing is written).
    """

    __slots__ = ("_keys",)
    _keys: Dict[str, Any]

    def __init__(self, **keys: Any) -> None:
        self._keys = _copy(keys)
        check_experiment(self._keys)

    @classmethod
    def from_dict(cls, config: Mapping[str, Any]) -> Experiment:
        """The experiment of a dict of the TOML file's keys (``tomllib.load``'s result)."""
        if not isinstance(config, Mapping):
            raise TypeError(f"a description is a mapping of keys, not {type(config).__name__}")
        e = cls.__new__(cls)
        e._keys = _copy(config)
        check_experiment(e._keys)
        return e

    def to_dict(self) -> Dict[str, Any]:
        """The keys as given (a copy): what ``Experiment(**keys)`` takes."""
        out: Dict[str, Any] = _copy(self._keys)
        return out

    def replace(self, **keys: Any) -> Experiment:
        """A copy with these keys changed; a table is merged key by key, so
        ``e.replace(physical={"m": 2.0})`` changes ``physical.m`` and keeps the rest of
        ``[physical]``. Checked like the constructor."""
        return Experiment.from_dict(_merged(self._keys, keys))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Experiment):
            return NotImplemented
        return _equal(self._keys, other._keys)

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self._keys.items())
        return f"Experiment({args})"


@dataclass(frozen=True)
class Run:
    """One run of a simulation (the offsets scenario has one per offset): its ``label`` (as in
    summary.json), one float64 array per recorded channel in the CSV's column order (``t``
    first), their units, and its part of the summary (``summary["runs"][i]``)."""

    label: str
    channels: Dict[str, npt.NDArray[np.float64]]
    units: Dict[str, str]
    summary: Dict[str, Any]

    @property
    def error(self) -> Optional[str]:
        """Why the run ended before its duration (None: it did not); its samples up to then
        are kept."""
        e = self.summary.get("error")
        return None if e is None else str(e)

    @property
    def vehicles(self) -> Optional[int]:
        """A team run's number of vehicles (``system = "load_team"``); None for one vehicle."""
        n = self.summary.get("vehicles")
        return None if n is None else int(n)

    def per_vehicle(self, pattern: str) -> npt.NDArray[np.float64]:
        """A team run's channel of every vehicle side by side: ``pattern`` is its name with
        ``{i}`` for the vehicle (from 1, as in the CSV). ``run.per_vehicle("tension_{i}_n")``
        is (samples, N); a vector's name without ``_x``, ``_y``, ``_z`` (``"p_{i}"``,
        ``"v_{i}"``, ``"U_{i}"``) gives (samples, N, 3). A ``KeyError`` names a channel the run
        does not have, a ``ValueError`` a run of one vehicle."""
        n = self.vehicles
        if n is None:
            raise ValueError(f"run {self.label!r} is not a team run (no per-vehicle channels)")
        if "{i}" not in pattern:
            raise ValueError(f"`pattern` names the vehicle by {{i}}, as in 'tension_{{i}}_n', not {pattern!r}")
        names = [pattern.replace("{i}", str(i)) for i in range(1, n + 1)]
        if names[0] not in self.channels and f"{names[0]}_x" in self.channels:
            return np.stack([self.per_vehicle(f"{pattern}_{a}") for a in "xyz"], axis=-1)
        missing = [name for name in names if name not in self.channels]
        if missing:
            raise KeyError(f"run {self.label!r} has no channel {missing[0]!r}")
        return np.stack([self.channels[name] for name in names], axis=-1)


@dataclass(frozen=True)
class Simulation:
    """What :func:`simulate` gives: every run's channels, and summary.json's document
    (``files`` left out: nothing is written)."""

    runs: List[Run]
    summary: Dict[str, Any]
    ended_early: bool
    """Whether a run ended before its duration (``slung sim`` exits 1 then)."""

    @property
    def channels(self) -> Dict[str, npt.NDArray[np.float64]]:
        """The first run's channels (the only run but in the offsets scenario)."""
        return self.runs[0].channels

    @property
    def units(self) -> Dict[str, str]:
        """The first run's units."""
        return self.runs[0].units

    def per_vehicle(self, pattern: str) -> npt.NDArray[np.float64]:
        """The first run's :meth:`Run.per_vehicle`."""
        return self.runs[0].per_vehicle(pattern)

    @property
    def errors(self) -> List[Dict[str, str]]:
        """The runs that ended early: ``{"run": label, "error": message}`` each."""
        errors: List[Dict[str, str]] = self.summary["errors"]
        return errors

    def __iter__(self) -> Iterator[Run]:
        return iter(self.runs)

    def __len__(self) -> int:
        return len(self.runs)


def simulate(
    config: Union[Mapping[str, Any], Experiment], *, progress: Optional[Progress] = None
) -> Simulation:
    """Runs an experiment as ``slung sim`` does and returns its channels and summary.

    ``config`` is an :class:`Experiment` or a dict of the TOML file's keys (nested dicts for
    its tables: ``tomllib.load``'s result). The Python thread's GIL is released while the
    simulation runs, so other threads go on. ``progress(done_s, total_s)``, if given, is
    called about 400 times with the simulated seconds done of every run and its consistency
    check, ``done_s`` never decreasing and ending at ``total_s``; the run cannot be stopped
    from it: an exception it raises (KeyboardInterrupt included) is kept, the callback is not
    called again, and the exception is raised when the run has ended.

    A refused description raises :class:`slung.ParamError` or :class:`TypeError` before
    anything runs (see :class:`Experiment`; the check builds the controllers and plants once,
    so one that refuses its parameters is refused there too); a run that ends early does not
    raise: see ``ended_early`` and ``errors``.
    """
    keys = config._keys if isinstance(config, Experiment) else _copy(config)
    if not isinstance(keys, dict):
        raise TypeError(f"a description is a mapping of keys or an Experiment, not {type(config).__name__}")
    runs, text, ended_early = simulate_experiment(keys, progress)
    summary: Dict[str, Any] = json.loads(text)
    summary.pop("files", None)
    return Simulation(
        runs=[
            Run(label, dict(zip(names, columns)), dict(zip(names, units)), part)
            for (label, names, units, columns), part in zip(runs, summary["runs"])
        ],
        summary=summary,
        ended_early=ended_early,
    )


__all__ = ["Experiment", "Run", "Simulation", "simulate"]
