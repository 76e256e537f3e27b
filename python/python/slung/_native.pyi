# Type stubs of the native module (python/src/*.rs); `python -m mypy.stubtest slung._native`
# checks them against the built module (.ci/run does).
from typing import Any, Callable, Dict, List, Optional, Tuple, Union, final


import numpy as np
import numpy.typing as npt

# A float64 array or any array or sequence of real numbers of the right length (complex
# numbers and bools, which ArrayLike admits, are refused at run time with a TypeError).
_Vector = npt.ArrayLike
_Array = npt.NDArray[np.float64]

__all__ = [
    "AdaptiveLoadController",
    "AttitudeSmoother",
    "AdaptiveLoadQuadrotorController",
    "Bounded",
    "EstimatedLoad",
    "Estimate",
    "Estimates",
    "FlightCommand",
    "INTERFACES",
    "Innovation",
    "Linear",
    "LoadCommand",
    "LoadController",
    "LoadQuadrotorCommand",
    "LoadQuadrotorController",
    "LoadTeamCommand",
    "LoadTeamController",
    "LoadTeamEstimate",
    "LoadTeamEstimates",
    "Observer",
    "PROTOCOL",
    "Quad2dCommand",
    "Quad2dController",
    "Quad3dCommand",
    "Quad3dController",
    "RopeEstimator",
    "SHAPINGS",
    "TEAM",
    "TEAM_INTERFACES",
    "Tolerances",
    "check_experiment",
    "evaluate_line",
    "hook_direction",
    "simulate_experiment",
]

PROTOCOL: int
SHAPINGS: Tuple[str, ...]
INTERFACES: Tuple[str, ...]
# Whether this build has the team (the `team` feature, on by default) and its interfaces.
TEAM: bool
TEAM_INTERFACES: Tuple[str, ...]

def evaluate_line(line: str, no_echo: bool = False) -> str: ...

# slung.simulate's native part (python/src/simulate.rs): a dict of the TOML file's keys checked,
# or run with the GIL released into (per run: label, channel names, units, one array per
# channel), summary.json's document as JSON text, and whether a run ended early.
def check_experiment(config: Dict[str, Any]) -> None: ...
def simulate_experiment(
    config: Dict[str, Any], progress: Optional[Callable[[float, float], None]] = None
) -> Tuple[List[Tuple[str, List[str], List[str], List[_Array]]], str, bool]: ...

@final
class Linear:
    def __new__(cls, k1: float, k2: float) -> Linear: ...
    @property
    def k1(self) -> float: ...
    @property
    def k2(self) -> float: ...

@final
class Bounded:
    def __new__(cls, k: float, shaping: str) -> Bounded: ...
    @property
    def k(self) -> float: ...
    @property
    def shaping(self) -> str: ...

_Law = Union[Linear, Bounded]

@final
class Observer:
    OFF: Observer
    DEFAULT: Observer
    def __new__(
        cls, k_d: float = ..., d_max: float = ..., k_a: float = ..., a_max: float = ...
    ) -> Observer: ...
    @property
    def k_d(self) -> float: ...
    @property
    def d_max(self) -> float: ...
    @property
    def k_a(self) -> float: ...
    @property
    def a_max(self) -> float: ...

@final
class Tolerances:
    def __new__(
        cls,
        unit: float = ...,
        orthonormal: float = ...,
        perpendicular: float = ...,
        min_force: float = ...,
    ) -> Tolerances: ...
    @property
    def unit(self) -> float: ...
    @property
    def orthonormal(self) -> float: ...
    @property
    def perpendicular(self) -> float: ...
    @property
    def min_force(self) -> float: ...

@final
class Estimates:
    def __new__(cls, z_d: Optional[_Vector] = None, z_a: Optional[_Vector] = None) -> Estimates: ...
    @property
    def z_d(self) -> _Array: ...
    @property
    def z_a(self) -> _Array: ...
    def advanced(self, rate: Estimates, h: float) -> Estimates: ...

@final
class Estimate:
    @property
    def d_hat(self) -> _Array: ...
    @property
    def a_hat(self) -> _Array: ...
    @property
    def rate(self) -> Estimates: ...

