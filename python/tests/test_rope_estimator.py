"""`slung.RopeEstimator`: the rope estimator from Python, on a swinging load simulated here
(two bodies on a rigid rope, integrated independently of the filter's own model), and its
refusals, each of which leaves the filter as it was."""

from __future__ import annotations

from typing import Any, Dict, Tuple

import numpy as np
import pytest

import slung
from slung import errors

G, M, M_L, L = 9.81, 0.75, 0.15, 1.0
THRUST = (M + M_L) * G
R_I = np.eye(3)


def rates(x: np.ndarray, f: float) -> Tuple[np.ndarray, float]:
    """ṗ, v̇, ṙ, ω̇ of the vehicle and the load on a taut rope of length L, thrust f along
    e₃ (R = I), and the tension: m v̇ = f e₃ − T r − m g e₃, m_l v̇_l = T r − m_l g e₃ with
    p_l = p − L r (so r·r̈ = −‖ω‖² gives T)."""
    v, r, w = x[3:6], x[6:9], x[9:12]
    e3 = np.array([0.0, 0.0, 1.0])
    mu = M * M_L / (M + M_L)
    tension = mu * (f * r[2] / M + L * w @ w)
    v_dot = (f * e3 - tension * r) / M - G * e3
    v_l_dot = tension * r / M_L - G * e3
    r_ddot = (v_dot - v_l_dot) / L
    return np.concatenate([v, v_dot, np.cross(w, r), np.cross(r, r_ddot)]), tension


def step(x: np.ndarray, f: float, h: float) -> np.ndarray:
    k1 = rates(x, f)[0]
    k2 = rates(x + h / 2 * k1, f)[0]
    k3 = rates(x + h / 2 * k2, f)[0]
    k4 = rates(x + h * k3, f)[0]
    y: np.ndarray = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    y[6:9] /= np.linalg.norm(y[6:9])
    y[9:12] -= (y[9:12] @ y[6:9]) * y[6:9]
    return y


def specific_force(x: np.ndarray, f: float) -> np.ndarray:
    """What the vehicle's accelerometer reads: (f e₃ − T r)/m, body = world here."""
    _, tension = rates(x, f)
    force: np.ndarray = (f * np.array([0.0, 0.0, 1.0]) - tension * x[6:9]) / M
    return force


def truth(x: np.ndarray) -> Dict[str, Any]:
    return {"p": x[0:3], "v": x[3:6], "r_l": x[6:9], "omega_l": x[9:12]}


def angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b)), a @ b)))


def swinging() -> np.ndarray:
    a = np.radians(8.0)
    r = np.array([np.sin(a), 0.0, np.cos(a)])
    w = np.array([0.0, 0.3, 0.0])
    return np.concatenate([np.zeros(3), np.zeros(3), r, w - (w @ r) * r])


def filter_at_hanging() -> slung.RopeEstimator:
    return slung.RopeEstimator(
        G,
        M,
        M_L,
        L,
        noise={"accel": 0.05, "position": 1e-3},
        sigmas={"rope_angle": 0.2, "rope_rate": 0.5},
    )


def test_the_filter_finds_a_swinging_load_from_the_vehicle_alone() -> None:
    """From a hanging guess (the truth 8° off and swinging), 500 Hz accelerometer and 100 Hz
    position fixes with noise: the rope within 0.5° and the NEES of a consistent filter."""
    rng = np.random.default_rng(7)
    est = filter_at_hanging()
    x = swinging()
    h = 0.002
    errors_deg, nees = [], []
    for k in range(2500):
        x = step(x, THRUST, h)
        est.predict(THRUST, R_I, h)
        z = specific_force(x, THRUST) + rng.normal(0.0, 0.05, 3)
        est.update_accelerometer(THRUST, R_I, z)
        if k % 5 == 0:
            est.update_position(THRUST, R_I, x[0:3] + rng.normal(0.0, 1e-3, 3))
        if k * h >= 2.0:
            errors_deg.append(angle_deg(est.load.r_l, x[6:9]))
            # p, v, the rope and its rate: the parts this truth defines (the bias, scale, d
            # and a_v are exact at their start, held or walking from there).
            value = est.nees(truth(x), 0, 10)
            assert value is not None
            nees.append(value)
    rms = float(np.sqrt(np.mean(np.square(errors_deg))))
    assert rms < 0.5, f"rope angle RMS {rms:.3f}°"
    # 0.34°, NEES 3.8 of 10 (seed 7): the filter expects unmodelled forces this truth lacks.
    assert 1.0 < float(np.mean(nees)) < 15.0, np.mean(nees)
    p = est.covariance
    assert p.shape == (20, 20) and np.allclose(p, p.T, atol=0.0)
    assert np.linalg.eigvalsh(p).min() >= -1e-15
    r, w = est.state["r_l"], est.state["omega_l"]
    assert abs(np.linalg.norm(r) - 1.0) < 1e-12 and abs(r @ w) < 1e-12
    # The load is p − L r_l.
    load = est.load
    assert np.allclose(load.p_l, est.state["p"] - L * r, atol=1e-14)
    assert load.tension > 0.5 * M_L * G and not load.slack
    assert est.load_position_covariance().shape == (3, 3)


def snapshot(est: slung.RopeEstimator) -> Tuple[Dict[str, Any], np.ndarray, Dict[str, Any]]:
    return est.state, est.covariance, est.mode


def assert_unchanged(est: slung.RopeEstimator, before: Tuple[Dict[str, Any], np.ndarray, Dict[str, Any]]) -> None:
    state, cov, mode = snapshot(est)
    for key, value in before[0].items():
        assert np.array_equal(state[key], value), key
    assert np.array_equal(cov, before[1])
    assert mode["slack"] == before[2]["slack"] and mode["streak"] == before[2]["streak"]


