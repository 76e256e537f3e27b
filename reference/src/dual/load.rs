//! Chapter 5 with num-dual: the load on a rope below a fully actuated vehicle, in the
//! transformed model (5.3) ė_p = e_v, ė_v = T_l r_l − g e₃ − p̈*, ṙ_l = ω_l × r_l,
//! ω̇_l = r_l × τ, backstepped through U_l, r*_l and ω*_l to τ (5.6).
//!
//! U_l is written once ([`force_l`]); its time derivatives come from evaluating it along the
//! closed loop with the state seeded as a time jet, built one order at a time: the rates at
//! order 0 give the first-order jet (`Dual64`), whose U_l gives ë_v and with it the
//! second-order jet (`Dual2_64`) that yields U_l, U̇_l, Ü_l, r*_l, ṙ*_l and r̈*_l at once.
//! ω*_l contains ṙ*_l, so its first-order jet (ω*_l, ω̇*_l) takes the derivative of the
//! second-order jet of r*_l. No order needs r̈_l (that is, τ): ω̇*_l does not depend on τ.

use nalgebra::Vector3;
use num_dual::{Dual2_64, Dual64};
use slung_generated::load::verification::Outputs;
use slung_generated::load::Command;

use super::jet::{self, norm};
use super::law;
use super::Scalar;
use crate::hand::PositionLaw;
use slung_runtime::load::{Reference, State};

/// The parameters with the law in this implementation's terms.
type Params = super::WithLaw<slung_runtime::load::Params>;

/// The load's tracking errors e_p = p_l − p*, e_v = v_l − ṗ* and g* = g e₃ + p̈* (§5.1).
#[derive(Clone, Copy, Debug)]
struct Errors<D: Scalar> {
    e_p: Vector3<D>,
    e_v: Vector3<D>,
    g_star: Vector3<D>,
}

/// U_l = U_pv(e_p, e_v) + g* (§5.1).
pub fn force_l<D: Scalar>(
    law: &PositionLaw,
    e_p: &Vector3<D>,
    e_v: &Vector3<D>,
    g_star: &Vector3<D>,
) -> Vector3<D> {
    law::u_pv(law, e_p, e_v) + g_star
}

/// ė_v = T_l r_l − g e₃ − p̈* with T_l = U_lᵀ r_l (5.3).
fn e_v_rate<D: Scalar>(force_l: &Vector3<D>, r_l: &Vector3<D>, g_star: &Vector3<D>) -> Vector3<D> {
    r_l * force_l.dot(r_l) - g_star
}

/// ω*_l = k_r r_l × r*_l + r*_l × ṙ*_l − (‖U_l‖/w_r) r_l × (∂V_pv/∂e_v)ᵀ (§5.1, the law for ω
/// of Chapter 2).
pub fn omega_star<D: Scalar>(
    p: &Params,
    r_l: &Vector3<D>,
    r_star: &Vector3<D>,
    r_star_dot: &Vector3<D>,
    force_l_norm: D,
    dv_pv_de_v: &Vector3<D>,
) -> Vector3<D> {
    r_l.cross(r_star) * D::from(p.k_r) + r_star.cross(r_star_dot)
        - r_l.cross(dv_pv_de_v) * (force_l_norm / p.w_r)
}

/// V = V_pv + w_r(1 − r_lᵀr*_l) + ½w_ω‖r_l × (ω_l − ω*_l)‖² (5.5).
pub fn lyapunov<D: Scalar>(
    p: &Params,
    e_p: &Vector3<D>,
    e_v: &Vector3<D>,
    r_l: &Vector3<D>,
    r_star: &Vector3<D>,
    omega_l: &Vector3<D>,
    omega_star: &Vector3<D>,
) -> D {
    let s = r_l.cross(&(omega_l - omega_star));
    law::v_pv(&p.law, e_p, e_v) - (r_l.dot(r_star) - 1.0) * p.w_r + s.dot(&s) * (0.5 * p.w_w)
}

/// The chain from the state to τ (5.6), with what the Lyapunov function needs on the way.
struct Chain {
    x1: Errors<Dual64>,
    r_l1: Vector3<Dual64>,
    r_l_dot: Vector3<f64>,
    force_l2: Vector3<Dual2_64>,
    r_star2: Vector3<Dual2_64>,
    tension: f64,
    omega_star1: Vector3<Dual64>,
    omega_err: Vector3<f64>,
    tau: Vector3<f64>,
}

