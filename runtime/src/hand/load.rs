//! The load on a rope below a fully actuated vehicle, Chapter 5: backstepping on
//! ė_p = e_v, ė_v = T_l r_l − g e₃ − p̈*, ṙ_l = S(ω_l) r_l, ω̇_l = S(r_l) τ, and the force on
//! the vehicle of §5.3.

use nalgebra::Vector3;

use super::law::{PositionLaw, VectorSecond};
use super::quad3d::lift;
use super::{OutputValue, Reference};

/// Parameters: gravity g, vehicle mass m, load mass m_l, rope length L, the gains and weights
/// k_r, w_r (rope direction), k_ω, w_ω (its rate) of (5.5)–(5.6), and the position law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadParams {
    pub g: f64,
    pub m: f64,
    pub m_l: f64,
    pub rope_len: f64,
    pub k_r: f64,
    pub w_r: f64,
    pub k_w: f64,
    pub w_w: f64,
    pub law: PositionLaw,
}

/// State: load position p_l, velocity v_l, unit rope direction r_l (load to vehicle) and its
/// angular velocity ω_l ⊥ r_l (§5, (5.3)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadState {
    pub p_l: Vector3<f64>,
    pub v_l: Vector3<f64>,
    pub r_l: Vector3<f64>,
    pub omega_l: Vector3<f64>,
}

/// Rates of the closed-loop state (5.3): ṗ_l = v_l, v̇_l = T_l r_l − g e₃, ṙ_l = ω_l × r_l,
/// ω̇_l = r_l × τ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadRates {
    pub dp_l: Vector3<f64>,
    pub dv_l: Vector3<f64>,
    pub dr_l: Vector3<f64>,
    pub domega_l: Vector3<f64>,
}

/// The outputs of the controller, named as in the reference files.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadOutputs {
    pub u_l: Vector3<f64>,
    pub t_l: f64,
    pub r_star: Vector3<f64>,
    pub du_l: Vector3<f64>,
    pub ddu_l: Vector3<f64>,
    pub dr_star: Vector3<f64>,
    pub ddr_star: Vector3<f64>,
    pub omega_star: Vector3<f64>,
    pub domega_star: Vector3<f64>,
    pub tau: Vector3<f64>,
    /// The force on the vehicle (§5.3).
    pub u: Vector3<f64>,
    pub v: f64,
    pub dv: f64,
    pub dv_formula: f64,
}

impl LoadOutputs {
    /// (JSON name, value) pairs in the order of the reference files.
    pub fn named(&self) -> Vec<(&'static str, OutputValue)> {
        vec![
            ("U_l", OutputValue::from(&self.u_l)),
            ("T_l", self.t_l.into()),
            ("r_star", OutputValue::from(&self.r_star)),
            ("dU_l", OutputValue::from(&self.du_l)),
            ("ddU_l", OutputValue::from(&self.ddu_l)),
            ("dr_star", OutputValue::from(&self.dr_star)),
            ("ddr_star", OutputValue::from(&self.ddr_star)),
            ("omega_star", OutputValue::from(&self.omega_star)),
            ("domega_star", OutputValue::from(&self.domega_star)),
            ("tau", OutputValue::from(&self.tau)),
            ("U", OutputValue::from(&self.u)),
            ("V", self.v.into()),
            ("dV", self.dv.into()),
            ("dV_formula", self.dv_formula.into()),
        ]
    }
}

/// Ü_l (5.4), componentwise form: d/dt(∂Upv/∂e_p) e_v + ∂Upv/∂e_p ė_v + d/dt(∂Upv/∂e_v) ė_v
/// + ∂Upv/∂e_v ë_v + p⁗*.
fn force_accel(
    upv: &VectorSecond<3>,
    e_v: &Vector3<f64>,
    de_v: &Vector3<f64>,
    dde_v: &Vector3<f64>,
    snap: &Vector3<f64>,
) -> Vector3<f64> {
    upv.d_p_rate(e_v, de_v).component_mul(e_v)
        + upv.d_p.component_mul(de_v)
        + upv.d_v_rate(e_v, de_v).component_mul(de_v)
        + upv.d_v.component_mul(dde_v)
        + snap
}

/// ṙ*_l = (I − r*r*ᵀ) U̇_l/‖U_l‖.
fn rope_dir_star_dot(r_star: &Vector3<f64>, du: &Vector3<f64>, u_norm: f64) -> Vector3<f64> {
    (du - r_star * r_star.dot(du)) / u_norm
}

/// r̈*_l = −(ṙ*r*ᵀ + r*ṙ*ᵀ) U̇/‖U‖ + (I − r*r*ᵀ)(Ü/‖U‖ − U̇ U̇ᵀU/‖U‖³) (§5.1).
fn rope_dir_star_ddot(
    u: &Vector3<f64>,
    du: &Vector3<f64>,
    ddu: &Vector3<f64>,
    r_star: &Vector3<f64>,
    dr_star: &Vector3<f64>,
) -> Vector3<f64> {
    let n = u.norm();
    let first = -(dr_star * r_star.dot(du) + r_star * dr_star.dot(du)) / n;
    let inner = ddu / n - du * (du.dot(u) / (n * n * n));
    first + inner - r_star * r_star.dot(&inner)
}

