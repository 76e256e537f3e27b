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

/// The error state and the desired force with its derivatives along the closed loop.
struct ForceJet {
    e_p: Vector3<f64>,
    e_v: Vector3<f64>,
    /// ė_v = T_l r_l − g* (g* = g e₃ + p̈*).
    de_v: Vector3<f64>,
    /// ṙ_l = S(ω_l) r_l.
    dr: Vector3<f64>,
    vpv: VectorSecond<3>,
    u: Vector3<f64>,
    t_l: f64,
    du: Vector3<f64>,
    ddu: Vector3<f64>,
    r_star: Vector3<f64>,
    dr_star: Vector3<f64>,
    ddr_star: Vector3<f64>,
}

/// U_l = Upv + g*, T_l = U_lᵀr_l, U̇_l, Ü_l (5.4) and r*_l, ṙ*_l, r̈*_l (§5.1).
fn force_jet(params: &LoadParams, x: &LoadState, reference: &Reference<3>) -> ForceJet {
    let law = &params.law;
    let e_p = x.p_l - reference.pos;
    let e_v = x.v_l - reference.vel;
    let r = x.r_l;
    let upv = law.vector_control(&e_p, &e_v);

    let u = upv.value + lift(params.g) + reference.acc;
    let t_l = u.dot(&r);
    let u_norm = u.norm();
    let r_star = u / u_norm;

    let de_v = t_l * r - lift(params.g) - reference.acc;
    let dr = x.omega_l.cross(&r);
    // U̇_l = ∂Upv/∂e_p e_v + ∂Upv/∂e_v ė_v + ġ*.
    let du = upv.rate(&e_v, &de_v) + reference.jerk;
    // ë_v as in (5.4): d/dt Upv + (ṙrᵀ + rṙᵀ)U_l − (I − rrᵀ)U̇_l.
    let dde_v = upv.rate(&e_v, &de_v) + dr * r.dot(&u) + r * dr.dot(&u) - (du - r * r.dot(&du));
    let ddu = force_accel(&upv, &e_v, &de_v, &dde_v, &reference.snap);

    let dr_star = rope_dir_star_dot(&r_star, &du, u_norm);
    let ddr_star = rope_dir_star_ddot(&u, &du, &ddu, &r_star, &dr_star);
    ForceJet {
        e_p,
        e_v,
        de_v,
        dr,
        vpv: law.vector_lyapunov(&e_p, &e_v),
        u,
        t_l,
        du,
        ddu,
        r_star,
        dr_star,
        ddr_star,
    }
}

/// ω*_l = k_r S(r_l)r*_l + S(r*_l)ṙ*_l − (‖U_l‖/w_r) S(r_l)(∂V_pv/∂e_v)ᵀ (§5.1).
fn omega_star(params: &LoadParams, r: &Vector3<f64>, jet: &ForceJet) -> Vector3<f64> {
    let grad_v = jet.vpv.d_v;
    params.k_r * r.cross(&jet.r_star) + jet.r_star.cross(&jet.dr_star)
        - jet.u.norm() / params.w_r * r.cross(&grad_v)
}

/// ω̇*_l = k_r S(ṙ)r* + k_r S(r)ṙ* + S(r*)r̈* − UᵀU̇/(w_r‖U‖) S(r)∇ᵥV − (‖U‖/w_r) S(ṙ)∇ᵥV
/// − (‖U‖/w_r) S(r)(∂∇ᵥV/∂e_p e_v + ∂∇ᵥV/∂e_v ė_v) (§5.1; the Hessian blocks are diagonal).
fn omega_star_dot(params: &LoadParams, r: &Vector3<f64>, jet: &ForceJet) -> Vector3<f64> {
    let (k_r, w_r) = (params.k_r, params.w_r);
    let u_norm = jet.u.norm();
    let grad_v = jet.vpv.d_v;
    let dgrad_v = jet.vpv.d_v_rate(&jet.e_v, &jet.de_v);
    k_r * jet.dr.cross(&jet.r_star) + k_r * r.cross(&jet.dr_star) + jet.r_star.cross(&jet.ddr_star)
        - jet.u.dot(&jet.du) / (w_r * u_norm) * r.cross(&grad_v)
        - u_norm / w_r * jet.dr.cross(&grad_v)
        - u_norm / w_r * r.cross(&dgrad_v)
}

