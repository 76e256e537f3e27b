"""One load on N ropes below N vehicles (docs/load_team.md): `slung.simulate` with
`system = "load_team"`, `slung.LoadTeamController` against `slung.evaluate` (one implementation
reached two ways), the hanging equilibrium, and refused inputs."""

from __future__ import annotations

from typing import Any, Dict, List

import numpy as np
import pytest

import slung
from conftest import assert_close, law, observer

SIZES = (2, 3, 4)
G = 9.81


def rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q @ np.diag(np.sign(np.diag(r)))
    return q if np.linalg.det(q) > 0 else -q


def aligned(axis: np.ndarray) -> np.ndarray:
    """A rotation whose third column (b₃) is along `axis`."""
    b3 = axis / np.linalg.norm(axis)
    b1 = np.array([1.0, 0.0, 0.0]) - b3[0] * b3
    b1 /= np.linalg.norm(b1)
    return np.column_stack([b1, np.cross(b3, b1), b3])


# --- slung.simulate ------------------------------------------------------------------------


def team_experiment(n: int, **keys: Any) -> Dict[str, Any]:
    config: Dict[str, Any] = {
        "system": "load_team", "vehicles": n, "scenario": "circle", "duration": 2.0,
        "output": {"plots": False},
    }
    config.update(keys)
    return config


@pytest.mark.parametrize("n", SIZES)
def test_a_team_flies_the_circle_with_n_vehicles_and_ropes(n: int) -> None:
    sim = slung.simulate(team_experiment(n))
    assert not sim.ended_early and sim.errors == []
    s = sim.summary
    assert s["system"] == "load_team" and s["vehicles"] == n and sim.runs[0].vehicles == n
    assert len(s["per_vehicle"]) == n and len(s["per_rope"]) == n
    for v in s["per_vehicle"]:
        assert set(v) == {"thrust_max_n", "thrust_mean_n", "max_tilt_deg", "saturation_fraction"}
        # Each vehicle carries its weight and part of the load's (0.75 kg, 1 kg).
        assert 0.75 * G < v["thrust_mean_n"] <= v["thrust_max_n"] < 16.0
        assert v["saturation_fraction"] == 0.0
    for rope in s["per_rope"]:
        assert set(rope) == {"min_tension_n", "max_tension_n", "slack_samples", "slack_events", "retensions"}
        assert 0.0 < rope["min_tension_n"] <= rope["max_tension_n"]
        assert rope["slack_events"] == 0 and rope["slack_samples"] == 0
    # The spread keeps the vehicles apart (0.5 m from the load's vertical: ≥ 0.69 m for N = 4).
    assert 0.5 < s["min_vehicle_separation_m"] < 1.1
    assert s["runs"][0]["per_rope"] == s["per_rope"]

    ch, t = sim.channels, sim.channels["t"]
    assert t.dtype == np.float64 and t.shape == (201,) and t[-1] == pytest.approx(2.0)
    assert all(c.shape == t.shape for c in ch.values())
    for i in range(1, n + 1):
        for name in (f"p_{i}_x", f"v_{i}_z", f"tilt_{i}_deg", f"thrust_{i}_n", f"saturated_{i}",
                     f"taut_{i}", f"tension_{i}_n", f"U_{i}_x", f"T_{i}_cmd"):
            assert name in ch, name
    assert f"p_{n + 1}_x" not in ch and f"tension_{n + 1}_n" not in ch
    assert sim.units[f"tension_{n}_n"] == "N" and sim.units[f"p_{n}_x"] == "m"

    p = sim.per_vehicle("p_{i}")
    assert p.shape == (201, n, 3)
    np.testing.assert_array_equal(p[:, n - 1, 2], ch[f"p_{n}_z"])
    tension = sim.per_vehicle("tension_{i}_n")
    assert tension.shape == (201, n) and np.all(tension > 0)
    assert tension.min() == pytest.approx(min(r["min_tension_n"] for r in s["per_rope"]))
    # The vehicles stay above the load, each on its rope of 1 m.
    rope = p - np.stack([ch["p_l_x"], ch["p_l_y"], ch["p_l_z"]], axis=-1)[:, None, :]
    np.testing.assert_allclose(np.linalg.norm(rope, axis=-1), 1.0, atol=1e-6)
    assert np.all(rope[..., 2] > 0.5)


