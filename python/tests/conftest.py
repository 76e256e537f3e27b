"""Shared helpers: the repository's reference cases, and a request run through the typed
classes with its outputs under the names `slung eval` gives them."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Dict, Iterator, List, Tuple

import numpy as np

import slung

CASES = Path(__file__).resolve().parents[2] / "tests" / "data" / "reference-cases"


def reference_cases() -> List[Tuple[str, Dict[str, Any], Dict[str, Any]]]:
    """(file:line, request, expected outputs) of every reference case."""
    out = []
    for cases in sorted(CASES.glob("*.cases.jsonl")):
        expected = cases.with_name(cases.name.replace(".cases.", ".expected."))
        pairs = zip(cases.read_text().splitlines(), expected.read_text().splitlines())
        for i, (req, exp) in enumerate(pairs, start=1):
            out.append((f"{cases.name}:{i}", json.loads(req), json.loads(exp)["outputs"]))
    return out


def law(case: Dict[str, Any]) -> "slung.Linear | slung.Bounded":
    p = case["params"]
    if case["law"] == "linear":
        return slung.Linear(k1=p["k1"], k2=p["k2"])
    return slung.Bounded(k=p["k"], shaping=case["shaping"])


def observer(p: Dict[str, Any]) -> "slung.Observer | None":
    if "k_d" not in p and "k_a" not in p:
        return None
    return slung.Observer(
        k_d=p.get("k_d", 0.0), d_max=p.get("d_max", 1.0), k_a=p.get("k_a", 0.0), a_max=p.get("a_max", 1.0)
    )


def typed_outputs(case: Dict[str, Any]) -> Dict[str, Any]:
    """The request through the typed classes, the outputs named as in `slung eval`."""
    p, s = case["params"], case["state"]
    ref = np.array(case["reference"], dtype=float)
    system = case["system"]
    if system in ("quad2d", "quad3d"):
        if system == "quad2d":
            c = slung.Quad2dController(g=p["g"], k_r=p["k_r"], w=p["w"], law=law(case))
            q = c.control(np.array(s["p"]), np.array(s["v"]), s["theta"], ref)
            omega: Any = q.omega
        else:
            c3 = slung.Quad3dController(g=p["g"], k_r=p["k_r"], w=p["w"], law=law(case))
            q3 = c3.control(np.array(s["p"]), np.array(s["v"]), np.reshape(s["R"], (3, 3)), ref)
            q, omega = q3, q3.omega  # type: ignore[assignment]
        return {
            "U": q.force, "T": q.thrust, "r_star": q.r_star, "dU": q.force_dot,
            "dr_star": q.r_star_dot, "V": q.lyapunov, "dV": q.lyapunov_dot,
            "dV_formula": q.lyapunov_dot_formula, "omega": omega,
        }
    common = dict(
        g=p["g"], m=p["m"], m_l=p["m_l"], rope_length=p["L"], k_r=p["k_r"], w_r=p["w_r"],
        k_w=p["k_w"], w_w=p["w_w"], law=law(case), observer=observer(p),
    )
    state = [np.array(s[k], dtype=float) for k in ("p_l", "v_l", "r_l", "omega_l")]
    z = case.get("estimates", {})
    estimates = slung.Estimates(z.get("z_d"), z.get("z_a"))
    if system == "load":
        c = slung.LoadController(**common)
        l = c.control(*state, ref, estimates=estimates)
        return {
            "U_l": l.force_l, "T_l": l.tension, "r_star": l.r_star, "dU_l": l.force_l_dot,
            "ddU_l": l.force_l_ddot, "dr_star": l.r_star_dot, "ddr_star": l.r_star_ddot,
            "omega_star": l.omega_star, "domega_star": l.omega_star_dot, "tau": l.tau,
            "U": l.vehicle_force, "V": l.lyapunov, "dV": l.lyapunov_dot,
            "dV_formula": l.lyapunov_dot_formula, "slack": l.slack,
            "d_hat": l.estimate.d_hat, "a_hat": l.estimate.a_hat,
            "dz_d": l.estimate.rate.z_d, "dz_a": l.estimate.rate.z_a,
        }
    interface = case.get("interface", "rates")
    lq = slung.LoadQuadrotorController(
        **common, k_b=p["k_b"], w_b=p["w_b"], k_yaw=p.get("k_yaw", 0.0), yaw=p.get("yaw", 0.0),
        k_omega=p.get("k_Omega", 1.0), w_omega=p.get("w_Omega", 1.0), inertia=p.get("J", [1.0] * 3),
    )
    if len(ref) < lq.JET_LEN:
        ref = np.vstack([ref, np.zeros((lq.JET_LEN - len(ref), 3))])
    omega_body = s.get("Omega", [0.0, 0.0, 0.0])
    full = lq.control(*state, np.reshape(s["R"], (3, 3)), omega_body, ref, estimates=estimates)
    v, dv, formula = (
        (full.lyapunov, full.lyapunov_dot, full.lyapunov_dot_formula)
        if interface == "rates"
        else (full.lyapunov_torque, full.lyapunov_torque_dot, full.lyapunov_torque_dot_formula)
    )
    out = {
        "thrust": full.thrust, "U": full.force_star, "U_l": full.force_l, "T_l": full.tension,
        "V": v, "dV": dv, "dV_formula": formula, "slack": full.slack,
        "d_hat": full.estimate.d_hat, "a_hat": full.estimate.a_hat,
        "dz_d": full.estimate.rate.z_d, "dz_a": full.estimate.rate.z_a,
    }
    out["body_rates" if interface == "rates" else "torque"] = (
        full.body_rates if interface == "rates" else full.torque
    )
    return out


def assert_close(name: str, got: Any, expected: Any, rel: float = 1e-9) -> None:
    """Every number within rel × max(1, |expected|), as the Rust reference-case tests."""
    if isinstance(expected, bool):
        assert bool(got) == expected, name
        return
    g = np.atleast_1d(np.asarray(got, dtype=float))
    e = np.atleast_1d(np.asarray(expected, dtype=float))
    assert g.shape == e.shape, f"{name}: shape {g.shape} != {e.shape}"
    err = np.abs(g - e) / np.maximum(1.0, np.abs(e))
    assert np.all(err <= rel), f"{name}: {g} vs {e} (worst {err.max():.3e})"


def random_unit(rng: np.random.Generator) -> np.ndarray:
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def iter_systems() -> Iterator[str]:
    yield from ("quad2d", "quad3d", "load", "load_quadrotor")
