"""Numbers that are not real: a complex array or number (NumPy would drop its imaginary part
with a warning) and bools (True read as 1) are refused with a TypeError naming the argument,
for every vector, matrix and jet argument (and quad2d's θ) of every controller."""

from __future__ import annotations

import warnings
from typing import Any, Callable, Dict, Iterator, List, Tuple

import numpy as np
import pytest

import slung

LAW = slung.Bounded(k=1.0, shaping="c5")
LOAD_KW: Dict[str, Any] = dict(g=9.81, m=1.0, m_l=0.3, rope_length=1.2, k_r=2.0, w_r=1.5, k_w=3.0, w_w=0.8)
QUADROTOR_KW: Dict[str, Any] = dict(LOAD_KW, k_b=4.0, w_b=2.0, k_omega=6.0, w_omega=0.5, law=LAW)
INERTIA = np.array([0.02, 0.021, 0.04])


def load() -> slung.LoadController:
    return slung.LoadController(**LOAD_KW, law=LAW, observer=slung.Observer.DEFAULT)


def quadrotor(inertia: Any = INERTIA) -> slung.LoadQuadrotorController:
    return slung.LoadQuadrotorController(**QUADROTOR_KW, inertia=inertia, observer=slung.Observer.DEFAULT)


LOAD_STATE: Dict[str, Any] = dict(
    p_l=np.array([0.1, -0.2, 0.3]), v_l=np.array([0.0, 0.1, 0.0]), r_l=np.array([0.0, 0.0, 1.0]),
    omega_l=np.array([0.2, -0.1, 0.0]),
)
ROT = np.eye(3)
QUADROTOR_STATE: Dict[str, Any] = dict(LOAD_STATE, R=ROT, Omega=np.array([0.1, 0.0, -0.2]))


def jet(rows: int, dim: int) -> np.ndarray:
    return np.linspace(-0.1, 0.1, rows * dim).reshape(rows, dim)


# (what, the call with its arguments by name, the valid arguments); a call takes them by name
# where the method does, else in order.
Call = Tuple[str, Callable[..., Any], Dict[str, Any]]


def calls() -> Iterator[Call]:
    ld, lq = load(), quadrotor()
    q2 = slung.Quad2dController(g=9.81, k_r=1.0, w=1.0, law=LAW)
    q3 = slung.Quad3dController(g=9.81, k_r=1.0, w=1.0, law=LAW)
    load_args = dict(LOAD_STATE, reference=jet(ld.JET_LEN, 3))
    lq_args = dict(QUADROTOR_STATE, reference=jet(lq.JET_LEN, 3))
    yield "LoadController.control", lambda **a: ld.control(**a), load_args
    yield "LoadController.switches", lambda **a: ld.switches(**a), load_args
    adaptive = slung.AdaptiveLoadController(ld, 0.01)
    yield "AdaptiveLoadController.step", lambda **a: adaptive.step(**a), load_args
    yield "LoadQuadrotorController.control", lambda **a: lq.control(**a), lq_args
    yield "LoadQuadrotorController.switches", lambda **a: lq.switches(**a), lq_args
    for interface in slung.INTERFACES:
        yield f"LoadQuadrotorController.command {interface}", (
            lambda i=interface, **a: lq.command(i, **a)), lq_args
        aq = slung.AdaptiveLoadQuadrotorController(lq, 0.01)
        yield f"AdaptiveLoadQuadrotorController.step {interface}", (
            lambda i=interface, c=aq, **a: c.step(i, **a)), lq_args
    q2_args = dict(p=np.array([1.0, 0.2]), v=np.array([0.1, 0.0]), theta=0.1, reference=jet(q2.JET_LEN, 2))
    yield "Quad2dController.control", lambda **a: q2.control(**a), q2_args
    yield "Quad2dController.switches", lambda **a: q2.switches(**a), q2_args
    q3_args = dict(p=np.array([0.3, -0.2, 0.1]), v=np.array([0.1, 0.0, -0.1]), R=ROT, reference=jet(q3.JET_LEN, 3))
    yield "Quad3dController.control", lambda **a: q3.control(**a), q3_args
    yield "Quad3dController.switches", lambda **a: q3.switches(**a), q3_args
    yield "LoadQuadrotorController(inertia=…)", lambda **a: quadrotor(**a), dict(inertia=INERTIA)
    yield "Estimates", lambda **a: slung.Estimates(**a), dict(z_d=np.array([0.1, 0.0, -0.1]), z_a=np.zeros(3))
    yield "LoadController.control(estimates=…)", (
        lambda z_d, **a: ld.control(**a, estimates=slung.Estimates(z_d=z_d))), dict(load_args, z_d=np.zeros(3))


