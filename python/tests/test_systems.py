"""Every system, law, shaping set and interface of the runtime through the typed classes,
checked against `slung.evaluate` (one implementation behind both, reached two ways), and the
observers' stepping."""

from __future__ import annotations

from typing import Any, Dict, List

import numpy as np
import pytest

import slung
from conftest import assert_close, random_unit, typed_outputs

RNG = np.random.default_rng(7)


def rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q @ np.diag(np.sign(np.diag(r)))
    return q if np.linalg.det(q) > 0 else -q


def load_state(rng: np.random.Generator) -> Dict[str, List[float]]:
    r = random_unit(rng)
    r[2] = abs(r[2]) + 0.5
    r /= np.linalg.norm(r)
    w = np.cross(r, rng.normal(size=3))
    return {
        "p_l": rng.normal(scale=0.5, size=3).tolist(), "v_l": rng.normal(scale=0.3, size=3).tolist(),
        "r_l": r.tolist(), "omega_l": w.tolist(),
    }


def request(system: str, law: str, shaping: str, rng: np.random.Generator, interface: str = "rates") -> Dict[str, Any]:
    params: Dict[str, Any] = {"g": 9.81}
    params.update({"k1": 1.2, "k2": 1.6} if law == "linear" else {"k": 1.0})
    if system in ("quad2d", "quad3d"):
        params.update({"k_r": 1.3, "w": 2.0})
        dim = 2 if system == "quad2d" else 3
        state: Dict[str, Any] = {"p": rng.normal(size=dim).tolist(), "v": rng.normal(size=dim).tolist()}
        if system == "quad2d":
            state["theta"] = 0.2
        else:
            state["R"] = rotation(rng).reshape(-1).tolist()
        jet = (slung.Quad2dController if system == "quad2d" else slung.Quad3dController).JET_LEN
    else:
        params.update({"m": 1.5, "m_l": 0.3, "L": 1.1, "k_r": 2.0, "w_r": 1.5, "k_w": 3.0, "w_w": 0.8})
        params.update({"k_d": 5.0, "d_max": 2.5, "k_a": 5.0, "a_max": 3.0})
        state = load_state(rng)
        jet = slung.LoadController.JET_LEN
        dim = 3
        if system == "load_quadrotor":
            params.update({"k_b": 4.0, "w_b": 2.0, "k_yaw": 0.5, "yaw": 0.3, "k_Omega": 6.0, "w_Omega": 0.5,
                           "J": [0.02, 0.021, 0.04]})
            state["R"] = rotation(rng).reshape(-1).tolist()
            state["Omega"] = rng.normal(size=3).tolist()
            # The rates outputs need p* to p*⁽⁵⁾, the torque p*⁽⁶⁾ as well (docs/eval.md).
            jet = slung.LoadQuadrotorController.JET_LEN - (interface == "rates")
    case: Dict[str, Any] = {
        "system": system, "law": law, "shaping": shaping if law == "bounded" else "none",
        "params": params, "state": state,
        "reference": (rng.normal(scale=0.2, size=(jet, dim))).tolist(),
    }
    if system == "load_quadrotor":
        case["interface"] = interface
    if system in ("load", "load_quadrotor"):
        case["estimates"] = {"z_d": rng.normal(size=3).tolist(), "z_a": rng.normal(size=3).tolist()}
    return case


LAWS = [("linear", "none")] + [("bounded", s) for s in slung.SHAPINGS]
CASES = [
    (system, law, shaping, interface)
    for system in ("quad2d", "quad3d", "load", "load_quadrotor")
    for law, shaping in LAWS
    for interface in (slung.INTERFACES if system == "load_quadrotor" else ("rates",))
]


@pytest.mark.parametrize("system,law,shaping,interface", CASES)
def test_typed_classes_and_evaluate_agree(system: str, law: str, shaping: str, interface: str) -> None:
    for _ in range(5):
        case = request(system, law, shaping, RNG, interface)
        answer = slung.evaluate(case)
        try:
            got = typed_outputs(case)
        except slung.ParamError as e:
            # A system without this shaping set refuses it by name, in both ways.
            assert e.name == "shaping" and answer["error"] == str(e)
            return
        assert "error" not in answer, answer["error"]
        for name, value in answer["outputs"].items():
            assert_close(f"{system} {law} {shaping} {name}", got[name], value, rel=1e-12)