def test_refused_inputs_raise_typed_errors_and_change_nothing() -> None:
    est = filter_at_hanging()
    est.predict(THRUST, R_I, 0.002)
    before = snapshot(est)
    with pytest.raises(errors.NonFiniteInput) as nan:
        est.update_accelerometer(THRUST, R_I, [0.0, float("nan"), 9.81])
    assert nan.value.field == "specific_force"
    with pytest.raises(errors.MeasurementRejected) as outlier:
        est.update_position(THRUST, R_I, [10.0, 0.0, 0.0])
    assert outlier.value.sensor == "position" and outlier.value.nis > outlier.value.gate
    with pytest.raises(errors.NotRotation):
        est.predict(THRUST, 2.0 * R_I, 0.002)
    with pytest.raises(errors.ParamError) as step_error:
        est.predict(THRUST, R_I, 0.0)
    assert step_error.value.name == "dt"
    with pytest.raises(errors.NotUnit):
        est.update_hook(R_I, [0.0, 0.0, 2.0])
    with pytest.raises(ValueError):
        est.update_load_position([0.0, 0.0])
    assert_unchanged(est, before)


def test_refused_parameters_name_what_is_wrong() -> None:
    with pytest.raises(errors.ParamError) as unknown:
        slung.RopeEstimator(G, M, M_L, L, noise={"acel": 0.1})
    assert unknown.value.name == "noise.acel" and "accel" in str(unknown.value)
    with pytest.raises(errors.ParamError) as negative:
        slung.RopeEstimator(G, M, M_L, -1.0)
    assert negative.value.name == "rope_length"
    with pytest.raises(errors.ParamError):
        slung.RopeEstimator(G, M, M_L, L, sigmas={"p": 0.1}, covariance=np.eye(20))
    bad = np.eye(20)
    bad[0, 1] = 0.5
    with pytest.raises(errors.InvalidCovariance) as cov:
        slung.RopeEstimator(G, M, M_L, L, covariance=bad)
    assert cov.value.asymmetry > 0.1
    with pytest.raises(errors.NotUnit):
        slung.RopeEstimator(G, M, M_L, L, state={"r_l": [0.0, 0.0, 2.0]})
    with pytest.raises(errors.ParamError) as key:
        slung.RopeEstimator(G, M, M_L, L, state={"rl": [0.0, 0.0, 1.0]})
    assert key.value.name == "state.rl"


def test_a_slack_rope_is_reported_and_the_mode_travels_with_the_state() -> None:
    est = filter_at_hanging()
    free = np.array([0.0, 0.0, THRUST / M])  # the thrust alone: no pull of the rope
    for _ in range(5):
        est.predict(THRUST, R_I, 0.002)
        innovation = est.update_accelerometer(THRUST, R_I, free)
    assert est.is_slack and est.load.slack and est.load.tension == 0.0
    assert innovation.residual.shape == (3,)
    # A filter rebuilt from the state, the covariance and the mode runs as this one.
    copy = slung.RopeEstimator(G, M, M_L, L, noise={"accel": 0.05, "position": 1e-3},
                               state=est.state, covariance=est.covariance).with_mode(est.mode)
    for f in (est, copy):
        f.predict(THRUST, R_I, 0.002)
        f.update_accelerometer(THRUST, R_I, free)
    assert_unchanged(copy, snapshot(est))
    with pytest.raises(errors.ParamError):
        est.with_mode({"streak": 5})
    assert slung.RopeEstimator.index()["rope"] == 6 and slung.RopeEstimator.ERROR_DIM == 20


def test_a_hook_encoder_sharpens_the_rope() -> None:
    """With the truth 8° off, a hook encoder's direction pulls the rope to it at once."""
    x = swinging()
    est = filter_at_hanging()
    est.update_hook(R_I, x[6:9])
    assert angle_deg(est.load.r_l, x[6:9]) < 1.0
    d = slung.hook_direction(0.0, 0.0)
    assert np.allclose(d, [0.0, 0.0, 1.0])


def test_the_attitude_smoother_follows_the_gyro_and_refuses_what_is_not_an_attitude() -> None:
    """A constant rate about z with a reported attitude that jitters by 0.5°: the smoothed
    attitude stays within 0.1° of the truth (the gyro carries it, the reports only pull it
    slowly); a NaN rate, a matrix that is not a rotation and a step ≤ 0 are refused."""
    rng = np.random.default_rng(3)
    smoother = slung.AttitudeSmoother(0.5)
    rate = np.array([0.0, 0.0, 0.4])
    worst = 0.0
    for k in range(1000):
        t = k * 0.002
        c, s = np.cos(0.4 * t), np.sin(0.4 * t)
        truth = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        w = rng.normal(0.0, np.radians(0.5), 3)
        jitter = np.eye(3) + np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
        u, _, vt = np.linalg.svd(jitter)
        reported = truth @ (u @ vt) if k > 0 else truth  # the first report is exact
        smoothed = smoother.update(rate, 0.002, reported)
        if k > 0:
            off = np.degrees(np.arccos(np.clip((np.trace(truth.T @ smoothed) - 1) / 2, -1, 1)))
            worst = max(worst, float(off))
    assert worst < 0.1, worst
    with pytest.raises(errors.NonFiniteInput):
        smoother.update([float("nan"), 0.0, 0.0], 0.002, np.eye(3))
    with pytest.raises(errors.NotRotation):
        smoother.update(rate, 0.002, 2.0 * np.eye(3))
    with pytest.raises(errors.ParamError):
        smoother.update(rate, 0.0, np.eye(3))
    with pytest.raises(errors.ParamError):
        slung.AttitudeSmoother(-1.0)
