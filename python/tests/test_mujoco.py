"""slung's controller and rope estimator flying a quadrotor with a cable and a load in MuJoCo
(docs/estimation.md, "On a real physics engine (MuJoCo)").

The plant is `models/quadrotor_cable_load.xml`: the acceptance vehicle (0.75 kg, four 0–10 N
rotors), a 1 m cable of 20 capsules on ball joints (20 g, with bending stiffness and damping)
and a 0.15 kg load. Neither the controller nor the filter knows the cable: their rope is rigid
and massless, L the hook-to-load length, and half the cable's mass is lumped into each body.

The loop, in Python around `mujoco.mj_step` (1 ms):
- the vehicle's body-rate loop at every physics step: M = J (Ω* − Ω)/τ + Ω × JΩ (τ = 20 ms)
  on the gyro, thrust and torque mixed into the four rotors and clipped to [0, 10 N];
- the sensors from MuJoCo's own (accelerometer, gyro, framepos, framequat at the IMU site),
  with seeded Gaussian noise of the sigmas in the model's `noise` attributes (MuJoCo stores
  them but adds no noise since 3.1.4: `test_mujoco_sensors_are_what_the_filter_reads` checks
  both the convention and that the engine adds nothing);
- `slung.RopeEstimator` at the IMU's 500 Hz (predict with the thrust the rotors gave, the
  accelerometer, the position fixes at 100 Hz arriving 10 ms late), the reported attitude
  smoothed by the gyro (a complementary filter at 0.5 Hz, as `slung sim`'s);
- `slung.AdaptiveLoadQuadrotorController` (rates interface, bounded law, c5, the observers on)
  at 250 Hz on the estimated load, or, in the truth-fed run, on MuJoCo's true state with no
  sensor noise.

The load flies a circle of radius 1 m in 8 s, starting on it: the whole system at the circle's
start point with the circle's velocity (0.5 m/s), the cable hanging straight; the figures are
taken over 8–16 s.
"""

from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Deque, Dict, List, Optional, Tuple

import mujoco  # type: ignore[import-untyped]  # (no stubs in mujoco 4.2)
import numpy as np
import numpy.typing as npt
import pytest

import slung
from slung import errors

Array = npt.NDArray[np.float64]

MODEL = Path(__file__).resolve().parent / "models" / "quadrotor_cable_load.xml"

G = 9.81
SEED = 11
DURATION = 16.0
WINDOW = (8.0, 16.0)
CONTROL_RATE = 250.0
RATE_TIME_CONSTANT = 0.020
# The circle: p*(t) = c + r (cos ωt, sin ωt, 0).
CENTRE = np.array([0.0, 0.0, 2.0])
RADIUS, PERIOD = 1.0, 8.0
# The attitude smoother's cut-off (Hz), as slung sim's (`estimator::AttitudeSmoother`).
ATTITUDE_CUTOFF_HZ = 0.5
# The filter's allowance for unmodelled accelerations of both bodies (m/s²/√Hz).
PROCESS_NOISE = 0.002


def circle_jet(t: float, rows: int) -> Array:
    """p*(t) and its derivatives up to order rows − 1: d^n/dt^n of r (cos ωt, sin ωt) is
    r ωⁿ (cos(ωt + nπ/2), sin(ωt + nπ/2))."""
    w = 2.0 * math.pi / PERIOD
    jet = np.zeros((rows, 3))
    for n in range(rows):
        phase = w * t + n * math.pi / 2.0
        jet[n, 0] = RADIUS * w**n * math.cos(phase)
        jet[n, 1] = RADIUS * w**n * math.sin(phase)
    jet[0] += CENTRE
    return jet


def skew(v: Array) -> Array:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def so3_exp(w: Array) -> Array:
    theta = float(np.linalg.norm(w))
    k = skew(w)
    if theta < 1e-9:
        return np.eye(3) + k + 0.5 * k @ k
    return np.eye(3) + math.sin(theta) / theta * k + (1.0 - math.cos(theta)) / theta**2 * k @ k