@final
class LoadCommand:
    @property
    def vehicle_force(self) -> _Array: ...
    @property
    def tau(self) -> _Array: ...
    @property
    def r_star(self) -> _Array: ...
    @property
    def force_l(self) -> _Array: ...
    @property
    def force_l_dot(self) -> _Array: ...
    @property
    def force_l_ddot(self) -> _Array: ...
    @property
    def r_star_dot(self) -> _Array: ...
    @property
    def r_star_ddot(self) -> _Array: ...
    @property
    def omega_star(self) -> _Array: ...
    @property
    def omega_star_dot(self) -> _Array: ...
    @property
    def tension(self) -> float: ...
    @property
    def lyapunov(self) -> float: ...
    @property
    def lyapunov_dot(self) -> float: ...
    @property
    def lyapunov_dot_formula(self) -> float: ...
    @property
    def slack(self) -> bool: ...
    @property
    def estimate(self) -> Estimate: ...
    def to_dict(self) -> dict[str, Any]: ...

@final
class LoadController:
    JET_LEN: int
    def __new__(
        cls,
        *,
        g: float,
        m: float,
        m_l: float,
        rope_length: float,
        k_r: float,
        w_r: float,
        k_w: float,
        w_w: float,
        law: _Law,
        observer: Optional[Observer] = None,
        tolerances: Optional[Tolerances] = None,
    ) -> LoadController: ...
    @property
    def instance(self) -> str: ...
    def control(
        self,
        p_l: _Vector,
        v_l: _Vector,
        r_l: _Vector,
        omega_l: _Vector,
        reference: _Vector,
        estimates: Optional[Estimates] = None,
    ) -> LoadCommand: ...
    def switches(
        self, p_l: _Vector, v_l: _Vector, r_l: _Vector, omega_l: _Vector, reference: _Vector
    ) -> _Array: ...
    def _seconds_per_call(
        self,
        p_l: _Vector,
        v_l: _Vector,
        r_l: _Vector,
        omega_l: _Vector,
        reference: _Vector,
        calls: int,
    ) -> float: ...

@final
class AdaptiveLoadController:
    def __new__(cls, controller: LoadController, period: float) -> AdaptiveLoadController: ...
    def step(
        self, p_l: _Vector, v_l: _Vector, r_l: _Vector, omega_l: _Vector, reference: _Vector
    ) -> LoadCommand: ...
    @property
    def estimates(self) -> Estimates: ...
    @estimates.setter
    def estimates(self, z: Estimates) -> None: ...
    @property
    def period(self) -> float: ...
    def reset(self) -> None: ...

@final
class LoadQuadrotorCommand:
    @property
    def body_rates(self) -> _Array: ...
    @property
    def torque(self) -> _Array: ...
    @property
    def force_star(self) -> _Array: ...
    @property
    def force_l(self) -> _Array: ...
    @property
    def thrust(self) -> float: ...
    @property
    def tension(self) -> float: ...
    @property
    def lyapunov(self) -> float: ...
    @property
    def lyapunov_dot(self) -> float: ...
    @property
    def lyapunov_dot_formula(self) -> float: ...
    @property
    def lyapunov_torque(self) -> float: ...
    @property
    def lyapunov_torque_dot(self) -> float: ...
    @property
    def lyapunov_torque_dot_formula(self) -> float: ...
    @property
    def slack(self) -> bool: ...
    @property
    def estimate(self) -> Estimate: ...
    def to_dict(self) -> dict[str, Any]: ...

@final
class FlightCommand:
    @property
    def interface(self) -> str: ...
    @property
    def thrust(self) -> float: ...
    @property
    def vector(self) -> _Array: ...
    @property
    def estimate(self) -> Estimate: ...

@final
class LoadQuadrotorController:
    JET_LEN: int
    def __new__(
        cls,
        *,
        g: float,
        m: float,
        m_l: float,
        rope_length: float,
        k_r: float,
        w_r: float,
        k_w: float,
        w_w: float,
        k_b: float,
        w_b: float,
        k_omega: float,
        w_omega: float,
        inertia: _Vector,
        law: _Law,
        k_yaw: float = 0.0,
        yaw: float = 0.0,
        observer: Optional[Observer] = None,
        tolerances: Optional[Tolerances] = None,
    ) -> LoadQuadrotorController: ...
    @property
    def instance(self) -> str: ...
    def control(
        self,
        p_l: _Vector,
        v_l: _Vector,
        r_l: _Vector,
        omega_l: _Vector,
        R: _Vector,
        Omega: _Vector,
        reference: _Vector,
        estimates: Optional[Estimates] = None,
    ) -> LoadQuadrotorCommand: ...
    def switches(
        self,
        p_l: _Vector,
        v_l: _Vector,
        r_l: _Vector,
        omega_l: _Vector,
        R: _Vector,
        Omega: _Vector,
        reference: _Vector,
    ) -> _Array: ...
    def command(
        self,
        interface: str,
        p_l: _Vector,
        v_l: _Vector,
        r_l: _Vector,
        omega_l: _Vector,
        R: _Vector,
        Omega: _Vector,
        reference: _Vector,
        estimates: Optional[Estimates] = None,
    ) -> FlightCommand: ...