@pytest.mark.parametrize("law,shaping", LAWS)
def test_lyapunov_identity_holds_through_python(law: str, shaping: str) -> None:
    # V̇ from the generator equals its closed form (5.7) with the estimates' error terms.
    for _ in range(20):
        out = typed_outputs(request("load", law, shaping, RNG))
        assert abs(out["dV"] - out["dV_formula"]) <= 1e-9 * max(1.0, abs(out["dV"]))


def quadrotor() -> slung.LoadQuadrotorController:
    return slung.LoadQuadrotorController(
        g=9.81, m=1.5, m_l=0.3, rope_length=1.1, k_r=2.0, w_r=1.5, k_w=3.0, w_w=0.8, k_b=4.0,
        w_b=2.0, k_omega=6.0, w_omega=0.5, inertia=[0.02, 0.021, 0.04], law=slung.Bounded(k=1.0, shaping="c5"),
        observer=slung.Observer.DEFAULT,
    )


@pytest.mark.parametrize("interface", slung.INTERFACES)
def test_flight_command_is_the_full_commands_part(interface: str) -> None:
    c = quadrotor()
    s = load_state(RNG)
    R, Omega = rotation(RNG), RNG.normal(size=3)
    ref = RNG.normal(scale=0.2, size=(c.JET_LEN, 3))
    z = slung.Estimates([0.1, 0.0, -0.2], [0.0, 0.3, 0.0])
    full = c.control(*s.values(), R, Omega, ref, estimates=z)
    flight = c.command(interface, *s.values(), R, Omega, ref, estimates=z)
    assert flight.interface == interface
    assert flight.thrust == pytest.approx(full.thrust, rel=1e-12)
    expected = full.body_rates if interface == "rates" else full.torque
    np.testing.assert_allclose(flight.vector, expected, rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(flight.estimate.d_hat, full.estimate.d_hat, rtol=1e-12)
    with pytest.raises(slung.ParamError) as info:
        c.command("thrust", *s.values(), R, Omega, ref)
    assert info.value.name == "interface"


def test_adaptive_load_controller_advances_its_estimates_by_one_euler_step() -> None:
    ctrl = slung.LoadController(
        g=9.81, m=1.0, m_l=0.3, rope_length=1.2, k_r=2.0, w_r=1.5, k_w=3.0, w_w=0.8,
        law=slung.Bounded(k=1.0, shaping="c3"), observer=slung.Observer.DEFAULT,
    )
    adaptive = slung.AdaptiveLoadController(ctrl, 0.01)
    s = load_state(RNG)
    ref = np.zeros(3)
    z0 = adaptive.estimates
    cmd = adaptive.step(*s.values(), ref)
    same = ctrl.control(*s.values(), ref, estimates=z0)
    np.testing.assert_array_equal(cmd.tau, same.tau)
    expected = z0.advanced(cmd.estimate.rate, 0.01)
    np.testing.assert_array_equal(adaptive.estimates.z_d, expected.z_d)
    np.testing.assert_array_equal(adaptive.estimates.z_a, expected.z_a)
    assert np.any(adaptive.estimates.z_d != 0)
    # An error changes nothing.
    before = adaptive.estimates
    with pytest.raises(slung.errors.NotUnit):
        adaptive.step(s["p_l"], s["v_l"], [0.0, 0.0, 2.0], s["omega_l"], ref)
    np.testing.assert_array_equal(adaptive.estimates.z_d, before.z_d)
    adaptive.reset()
    assert not np.any(adaptive.estimates.z_d)
    with pytest.raises(slung.ParamError) as info:
        slung.AdaptiveLoadController(ctrl, 0.0)
    assert info.value.name == "period"


def test_adaptive_quadrotor_matches_evaluate_with_a_period() -> None:
    c = quadrotor()
    adaptive = slung.AdaptiveLoadQuadrotorController(c, 0.005)
    case = request("load_quadrotor", "bounded", "c5", RNG)
    adaptive.estimates = slung.Estimates(case["estimates"]["z_d"], case["estimates"]["z_a"])
    case["params"].update({"m": 1.5, "k_b": 4.0, "w_b": 2.0, "k_Omega": 6.0, "w_Omega": 0.5,
                           "J": [0.02, 0.021, 0.04], "k_yaw": 0.0, "yaw": 0.0})
    case["period"] = 0.005
    s = case["state"]
    ref = np.vstack([case["reference"], np.zeros((1, 3))])
    flight = adaptive.step("rates", s["p_l"], s["v_l"], s["r_l"], s["omega_l"],
                           np.reshape(s["R"], (3, 3)), s["Omega"], ref)
    out = slung.evaluate(case)["outputs"]
    assert_close("thrust", flight.thrust, out["thrust"], rel=1e-12)
    assert_close("body_rates", flight.vector, out["body_rates"], rel=1e-12)
    assert_close("z_d_next", adaptive.estimates.z_d, out["z_d_next"], rel=1e-12)
    assert_close("z_a_next", adaptive.estimates.z_a, out["z_a_next"], rel=1e-12)


def test_commands_convert_to_dicts_of_arrays() -> None:
    ctrl = slung.LoadController(
        g=9.81, m=1.0, m_l=0.3, rope_length=1.2, k_r=2.0, w_r=1.5, k_w=3.0, w_w=0.8, law=slung.Linear(1.0, 1.5)
    )
    cmd = ctrl.control(*load_state(RNG).values(), np.zeros(3))
    d = cmd.to_dict()
    assert d["tension"] == cmd.tension and isinstance(d["tau"], np.ndarray)
    np.testing.assert_array_equal(d["tau"], cmd.tau)
    assert set(d) >= {"vehicle_force", "tau", "slack", "lyapunov_dot_formula"}
    assert ctrl.instance == "linear"
    assert "Linear(k1=1.0, k2=1.5)" == repr(slung.Linear(1.0, 1.5))


def test_protocol_and_names_come_from_the_generator() -> None:
    assert slung.PROTOCOL == 2
    assert "c3" in slung.SHAPINGS and "thesis" in slung.SHAPINGS
    assert slung.INTERFACES == ("rates", "torque")


def test_switches_change_sign_where_the_bounded_law_changes_piece() -> None:
    # Near the reference every σ is on its inner piece; 3 m off, saturated: some switching
    # function x − c changes sign between the two, and the linear law has none.
    kw = dict(g=9.81, m=1.0, m_l=0.3, rope_length=1.2, k_r=2.0, w_r=1.5, k_w=3.0, w_w=0.8)
    bounded = slung.LoadController(**kw, law=slung.Bounded(k=1.0, shaping="thesis"))
    linear = slung.LoadController(**kw, law=slung.Linear(1.0, 1.5))
    r, z = [0.0, 0.0, 1.0], np.zeros(3)
    near = bounded.switches([0.01, 0.0, 0.0], z, r, z, np.zeros(3))
    far = bounded.switches([3.0, 0.0, 0.0], z, r, z, np.zeros(3))
    assert near.shape == far.shape and near.size > 0 and np.all(np.isfinite(near))
    assert np.any(np.sign(near) != np.sign(far))
    assert linear.switches([3.0, 0.0, 0.0], z, r, z, np.zeros(3)).size == 0
    quad = slung.Quad3dController(g=9.81, k_r=1.0, w=1.0, law=slung.Bounded(k=1.0, shaping="c3"))
    q_near = quad.switches([0.01, 0.0, 0.0], z, np.eye(3), np.zeros(3))
    q_far = quad.switches([3.0, 0.0, 0.0], z, np.eye(3), np.zeros(3))
    assert np.any(np.sign(q_near) != np.sign(q_far))
    quad2 = slung.Quad2dController(g=9.81, k_r=1.0, w=1.0, law=slung.Bounded(k=1.0, shaping="c3"))
    assert quad2.switches([3.0, 0.0], [0.0, 0.0], 0.0, np.zeros(2)).size > 0
    lq = quadrotor()
    assert lq.switches([3.0, 0.0, 0.0], z, r, z, np.eye(3), z, np.zeros(3)).size > 0


@pytest.mark.parametrize("system", ["quad3d", "load_quadrotor"])
def test_evaluate_takes_numpy_rotations_and_one_long_jet(system: str) -> None:
    # `R` as a (3, 3) NumPy array reaches `slung eval` as three rows (`tolist()`): the matrix
    # its 9 numbers give row by row. A jet of 7 vectors, sent to every system and interface,
    # gives the answer of the entries each chain needs (docs/eval.md).
    for interface in slung.INTERFACES if system == "load_quadrotor" else ("rates",):
        case = request(system, "bounded", "c5" if system == "load_quadrotor" else "c3", RNG, interface)
        rot = np.reshape(case["state"]["R"], (3, 3))
        assert not np.allclose(rot, rot.T), "a rotation that is not symmetric"
        want = slung.evaluate(case)["outputs"]
        as_rows = dict(case, state=dict(case["state"], R=rot))
        assert slung.evaluate(as_rows)["outputs"] == want
        transposed = dict(case, state=dict(case["state"], R=rot.T))
        assert slung.evaluate(transposed)["outputs"] != want
        jet = np.asarray(case["reference"])
        seven = np.vstack([jet, RNG.normal(scale=0.2, size=(7 - len(jet), 3))])
        assert slung.evaluate(dict(as_rows, reference=seven))["outputs"] == want
        short = slung.evaluate(dict(case, reference=jet[:-1]))["error"]
        assert f"`reference` has {len(jet) - 1} vectors, expected {len(jet)}" in short
        bad = slung.evaluate(dict(case, state=dict(case["state"], R=rot[:2])))["error"]
        assert "`state.R` has 2 rows" in bad


@pytest.mark.parametrize("system", ["quad2d", "load"])
def test_evaluate_uses_the_entries_of_a_long_jet_the_chain_needs(system: str) -> None:
    for _ in range(3):
        case = request(system, "linear", "none", RNG)
        dim = 2 if system == "quad2d" else 3
        seven = np.vstack([case["reference"], RNG.normal(size=(7 - len(case["reference"]), dim))])
        assert slung.evaluate(dict(case, reference=seven))["outputs"] == slung.evaluate(case)["outputs"]


def test_a_zero_observer_gain_turns_its_estimate_off_and_needs_no_bound() -> None:
    # Observer(k_d=0, d_max=0, …): accepted, and the commands are Observer.OFF's for that
    # estimate whatever its observer state; a bound with its gain on is still checked.
    z = slung.Estimates([0.3, -0.1, 0.2], [0.0, 0.4, -0.1])
    s = load_state(RNG)
    ref = np.array([0.0, 0.0, 0.5])
    lq_kw: Dict[str, Any] = dict(g=9.81, m=1.5, m_l=0.3, rope_length=1.1, k_r=2.0, w_r=1.5, k_w=3.0, w_w=0.8,
                                 k_b=4.0, w_b=2.0, k_omega=6.0, w_omega=0.5, inertia=[0.02, 0.021, 0.04],
                                 law=slung.Bounded(k=1.0, shaping="c5"))
    load_kw = {k: lq_kw[k] for k in ("g", "m", "m_l", "rope_length", "k_r", "w_r", "k_w", "w_w", "law")}

    def commands(observer: slung.Observer, estimates: slung.Estimates) -> List[Dict[str, Any]]:
        load = slung.LoadController(**load_kw, observer=observer)
        lq = slung.LoadQuadrotorController(**lq_kw, observer=observer)
        out = []
        for c in (load.control(*s.values(), ref, estimates=estimates),
                  lq.control(*s.values(), np.eye(3), np.zeros(3), ref, estimates=estimates)):
            e = c.estimate
            out.append(dict(c.to_dict(), d_hat=e.d_hat, a_hat=e.a_hat, dz_d=e.rate.z_d, dz_a=e.rate.z_a))
        return out

    def same(a: List[Dict[str, Any]], b: List[Dict[str, Any]]) -> bool:
        return all(set(x) == set(y) and all(np.array_equal(x[k], y[k]) for k in x) for x, y in zip(a, b))

    both_off = commands(slung.Observer(k_d=0.0, d_max=0.0, k_a=0.0, a_max=0.0), z)
    assert same(both_off, commands(slung.Observer.OFF, slung.Estimates()))
    assert all(not np.any(c[k]) for c in both_off for k in ("d_hat", "a_hat", "dz_d", "dz_a"))
    load_off = commands(slung.Observer(k_d=0.0, d_max=0.0, k_a=5.0, a_max=3.0), z)
    want = commands(slung.Observer(k_d=0.0, d_max=1.0, k_a=5.0, a_max=3.0), slung.Estimates(None, z.z_a))
    assert same(load_off, want)
    assert not same(load_off, both_off), "the rope estimate is on"
    with pytest.raises(slung.ParamError) as info:
        slung.LoadController(**load_kw, observer=slung.Observer(k_d=5.0, d_max=0.0, k_a=0.0, a_max=0.0))
    assert info.value.name == "d_max" and str(info.value) == "invalid parameter `d_max` = 0: must be finite and > 0"
