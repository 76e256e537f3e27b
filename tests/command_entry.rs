//! `eval_command` computes the `#[command]` outputs alone, bit for bit the values of `eval`,
//! with fewer operations; and `eval` (the flight part, without the `#[verification]` outputs)
//! gives bit for bit what the verification part's `eval` gives for the same outputs.

use slung_generated::{load, quad2d, quad3d};
use slung_reference::bench::{load_inputs, quad3d_inputs, Case};

fn a3(v: &nalgebra::Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

#[test]
fn load_command_equals_the_full_chain() {
    for (p, s, r) in load_inputs(Case::LoadBounded, 200, 5) {
        let state = load::State {
            xi_d: [0.0; 3],
            xi_a: [0.0; 3],
            d: [0.0; 3],
            a: [0.0; 3],
            p_l: a3(&s.p_l),
            v_l: a3(&s.v_l),
            r_l: a3(&s.r_l),
            omega_l: a3(&s.omega_l),
        };
        let jet: [[f64; 3]; 5] = core::array::from_fn(|k| a3(&r.jet[k]));
        let params = load::bounded_c3::Params {
            k_d: 0.0,
            d_max: 1.0,
            k_a: 0.0,
            a_max: 1.0,
            g: p.g,
            m: p.m,
            m_l: p.m_l,
            rope_length: p.rope_length,
            k_r: p.k_r,
            w_r: p.w_r,
            k_w: p.k_w,
            w_w: p.w_w,
            k: 1.3,
        };
        let (full, cmd) = (
            load::bounded_c3::eval(&params, &state, &jet),
            load::bounded_c3::eval_command(&params, &state, &jet),
        );
        assert_eq!(
            full,
            load::Outputs::from(&load::verification::bounded_c3::eval(&params, &state, &jet))
        );
        assert_eq!(
            cmd,
            load::Command {
                tension: full.tension,
                tau: full.tau,
                vehicle_force: full.vehicle_force,
                d_hat: full.d_hat,
                a_hat: full.a_hat,
                z_d_dot: full.z_d_dot,
                z_a_dot: full.z_a_dot,
            }
        );
        let params = load::linear::Params {
            k_d: 0.0,
            d_max: 1.0,
            k_a: 0.0,
            a_max: 1.0,
            g: p.g,
            m: p.m,
            m_l: p.m_l,
            rope_length: p.rope_length,
            k_r: p.k_r,
            w_r: p.w_r,
            k_w: p.k_w,
            w_w: p.w_w,
            k1: 1.2,
            k2: 1.6,
        };
        let (full, cmd) = (
            load::linear::eval(&params, &state, &jet),
            load::linear::eval_command(&params, &state, &jet),
        );
        assert_eq!(
            full,
            load::Outputs::from(&load::verification::linear::eval(&params, &state, &jet))
        );
        assert_eq!(
            (cmd.tension, cmd.tau, cmd.vehicle_force),
            (full.tension, full.tau, full.vehicle_force)
        );
    }
    const { assert!(load::bounded_thesis::COMMAND_OPERATIONS < load::bounded_thesis::OPERATIONS) };
}

#[test]
fn quadcopter_commands_equal_the_full_chains() {
    for (p, s, r) in quad3d_inputs(200, 9) {
        let rot: [f64; 9] = core::array::from_fn(|k| s.rot[(k / 3, k % 3)]);
        let state = quad3d::State {
            p: a3(&s.p),
            v: a3(&s.v),
            rot,
        };
        let jet: [[f64; 3]; 4] = core::array::from_fn(|k| a3(&r.jet[k]));
        let params = quad3d::bounded_thesis::Params {
            g: p.g,
            k_r: p.k_r,
            w: p.w,
            yaw_rate: 0.3,
            k: 0.9,
        };
        let (full, cmd) = (
            quad3d::bounded_thesis::eval(&params, &state, &jet),
            quad3d::bounded_thesis::eval_command(&params, &state, &jet),
        );
        assert_eq!(
            full,
            quad3d::Outputs::from(&quad3d::verification::bounded_thesis::eval(
                &params, &state, &jet
            ))
        );
        assert_eq!(
            cmd,
            quad3d::Command {
                thrust: full.thrust,
                omega: full.omega
            }
        );
        let state2 = quad2d::State {
            p: [s.p.x, s.p.z],
            v: [s.v.x, s.v.z],
            theta: s.p.y,
        };
        let jet2: [[f64; 2]; 4] = core::array::from_fn(|k| [r.jet[k].x, r.jet[k].z]);
        let params2 = quad2d::linear::Params {
            g: p.g,
            k_r: p.k_r,
            w: p.w,
            k1: 2.0,
            k2: 1.5,
        };
        let (full, cmd) = (
            quad2d::linear::eval(&params2, &state2, &jet2),
            quad2d::linear::eval_command(&params2, &state2, &jet2),
        );
        assert_eq!(
            full,
            quad2d::Outputs::from(&quad2d::verification::linear::eval(
                &params2, &state2, &jet2
            ))
        );
        assert_eq!((cmd.thrust, cmd.omega), (full.thrust, full.omega));
    }
}