/// τ = (w_r/w_ω) r*_l + S(ṙ_l)(ω_l − ω*_l) + k_ω S(r_l)(ω_l − ω*_l) − S(r_l)ω̇*_l (5.6).
fn rope_torque(
    params: &LoadParams,
    r: &Vector3<f64>,
    omega_err: &Vector3<f64>,
    domega_star: &Vector3<f64>,
    jet: &ForceJet,
) -> Vector3<f64> {
    params.w_r / params.w_w * jet.r_star + jet.dr.cross(omega_err) + params.k_w * r.cross(omega_err)
        - r.cross(domega_star)
}

/// What the vehicle needs (§5.3, (5.6)): the rope tension T_l, the input τ and the force U.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadCommand {
    pub tension: f64,
    pub tau: Vector3<f64>,
    pub vehicle_force: Vector3<f64>,
}

/// The chain from the state to τ (5.6), with what the Lyapunov function needs on the way.
struct Chain {
    jet: ForceJet,
    omega_star: Vector3<f64>,
    domega_star: Vector3<f64>,
    omega_err: Vector3<f64>,
    tau: Vector3<f64>,
}

fn chain(params: &LoadParams, x: &LoadState, reference: &Reference<3>) -> Chain {
    let r = x.r_l;
    let jet = force_jet(params, x, reference);
    let omega_star = omega_star(params, &r, &jet);
    let domega_star = omega_star_dot(params, &r, &jet);
    let omega_err = x.omega_l - omega_star;
    let tau = rope_torque(params, &r, &omega_err, &domega_star, &jet);
    Chain {
        jet,
        omega_star,
        domega_star,
        omega_err,
        tau,
    }
}

/// The controller from state to command, without the Lyapunov diagnostics.
pub fn command(params: &LoadParams, x: &LoadState, reference: &Reference<3>) -> LoadCommand {
    let c = chain(params, x, reference);
    LoadCommand {
        tension: c.jet.t_l,
        tau: c.tau,
        vehicle_force: vehicle_force(params, &x.r_l, &x.omega_l, c.jet.t_l, &c.tau),
    }
}

/// Everything the load chain computes at one state and reference.
pub fn evaluate(params: &LoadParams, x: &LoadState, reference: &Reference<3>) -> LoadOutputs {
    let (w_r, w_w) = (params.w_r, params.w_w);
    let r = x.r_l;
    let Chain {
        jet,
        omega_star,
        domega_star,
        omega_err,
        tau,
    } = chain(params, x, reference);

    // (5.5) and its derivative by the chain rule, with ω̇_l = S(r_l) τ.
    let rate_err = r.cross(&omega_err);
    let vpv = &jet.vpv;
    let v = vpv.total() + w_r * (1.0 - r.dot(&jet.r_star)) + 0.5 * w_w * rate_err.norm_squared();
    let drate_err = jet.dr.cross(&omega_err) + r.cross(&(r.cross(&tau) - domega_star));
    let dv = vpv.d_p.dot(&jet.e_v) + vpv.d_v.dot(&jet.de_v)
        - w_r * (jet.dr.dot(&jet.r_star) + r.dot(&jet.dr_star))
        + w_w * rate_err.dot(&drate_err);
    // (5.7).
    let dv_formula = params.law.vector_lie_derivative(&jet.e_p, &jet.e_v)
        - w_r * params.k_r * r.cross(&jet.r_star).norm_squared()
        - w_w * params.k_w * rate_err.norm_squared();

    LoadOutputs {
        u_l: jet.u,
        t_l: jet.t_l,
        r_star: jet.r_star,
        du_l: jet.du,
        ddu_l: jet.ddu,
        dr_star: jet.dr_star,
        ddr_star: jet.ddr_star,
        omega_star,
        domega_star,
        tau,
        u: vehicle_force(params, &r, &x.omega_l, jet.t_l, &tau),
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
