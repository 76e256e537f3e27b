//! Proposition 2.2 with num-dual: the quadcopter in three dimensions (unit mass, b₃ up) with
//! ė_p = e_v, ė_v = T r − g e₃ − p̈*, Ṙ = R S(ω), r = R e₃.
//!
//! U (2.15) is written once ([`force`]); evaluated along the closed loop at the first-order
//! time jet (`Dual64`) it gives U̇ (2.19) and, through r* = U/‖U‖ (2.17), ṙ* (2.18). V̇ is the
//! time derivative of V (2.14) at the same jet, with ṙ = R S(ω) e₃ from the ω of (2.16).

use nalgebra::Vector3;
use num_dual::Dual64;
use slung_generated::quad3d::verification::Outputs;
use slung_generated::quad3d::Command;

use super::jet::{self, norm};
use super::law;
use super::Scalar;
use crate::hand::PositionLaw;
use slung_runtime::quad3d::{Reference, State};

/// The parameters with the law in this implementation's terms.
type Params = super::WithLaw<slung_runtime::quad3d::Params>;

/// U = U_pv(e_p, e_v) + g e₃ + p̈* (2.15), with g* = g e₃ + p̈*.
pub fn force<D: Scalar>(
    law: &PositionLaw,
    e_p: &Vector3<D>,
    e_v: &Vector3<D>,
    g_star: &Vector3<D>,
) -> Vector3<D> {
    law::u_pv(law, e_p, e_v) + g_star
}

/// V = V_pv + w(1 − rᵀr*) (2.14).
pub fn lyapunov<D: Scalar>(
    p: &Params,
    e_p: &Vector3<D>,
    e_v: &Vector3<D>,
    r: &Vector3<D>,
    r_star: &Vector3<D>,
) -> D {
    law::v_pv(&p.law, e_p, e_v) - (r.dot(r_star) - 1.0) * p.w
}

/// The chain from the state to ω (2.16), with what the Lyapunov function needs on the way.
struct Chain {
    e_p1: Vector3<Dual64>,
    e_v1: Vector3<Dual64>,
    r: Vector3<f64>,
    force1: Vector3<Dual64>,
    r_star1: Vector3<Dual64>,
    omega: Vector3<f64>,
}

fn chain(params: &Params, state: &State, reference: &Reference) -> Chain {
    let law = &params.law;
    let [p_star, p_star_dot, p_star_ddot, p_star_dddot] = reference.jet;
    let rot = state.rot;
    let r = rot.column(2).into_owned(); // r = R e₃
    let e_p = state.p - p_star; // (2.2)
    let e_v = state.v - p_star_dot; // (2.3)
    let g_star = Vector3::z() * params.g + p_star_ddot;

    // Order 0: ė_v = T r − g*, T = rᵀU.
    let e_v_dot = r * force(law, &e_p, &e_v, &g_star).dot(&r) - g_star;

    // Order 1: U, U̇ and r*, ṙ*.
    let e_p1 = jet::first_order(&e_p, &e_v);
    let e_v1 = jet::first_order(&e_v, &e_v_dot);
    let force1 = force(law, &e_p1, &e_v1, &jet::first_order(&g_star, &p_star_dddot));
    let force_norm1 = norm(&force1);
    let r_star1 = force1 / force_norm1;
    let (r_star, r_star_dot) = (jet::value(&r_star1), jet::rate(&r_star1));

    // Body-frame angular velocity (2.16), with the free rate s about the thrust axis.
    let dv_pv_de_v = law::dv_pv_de_v(law, &e_p, &e_v);
    let omega = rot.transpose()
        * (r.cross(&r_star) * params.k_r + r_star.cross(&r_star_dot)
            - r.cross(&dv_pv_de_v) * (force_norm1.re / params.w))
        + Vector3::z() * params.yaw_rate;
    Chain {
        e_p1,
        e_v1,
        r,
        force1,
        r_star1,
        omega,
    }
}

/// The controller from state to command, without the Lyapunov diagnostics.
pub fn quad3d_command(params: &Params, state: &State, reference: &Reference) -> Command<f64> {
    let c = chain(params, state, reference);
    Command {
        thrust: c.r.dot(&jet::value(&c.force1)),
        omega: c.omega.into(),
    }
}

/// The outputs of the quadcopter chain (names of `derivations/quad3d.rs`), by automatic
/// differentiation.
pub fn quad3d_outputs(params: &Params, state: &State, reference: &Reference) -> Outputs<f64> {
    let law = &params.law;
    let c = chain(params, state, reference);
    let (e_p, e_v, r) = (jet::value(&c.e_p1), jet::value(&c.e_v1), c.r);
    let (force, force_dot) = (jet::value(&c.force1), jet::rate(&c.force1));
    let (r_star, r_star_dot) = (jet::value(&c.r_star1), jet::rate(&c.r_star1));

    // V (2.14) along the closed loop, ṙ = R S(ω) e₃, and V̇ from the closed form (2.20).
    let r_dot = state.rot * c.omega.cross(&Vector3::z());
    let lyapunov1 = lyapunov(
        params,
        &c.e_p1,
        &c.e_v1,
        &jet::first_order(&r, &r_dot),
        &c.r_star1,
    );
    let lyapunov_dot_formula =
        law::lie_v_pv(law, &e_p, &e_v) - params.w * params.k_r * r.cross(&r_star).norm_squared();

    let a = |v: Vector3<f64>| -> [f64; 3] { v.into() };
    Outputs {
        force: a(force),
        thrust: r.dot(&force),
        r_star: a(r_star),
        force_dot: a(force_dot),
        r_star_dot: a(r_star_dot),
        omega: a(c.omega),
        lyapunov: lyapunov1.re,
        lyapunov_dot: lyapunov1.eps,
        lyapunov_dot_formula,
    }
}