def test_an_experiment_of_a_team_runs_as_its_dict() -> None:
    e = slung.Experiment(**team_experiment(3, controller={"interface": "torque"}))
    a, b = slung.simulate(e), slung.simulate(e.to_dict())
    assert a.summary["interface"] == "torque" and a.summary["vehicles"] == 3
    assert a.channels.keys() == b.channels.keys()
    for k in a.channels:
        np.testing.assert_array_equal(a.channels[k], b.channels[k])
    four = slung.simulate(e.replace(vehicles=4))
    assert four.summary["vehicles"] == 4 and len(four.summary["per_rope"]) == 4


@pytest.mark.parametrize("vehicles", [5, 1, 0, -2])
def test_a_team_of_a_size_not_generated_is_refused_naming_vehicles(vehicles: int) -> None:
    config = team_experiment(3, vehicles=vehicles)
    for call in (lambda: slung.simulate(config), lambda: slung.Experiment(**config)):
        with pytest.raises(slung.ParamError, match="vehicles") as e:
            call()
        assert e.value.name == "vehicles"


def test_per_vehicle_names_what_it_cannot_stack() -> None:
    team = slung.simulate(team_experiment(2, duration=0.2))
    with pytest.raises(KeyError, match="nope_1"):
        team.per_vehicle("nope_{i}")
    with pytest.raises(ValueError, match="{i}"):
        team.per_vehicle("tension")
    one = slung.simulate({"duration": 0.2, "output": {"plots": False}})
    assert one.runs[0].vehicles is None
    with pytest.raises(ValueError, match="not a team run"):
        one.per_vehicle("p_{i}")


# --- slung.LoadTeamController against slung.evaluate ----------------------------------------


def team_request(n: int, interface: str, law_name: str, rng: np.random.Generator) -> Dict[str, Any]:
    """A random state of N ropes within ~35° of up, rates ⊥ ropes, random attitudes and body
    rates, observers' states, different masses, lengths and shares."""
    r = np.column_stack([rng.uniform(-0.7, 0.7, size=(n, 2)), np.ones(n)])
    r /= np.linalg.norm(r, axis=1, keepdims=True)
    w = rng.normal(size=(n, 3))
    w -= np.sum(w * r, axis=1, keepdims=True) * r
    params: Dict[str, Any] = {
        "g": G, "m": rng.uniform(0.5, 1.0, size=n).tolist(), "m_l": 1.2,
        "L": rng.uniform(0.8, 1.3, size=n).tolist(), "share": rng.uniform(0.5, 1.5, size=n).tolist(),
        "spread": 1.5, "spread_yaw": 0.3, "k_r": 2.0, "w_r": 15.0, "k_w": 3.0, "w_w": 1.0,
        "k_b": 10.0, "w_b": 3.0, "k_yaw": 0.5, "yaw": 0.2, "k_Omega": 6.0, "w_Omega": 0.5,
        "J": [0.0053, 0.0049, 0.0098], "k_d": 4.0, "d_max": 2.0, "k_a": 3.0, "a_max": 2.5,
    }
    params.update({"k1": 1.2, "k2": 1.6} if law_name == "linear" else {"k": 1.0})
    return {
        "system": "load_team", "law": law_name, "shaping": "c5" if law_name == "bounded" else "none",
        "interface": interface, "params": params,
        "state": {
            "p_l": rng.normal(scale=0.3, size=3).tolist(), "v_l": rng.normal(scale=0.3, size=3).tolist(),
            "r": r.tolist(), "omega": w.tolist(),
            "R": [rotation(rng).reshape(-1).tolist() for _ in range(n)],
            "Omega": rng.normal(size=(n, 3)).tolist(),
        },
        "estimates": {"z_d": rng.normal(size=3).tolist(), "z_a": rng.normal(size=(n, 3)).tolist()},
        "reference": rng.normal(scale=0.2, size=(slung.LoadTeamController.JET_LEN, 3)).tolist(),
    }