/// Everything the load chain computes at one state and reference.
pub fn evaluate(params: &LoadParams, x: &LoadState, reference: &Reference<3>) -> LoadOutputs {
    let law = &params.law;
    let (w_r, w_w, k_r, k_w) = (params.w_r, params.w_w, params.k_r, params.k_w);
    let e_p = x.p_l - reference.pos;
    let e_v = x.v_l - reference.vel;
    let r = x.r_l;
    let omega = x.omega_l;
    let upv = law.vector_control(&e_p, &e_v);
    let vpv = law.vector_lyapunov(&e_p, &e_v);

    // U_l = Upv + g* with g* = g e₃ + p̈*; T_l = U_lᵀ r_l; r*_l = U_l/‖U_l‖.
    let u = upv.value + lift(params.g) + reference.acc;
    let t_l = u.dot(&r);
    let u_norm = u.norm();
    let r_star = u / u_norm;

    // ė_v = T_l r_l − g*, ṙ_l = S(ω_l) r_l.
    let de_v = t_l * r - lift(params.g) - reference.acc;
    let dr = omega.cross(&r);
    // U̇_l = ∂Upv/∂e_p e_v + ∂Upv/∂e_v ė_v + ġ*.
    let du = upv.rate(&e_v, &de_v) + reference.jerk;
    // ë_v as in (5.4): d/dt Upv + (ṙrᵀ + rṙᵀ)U_l − (I − rrᵀ)U̇_l.
    let dde_v = upv.rate(&e_v, &de_v) + dr * r.dot(&u) + r * dr.dot(&u) - (du - r * r.dot(&du));
    let ddu = force_accel(&upv, &e_v, &de_v, &dde_v, &reference.snap);

    let dr_star = rope_dir_star_dot(&r_star, &du, u_norm);
    let ddr_star = rope_dir_star_ddot(&u, &du, &ddu, &r_star, &dr_star);

    // ω*_l = k_r S(r)r* + S(r*)ṙ* − (‖U‖/w_r) S(r) (∂V_pv/∂e_v)ᵀ.
    let grad_v = vpv.d_v;
    let omega_star =
        k_r * r.cross(&r_star) + r_star.cross(&dr_star) - u_norm / w_r * r.cross(&grad_v);
    // ω̇*_l (§5.1), with d/dt(∂V_pv/∂e_v)ᵀ = V_vp e_v + V_vv ė_v (componentwise).
    let dgrad_v = vpv.d_v_rate(&e_v, &de_v);
    let domega_star = k_r * dr.cross(&r_star) + k_r * r.cross(&dr_star) + r_star.cross(&ddr_star)
        - u.dot(&du) / (w_r * u_norm) * r.cross(&grad_v)
        - u_norm / w_r * dr.cross(&grad_v)
        - u_norm / w_r * r.cross(&dgrad_v);

    // τ (5.6).
    let omega_err = omega - omega_star;
    let tau = w_r / w_w * r_star + dr.cross(&omega_err) + k_w * r.cross(&omega_err)
        - r.cross(&domega_star);

    let u_vehicle = vehicle_force(params, &r, &omega, t_l, &tau);

    // (5.5) and its derivative by the chain rule, with ω̇_l = S(r_l) τ.
    let rate_err = r.cross(&omega_err);
    let v = vpv.total() + w_r * (1.0 - r.dot(&r_star)) + 0.5 * w_w * rate_err.norm_squared();
    let domega = r.cross(&tau);
    let drate_err = dr.cross(&omega_err) + r.cross(&(domega - domega_star));
    let dv = vpv.d_p.dot(&e_v) + vpv.d_v.dot(&de_v) - w_r * (dr.dot(&r_star) + r.dot(&dr_star))
        + w_w * rate_err.dot(&drate_err);
    // (5.7).
    let dv_formula = law.vector_lie_derivative(&e_p, &e_v)
        - w_r * k_r * r.cross(&r_star).norm_squared()
        - w_w * k_w * rate_err.norm_squared();

    LoadOutputs {
        u_l: u,
        t_l,
        r_star,
        du_l: du,
        ddu_l: ddu,
        dr_star,
        ddr_star,
        omega_star,
        domega_star,
        tau,
        u: u_vehicle,
        v,
        dv,
        dv_formula,
    }
}

/// The force on the vehicle (§5.3): U = (I − r_l r_lᵀ) τ m L + r_l(−(m/L)‖ṗ − ṗ_l‖² + T_l(m + m_l))
/// with ṗ − ṗ_l = L ṙ_l = L ω_l × r_l.
pub fn vehicle_force(
    params: &LoadParams,
    r: &Vector3<f64>,
    omega: &Vector3<f64>,
    t_l: f64,
    tau: &Vector3<f64>,
) -> Vector3<f64> {
    let (m, len) = (params.m, params.rope_len);
    let rel_vel = len * omega.cross(r);
    let perp = (tau - r * r.dot(tau)) * (m * len);
    let along = -(m / len) * rel_vel.norm_squared() + t_l * (m + params.m_l);
    perp + r * along
}

/// The closed-loop rates (5.3) at a state.
pub fn closed_loop_rates(
    params: &LoadParams,
    x: &LoadState,
    reference: &Reference<3>,
) -> LoadRates {
    let out = evaluate(params, x, reference);
    LoadRates {
        dp_l: x.v_l,
        dv_l: out.t_l * x.r_l - lift(params.g),
        dr_l: x.omega_l.cross(&x.r_l),
        domega_l: x.r_l.cross(&out.tau),
    }
}
