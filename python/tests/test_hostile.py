"""Hostile input: arbitrary shapes, dtypes and values into every controller give either a
finite command or one of the documented exceptions — never a panic, never a NaN."""

from __future__ import annotations

from typing import Any, Callable, List

import numpy as np
import pytest

import slung

RNG = np.random.default_rng(13)
SPECIALS = [np.nan, np.inf, -np.inf, 0.0, 1e308, -1e308, 1e-320, 1.0]


def hostile_vector(n: int) -> Any:
    """Usually a near-valid vector of n numbers, sometimes the wrong length, dtype or type."""
    kind = RNG.integers(0, 10)
    if kind == 0:
        return RNG.normal(size=int(RNG.integers(0, 6)))
    if kind == 1:
        return [float(RNG.choice(SPECIALS)) for _ in range(n)]
    if kind == 2:
        return RNG.integers(-3, 3, size=n)  # int64
    if kind == 3:
        return RNG.normal(size=n).astype(np.float32)
    if kind == 4:
        return RNG.choice([None, "abc", object(), {"x": 1}, 3.0])
    if kind == 5:
        return RNG.normal(size=(n, 1))
    v = RNG.normal(scale=float(10.0 ** RNG.integers(-3, 4)), size=n)
    return v[::-1] if kind == 6 else v  # a negative stride as well


def unit_or_not() -> Any:
    v = RNG.normal(size=3)
    return v / np.linalg.norm(v) if RNG.random() < 0.7 else hostile_vector(3)


def hostile_jet(rows: int, dim: int) -> Any:
    kind = RNG.integers(0, 5)
    if kind == 0:
        return hostile_vector(dim)
    if kind == 1:
        return RNG.normal(size=(int(RNG.integers(0, rows + 2)), dim))
    if kind == 2:
        j = RNG.normal(size=(rows, dim))
        j[RNG.integers(0, rows), RNG.integers(0, dim)] = RNG.choice(SPECIALS)
        return j
    if kind == 3:
        return np.asfortranarray(RNG.normal(size=(rows, dim)))
    return RNG.normal(scale=0.3, size=(rows, dim)).tolist()


OUTCOMES = {"command": 0, "refused": 0}


def check(call: Callable[[], Any], arrays: Callable[[Any], List[np.ndarray]]) -> None:
    try:
        cmd = call()
    except (slung.SlungError, ValueError, TypeError):
        OUTCOMES["refused"] += 1
        return
    OUTCOMES["command"] += 1
    for a in arrays(cmd):
        assert np.all(np.isfinite(a)), a


LAWS = [slung.Linear(1.0, 1.5), slung.Bounded(1.0, "c3"), slung.Bounded(1.0, "thesis")]


@pytest.mark.parametrize("trial", range(4))
def test_no_panic_and_no_nan_command(trial: int) -> None:
    OUTCOMES.update(command=0, refused=0)
    load_kw = dict(g=9.81, m=1.0, m_l=0.3, rope_length=1.2, k_r=2.0, w_r=1.5, k_w=3.0, w_w=0.8)
    for _ in range(250):
        law = LAWS[RNG.integers(0, len(LAWS))]
        load = slung.LoadController(**load_kw, law=law, observer=slung.Observer.DEFAULT)
        check(
            lambda: load.control(hostile_vector(3), hostile_vector(3), unit_or_not(), hostile_vector(3),
                                 hostile_jet(load.JET_LEN, 3)),
            lambda c: [c.vehicle_force, c.tau, np.array([c.tension, c.lyapunov, c.lyapunov_dot])],
        )
        q3 = slung.Quad3dController(g=9.81, k_r=1.0, w=1.0, law=law)
        check(
            lambda: q3.control(hostile_vector(3), hostile_vector(3), RNG.normal(size=(3, 3)) if RNG.random() < 0.5
                               else np.eye(3), hostile_jet(q3.JET_LEN, 3)),
            lambda c: [c.omega, c.force, np.array([c.thrust])],
        )
        q2 = slung.Quad2dController(g=9.81, k_r=1.0, w=1.0, law=law)
        theta = float(RNG.choice(SPECIALS + [0.3]))
        check(
            lambda: q2.control(hostile_vector(2), hostile_vector(2), theta, hostile_jet(q2.JET_LEN, 2)),
            lambda c: [c.force, np.array([c.thrust, c.omega])],
        )
        z = hostile_vector(3)
        check(
            lambda: load.control([0.1, 0.0, 0.0], [0.0] * 3, [0.0, 0.0, 1.0], [0.0] * 3, np.zeros(3),
                                 estimates=slung.Estimates(z, [0.0, 0.0, 0.0])),
            lambda c: [c.tau, c.estimate.d_hat],
        )
    # Both outcomes are exercised, or the test proves nothing.
    assert OUTCOMES["command"] > 100 and OUTCOMES["refused"] > 100, OUTCOMES