def team_controller(case: Dict[str, Any]) -> slung.LoadTeamController:
    p = case["params"]
    return slung.LoadTeamController(
        vehicles=len(case["state"]["r"]), interface=case["interface"], g=p["g"], m=np.array(p["m"]),
        m_l=p["m_l"], rope_length=p["L"], share=p["share"], spread=p["spread"],
        spread_yaw=p["spread_yaw"], k_r=p["k_r"], w_r=p["w_r"], k_w=p["k_w"], w_w=p["w_w"],
        k_b=p["k_b"], w_b=p["w_b"], k_yaw=p["k_yaw"], yaw=p["yaw"], k_omega=p["k_Omega"],
        w_omega=p["w_Omega"], inertia=p["J"], law=law(case), observer=observer(p),
    )


def typed_team_outputs(case: Dict[str, Any]) -> Dict[str, Any]:
    """The request through `LoadTeamController`, named as `slung eval` names its outputs."""
    s, z = case["state"], case["estimates"]
    n = len(s["r"])
    c = team_controller(case)
    cmd = c.control(
        np.array(s["p_l"]), s["v_l"], np.array(s["r"]), np.array(s["omega"]), np.array(case["reference"]),
        R=np.reshape(s["R"], (n, 3, 3)), Omega=np.array(s["Omega"]),
        estimates=slung.LoadTeamEstimates(n, z_d=z["z_d"], z_a=np.array(z["z_a"])),
    )
    assert cmd.interface == case["interface"] and cmd.vehicles == n
    out: Dict[str, Any] = {
        "U": cmd.vehicle_force, "U_l": cmd.force_l, "mu": cmd.cable_force, "T": cmd.tension,
        "slack": cmd.slack, "d_hat": cmd.estimate.d_hat, "a_hat": cmd.estimate.a_hat,
        "dz_d": cmd.estimate.rate.z_d, "dz_a": cmd.estimate.rate.z_a,
    }
    if case["interface"] == "force":
        assert cmd.thrust is None and cmd.body_rates is None and cmd.torque is None
        assert cmd.force is not None
        np.testing.assert_array_equal(cmd.force, cmd.vehicle_force)
    else:
        assert cmd.force is None
        out["thrust"] = cmd.thrust
        if case["interface"] == "rates":
            assert cmd.torque is None
            out["body_rates"] = cmd.body_rates
        else:
            assert cmd.body_rates is None
            out["torque"] = cmd.torque
    return out


def compare(case: Dict[str, Any]) -> None:
    answer = slung.evaluate(case)
    assert "error" not in answer, answer.get("error")
    expected = answer["outputs"]
    got = typed_team_outputs(case)
    assert set(got) == set(expected), (sorted(got), sorted(expected))
    for name, value in expected.items():
        if name == "slack":
            assert got[name].dtype == np.bool_ and got[name].tolist() == value, name
        else:
            # One implementation behind both: the same numbers, bit for bit.
            assert_close(name, got[name], value, rel=0.0)


def test_three_quadrotors_on_rates_match_slung_evaluate() -> None:
    rng = np.random.default_rng(31)
    for _ in range(20):
        for law_name in ("bounded", "linear"):
            case = team_request(3, "rates", law_name, rng)
            compare(case)
            shapes = typed_team_outputs(case)
            assert shapes["thrust"].shape == (3,) and shapes["body_rates"].shape == (3, 3)
            assert shapes["mu"].shape == (3, 3) and shapes["a_hat"].shape == (3, 3)


@pytest.mark.parametrize("n", SIZES)
@pytest.mark.parametrize("interface", ["force", "rates", "torque"])
def test_every_size_and_interface_matches_slung_evaluate(n: int, interface: str) -> None:
    rng = np.random.default_rng(100 * n + len(interface))
    for _ in range(5):
        compare(team_request(n, interface, "bounded", rng))


