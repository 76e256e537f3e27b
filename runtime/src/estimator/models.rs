//! The models of `derivations/rope_estimator.rs`, called on the filter's state and read into
//! nalgebra: the rates and the ambient Jacobians of the process (taut or slack), and each
//! sensor's prediction with its Jacobians. The generated functions give them ([`Generated`]);
//! another implementation that fills the same structs ([`Models`]) runs the same filter, which
//! is how the benchmark compares the generated Jacobians with automatic differentiation.

use super::{Input, Params, State};
use nalgebra::{Matrix3, Vector3};
use slung_generated::rope_estimator::{self as gen, default as model};

/// Where the filter's models come from: each a function of the generated model's parameters
/// and state (the filter's state with the input), returning the generated output struct.
/// (A type with no data: the filter derives Clone, Debug and PartialEq over it.)
pub trait Models: Clone + core::fmt::Debug + PartialEq {
    fn process(p: &model::Params<f64>, x: &gen::State<f64>) -> model::ProcessModel<f64>;
    fn slack(p: &model::Params<f64>, x: &gen::State<f64>) -> model::SlackModel<f64>;
    fn accelerometer(p: &model::Params<f64>, x: &gen::State<f64>)
        -> model::AccelerometerModel<f64>;
    fn position(p: &model::Params<f64>, x: &gen::State<f64>) -> model::PositionModel<f64>;
    fn hook(p: &model::Params<f64>, x: &gen::State<f64>) -> model::HookModel<f64>;
    fn load(p: &model::Params<f64>, x: &gen::State<f64>) -> model::LoadModel<f64>;
}

/// The generated models (`generated/src/rope_estimator.rs`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Generated;

impl Models for Generated {
    fn process(p: &model::Params<f64>, x: &gen::State<f64>) -> model::ProcessModel<f64> {
        model::eval_process_model(p, x)
    }
    fn slack(p: &model::Params<f64>, x: &gen::State<f64>) -> model::SlackModel<f64> {
        model::eval_slack_model(p, x)
    }
    fn accelerometer(
        p: &model::Params<f64>,
        x: &gen::State<f64>,
    ) -> model::AccelerometerModel<f64> {
        model::eval_accelerometer_model(p, x)
    }
    fn position(p: &model::Params<f64>, x: &gen::State<f64>) -> model::PositionModel<f64> {
        model::eval_position_model(p, x)
    }
    fn hook(p: &model::Params<f64>, x: &gen::State<f64>) -> model::HookModel<f64> {
        model::eval_hook_model(p, x)
    }
    fn load(p: &model::Params<f64>, x: &gen::State<f64>) -> model::LoadModel<f64> {
        model::eval_load_model(p, x)
    }
}

/// The generated model's parameters (the position fix's delay among them).
pub fn params(p: &Params) -> model::Params<f64> {
    model::Params {
        g: p.g,
        m: p.m,
        m_l: p.m_l,
        rope_length: p.rope_length,
        delay: p.position_delay,
    }
}

/// The generated model's state: the filter's state and the input.
pub fn state(x: &State, u: &Input) -> gen::State<f64> {
    let mut rot = [0.0; 9];
    for i in 0..3 {
        for j in 0..3 {
            rot[3 * i + j] = u.rot[(i, j)];
        }
    }
    gen::State {
        p: x.p.into(),
        v: x.v.into(),
        r_l: x.r_l.into(),
        omega_l: x.omega_l.into(),
        accel_bias: x.accel_bias.into(),
        thrust_scale: x.thrust_scale,
        d: x.d.into(),
        thrust: u.thrust,
        rot,
        vehicle_accel: (u.vehicle_accel + x.vehicle_accel).into(),
    }
}

pub fn vec(a: [f64; 3]) -> Vector3<f64> {
    Vector3::from(a)
}

/// A generated Mat3 (row-major).
pub fn mat(a: [f64; 9]) -> Matrix3<f64> {
    Matrix3::from_row_slice(&a)
}