def so3_log(r: Array) -> Array:
    cos = min(1.0, max(-1.0, (float(np.trace(r)) - 1.0) / 2.0))
    theta = math.acos(cos)
    v: Array = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    if theta < 1e-6:
        return 0.5 * v
    return theta / (2.0 * math.sin(theta)) * v


def angle_deg(a: Array, b: Array) -> float:
    return float(np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b)), a @ b)))


def rms(values: List[float]) -> float:
    return float(np.sqrt(np.mean(np.square(values))))


class Plant:
    """The MuJoCo model and what the test reads of it: ids, masses, the rotors' allocation,
    the sensors' sigmas and rates."""

    def __init__(self) -> None:
        m = mujoco.MjModel.from_xml_path(str(MODEL))
        self.model = m
        self.data = mujoco.MjData(m)
        self.dt = float(m.opt.timestep)
        body, site = mujoco.mjtObj.mjOBJ_BODY, mujoco.mjtObj.mjOBJ_SITE
        self.vehicle = mujoco.mj_name2id(m, body, "vehicle")
        self.load = mujoco.mj_name2id(m, body, "load")
        self.first_link = mujoco.mj_name2id(m, body, "link0")
        self.imu = mujoco.mj_name2id(m, site, "imu")
        self.hook = mujoco.mj_name2id(m, site, "hook")
        self.load_site = mujoco.mj_name2id(m, site, "load")
        self.m_vehicle = float(m.body_mass[self.vehicle])
        self.m_load = float(m.body_mass[self.load])
        self.m_cable = float(m.body_mass.sum()) - self.m_vehicle - self.m_load
        self.inertia = np.array(m.body_inertia[self.vehicle])
        mujoco.mj_forward(m, self.data)
        self.rope_length = float(
            np.linalg.norm(self.data.site_xpos[self.hook] - self.data.site_xpos[self.load_site])
        )
        # A: [f, M] = A u, from each motor's site and gear (the sites' axes are the body's).
        self.allocation = np.zeros((4, m.nu))
        for i in range(m.nu):
            gear = m.actuator_gear[i]
            r = m.site_pos[m.actuator_trnid[i, 0]]
            force = gear[0:3]
            self.allocation[0, i] = force[2]
            self.allocation[1:4, i] = np.cross(r, force) + gear[3:6]
        self.allocation_inverse = np.linalg.inv(self.allocation)
        self.rotor_range = np.array(m.actuator_ctrlrange)
        self.sensor: Dict[str, slice] = {}
        self.sigma: Dict[str, float] = {}
        for name in ("accelerometer", "gyro", "position", "attitude"):
            i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, name)
            adr, dim = int(m.sensor_adr[i]), int(m.sensor_dim[i])
            self.sensor[name] = slice(adr, adr + dim)
            self.sigma[name] = float(m.sensor_noise[i])
        self.imu_rate = float(m.numeric("imu_rate_hz").data[0])
        self.position_rate = float(m.numeric("position_rate_hz").data[0])
        self.position_latency = float(m.numeric("position_latency_s").data[0])

    def read(self, name: str) -> Array:
        return np.array(self.data.sensordata[self.sensor[name]])

    def velocity(self, site: int) -> Array:
        """The site's linear velocity in the world frame."""
        out = np.zeros(6)
        mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_SITE, site, out, 0)
        return out[3:6]

    def attitude(self) -> Array:
        return np.array(self.data.site_xmat[self.imu]).reshape(3, 3)

    def body_rate(self) -> Array:
        return np.array(self.data.qvel[3:6])  # the free joint's angular velocity, body frame

    def true_rope(self) -> Tuple[Array, Array, Array, Array]:
        """p_l, v_l of the load and r_l, ω_l of the straight line from the load to the hook."""
        p_h, p_l = self.data.site_xpos[self.hook], self.data.site_xpos[self.load_site]
        v_h, v_l = self.velocity(self.hook), self.velocity(self.load_site)
        chord = p_h - p_l
        n = float(np.linalg.norm(chord))
        r = chord / n
        dv = v_h - v_l
        r_dot = (dv - r * (r @ dv)) / n
        return np.array(p_l), v_l, r, np.cross(r, r_dot)

    def cable_bend_deg(self) -> float:
        """The angle between the first link (what pulls on the hook) and the hook-to-load
        chord: how far the cable is from the model's straight rope."""
        first = self.data.xmat[self.first_link].reshape(3, 3)[:, 2]
        _, _, r, _ = self.true_rope()
        return angle_deg(first, r)

    def mix(self, thrust: float, torque: Array) -> Array:
        low, high = self.rotor_range[:, 0], self.rotor_range[:, 1]
        u: Array = np.clip(self.unclipped(thrust, torque), low, high)
        return u

    def unclipped(self, thrust: float, torque: Array) -> Array:
        """A⁻¹ [f, M]: the rotor forces the thrust and torque ask for."""
        u: Array = self.allocation_inverse @ np.concatenate([[thrust], torque])
        return u