def test_the_documented_request_is_the_typed_command() -> None:
    """docs/eval.md's example (three vehicles 120° apart, level, no observers)."""
    c = slung.LoadTeamController(
        vehicles=3, g=G, m=0.75, m_l=1.0, rope_length=1.0, k_r=2.0, w_r=15.0, k_w=3.0, w_w=1.0,
        k_b=10.0, w_b=3.0, spread=1.9, law=slung.Bounded(k=1.0, shaping="c5"),
    )
    assert (c.vehicles, c.interface, c.instance) == (3, "rates", "bounded_c5")
    s30, c30 = 0.5, np.sqrt(3) / 2
    r = [[s30, 0, c30], [-s30 / 2, s30 * c30, c30], [-s30 / 2, -s30 * c30, c30]]
    cmd = c.control([0.1, 0, 2], np.zeros(3), r, np.zeros((3, 3)), np.array([0.0, 0.0, 2.0]),
                    R=np.tile(np.eye(3), (3, 1, 1)))
    assert cmd.thrust is not None
    np.testing.assert_allclose(cmd.thrust, [10.725864653782644, 10.567088734418206, 10.567088734418206], rtol=1e-12)
    np.testing.assert_allclose(cmd.tension, [3.7485697370417808, 3.7985697370417806, 3.798569737041781], rtol=1e-12)
    np.testing.assert_allclose(cmd.force_l, [-0.2, 0.0, 9.81], rtol=1e-12)
    assert not cmd.slack.any()
    d = cmd.to_dict()
    assert set(d) == {"interface", "force_l", "cable_force", "vehicle_force", "tension", "slack", "thrust", "body_rates"}


def test_estimates_advance_as_the_observers_rates_say() -> None:
    case = team_request(4, "rates", "bounded", np.random.default_rng(5))
    n, s = 4, case["state"]
    c = team_controller(case)
    z = slung.LoadTeamEstimates(4)
    assert z.vehicles == 4 and z.z_a.shape == (4, 3) and not z.z_a.any() and not z.z_d.any()
    cmd = c.control(s["p_l"], s["v_l"], s["r"], s["omega"], case["reference"],
                    R=np.reshape(s["R"], (n, 3, 3)), estimates=z)
    nxt = z.advanced(cmd.estimate.rate, 0.004)
    np.testing.assert_array_equal(nxt.z_a, 0.004 * cmd.estimate.rate.z_a)
    np.testing.assert_array_equal(nxt.z_d, 0.004 * cmd.estimate.rate.z_d)
    assert np.any(nxt.z_a != 0.0)
    with pytest.raises(ValueError, match="3 vehicles"):
        z.advanced(slung.LoadTeamEstimates(3), 0.1)


# --- the hanging equilibrium ----------------------------------------------------------------


@pytest.mark.parametrize("n", SIZES)
@pytest.mark.parametrize("interface", ["force", "rates", "torque"])
def test_at_hover_each_vehicle_carries_its_weight_and_its_rope(n: int, interface: str) -> None:
    """At rest on the setpoint with r_i = r_i* (μ_i/‖μ_i‖, which does not depend on r) and
    each thrust axis along its force: each force (and thrust) is the vehicle's weight plus its
    rope's tension, and the tensions carry the load (as tests/load_team.rs checks in Rust)."""
    rng = np.random.default_rng(n)
    m = rng.uniform(0.5, 1.0, size=n)
    m_l = 1.4
    c = slung.LoadTeamController(
        vehicles=n, interface=interface, g=G, m=m, m_l=m_l, rope_length=rng.uniform(0.8, 1.3, size=n),
        share=rng.uniform(0.5, 1.5, size=n), spread=2.0, spread_yaw=0.4, k_r=2.0, w_r=15.0,
        k_w=3.0, w_w=1.0, k_b=10.0, w_b=3.0, k_omega=6.0, w_omega=0.5,
        inertia=[0.0053, 0.0049, 0.0098], law=slung.Bounded(k=1.0, shaping="c5"),
    )
    p = np.array([0.3, -0.2, 2.0])
    ref = np.zeros((c.JET_LEN, 3))
    ref[0] = p
    up = np.tile([0.0, 0.0, 1.0], (n, 1))
    level = np.tile(np.eye(3), (n, 1, 1))
    zeros = np.zeros((n, 3))
    mu = c.control(p, np.zeros(3), up, zeros, ref, R=level, Omega=zeros).cable_force
    r = mu / np.linalg.norm(mu, axis=1, keepdims=True)
    u = c.control(p, np.zeros(3), r, zeros, ref, R=level, Omega=zeros).vehicle_force
    rot = np.stack([aligned(ui) for ui in u])
    cmd = c.control(p, np.zeros(3), r, zeros, ref, R=rot, Omega=zeros)
    e3 = np.array([0.0, 0.0, 1.0])
    want = cmd.tension[:, None] * r + (m * G)[:, None] * e3
    np.testing.assert_allclose(cmd.vehicle_force, want, rtol=0, atol=1e-12 * np.abs(want).max())
    assert np.all(cmd.tension > 0) and not cmd.slack.any()
    np.testing.assert_allclose(cmd.tension[:, None] * r, mu, atol=1e-12)
    carried = (cmd.tension[:, None] * r).sum(axis=0)
    np.testing.assert_allclose(carried, m_l * G * e3, atol=1e-12 * m_l * G)
    np.testing.assert_allclose(cmd.force_l, G * e3, atol=1e-12)
    if interface != "force":
        assert cmd.thrust is not None
        np.testing.assert_allclose(cmd.thrust, np.linalg.norm(want, axis=1), rtol=1e-12)
    # The rates command keeps every vehicle where it is (nothing to turn towards).
    if interface == "rates":
        assert cmd.body_rates is not None
        np.testing.assert_allclose(cmd.body_rates[:, :2], 0.0, atol=1e-9)