/// The rates of the state and the Jacobians of v̇, ṙ_l, ω̇_l by r_l, ω_l, s, d and the
/// vehicle's unmodelled acceleration a_v: the process model in one of its two modes.
pub struct Process {
    pub v_dot: Vector3<f64>,
    pub r_l_dot: Vector3<f64>,
    pub omega_l_dot: Vector3<f64>,
    pub v_dot_wrt_r_l: Matrix3<f64>,
    pub v_dot_wrt_omega_l: Matrix3<f64>,
    pub v_dot_wrt_thrust_scale: Vector3<f64>,
    pub v_dot_wrt_d: Matrix3<f64>,
    pub v_dot_wrt_vehicle_accel: Matrix3<f64>,
    pub r_l_dot_wrt_r_l: Matrix3<f64>,
    pub r_l_dot_wrt_omega_l: Matrix3<f64>,
    pub omega_l_dot_wrt_r_l: Matrix3<f64>,
    pub omega_l_dot_wrt_thrust_scale: Vector3<f64>,
    pub omega_l_dot_wrt_d: Matrix3<f64>,
    pub omega_l_dot_wrt_vehicle_accel: Matrix3<f64>,
}

/// The process with a taut rope (the generated `process` model).
pub fn taut<M: Models>(p: &model::Params<f64>, x: &gen::State<f64>) -> Process {
    let o = M::process(p, x);
    Process {
        v_dot: vec(o.v_dot),
        r_l_dot: vec(o.r_l_dot),
        omega_l_dot: vec(o.omega_l_dot),
        v_dot_wrt_r_l: mat(o.v_dot_wrt_r_l),
        v_dot_wrt_omega_l: mat(o.v_dot_wrt_omega_l),
        v_dot_wrt_thrust_scale: vec(o.v_dot_wrt_thrust_scale),
        v_dot_wrt_d: mat(o.v_dot_wrt_d),
        v_dot_wrt_vehicle_accel: mat(o.v_dot_wrt_vehicle_accel),
        r_l_dot_wrt_r_l: mat(o.r_l_dot_wrt_r_l),
        r_l_dot_wrt_omega_l: mat(o.r_l_dot_wrt_omega_l),
        omega_l_dot_wrt_r_l: mat(o.omega_l_dot_wrt_r_l),
        omega_l_dot_wrt_thrust_scale: vec(o.omega_l_dot_wrt_thrust_scale),
        omega_l_dot_wrt_d: mat(o.omega_l_dot_wrt_d),
        omega_l_dot_wrt_vehicle_accel: mat(o.omega_l_dot_wrt_vehicle_accel),
    }
}

/// The process with a slack rope: the vehicle on its thrust alone (the generated `slack`
/// model), the rope's direction turning with ω_l (its kinematics, from the `process` model),
/// ω_l constant but for the noise the filter adds while the rope is slack.
pub fn slack<M: Models>(p: &model::Params<f64>, x: &gen::State<f64>) -> Process {
    let s = M::slack(p, x);
    let t = M::process(p, x);
    let zero = Matrix3::zeros();
    Process {
        v_dot: vec(s.v_dot_slack),
        r_l_dot: vec(t.r_l_dot),
        omega_l_dot: Vector3::zeros(),
        v_dot_wrt_r_l: zero,
        v_dot_wrt_omega_l: zero,
        v_dot_wrt_thrust_scale: vec(s.v_dot_slack_wrt_thrust_scale),
        v_dot_wrt_d: zero,
        v_dot_wrt_vehicle_accel: Matrix3::identity(),
        r_l_dot_wrt_r_l: mat(t.r_l_dot_wrt_r_l),
        r_l_dot_wrt_omega_l: mat(t.r_l_dot_wrt_omega_l),
        omega_l_dot_wrt_r_l: zero,
        omega_l_dot_wrt_thrust_scale: Vector3::zeros(),
        omega_l_dot_wrt_d: zero,
        omega_l_dot_wrt_vehicle_accel: zero,
    }
}