@dataclass
class Flight:
    label: str
    rmse_m: float
    max_error_m: float
    rope_angle_rms_deg: float = float("nan")
    rope_angle_max_deg: float = float("nan")
    load_estimate_rms_m: float = float("nan")
    refused: Dict[str, int] = field(default_factory=dict)
    accel_updates: int = 0
    thrust_scale: float = float("nan")
    d_hat: Array = field(default_factory=lambda: np.zeros(3))
    max_tilt_deg: float = 0.0
    saturated_steps: int = 0
    cable_bend_rms_deg: float = 0.0
    seconds: float = 0.0

    def line(self) -> str:
        text = (
            f"{self.label:10s} true load RMSE {self.rmse_m * 1e3:7.2f} mm"
            f" (max {self.max_error_m * 1e3:6.2f} mm)"
            f", tilt ≤ {self.max_tilt_deg:4.1f}°, cable bend {self.cable_bend_rms_deg:.2f}° RMS"
            f", saturated steps {self.saturated_steps}, d̂ {np.round(self.d_hat, 3)}"
        )
        if not math.isnan(self.rope_angle_rms_deg):
            text += (
                f"\n{'':10s} rope angle error {self.rope_angle_rms_deg:.3f}° RMS"
                f" (max {self.rope_angle_max_deg:.3f}°)"
                f", estimated load {self.load_estimate_rms_m * 1e3:.2f} mm RMS"
                f", thrust scale {self.thrust_scale:.4f}, refused {self.refused} of"
                f" {self.accel_updates} accelerometer samples"
            )
        return text + f"  [{self.seconds:.1f} s]"


def controller(m: float, m_l: float, rope_length: float) -> slung.AdaptiveLoadQuadrotorController:
    """The acceptance gains (docs/load_quadrotor.md, configs/sim_load_quadrotor.toml) with the
    observers of `slung sim --adaptive`."""
    ctrl = slung.LoadQuadrotorController(
        g=G, m=m, m_l=m_l, rope_length=rope_length,
        k_r=2.0, w_r=15.0, k_w=3.0, w_w=1.0, k_b=10.0, w_b=3.0, k_omega=25.0, w_omega=0.5,
        inertia=[0.0053, 0.0049, 0.0098], law=slung.Bounded(k=1.0, shaping="c5"),
        k_yaw=1.0, yaw=0.0, observer=slung.Observer.DEFAULT,
    )
    return slung.AdaptiveLoadQuadrotorController(ctrl, period=1.0 / CONTROL_RATE)