# --- refused inputs -------------------------------------------------------------------------


def good_inputs(n: int) -> Dict[str, Any]:
    rng = np.random.default_rng(n + 40)
    case = team_request(n, "torque", "bounded", rng)
    s = case["state"]
    return {
        "p_l": np.array(s["p_l"]), "v_l": np.array(s["v_l"]), "r": np.array(s["r"]),
        "omega": np.array(s["omega"]), "reference": np.array(case["reference"]),
        "R": np.reshape(s["R"], (n, 3, 3)), "Omega": np.array(s["Omega"]),
    }


def torque_controller(n: int) -> slung.LoadTeamController:
    return team_controller(team_request(n, "torque", "bounded", np.random.default_rng(n + 40)))


@pytest.mark.parametrize("n", SIZES)
def test_a_non_finite_input_names_its_argument(n: int) -> None:
    c, good = torque_controller(n), good_inputs(n)
    c.control(**good)
    names = {"p_l": "p_l", "v_l": "v_l", "r": "r", "omega": "omega", "reference": "reference",
             "Omega": "Omega"}
    for arg, field in names.items():
        for bad_value in (np.nan, np.inf):
            bad = {k: v.copy() for k, v in good.items()}
            bad[arg].reshape(-1)[-1] = bad_value
            with pytest.raises(slung.NonFiniteInput) as e:
                c.control(**bad)
            assert e.value.field == field, (arg, e.value.field)


def test_inputs_that_are_no_rope_state_are_refused_by_kind() -> None:
    c, good = torque_controller(3), good_inputs(3)
    bad = dict(good, r=good["r"] * 1.01)
    with pytest.raises(slung.NotUnit) as e:
        c.control(**bad)
    assert e.value.field == "r"
    bad = dict(good, omega=good["omega"] + good["r"])
    with pytest.raises(slung.NotPerpendicular) as p:
        c.control(**bad)
    assert p.value.field == "omega"
    rot = good["R"].copy()
    rot[1] *= 1.1
    with pytest.raises(slung.NotRotation):
        c.control(**dict(good, R=rot))
    for err in (slung.NotUnit, slung.NotPerpendicular, slung.NotRotation, slung.NonFiniteInput):
        assert issubclass(err, slung.ControlError)


def test_wrong_shapes_name_the_argument_and_the_shape() -> None:
    c, good = torque_controller(3), good_inputs(3)
    for arg, value, shape in [
        ("r", np.zeros((2, 3)), r"\(3, 3\)"), ("r", np.zeros((4, 3)), r"\(3, 3\)"),
        ("omega", np.zeros(3), r"\(3, 3\)"), ("R", np.tile(np.eye(3), (4, 1, 1)), r"\(3, 3, 3\)"),
        ("R", np.eye(3), r"\(3, 3, 3\)"), ("Omega", [[0, 0, 0]] * 2, r"\(3, 3\)"),
        ("p_l", np.zeros(4), r"\(3,\)"), ("reference", np.zeros((3, 3)), "7, 3"),
    ]:
        with pytest.raises(ValueError, match=shape) as e:
            c.control(**dict(good, **{arg: value}))
        assert f"`{arg}`" in str(e.value)
    with pytest.raises(TypeError, match="real"):
        c.control(**dict(good, r=good["r"].astype(complex)))
    with pytest.raises(TypeError, match="`Omega`"):
        c.control(**{k: v for k, v in good.items() if k != "Omega"})
    with pytest.raises(TypeError, match="`R`"):
        c.control(**{k: v for k, v in good.items() if k != "R"})
    with pytest.raises(ValueError, match="4 vehicles"):
        c.control(**good, estimates=slung.LoadTeamEstimates(4))


