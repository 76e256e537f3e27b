//! The `#[specialize(unobserved, …)]` twins of the command groups: `eval_…command_unobserved`
//! gives what the group gives with the observers off (ξ_d = ξ_a = 0, K_d = K_a = 0), for every
//! instance of `load` and `load_quadrotor`, in f64 and f32; it reads none of those slots (the
//! same answer whatever they hold); and it costs fewer operations than the group it specializes.
//! On the same states, load_quadrotor's flight `eval` is its verification part's without V̇.

use slung_generated::registry::Fields;
use slung_generated::{load, load_quadrotor};
use slung_testkit::{rel_err_slice, MaxErr, Rng};

/// Every number of a generated struct, in field order.
fn numbers<F: Copy + Into<f64>, T: Fields<F>>(x: &T) -> Vec<f64> {
    let mut v = Vec::new();
    x.visit(|_, _, f| v.push(f.into()));
    v
}

fn vec3(rng: &mut Rng, a: f64) -> [f64; 3] {
    let v = rng.box_vec::<3>(a);
    [v.x, v.y, v.z]
}

/// r_l a unit vector and ω_l ⊥ r_l, as the chains assume.
fn rope(rng: &mut Rng) -> ([f64; 3], [f64; 3]) {
    let r = rng.unit_vec::<3>();
    let w = rng.box_vec::<3>(1.0);
    let w = w - r * r.dot(&w);
    ([r.x, r.y, r.z], [w.x, w.y, w.z])
}

fn f32s<const N: usize>(a: [f64; N]) -> [f32; N] {
    a.map(|x| x as f32)
}

/// A load case with the observers off.
fn load_case(rng: &mut Rng) -> (load::AnyParams<f64>, load::State<f64>) {
    let (r_l, omega_l) = rope(rng);
    let p = load::AnyParams {
        g: 9.81,
        m: 1.1,
        m_l: 0.3,
        rope_length: 1.2,
        k_r: 2.0,
        w_r: 1.5,
        k_w: 3.0,
        w_w: 0.8,
        k1: 1.2,
        k2: 1.6,
        k: 0.9,
        k_d: 0.0,
        d_max: 2.0,
        k_a: 0.0,
        a_max: 3.0,
    };
    let s = load::State {
        p_l: vec3(rng, 1.0),
        v_l: vec3(rng, 1.0),
        r_l,
        omega_l,
        xi_d: [0.0; 3],
        xi_a: [0.0; 3],
        d: [0.0; 3],
        a: [0.0; 3],
    };
    (p, s)
}

#[test]
fn the_unobserved_load_command_is_the_command_with_the_observers_off() {
    let mut rng = Rng::new(21);
    let (mut f64_err, mut f32_err) = (
        MaxErr::new("unobserved = command at ξ = 0, K = 0 (f64)", 1e-12),
        MaxErr::new("unobserved = command at ξ = 0, K = 0 (f32)", 1e-4),
    );
    let mut differs = 0;
    for inst in load::Instance::ALL {
        for k in 0..50 {
            let jet: [[f64; 3]; load::P_STAR_ORDER + 1] =
                core::array::from_fn(|_| vec3(&mut rng, 0.5));
            let (p0, s0) = load_case(&mut rng);
            let plain = numbers(&load::eval_command(inst, &p0, &s0, &jet));
            // Observers on, in the slots the twin must not read.
            let (mut p1, mut s1) = (p0, s0);
            (p1.k_d, p1.k_a) = (rng.uniform(0.5, 3.0), rng.uniform(0.5, 3.0));
            (s1.xi_d, s1.xi_a) = (vec3(&mut rng, 0.5), vec3(&mut rng, 0.5));
            let twin = numbers(&load::eval_command_unobserved(inst, &p1, &s1, &jet));
            f64_err.add(rel_err_slice(&twin, &plain, 1.0), || {
                format!("{inst:?} case {k}")
            });
            // The observers do change the plain command: the comparison can fail.
            if rel_err_slice(
                &numbers(&load::eval_command(inst, &p1, &s1, &jet)),
                &plain,
                1.0,
            ) > 1e-6
            {
                differs += 1;
            }
            let p32 = load::AnyParams::<f32> {
                g: p1.g as f32,
                m: p1.m as f32,
                m_l: p1.m_l as f32,
                rope_length: p1.rope_length as f32,
                k_r: p1.k_r as f32,
                w_r: p1.w_r as f32,
                k_w: p1.k_w as f32,
                w_w: p1.w_w as f32,
                k1: p1.k1 as f32,
                k2: p1.k2 as f32,
                k: p1.k as f32,
                k_d: p1.k_d as f32,
                d_max: p1.d_max as f32,
                k_a: p1.k_a as f32,
                a_max: p1.a_max as f32,
            };
            let s32 = load::State::<f32> {
                p_l: f32s(s1.p_l),
                v_l: f32s(s1.v_l),
                r_l: f32s(s1.r_l),
                omega_l: f32s(s1.omega_l),
                xi_d: f32s(s1.xi_d),
                xi_a: f32s(s1.xi_a),
                d: [0.0; 3],
                a: [0.0; 3],
            };
            let twin32 = numbers(&load::eval_command_unobserved_f32(
                inst,
                &p32,
                &s32,
                &jet.map(f32s),
            ));
            f32_err.add(rel_err_slice(&twin32, &plain, 1.0), || {
                format!("{inst:?} case {k}")
            });
        }
    }
    assert!(f64_err.passed(), "{}", f64_err.summary());
    assert!(f32_err.passed(), "{}", f32_err.summary());
    assert!(
        differs > 200,
        "the observers changed only {differs} of 250 commands"
    );
}