def rope_estimator(plant: Plant, m: float, m_l: float, p0: Array, v0: Array) -> slung.RopeEstimator:
    """The filter of `slung sim --estimator ekf --sensors mocap` (sim/src/estimation.rs) on
    this model's sensors: the attitude's smoothed error folded into the accelerometer's σ and
    into the vehicle's process noise, a load-force state d, the gate at NIS 1000."""
    s = plant.sigma
    alpha = 1.0 - math.exp(-2.0 * math.pi * ATTITUDE_CUTOFF_HZ / plant.imu_rate)
    attitude = s["attitude"] * math.sqrt(alpha / (2.0 - alpha))
    turned = m_l * G / m * attitude
    thrust_accel = (m + m_l) * G / m * attitude
    return slung.RopeEstimator(
        G, m, m_l, plant.rope_length,
        position_delay=plant.position_latency,
        gate=1e3,
        noise={
            "accel": math.hypot(s["accelerometer"], turned),
            "position": s["position"],
            "accel_bias_walk": 1e-3,
            "vehicle_accel": math.sqrt(PROCESS_NOISE**2 + thrust_accel**2 / plant.imu_rate),
            "load_accel": PROCESS_NOISE,
            "thrust_scale_walk": 1e-4,
            "disturbance_walk": 0.02,
            "vehicle_accel_walk": 0.0,
        },
        state={"p": p0, "v": v0, "r_l": [0.0, 0.0, 1.0], "omega_l": [0.0, 0.0, 0.0]},
        sigmas={
            "p": s["position"], "v": 0.05, "rope_angle": 0.03, "rope_rate": 0.1,
            "accel_bias": 0.05, "thrust_scale": 0.05, "d": 0.2, "d_vertical": 0.0,
            "vehicle_accel": 0.0,
        },
    )


