"""A closed loop in Python: slung's load controller steps a simple simulator.

The simulator is the load model (5.3) of the thesis, integrated with RK4 in NumPy:
ṗ_l = v_l, v̇_l = T_l r_l − g e₃ + d, ṙ_l = ω_l × r_l, ω̇_l = r_l × (τ − â), with a constant
wind d on the load that the controller is not told about. The controller runs at 100 Hz (the
command held between its calls); the load follows a circle. Run it:

    python examples/closed_loop.py

and it prints the tracking error of the thesis's law and of the adaptive one (the observers
of docs/adaptive.md learn d and cancel it).
"""

from __future__ import annotations

from typing import Tuple

import numpy as np

import slung

G = 9.81
E3 = np.array([0.0, 0.0, 1.0])


def circle(t: float, radius: float = 1.0, rate: float = 0.5) -> np.ndarray:
    """p*(t) on a circle at 1 m height, with its derivatives up to the fourth: (5, 3)."""
    jet = np.zeros((5, 3))
    for k in range(5):
        # d^k/dt^k of (r cos wt, r sin wt): a rotation by k·90° scaled by w^k.
        phase = rate * t + k * np.pi / 2
        jet[k, :2] = radius * rate**k * np.array([np.cos(phase), np.sin(phase)])
    jet[0, 2] = 1.0
    return jet


def derivative(x: np.ndarray, tension: float, tau: np.ndarray, wind: np.ndarray) -> np.ndarray:
    """(5.3) with the unknown acceleration d on the load; x = (p_l, v_l, r_l, ω_l)."""
    v, r, w = x[3:6], x[6:9], x[9:12]
    return np.concatenate([v, tension * r - G * E3 + wind, np.cross(w, r), np.cross(r, tau)])


def rk4(x: np.ndarray, h: float, *u: object) -> np.ndarray:
    k1 = derivative(x, *u)  # type: ignore[arg-type]
    k2 = derivative(x + h / 2 * k1, *u)  # type: ignore[arg-type]
    k3 = derivative(x + h / 2 * k2, *u)  # type: ignore[arg-type]
    k4 = derivative(x + h * k3, *u)  # type: ignore[arg-type]
    y: np.ndarray = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    r = y[6:9] / np.linalg.norm(y[6:9])  # back onto ‖r_l‖ = 1, ω_l ⊥ r_l
    y[6:9], y[9:12] = r, y[9:12] - r * np.dot(y[9:12], r)
    return y


def run(adaptive: bool, duration: float = 20.0, wind_newton: float = 0.3) -> Tuple[float, float]:
    """The loop for `duration` s; returns (the largest tracking error over the last quarter,
    the largest ‖d̂ − d‖ there)."""
    m_l = 0.3
    law = slung.Bounded(k=1.0, shaping="c3")
    controller = slung.LoadController(
        g=G, m=1.0, m_l=m_l, rope_length=1.0, k_r=2.0, w_r=1.5, k_w=3.0, w_w=0.8, law=law,
        observer=slung.Observer.DEFAULT if adaptive else None,
    )
    period, substeps = 0.01, 4
    loop = slung.AdaptiveLoadController(controller, period)
    wind = np.array([wind_newton / m_l, 0.0, 0.0])
    x = np.concatenate([circle(0.0)[0] + [0.3, -0.2, 0.0], np.zeros(3), E3, np.zeros(3)])
    worst, worst_estimate = 0.0, 0.0
    steps = int(round(duration / period))
    for i in range(steps):
        t = i * period
        reference = circle(t)
        cmd = loop.step(x[0:3], x[3:6], x[6:9], x[9:12], reference)
        if cmd.slack:
            raise RuntimeError(f"the rope went slack at t = {t:.2f} s")
        tau = cmd.tau - cmd.estimate.a_hat  # what the vehicle force applies (docs/adaptive.md)
        for _ in range(substeps):
            x = rk4(x, period / substeps, cmd.tension, tau, wind)
        if i >= 0.75 * steps:
            worst = max(worst, float(np.linalg.norm(x[0:3] - circle(t + period)[0])))
            worst_estimate = max(worst_estimate, float(np.linalg.norm(cmd.estimate.d_hat - wind)))
    return worst, worst_estimate


def main() -> None:
    for adaptive in (False, True):
        err, est = run(adaptive)
        name = "adaptive" if adaptive else "thesis  "
        extra = f", ‖d̂ − d‖ ≤ {est:.2e} m/s²" if adaptive else ""
        print(f"{name}: tracking error over the last 5 s ≤ {err * 1000:.3f} mm{extra}")


if __name__ == "__main__":
    main()