@final
class AdaptiveLoadQuadrotorController:
    def __new__(cls, controller: LoadQuadrotorController, period: float) -> AdaptiveLoadQuadrotorController: ...
    def step(
        self,
        interface: str,
        p_l: _Vector,
        v_l: _Vector,
        r_l: _Vector,
        omega_l: _Vector,
        R: _Vector,
        Omega: _Vector,
        reference: _Vector,
    ) -> FlightCommand: ...
    @property
    def estimates(self) -> Estimates: ...
    @estimates.setter
    def estimates(self, z: Estimates) -> None: ...
    @property
    def period(self) -> float: ...
    def reset(self) -> None: ...

# One load on N ropes below N vehicles (python/src/load_team.rs): per-vehicle arrays have one
# row per vehicle, (N, 3), rotations (N, 3, 3).
_Bools = npt.NDArray[np.bool_]

@final
class LoadTeamEstimates:
    def __new__(cls, vehicles: int, z_d: Optional[_Vector] = None, z_a: Optional[_Vector] = None) -> LoadTeamEstimates: ...
    @property
    def vehicles(self) -> int: ...
    @property
    def z_d(self) -> _Array: ...
    @property
    def z_a(self) -> _Array: ...
    def advanced(self, rate: LoadTeamEstimates, h: float) -> LoadTeamEstimates: ...

@final
class LoadTeamEstimate:
    @property
    def d_hat(self) -> _Array: ...
    @property
    def a_hat(self) -> _Array: ...
    @property
    def rate(self) -> LoadTeamEstimates: ...

@final
class LoadTeamCommand:
    @property
    def interface(self) -> str: ...
    @property
    def vehicles(self) -> int: ...
    @property
    def force_l(self) -> _Array: ...
    @property
    def cable_force(self) -> _Array: ...
    @property
    def vehicle_force(self) -> _Array: ...
    @property
    def force(self) -> Optional[_Array]: ...
    @property
    def tension(self) -> _Array: ...
    @property
    def slack(self) -> _Bools: ...
    @property
    def thrust(self) -> Optional[_Array]: ...
    @property
    def body_rates(self) -> Optional[_Array]: ...
    @property
    def torque(self) -> Optional[_Array]: ...
    @property
    def estimate(self) -> LoadTeamEstimate: ...
    def to_dict(self) -> dict[str, Any]: ...

@final
class LoadTeamController:
    JET_LEN: int
    def __new__(
        cls,
        *,
        vehicles: int,
        g: float,
        m: Union[float, _Vector],
        m_l: float,
        rope_length: Union[float, _Vector],
        k_r: float,
        w_r: float,
        k_w: float,
        w_w: float,
        law: _Law,
        interface: str = "rates",
        share: Optional[Union[float, _Vector]] = None,
        spread: float = 0.0,
        spread_yaw: float = 0.0,
        k_b: Optional[float] = None,
        w_b: Optional[float] = None,
        k_yaw: float = 0.0,
        yaw: float = 0.0,
        k_omega: Optional[float] = None,
        w_omega: Optional[float] = None,
        inertia: Optional[_Vector] = None,
        observer: Optional[Observer] = None,
        tolerances: Optional[Tolerances] = None,
    ) -> LoadTeamController: ...
    @property
    def vehicles(self) -> int: ...
    @property
    def interface(self) -> str: ...
    @property
    def instance(self) -> str: ...
    def control(
        self,
        p_l: _Vector,
        v_l: _Vector,
        r: _Vector,
        omega: _Vector,
        reference: _Vector,
        R: Optional[_Vector] = None,
        Omega: Optional[_Vector] = None,
        estimates: Optional[LoadTeamEstimates] = None,
    ) -> LoadTeamCommand: ...

@final
class Quad2dCommand:
    @property
    def force(self) -> _Array: ...
    @property
    def force_dot(self) -> _Array: ...
    @property
    def r_star(self) -> _Array: ...
    @property
    def r_star_dot(self) -> _Array: ...
    @property
    def thrust(self) -> float: ...
    @property
    def omega(self) -> float: ...
    @property
    def lyapunov(self) -> float: ...
    @property
    def lyapunov_dot(self) -> float: ...
    @property
    def lyapunov_dot_formula(self) -> float: ...
    def to_dict(self) -> dict[str, Any]: ...