def test_bad_parameters_are_param_errors_naming_them() -> None:
    base: Dict[str, Any] = dict(
        vehicles=3, g=G, m=0.75, m_l=1.0, rope_length=1.0, k_r=2.0, w_r=15.0, k_w=3.0, w_w=1.0,
        k_b=10.0, w_b=3.0, law=slung.Bounded(k=1.0, shaping="c5"),
    )
    slung.LoadTeamController(**base)
    for change, name in [
        ({"vehicles": 5}, "vehicles"), ({"vehicles": 1}, "vehicles"), ({"vehicles": -1}, "vehicles"),
        ({"m": [0.75, -1.0, 0.75]}, "m"), ({"m_l": 0.0}, "m_l"), ({"rope_length": np.nan}, "L"),
        ({"share": [1.0, 0.0, 1.0]}, "share"), ({"spread": np.inf}, "spread"),
        ({"interface": "thrust"}, "interface"), ({"interface": "torque"}, "inertia"),
        ({"interface": "torque", "inertia": [1, 1, 1]}, "k_omega"),
        ({"k_b": None}, "k_b"), ({"w_b": None}, "w_b"), ({"law": slung.Bounded(k=1.0, shaping="c3")}, "shaping"),
        ({"law": slung.Linear(k1=1.0, k2=3.0)}, "k2"),
    ]:
        with pytest.raises(slung.ParamError) as e:
            slung.LoadTeamController(**dict(base, **change))
        assert e.value.name == name, (change, e.value.name, str(e.value))
    five = pytest.raises(slung.ParamError, match="2, 3 or 4")
    with five:
        slung.LoadTeamEstimates(5)
    with pytest.raises(ValueError, match="3 numbers"):
        slung.LoadTeamController(**dict(base, m=[0.75, 0.75]))
    # On the force interface the quadrotors' gains are not needed.
    slung.LoadTeamController(**dict(base, interface="force", k_b=None, w_b=None))


def test_hostile_inputs_give_a_finite_command_or_a_documented_error() -> None:
    rng = np.random.default_rng(17)
    specials = [np.nan, np.inf, -np.inf, 0.0, 1e308, -1e308, 1e-320]
    c, good = torque_controller(3), good_inputs(3)
    outcomes = {"command": 0, "refused": 0}

    def hostile(v: np.ndarray) -> Any:
        kind = rng.integers(0, 8)
        if kind == 0:
            return rng.normal(size=tuple(int(x) for x in rng.integers(0, 5, size=rng.integers(0, 4))))
        if kind == 1:
            w = v.copy()
            w.reshape(-1)[rng.integers(0, w.size)] = rng.choice(specials)
            return w
        if kind == 2:
            return v.astype(np.float32)
        if kind == 3:
            return rng.choice(np.array([None, "abc", {"x": 1}, 3.0], dtype=object))
        if kind == 4:
            return v.tolist()
        if kind == 5:
            return v * float(10.0 ** rng.integers(-3, 4))
        return v

    for _ in range(400):
        args = {k: (hostile(v) if rng.random() < 0.3 else v) for k, v in good.items()}
        try:
            cmd = c.control(**args)
        except (slung.ControlError, ValueError, TypeError):
            outcomes["refused"] += 1
            continue
        outcomes["command"] += 1
        arrays: List[np.ndarray] = [cmd.force_l, cmd.cable_force, cmd.vehicle_force, cmd.tension]
        assert cmd.thrust is not None and cmd.torque is not None
        arrays += [cmd.thrust, cmd.torque, cmd.estimate.d_hat, cmd.estimate.a_hat]
        assert all(np.all(np.isfinite(a)) for a in arrays)
    assert outcomes["command"] > 50 and outcomes["refused"] > 50, outcomes


def test_this_build_has_the_team() -> None:
    """The package's default features include the team (python/Cargo.toml)."""
    assert slung.TEAM is True
    assert slung.TEAM_INTERFACES == ("force", "rates", "torque")

