"""Bad input: every typed error of the runtime arrives as its exception, with the runtime's
message (the same text `slung eval` answers with) and its fields as attributes."""

from __future__ import annotations

import math
from typing import Any, Dict

import numpy as np
import pytest

import slung
from slung import errors

LOAD = dict(g=9.81, m=1.0, m_l=0.3, rope_length=1.2, k_r=2.0, w_r=1.5, k_w=3.0, w_w=0.8)
STATE = dict(p_l=[0.1, -0.2, 0.3], v_l=[0.0, 0.0, 0.0], r_l=[0.0, 0.0, 1.0], omega_l=[0.0, 0.0, 0.0])


def request(**state: Any) -> Dict[str, Any]:
    p = {"g": 9.81, "m": 1.0, "m_l": 0.3, "L": 1.2, "k_r": 2.0, "w_r": 1.5, "k_w": 3.0, "w_w": 0.8, "k": 1.0}
    return {
        "system": "load", "law": "bounded", "shaping": "c3", "params": p,
        "state": {**STATE, **state}, "reference": [[0.0, 0.0, 0.0]] * 5,
    }


def controller() -> slung.LoadController:
    return slung.LoadController(**LOAD, law=slung.Bounded(k=1.0, shaping="c3"))


@pytest.mark.parametrize(
    "state,cls,field",
    [
        ({"p_l": [math.nan, 0.0, 0.0]}, errors.NonFiniteInput, "p_l"),
        ({"v_l": [0.0, math.inf, 0.0]}, errors.NonFiniteInput, "v_l"),
        ({"r_l": [0.0, 0.0, 1.1]}, errors.NotUnit, "r_l"),
        ({"omega_l": [0.0, 0.0, 0.5]}, errors.NotPerpendicular, "omega_l"),
    ],
)
def test_a_bad_state_raises_its_error_with_the_pipes_message(state: Dict[str, Any], cls: type, field: str) -> None:
    s = {**STATE, **state}
    with pytest.raises(cls) as info:
        controller().control(s["p_l"], s["v_l"], s["r_l"], s["omega_l"], np.zeros(3))
    e = info.value
    assert isinstance(e, slung.ControlError) and isinstance(e, slung.SlungError)
    assert e.field == field
    answer = slung.evaluate(request(**state))["error"]
    if cls is errors.NonFiniteInput:
        # The pipe refuses a NaN while reading the line, naming the JSON path.
        assert str(e).startswith(f"non-finite input `{field}` = ") and f"state.{field}[" in answer
    else:
        # One message for one error, whichever way the controller is reached.
        assert answer == str(e)


def test_nan_reference_is_refused() -> None:
    ref = np.zeros((5, 3))
    ref[3, 1] = math.nan
    with pytest.raises(errors.NonFiniteInput) as info:
        controller().control(*STATE.values(), ref)
    assert info.value.field == "dddp*" and math.isnan(info.value.value)


def test_free_fall_is_a_singular_force() -> None:
    # p̈* = −g e₃ asks for no force at all: ‖U‖ → 0 and r* is undefined (§3.3).
    quad = slung.Quad3dController(g=9.81, k_r=1.0, w=1.0, law=slung.Linear(k1=1.0, k2=1.5))
    ref = np.zeros((quad.JET_LEN, 3))
    ref[2] = [0.0, 0.0, -9.81]
    with pytest.raises(errors.SingularForce) as info:
        quad.control(np.zeros(3), np.zeros(3), np.eye(3), ref)
    assert info.value.field == "U" and info.value.norm < info.value.threshold
    assert "free fall" in str(info.value)


def test_a_matrix_that_is_not_a_rotation() -> None:
    quad = slung.Quad3dController(g=9.81, k_r=1.0, w=1.0, law=slung.Linear(k1=1.0, k2=1.5))
    with pytest.raises(errors.NotRotation) as info:
        quad.control(np.zeros(3), np.zeros(3), np.diag([1.0, 1.0, -1.0]), np.zeros(3))
    assert info.value.det == pytest.approx(-1.0)


def test_an_overflowing_command_is_refused_not_returned_as_nan() -> None:
    c = slung.LoadController(**LOAD, law=slung.Linear(k1=1.0, k2=1.5))
    with pytest.raises((errors.NonFiniteOutput, errors.SingularForce)):
        c.control([1e300, 0.0, 0.0], [1e300, 0.0, 0.0], [0.0, 0.0, 1.0], np.zeros(3), np.zeros(3))


@pytest.mark.parametrize(
    "change,name",
    [({"m": -1.0}, "m"), ({"rope_length": 0.0}, "L"), ({"k_w": math.nan}, "k_w"), ({"g": math.inf}, "g")],
)
def test_a_bad_parameter_is_named(change: Dict[str, float], name: str) -> None:
    with pytest.raises(slung.ParamError) as info:
        slung.LoadController(**{**LOAD, **change}, law=slung.Bounded(k=1.0, shaping="c3"))
    assert info.value.name == name and isinstance(info.value, ValueError)
    assert f"`{name}`" in str(info.value)


def test_law_gains_and_observer_bounds_are_checked() -> None:
    with pytest.raises(slung.ParamError) as info:
        slung.LoadController(**LOAD, law=slung.Linear(k1=1.0, k2=3.0))  # 4k1 ≤ k2²
    assert info.value.name in ("k1", "k2")
    with pytest.raises(slung.ParamError) as info:
        slung.LoadController(**LOAD, law=slung.Bounded(k=1.0, shaping="c3"), observer=slung.Observer(d_max=-1.0))
    assert info.value.name == "d_max"


def test_unknown_names_are_param_errors_that_list_the_choices() -> None:
    with pytest.raises(slung.ParamError) as info:
        slung.Bounded(k=1.0, shaping="c4")
    assert info.value.name == "shaping"
    assert all(s in str(info.value) for s in slung.SHAPINGS)
    with pytest.raises(TypeError):
        slung.LoadController(**LOAD, law="bounded")  # type: ignore[arg-type]


def test_wrong_shapes_name_the_argument() -> None:
    with pytest.raises(ValueError, match="`v_l` must have shape \\(3,\\)"):
        controller().control([0.0] * 3, [0.0] * 2, [0.0, 0.0, 1.0], [0.0] * 3, np.zeros(3))
    with pytest.raises(ValueError, match="`reference` must have shape \\(5, 3\\)"):
        controller().control([0.0] * 3, [0.0] * 3, [0.0, 0.0, 1.0], [0.0] * 3, np.zeros((4, 3)))


def test_a_slack_rope_is_reported_not_hidden() -> None:
    # The vehicle below the load: the rope would push, T_l < 0.
    cmd = controller().control([0.0] * 3, [0.0] * 3, [0.0, 0.0, -1.0], [0.0] * 3, np.zeros(3))
    assert cmd.slack and cmd.tension < 0
    assert np.all(np.isfinite(cmd.vehicle_force))


def test_evaluate_answers_errors_instead_of_raising() -> None:
    bad = request()
    bad["params"]["k_typo"] = 1.0
    assert "unknown key `params.k_typo`" in slung.evaluate(bad)["error"]
    assert "is NaN" in slung.evaluate(request(p_l=[math.nan, 0, 0]))["error"]
    with pytest.raises(TypeError):
        slung.evaluate("not a dict")  # type: ignore[arg-type]
