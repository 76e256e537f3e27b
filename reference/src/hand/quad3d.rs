//! The quadcopter in three dimensions of §2.3 under the backstepping law of Proposition 2.2.

use nalgebra::{Matrix3, Vector3};

use super::law::{PositionLaw, VectorSecond};
use super::{skew, OutputValue, Reference};

/// Parameters: gravity g, the rotation gain k_r (the k of (2.16)), the weight w of (2.14), the law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quad3dParams {
    pub g: f64,
    pub k_r: f64,
    pub w: f64,
    pub law: PositionLaw,
}

/// State: position p, velocity v, attitude R ∈ SO(3) (body to inertial); r = R e₃.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quad3dState {
    pub p: Vector3<f64>,
    pub v: Vector3<f64>,
    pub rot: Matrix3<f64>,
}

impl Quad3dState {
    /// R from 9 numbers in row-major order (the reference files' layout).
    pub fn rot_from_row_major(m: &[f64]) -> Matrix3<f64> {
        Matrix3::from_row_slice(m)
    }
}

/// Rates of the closed-loop state: ṗ = v, v̇ = T r − g e₃, Ṙ = R S(ω) (§2.3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quad3dRates {
    pub dp: Vector3<f64>,
    pub dv: Vector3<f64>,
    /// The body-frame angular velocity ω of Ṙ = R S(ω).
    pub omega_body: Vector3<f64>,
}

/// The outputs of the controller, named as in the reference files.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quad3dOutputs {
    pub u: Vector3<f64>,
    pub t: f64,
    pub r_star: Vector3<f64>,
    pub du: Vector3<f64>,
    pub dr_star: Vector3<f64>,
    /// Body-frame angular velocity (2.16) with s = 0.
    pub omega: Vector3<f64>,
    pub v: f64,
    pub dv: f64,
    pub dv_formula: f64,
}

impl Quad3dOutputs {
    /// (JSON name, value) pairs in the order of the reference files.
    pub fn named(&self) -> Vec<(&'static str, OutputValue)> {
        vec![
            ("U", OutputValue::from(&self.u)),
            ("T", self.t.into()),
            ("r_star", OutputValue::from(&self.r_star)),
            ("dU", OutputValue::from(&self.du)),
            ("dr_star", OutputValue::from(&self.dr_star)),
            ("omega", OutputValue::from(&self.omega)),
            ("V", self.v.into()),
            ("dV", self.dv.into()),
            ("dV_formula", self.dv_formula.into()),
        ]
    }
}

/// The thrust direction r = R e₃ (last column of R).
pub fn thrust_dir(rot: &Matrix3<f64>) -> Vector3<f64> {
    rot.column(2).into_owned()
}

/// Gravity compensation g e₃.
pub(crate) fn lift(g: f64) -> Vector3<f64> {
    Vector3::new(0.0, 0.0, g)
}

/// What the vehicle needs: the thrust T and the body rates ω (Proposition 2.2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quad3dCommand {
    pub thrust: f64,
    pub omega: Vector3<f64>,
}

/// The chain from the state to ω, with what the Lyapunov function needs on the way.
struct Chain {
    e_p: Vector3<f64>,
    e_v: Vector3<f64>,
    de_v: Vector3<f64>,
    r: Vector3<f64>,
    vpv: VectorSecond<3>,
    u: Vector3<f64>,
    thrust: f64,
    r_star: Vector3<f64>,
    du: Vector3<f64>,
    dr_star: Vector3<f64>,
    omega: Vector3<f64>,
}

fn chain(params: &Quad3dParams, x: &Quad3dState, reference: &Reference<3>) -> Chain {
    let law = &params.law;
    let e_p = x.p - reference.pos;
    let e_v = x.v - reference.vel;
    let r = thrust_dir(&x.rot);
    let upv = law.vector_control(&e_p, &e_v);
    let vpv = law.vector_lyapunov(&e_p, &e_v);

    // (2.15), T = rᵀU, (2.17).
    let u = upv.value + lift(params.g) + reference.acc;
    let thrust = r.dot(&u);
    let u_norm = u.norm();
    let r_star = u / u_norm;
    // ė_v = T r − g e₃ − p̈*, then (2.19) and (2.18).
    let de_v = thrust * r - lift(params.g) - reference.acc;
    let du = upv.rate(&e_v, &de_v) + reference.jerk;
    let dr_star = (du - r_star * r_star.dot(&du)) / u_norm;
    // (2.16) in the inertial frame, then to the body frame: ω = Rᵀ ω_I.
    let omega_inertial = params.k_r * r.cross(&r_star) + r_star.cross(&dr_star)
        - u_norm / params.w * r.cross(&vpv.d_v);
    let omega = x.rot.transpose() * omega_inertial;
    Chain {
        e_p,
        e_v,
        de_v,
        r,
        vpv,
        u,
        thrust,
        r_star,
        du,
        dr_star,
        omega,
    }
}

/// The controller from state to command, without the Lyapunov diagnostics.
pub fn command(params: &Quad3dParams, x: &Quad3dState, reference: &Reference<3>) -> Quad3dCommand {
    let c = chain(params, x, reference);
    Quad3dCommand {
        thrust: c.thrust,
        omega: c.omega,
    }
}

/// Evaluate every output of Proposition 2.2 at one state and reference (yaw input s = 0).
pub fn evaluate(params: &Quad3dParams, x: &Quad3dState, reference: &Reference<3>) -> Quad3dOutputs {
    let c = chain(params, x, reference);
    let (r, vpv, r_star, omega) = (c.r, &c.vpv, c.r_star, c.omega);

    // (2.14) and its derivative by the chain rule, with ṙ = R S(ω) e₃.
    let v = vpv.total() + params.w * (1.0 - r.dot(&r_star));
    let dr = x.rot * skew(&omega) * Vector3::z();
    let dv = vpv.d_p.dot(&c.e_v) + vpv.d_v.dot(&c.de_v)
        - params.w * (dr.dot(&r_star) + r.dot(&c.dr_star));
    // (2.20).
    let dv_formula = params.law.vector_lie_derivative(&c.e_p, &c.e_v)
        - params.w * params.k_r * r.cross(&r_star).norm_squared();

    Quad3dOutputs {
        u: c.u,
        t: c.thrust,
        r_star,
        du: c.du,
        dr_star: c.dr_star,
        omega,
        v,
        dv,
        dv_formula,
    }
}

/// The closed-loop rates at a state: ṗ = v, v̇ = T r − g e₃, Ṙ = R S(ω).
pub fn closed_loop_rates(
    params: &Quad3dParams,
    x: &Quad3dState,
    reference: &Reference<3>,
) -> Quad3dRates {
    let out = evaluate(params, x, reference);
    Quad3dRates {
        dp: x.v,
        dv: out.t * thrust_dir(&x.rot) - lift(params.g),
        omega_body: out.omega,
    }
}
