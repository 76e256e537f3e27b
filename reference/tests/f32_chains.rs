//! The f32 entry points of the big chains against f64 on moderate states: the deviation is
//! reported (run with --nocapture) and bounded.

use slung_generated::load;
use slung_reference::bench::{load_inputs, Case};
use slung_testkit::{rel_err_slice, Checks};

/// The relative error of the f32 outputs `a` against the f64 ones `b` (NaN-propagating).
fn rel(a: &[f32], b: &[f64]) -> f64 {
    let a: Vec<f64> = a.iter().map(|x| f64::from(*x)).collect();
    rel_err_slice(&a, b, 1.0)
}

fn f32s<const N: usize>(a: [f64; N]) -> [f32; N] {
    a.map(|x| x as f32)
}

#[test]
fn load_bounded_c3_f32_tracks_f64() {
    let mut worst = Checks::new("f32 vs f64, load::bounded_c3");
    for (p, s, r) in load_inputs(Case::LoadBounded, 1000, 3) {
        let k = 1.0;
        let p64 = load::bounded_c3::Params {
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
            k,
        };
        let p32 = load::bounded_c3::Params {
            k_d: 0.0,
            d_max: 1.0,
            k_a: 0.0,
            a_max: 1.0,
            g: p.g as f32,
            m: p.m as f32,
            m_l: p.m_l as f32,
            rope_length: p.rope_length as f32,
            k_r: p.k_r as f32,
            w_r: p.w_r as f32,
            k_w: p.k_w as f32,
            w_w: p.w_w as f32,
            k: k as f32,
        };
        let a = |v: &nalgebra::Vector3<f64>| [v.x, v.y, v.z];
        let s64 = load::State {
            xi_d: [0.0; 3],
            xi_a: [0.0; 3],
            d: [0.0; 3],
            a: [0.0; 3],
            p_l: a(&s.p_l),
            v_l: a(&s.v_l),
            r_l: a(&s.r_l),
            omega_l: a(&s.omega_l),
        };
        let s32 = load::State {
            xi_d: [0.0; 3],
            xi_a: [0.0; 3],
            d: [0.0; 3],
            a: [0.0; 3],
            p_l: f32s(s64.p_l),
            v_l: f32s(s64.v_l),
            r_l: f32s(s64.r_l),
            omega_l: f32s(s64.omega_l),
        };
        let j64: [[f64; 3]; 5] = core::array::from_fn(|k| a(&r.jet[k]));
        let (o64, o32) = (
            load::verification::bounded_c3::eval(&p64, &s64, &j64),
            load::verification::bounded_c3::eval_f32(&p32, &s32, &j64.map(f32s)),
        );
        let rows = [
            ("force_l", rel(&o32.force_l, &o64.force_l)),
            ("force_l_ddot", rel(&o32.force_l_ddot, &o64.force_l_ddot)),
            (
                "omega_star_dot",
                rel(&o32.omega_star_dot, &o64.omega_star_dot),
            ),
            ("tau", rel(&o32.tau, &o64.tau)),
            ("vehicle_force", rel(&o32.vehicle_force, &o64.vehicle_force)),
            (
                "lyapunov_dot",
                rel(&[o32.lyapunov_dot], &[o64.lyapunov_dot]),
            ),
        ];
        for (name, e) in rows {
            worst.add(name, 1e-3, e, || format!("{p:?} {s:?} {r:?}"));
        }
    }
    worst.check();
}