def with_first(nested: List[Any], x: Any) -> List[Any]:
    """The nested list with its first number replaced by x."""
    if isinstance(nested[0], list):
        return [with_first(nested[0], x)] + nested[1:]
    return [x] + nested[1:]


def not_real(valid: Any) -> Iterator[Tuple[str, Any]]:
    """Forms of a valid argument that hold a complex number or a bool."""
    if np.ndim(valid) == 0:
        yield "a bool", True
        yield "np.bool_", np.bool_(False)
        yield "a complex", complex(valid, 5.0)
        yield "a complex with no imaginary part", complex(valid, 0.0)
        yield "np.complex128", np.complex128(valid)
        yield "np.complex64", np.complex64(valid)
        return
    a = np.asarray(valid, dtype=float)
    c = a.astype(complex)
    c.flat[0] += 5j
    yield "a complex128 array", c
    yield "a complex64 array", a.astype(np.complex64)
    yield "a complex array with no imaginary part", a.astype(complex)
    yield "a bool array", a != 0
    yield "an object array with a complex", np.array(with_first(a.tolist(), 1 + 5j), dtype=object)
    for what, x in [("a complex", a.flat[0] + 5j), ("np.complex128", np.complex128(a.flat[0])),
                    ("np.complex64", np.complex64(a.flat[0])), ("a bool", True), ("np.bool_", np.bool_(True))]:
        yield f"a list with {what}", with_first(a.tolist(), x)
        yield f"a tuple with {what}", tuple(with_first(a.tolist(), x))
    if a.ndim == 2:
        yield "a list of arrays, one complex", [c[0]] + list(a[1:])
        yield "a list of arrays, one bool", [a[0] != 0] + list(a[1:])
    if a.ndim == 2 and a.shape != (3, 3):
        # A jet given as a position to hold: (N,) alone.
        yield "a complex position", c[0]
        yield "a bool position", a[0] != 0
        yield "a position list with a bool", [True] + a[0, 1:].tolist()


CASES = [
    (what, name, form, value)
    for what, call, args in calls()
    for name in args
    for form, value in not_real(args[name])
]


def test_the_valid_arguments_give_commands() -> None:
    # The cases below differ from these in one argument: without that, a refusal proves nothing.
    for what, call, args in calls():
        assert call(**args) is not None, what
        # Other real dtypes are still numbers.
        single = {k: (np.asarray(v).astype(np.float32) if np.ndim(v) else v) for k, v in args.items()}
        assert call(**single) is not None, what
    # Integers too: in lists, tuples and integer arrays.
    assert load().control([0, 0, 0], [0, 0, 0], np.array([0, 0, 1]), (0, 0, 0), [1, 2, 3]).tension > 0


@pytest.mark.parametrize("what,name,form,value", CASES, ids=[f"{c[0]}-{c[1]}-{c[2]}" for c in CASES])
def test_not_real_numbers_are_type_errors_naming_the_argument(what: str, name: str, form: str, value: Any) -> None:
    call, args = next((c, a) for w, c, a in calls() if w == what)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # NumPy's ComplexWarning would mean the part was read
        with pytest.raises(TypeError) as info:
            call(**{**args, name: value})
    message = str(info.value)
    assert f"`{name}" in message, message
    assert ("complex" in message) == ("complex" in form), message
    assert ("bool" in message) == ("bool" in form), message


def test_the_users_cases() -> None:
    ld = load()
    s = LOAD_STATE
    with pytest.raises(TypeError, match="`p_l` must hold real numbers, got an array of dtype complex128"):
        ld.control(np.array([0.1 + 5j, -0.2, 0.3]), s["v_l"], s["r_l"], s["omega_l"], np.zeros(3))
    with pytest.raises(TypeError, match="`r_l` must hold real numbers, got an array of dtype bool"):
        ld.control(s["p_l"], s["v_l"], np.array([False, False, True]), s["omega_l"], np.zeros(3))
    with pytest.raises(TypeError, match=r"`p_l\[0\]` must be a real number, got bool True"):
        ld.control([True, False, True], s["v_l"], s["r_l"], s["omega_l"], np.zeros(3))
    with pytest.raises(TypeError, match=r"`reference\[2\]\[1\]` must be a real number, got complex"):
        ref = jet(ld.JET_LEN, 3).tolist()
        ref[2][1] = 0.5j
        ld.control(s["p_l"], s["v_l"], s["r_l"], s["omega_l"], ref)
