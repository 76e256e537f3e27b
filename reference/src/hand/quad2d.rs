//! The planar quadcopter of §2.1–2.2 under the backstepping law of Proposition 2.1.

use nalgebra::{Matrix2, Vector2};

use super::law::PositionLaw;
use super::{OutputValue, Reference};

/// Parameters: gravity g, the rotation gain k_r (the k of (2.8)), the weight w of (2.5), the law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quad2dParams {
    pub g: f64,
    pub k_r: f64,
    pub w: f64,
    pub law: PositionLaw,
}

/// State: position p, velocity v and angle θ with thrust direction r = (−sin θ, cos θ) (§2.1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quad2dState {
    pub p: Vector2<f64>,
    pub v: Vector2<f64>,
    pub theta: f64,
}

/// Rates of the closed-loop state: ṗ = v, v̇ = T r − g e₂, θ̇ = ω (§2.1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quad2dRates {
    pub dp: Vector2<f64>,
    pub dv: Vector2<f64>,
    pub dtheta: f64,
}

/// The outputs of the controller, named as in the reference files.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quad2dOutputs {
    pub u: Vector2<f64>,
    pub t: f64,
    pub r_star: Vector2<f64>,
    pub du: Vector2<f64>,
    pub dr_star: Vector2<f64>,
    pub omega: f64,
    pub v: f64,
    pub dv: f64,
    pub dv_formula: f64,
}

impl Quad2dOutputs {
    /// (JSON name, value) pairs in the order of the reference files.
    pub fn named(&self) -> Vec<(&'static str, OutputValue)> {
        vec![
            ("U", OutputValue::from(&self.u)),
            ("T", self.t.into()),
            ("r_star", OutputValue::from(&self.r_star)),
            ("dU", OutputValue::from(&self.du)),
            ("dr_star", OutputValue::from(&self.dr_star)),
            ("omega", self.omega.into()),
            ("V", self.v.into()),
            ("dV", self.dv.into()),
            ("dV_formula", self.dv_formula.into()),
        ]
    }
}

/// S(1) = [[0, −1], [1, 0]]: S(ω)r = S(1)r ω is the planar cross product (§2.1).
pub fn s1() -> Matrix2<f64> {
    Matrix2::new(0.0, -1.0, 1.0, 0.0)
}

/// The thrust direction r = (−sin θ, cos θ).
pub fn thrust_dir(theta: f64) -> Vector2<f64> {
    Vector2::new(-theta.sin(), theta.cos())
}

/// Gravity compensation g e₂.
fn lift(g: f64) -> Vector2<f64> {
    Vector2::new(0.0, g)
}

/// Evaluate every output of Proposition 2.1 at one state and reference.
pub fn evaluate(params: &Quad2dParams, x: &Quad2dState, reference: &Reference<2>) -> Quad2dOutputs {
    let law = &params.law;
    let e_p = x.p - reference.pos;
    let e_v = x.v - reference.vel;
    let r = thrust_dir(x.theta);
    let upv = law.vector_control(&e_p, &e_v);
    let vpv = law.vector_lyapunov(&e_p, &e_v);

    // (2.7), T = rᵀU, (2.9).
    let u = upv.value + lift(params.g) + reference.acc;
    let thrust = r.dot(&u);
    let u_norm = u.norm();
    let r_star = u / u_norm;
    // ė_v = T r − g e₂ − p̈* = Upv − (I − rrᵀ)U, then (2.11) and (2.10).
    let de_v = thrust * r - lift(params.g) - reference.acc;
    let du = upv.rate(&e_v, &de_v) + reference.jerk;
    let dr_star = (du - r_star * r_star.dot(&du)) / u_norm;
    // (2.8): ω = k r*ᵀS(1)r − r*ᵀS(1)ṙ* − (‖U‖/w) ∂V_pv/∂e_v S(1)r.
    let j = s1();
    let omega = params.k_r * r_star.dot(&(j * r))
        - r_star.dot(&(j * dr_star))
        - u_norm / params.w * vpv.d_v.dot(&(j * r));

    // (2.5) and its derivative by the chain rule along the closed loop.
    let v = vpv.total() + params.w * (1.0 - r.dot(&r_star));
    let dr = j * r * omega;
    let dv =
        vpv.d_p.dot(&e_v) + vpv.d_v.dot(&de_v) - params.w * (dr.dot(&r_star) + r.dot(&dr_star));
    // (2.12).
    let misalign = r_star.dot(&(j * r));
    let dv_formula =
        law.vector_lie_derivative(&e_p, &e_v) - params.w * params.k_r * misalign * misalign;

    Quad2dOutputs {
        u,
        t: thrust,
        r_star,
        du,
        dr_star,
        omega,
        v,
        dv,
        dv_formula,
    }
}

/// The closed-loop rates at a state: ṗ = v, v̇ = T r − g e₂, θ̇ = ω.
pub fn closed_loop_rates(
    params: &Quad2dParams,
    x: &Quad2dState,
    reference: &Reference<2>,
) -> Quad2dRates {
    let out = evaluate(params, x, reference);
    Quad2dRates {
        dp: x.v,
        dv: out.t * thrust_dir(x.theta) - lift(params.g),
        dtheta: out.omega,
    }
}