@final
class Quad2dController:
    JET_LEN: int
    def __new__(
        cls, *, g: float, k_r: float, w: float, law: _Law, tolerances: Optional[Tolerances] = None
    ) -> Quad2dController: ...
    @property
    def instance(self) -> str: ...
    def control(self, p: _Vector, v: _Vector, theta: float, reference: _Vector) -> Quad2dCommand: ...
    def switches(self, p: _Vector, v: _Vector, theta: float, reference: _Vector) -> _Array: ...

@final
class Quad3dCommand:
    @property
    def omega(self) -> _Array: ...
    @property
    def force(self) -> _Array: ...
    @property
    def force_dot(self) -> _Array: ...
    @property
    def r_star(self) -> _Array: ...
    @property
    def r_star_dot(self) -> _Array: ...
    @property
    def thrust(self) -> float: ...
    @property
    def lyapunov(self) -> float: ...
    @property
    def lyapunov_dot(self) -> float: ...
    @property
    def lyapunov_dot_formula(self) -> float: ...
    def to_dict(self) -> dict[str, Any]: ...

@final
class Quad3dController:
    JET_LEN: int
    def __new__(
        cls,
        *,
        g: float,
        k_r: float,
        w: float,
        law: _Law,
        yaw_rate: float = 0.0,
        tolerances: Optional[Tolerances] = None,
    ) -> Quad3dController: ...
    @property
    def instance(self) -> str: ...
    def control(self, p: _Vector, v: _Vector, R: _Vector, reference: _Vector) -> Quad3dCommand: ...
    def switches(self, p: _Vector, v: _Vector, R: _Vector, reference: _Vector) -> _Array: ...

# The rope estimator (python/src/rope_estimator.rs, docs/estimation.md).
_Matrix = npt.NDArray[np.float64]

def hook_direction(about_x: float, about_y: float) -> _Array: ...
@final
class Innovation:
    @property
    def residual(self) -> _Array: ...
    @property
    def nis(self) -> float: ...
    @property
    def applied(self) -> bool: ...

@final
class EstimatedLoad:
    @property
    def p_l(self) -> _Array: ...
    @property
    def v_l(self) -> _Array: ...
    @property
    def r_l(self) -> _Array: ...
    @property
    def omega_l(self) -> _Array: ...
    @property
    def d(self) -> _Array: ...
    @property
    def tension(self) -> float: ...
    @property
    def slack(self) -> bool: ...

@final
class RopeEstimator:
    ERROR_DIM: int
    def __new__(
        cls,
        g: float,
        m: float,
        m_l: float,
        rope_length: float,
        *,
        position_delay: float = 0.0,
        noise: Optional[Dict[str, float]] = None,
        slack_tension: Optional[float] = None,
        mode_samples: int = 5,
        gate: float = 100.0,
        retension_angle: float = 0.1,
        retension_rate: float = 1.0,
        state: Optional[Dict[str, Any]] = None,
        sigmas: Optional[Dict[str, float]] = None,
        covariance: Optional[_Vector] = None,
    ) -> RopeEstimator: ...
    def predict(
        self, thrust: float, R: _Vector, dt: float, vehicle_accel: Optional[_Vector] = None
    ) -> None: ...
    def update_accelerometer(
        self,
        thrust: float,
        R: _Vector,
        specific_force: _Vector,
        vehicle_accel: Optional[_Vector] = None,
    ) -> Innovation: ...
    def update_position(
        self,
        thrust: float,
        R: _Vector,
        position: _Vector,
        vehicle_accel: Optional[_Vector] = None,
    ) -> Innovation: ...
    def update_hook(self, R: _Vector, rope_dir_body: _Vector) -> Innovation: ...
    def update_load_position(self, load_position: _Vector) -> Innovation: ...
    @property
    def load(self) -> EstimatedLoad: ...
    @property
    def state(self) -> Dict[str, Any]: ...
    @property
    def covariance(self) -> _Matrix: ...
    def load_position_covariance(self) -> _Matrix: ...
    @property
    def is_slack(self) -> bool: ...
    @property
    def mode(self) -> Dict[str, Any]: ...
    def with_mode(self, mode: Dict[str, Any]) -> RopeEstimator: ...
    def nees(self, truth: Dict[str, Any], start: int = 0, dim: int = 20) -> Optional[float]: ...
    @staticmethod
    def index() -> Dict[str, int]: ...
    def copy(self) -> RopeEstimator: ...
    def __copy__(self) -> RopeEstimator: ...

@final
class AttitudeSmoother:
    def __new__(cls, cutoff_hz: float) -> AttitudeSmoother: ...
    def update(self, gyro: _Vector, dt: float, R: _Vector) -> _Matrix: ...