def fly(filtered: bool, seed: int = SEED) -> Flight:
    """One circle: the controller on the rope estimator (`filtered`) or on the truth."""
    start = time.perf_counter()
    plant = Plant()
    d, dt = plant.data, plant.dt
    rng = np.random.default_rng(seed)
    # The models' masses: half the cable's in each body.
    m = plant.m_vehicle + 0.5 * plant.m_cable
    m_l = plant.m_load + 0.5 * plant.m_cable
    loop = controller(m, m_l, plant.rope_length)
    rows = slung.LoadQuadrotorController.JET_LEN
    # Start on the circle with its velocity: every body moves at ṗ*(0), the rope still.
    v0 = circle_jet(0.0, 2)[1]
    # The observers start at d̂ = â = 0 for that state (d̂ = π(z_d + K_d v_l), â = π(z_a +
    # K_a ṙ_l)): from z = 0 the start's 0.5 m/s would read as a 1.8 m/s² disturbance.
    loop.estimates = slung.Estimates(z_d=-slung.Observer.DEFAULT.k_d * v0, z_a=np.zeros(3))
    d.qvel[0:3] = v0
    # The rotors at hover until the first command.
    d.ctrl[:] = plant.mix(float(plant.model.body_mass.sum()) * G, np.zeros(3))
    mujoco.mj_forward(plant.model, d)
    steps = round(DURATION / dt)
    per_imu = round(1.0 / (plant.imu_rate * dt))
    per_control = round(1.0 / (CONTROL_RATE * dt))
    per_fix = round(1.0 / (plant.position_rate * dt))
    latency_steps = round(plant.position_latency / dt)
    imu_dt = per_imu * dt
    assert per_control % per_imu == 0 and abs(per_imu * dt * plant.imu_rate - 1.0) < 1e-12

    est = rope_estimator(plant, m, m_l, plant.read("position"), v0) if filtered else None
    smoother = slung.AttitudeSmoother(ATTITUDE_CUTOFF_HZ)
    fixes: Deque[Tuple[int, Array]] = deque()
    refused: Dict[str, int] = {}
    accel_updates = 0
    thrust_cmd, rates_cmd = 0.0, np.zeros(3)
    applied_sum, applied_n = 0.0, 0
    rot_est = np.eye(3)
    rot_est_prev: Optional[Array] = None
    errors_m: List[float] = []
    angles: List[float] = []
    load_errors: List[float] = []
    bends: List[float] = []
    max_tilt, saturated = 0.0, 0
    d_hat = np.zeros(3)

    def noisy(name: str) -> Array:
        """A 3-vector sensor with its seeded noise (none in the truth-fed run)."""
        value = plant.read(name)
        return value + rng.normal(0.0, plant.sigma[name], 3) if filtered else value

    def refuse(e: errors.MeasurementRejected) -> None:
        refused[e.sensor] = refused.get(e.sensor, 0) + 1

    for k in range(steps):
        t = k * dt
        # The sensors at x(t), the accelerometer under the rotor forces now applied.
        mujoco.mj_forward(plant.model, d)
        gyro = noisy("gyro")
        applied = float(np.sum(d.ctrl))
        in_window = WINDOW[0] <= t <= WINDOW[1]
        if est is not None and k % per_fix == 0:
            fixes.append((k + latency_steps, noisy("position")))
        if est is not None and k % per_imu == 0:
            if rot_est_prev is not None:
                est.predict(applied_sum / applied_n, rot_est_prev, imu_dt)
            applied_sum, applied_n = 0.0, 0
            quat = plant.read("attitude")
            rot = np.zeros(9)
            mujoco.mju_quat2Mat(rot, quat)
            reported = rot.reshape(3, 3) @ so3_exp(rng.normal(0.0, plant.sigma["attitude"], 3))
            rot_est = smoother.update(gyro, imu_dt, reported)
            rot_est_prev = rot_est
            try:
                accel_updates += 1
                est.update_accelerometer(applied, rot_est, noisy("accelerometer"))
            except errors.MeasurementRejected as e:
                refuse(e)
            while fixes and fixes[0][0] <= k:
                _, fix = fixes.popleft()
                try:
                    est.update_position(applied, rot_est, fix)
                except errors.MeasurementRejected as e:
                    refuse(e)
            if in_window:
                _, _, r_true, _ = plant.true_rope()
                angles.append(angle_deg(est.load.r_l, r_true))
                load_errors.append(float(np.linalg.norm(est.load.p_l - plant.true_rope()[0])))
        if k % per_control == 0:
            jet = circle_jet(t, rows)
            if est is not None:
                load = est.load
                state = (load.p_l, load.v_l, load.r_l, load.omega_l, rot_est, gyro)
            else:
                state = (*plant.true_rope(), plant.attitude(), plant.body_rate())
            cmd = loop.step("rates", *state, jet)
            thrust_cmd, rates_cmd, d_hat = cmd.thrust, cmd.vector, cmd.estimate.d_hat
            p_true = plant.true_rope()[0]
            if in_window:
                errors_m.append(float(np.linalg.norm(p_true - jet[0])))
                bends.append(plant.cable_bend_deg())
            b3 = plant.attitude()[:, 2]
            max_tilt = max(max_tilt, math.degrees(math.acos(min(1.0, float(b3[2])))))
        # The vehicle's rate loop on the gyro, at the physics rate.
        j = plant.inertia
        torque = j * (rates_cmd - gyro) / RATE_TIME_CONSTANT + np.cross(gyro, j * gyro)
        u = plant.mix(thrust_cmd, torque)
        saturated += int(not np.allclose(u, plant.unclipped(thrust_cmd, torque)))
        d.ctrl[:] = u
        applied_sum += float(np.sum(u))
        applied_n += 1
        mujoco.mj_step(plant.model, d)

    flight = Flight(
        label="filter" if filtered else "truth-fed",
        rmse_m=rms(errors_m),
        max_error_m=max(errors_m),
        max_tilt_deg=max_tilt,
        saturated_steps=saturated,
        cable_bend_rms_deg=rms(bends),
        d_hat=d_hat,
    )
    if est is not None:
        flight.rope_angle_rms_deg = rms(angles)
        flight.rope_angle_max_deg = max(angles)
        flight.load_estimate_rms_m = rms(load_errors)
        flight.refused = refused
        flight.accel_updates = accel_updates
        flight.thrust_scale = float(est.state["thrust_scale"])
    flight.seconds = time.perf_counter() - start
    return flight


