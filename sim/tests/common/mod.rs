//! What the sim tests share (`mod common;` in each): a scripted "controller", issue 11's
//! acceptance vehicle (m = 0.75 kg, m_l = 0.15 kg, L = 1 m, J = (0.0053, 0.0049, 0.0098) kg m²)
//! with its gains, the load hanging at rest or on a circle, the 250 Hz control options, and
//! the figures of a run on the rotor plant.

// Every test crate that includes this module uses only part of it.
#![allow(dead_code)]

use nalgebra::{Matrix3, Vector3};
use slung_runtime::load_quadrotor::{self, Interface};
use slung_runtime::{load, ControlError, PositionLaw, Shaping};
use slung_sim::driver::{Law, Method, SimOptions};
use slung_sim::plant::Plant;
use slung_sim::trajectory::{Jet, Trajectory};
use slung_sim::{Circle, QuadrotorLaw, RopeModel, RotorQuad, RotorQuadState, Rotors, Run};

/// A "controller" that applies a scripted input u(t, x), with V = V̇ = 0.
pub struct Script<F>(pub F);

impl<P: Plant, F: Fn(f64, &P::State) -> P::Input> Law<P> for Script<F> {
    type Command = P::Input;
    fn command(
        &self,
        _: &P,
        t: f64,
        x: &P::State,
        _: &slung_runtime::Estimates,
        _: &Jet,
    ) -> Result<P::Input, ControlError> {
        Ok((self.0)(t, x))
    }
    fn input(&self, c: &P::Input) -> P::Input {
        *c
    }
    fn lyapunov(_: &P::Input) -> (f64, f64) {
        (0.0, 0.0)
    }
}

pub const G: f64 = 9.81;
pub const M: f64 = 0.75;
pub const M_L: f64 = 0.15;
pub const L: f64 = 1.0;
pub const J: [f64; 3] = [0.0053, 0.0049, 0.0098];

pub fn model() -> RopeModel {
    RopeModel {
        g: G,
        m: M,
        m_l: M_L,
        rope_length: L,
    }
}

pub fn inertia() -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::from(J))
}

pub fn plant(rotors: Rotors) -> RotorQuad {
    RotorQuad::new(model(), inertia(), rotors).unwrap()
}

/// The gains of the acceptance runs (`configs/sim_load_quadrotor.toml`). The rope weight
/// w_r is 10× the load's default: ω*_l carries −(‖U_l‖/w_r) r_l × ∂V_pv/∂e_v, which at
/// w_r = 1.5 asks a 1 m step for rope rates of ~7 rad/s, and the vehicle flips trying (tilt
/// 180°, 96–99 % of the control steps saturated, measured with the acceptance tests); a random
/// search over the nine gains found every good set at w_r ≥ 4.
pub fn acceptance_params(shaping: Shaping) -> load_quadrotor::Params {
    load_quadrotor::Params {
        observer: slung_runtime::Observer::OFF,
        g: G,
        m: M,
        m_l: M_L,
        rope_length: L,
        k_r: 2.0,
        w_r: 15.0,
        k_w: 3.0,
        w_w: 1.0,
        k_b: 10.0,
        w_b: 3.0,
        k_yaw: 1.0,
        yaw: 0.0,
        k_omega: 25.0,
        w_omega: 0.5,
        inertia: J,
        law: PositionLaw::Bounded { k: 1.0, shaping },
    }
}

/// The `load_quadrotor` controller with these parameters on an interface.
pub fn quadrotor_law(params: load_quadrotor::Params, interface: Interface) -> QuadrotorLaw {
    QuadrotorLaw {
        controller: load_quadrotor::Controller::new(params).unwrap(),
        interface,
    }
}

/// The load at rest at p_l, the rope straight up.
pub fn hanging(p_l: Vector3<f64>) -> load::State {
    load::State {
        p_l,
        v_l: Vector3::zeros(),
        r_l: Vector3::z(),
        omega_l: Vector3::zeros(),
    }
}

/// The vehicle level above the load at rest at p_l.
pub fn hanging_at(p_l: Vector3<f64>) -> RotorQuadState {
    RotorQuadState::from_load(&model(), &hanging(p_l), 0.0)
}

/// The 1 m circle of period 8 s around `centre`.
pub fn circle(centre: Vector3<f64>) -> Circle {
    Circle::new(centre, 1.0, 2.0 * core::f64::consts::PI / 8.0)
}

/// The load at the start of the trajectory with its velocity, hanging straight below a level
/// vehicle.
pub fn on_trajectory(traj: &impl Trajectory) -> RotorQuadState {
    let jet = traj.jet(0.0);
    let s = load::State {
        v_l: jet[1],
        ..hanging(jet[0])
    };
    RotorQuadState::from_load(&model(), &s, 0.0)
}

/// Control at 250 Hz under zero-order hold, four RK4 steps a period, every sample recorded.
pub fn opts_250hz(t_end: f64) -> SimOptions {
    SimOptions {
        t_end,
        dt: 0.004,
        method: Method::Rk4 { substeps: 4 },
        record_every: 1,
        ..SimOptions::default()
    }
}

/// The load's RMS distance from p* over t ≥ t_from.
pub fn rmse<C>(run: &Run<RotorQuadState, C>, t_from: f64) -> f64 {
    let errs: Vec<f64> = run
        .samples
        .iter()
        .filter(|s| s.t >= t_from)
        .map(|s| (s.state.body.p_l - s.reference[0]).norm_squared())
        .collect();
    (errs.iter().sum::<f64>() / errs.len() as f64).sqrt()
}

/// The largest tilt of the thrust axis over the run (rad).
pub fn max_tilt<C>(run: &Run<RotorQuadState, C>) -> f64 {
    run.samples
        .iter()
        .map(|s| RotorQuad::tilt(&s.state))
        .fold(0.0, f64::max)
}