#[test]
fn the_unobserved_quadrotor_commands_are_the_commands_with_the_observers_off() {
    let mut rng = Rng::new(22);
    let mut err = MaxErr::new("unobserved = command at ξ = 0, K = 0", 1e-12);
    for inst in load_quadrotor::Instance::ALL {
        for k in 0..20 {
            let (r_l, omega_l) = rope(&mut rng);
            let axis = rng.unit_vec::<3>() * rng.uniform(0.0, 0.4);
            let rot = nalgebra::Rotation3::new(axis);
            let mut p = load_quadrotor::AnyParams {
                g: 9.81,
                m: 1.1,
                m_l: 0.3,
                rope_length: 1.2,
                k_r: 2.0,
                w_r: 1.5,
                k_w: 3.0,
                w_w: 0.8,
                k_b: 2.0,
                w_b: 1.0,
                k_yaw: 1.0,
                yaw: 0.3,
                k_omega: 25.0,
                w_omega: 0.5,
                j1: 0.0053,
                j2: 0.0049,
                j3: 0.0098,
                k_d: 0.0,
                d_max: 2.0,
                k_a: 0.0,
                a_max: 3.0,
                k1: 1.2,
                k2: 1.6,
                k: 0.9,
            };
            let mut s = load_quadrotor::State {
                p_l: vec3(&mut rng, 1.0),
                v_l: vec3(&mut rng, 1.0),
                r_l,
                omega_l,
                rot: core::array::from_fn(|i| rot.matrix()[(i / 3, i % 3)]),
                omega: vec3(&mut rng, 0.5),
                xi_d: [0.0; 3],
                xi_a: [0.0; 3],
                d: [0.0; 3],
                a: [0.0; 3],
            };
            let jet: [[f64; 3]; load_quadrotor::P_STAR_ORDER + 1] =
                core::array::from_fn(|_| vec3(&mut rng, 0.5));
            // The flight part's `eval` is the verification part's without the V̇ identities.
            assert_eq!(
                load_quadrotor::eval(inst, &p, &s, &jet),
                load_quadrotor::Outputs::from(&load_quadrotor::verification::eval(
                    inst, &p, &s, &jet
                ))
            );
            let rates = numbers(&load_quadrotor::eval_rates_command(inst, &p, &s, &jet));
            let torque = numbers(&load_quadrotor::eval_torque_command(inst, &p, &s, &jet));
            (p.k_d, p.k_a) = (rng.uniform(0.5, 3.0), rng.uniform(0.5, 3.0));
            (s.xi_d, s.xi_a) = (vec3(&mut rng, 0.5), vec3(&mut rng, 0.5));
            let at = || format!("{inst:?} case {k}");
            let r = numbers(&load_quadrotor::eval_rates_command_unobserved(
                inst, &p, &s, &jet,
            ));
            err.add(rel_err_slice(&r, &rates, 1.0), at);
            let t = numbers(&load_quadrotor::eval_torque_command_unobserved(
                inst, &p, &s, &jet,
            ));
            err.add(rel_err_slice(&t, &torque, 1.0), at);
        }
    }
    assert!(err.passed(), "{}", err.summary());
}

#[test]
fn the_unobserved_commands_cost_less() {
    use load::bounded_smooth as ls;
    use load_quadrotor::bounded_smooth as qs;
    for (twin, plain) in [
        (ls::COMMAND_UNOBSERVED_OPERATIONS, ls::COMMAND_OPERATIONS),
        (
            qs::RATES_COMMAND_UNOBSERVED_OPERATIONS,
            qs::RATES_COMMAND_OPERATIONS,
        ),
        (
            qs::TORQUE_COMMAND_UNOBSERVED_OPERATIONS,
            qs::TORQUE_COMMAND_OPERATIONS,
        ),
    ] {
        assert!(twin < plain, "{twin} ≥ {plain}");
    }
    // What the load command cost before the observers were added to the chain.
    let unobserved = ls::COMMAND_UNOBSERVED_OPERATIONS;
    assert!(unobserved <= 1046, "{unobserved} > 1046");
}