def test_mujoco_sensors_are_what_the_filter_reads() -> None:
    """MuJoCo's accelerometer is the body-frame specific force Rᵀ(v̇ + g e₃) (+g b₃ at rest),
    its gyro the body rate, framepos/framequat the IMU site's pose; and the engine adds no
    noise of its own (the `noise` attributes are only stored), so the test draws it."""
    plant = Plant()
    m, d = plant.model, plant.data
    d.qpos[3:7] = [math.cos(0.2), math.sin(0.2) * 0.6, math.sin(0.2) * 0.8, 0.0]  # 23° tilt
    d.qvel[3:6] = [0.3, -0.2, 0.1]
    d.ctrl[:] = [3.0, 2.0, 2.5, 1.5]
    mujoco.mj_forward(m, d)
    rot = plant.attitude()
    specific = rot.T @ (d.qacc[0:3] + np.array([0.0, 0.0, G]))
    assert np.allclose(plant.read("accelerometer"), specific, atol=1e-9)
    assert np.allclose(plant.read("gyro"), d.qvel[3:6], atol=1e-12)
    assert np.allclose(plant.read("position"), d.qpos[0:3], atol=1e-12)
    quat_rot = np.zeros(9)
    mujoco.mju_quat2Mat(quat_rot, plant.read("attitude"))
    assert np.allclose(quat_rot.reshape(3, 3), rot, atol=1e-12)
    first = np.array(d.sensordata)
    mujoco.mj_forward(m, d)
    assert np.array_equal(first, d.sensordata), "MuJoCo added sensor noise: do not add it twice"
    assert plant.sigma == {"accelerometer": 0.05, "gyro": 0.003, "position": 0.001,
                           "attitude": pytest.approx(math.radians(0.5), rel=1e-4)}
    # At rest (no velocity, the rotors carrying the whole system's weight: nothing
    # accelerates) it reads +g along b₃.
    d.qpos[3:7] = [1.0, 0.0, 0.0, 0.0]
    d.qvel[:] = 0.0
    d.ctrl[:] = plant.mix(float(m.body_mass.sum()) * G, np.zeros(3))
    mujoco.mj_forward(m, d)
    assert np.allclose(plant.read("accelerometer"), [0.0, 0.0, G], atol=1e-9)
    # The model is the acceptance vehicle, its cable and its load.
    assert plant.m_vehicle == 0.75 and plant.m_load == 0.15
    assert abs(plant.m_cable - 0.02) < 1e-12 and abs(plant.rope_length - 1.0) < 1e-12
    assert np.allclose(plant.inertia, [0.0053, 0.0049, 0.0098])
    assert m.opt.timestep <= 0.002 and abs(m.opt.gravity[2] + G) < 1e-12
    links = [i for i in range(m.njnt) if m.jnt_type[i] == mujoco.mjtJoint.mjJNT_BALL]
    assert len(links) >= 11  # the hook, the cable's bends, the load


# Measured with mujoco 4.2.0, NumPy 2.4 (seed 11): truth-fed 0.42 mm; filter 2.91 mm, rope
# angle 0.134° RMS (seeds 1–5: 2.6–4.2 mm, 0.12–0.16°).
TRUTH_FED_RMSE_M = 0.42e-3
FILTER_RMSE_M = 2.91e-3
ROPE_ANGLE_RMS_DEG = 0.134


def test_a_circle_on_mujoco_through_the_rope_estimator_and_the_observers() -> None:
    """The load's 1 m circle (8 s) below the MuJoCo quadrotor, on its cable: within 3 cm RMS
    (the acceptance target) through the rope estimator, and no worse than twice what was
    measured, truth-fed and filtered, so a real regression fails."""
    truth = fly(filtered=False)
    est = fly(filtered=True)
    print()
    print(truth.line())
    print(est.line())
    assert truth.rmse_m <= 2.0 * TRUTH_FED_RMSE_M, truth.line()
    assert est.rmse_m <= 0.03, est.line()
    assert est.rmse_m <= 2.0 * FILTER_RMSE_M, est.line()
    assert est.rope_angle_rms_deg <= 2.0 * ROPE_ANGLE_RMS_DEG, est.line()
    # A refused measurement is counted and the loop goes on; these sensors should see none
    # (a wrong accelerometer frame has 15 % refused, the rope 11° off).
    assert sum(est.refused.values()) <= 0.01 * est.accel_updates, est.refused
    assert truth.max_tilt_deg < 20.0 and est.max_tilt_deg < 20.0


if __name__ == "__main__":
    for filtered in (False, True):
        print(fly(filtered).line())