fn chain(params: &Params, state: &State, reference: &Reference) -> Chain {
    let law = &params.law;
    let [p_star, p_star_dot, p_star_ddot, p_star_dddot, p_star_ddddot] = reference.jet;
    let e_p = state.p_l - p_star;
    let e_v = state.v_l - p_star_dot;
    let g_star = Vector3::z() * params.g + p_star_ddot;
    let (r_l, omega_l) = (state.r_l, state.omega_l);
    let r_l_dot = omega_l.cross(&r_l); // ṙ_l = S(ω_l) r_l

    // Order 0: ė_v from U_l.
    let e_v_dot = e_v_rate(&force_l(law, &e_p, &e_v, &g_star), &r_l, &g_star);

    // Order 1: ë_v from U̇_l.
    let x1 = Errors::<Dual64> {
        e_p: jet::first_order(&e_p, &e_v),
        e_v: jet::first_order(&e_v, &e_v_dot),
        g_star: jet::first_order(&g_star, &p_star_dddot),
    };
    let r_l1 = jet::first_order(&r_l, &r_l_dot);
    let force_l1 = force_l(law, &x1.e_p, &x1.e_v, &x1.g_star);
    let e_v_ddot = jet::rate(&e_v_rate(&force_l1, &r_l1, &x1.g_star));

    // Order 2: U_l, U̇_l, Ü_l (5.4) and r*_l = U_l/‖U_l‖ with ṙ*_l, r̈*_l.
    let x2 = Errors::<Dual2_64> {
        e_p: jet::second_order(&e_p, &e_v, &e_v_dot),
        e_v: jet::second_order(&e_v, &e_v_dot, &e_v_ddot),
        g_star: jet::second_order(&g_star, &p_star_dddot, &p_star_ddddot),
    };
    let force_l2 = force_l(law, &x2.e_p, &x2.e_v, &x2.g_star);
    let force_l_norm2 = norm(&force_l2);
    let r_star2 = force_l2 / force_l_norm2;
    let tension = jet::value(&force_l2).dot(&r_l);

    // ω*_l and ω̇*_l from the first-order jets of its ingredients.
    let omega_star1 = omega_star(
        params,
        &r_l1,
        &jet::truncate_vec(&r_star2),
        &jet::differentiate_vec(&r_star2),
        jet::truncate(force_l_norm2),
        &law::dv_pv_de_v(law, &x1.e_p, &x1.e_v),
    );
    let omega_star_dot = jet::rate(&omega_star1);

    // τ (5.6).
    let omega_err = omega_l - jet::value(&omega_star1);
    let tau = jet::value(&r_star2) * (params.w_r / params.w_w)
        + r_l_dot.cross(&omega_err)
        + r_l.cross(&omega_err) * params.k_w
        - r_l.cross(&omega_star_dot);
    Chain {
        x1,
        r_l1,
        r_l_dot,
        force_l2,
        r_star2,
        tension,
        omega_star1,
        omega_err,
        tau,
    }
}

/// The force on the vehicle (§5.3): U = U⊥ + U∥.
fn vehicle_force(params: &Params, state: &State, c: &Chain) -> Vector3<f64> {
    let r_l = state.r_l;
    let m_rope = params.m * params.rope_length;
    let u_perp = (c.tau - r_l * r_l.dot(&c.tau)) * m_rope;
    let u_par = r_l * (c.tension * (params.m + params.m_l) - m_rope * c.r_l_dot.norm_squared());
    u_perp + u_par
}

/// The controller from state to command, without the Lyapunov diagnostics.
pub fn load_command(params: &Params, state: &State, reference: &Reference) -> Command<f64> {
    let c = chain(params, state, reference);
    Command {
        tension: c.tension,
        tau: c.tau.into(),
        vehicle_force: vehicle_force(params, state, &c).into(),
        // The oracle has no observers: its chain is the generated one at ξ = 0 and zero
        // gains, where d̂ = â = 0 and ż = 0.
        ..Default::default()
    }
}

/// The outputs of the load chain (names of `derivations/load.rs`), by automatic
/// differentiation.
pub fn load_outputs(params: &Params, state: &State, reference: &Reference) -> Outputs<f64> {
    let law = &params.law;
    let c = chain(params, state, reference);
    let (e_p, e_v) = (jet::value(&c.x1.e_p), jet::value(&c.x1.e_v));
    let (r_l, omega_l) = (state.r_l, state.omega_l);
    let [force_l, force_l_dot, force_l_ddot] = jet::derivatives(&c.force_l2);
    let [r_star, r_star_dot, r_star_ddot] = jet::derivatives(&c.r_star2);

    // V (5.5) along the closed loop, ω̇_l = r_l × τ, and V̇ from the closed form (5.7).
    let lyapunov1 = lyapunov(
        params,
        &c.x1.e_p,
        &c.x1.e_v,
        &c.r_l1,
        &jet::truncate_vec(&c.r_star2),
        &jet::first_order(&omega_l, &r_l.cross(&c.tau)),
        &c.omega_star1,
    );
    let lyapunov_dot_formula = law::lie_v_pv(law, &e_p, &e_v)
        - params.w_r * params.k_r * r_l.cross(&r_star).norm_squared()
        - params.w_w * params.k_w * r_l.cross(&c.omega_err).norm_squared();

    let a = |v: Vector3<f64>| -> [f64; 3] { v.into() };
    Outputs {
        force_l: a(force_l),
        tension: c.tension,
        r_star: a(r_star),
        force_l_dot: a(force_l_dot),
        force_l_ddot: a(force_l_ddot),
        r_star_dot: a(r_star_dot),
        r_star_ddot: a(r_star_ddot),
        omega_star: a(jet::value(&c.omega_star1)),
        omega_star_dot: a(jet::rate(&c.omega_star1)),
        tau: a(c.tau),
        vehicle_force: a(vehicle_force(params, state, &c)),
        lyapunov: lyapunov1.re,
        lyapunov_dot: lyapunov1.eps,
        lyapunov_dot_formula,
        // As in `load_command`: no observers.
        ..Default::default()
    }
}
