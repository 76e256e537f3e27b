//! The rope estimator (`slung_runtime::estimator`): its generated models against finite
//! differences and against Newton's laws for the two bodies solved as a linear system; its
//! geometry (the tangent basis, the error map and its inverse); the covariance step against
//! the finite-difference transition of the nonlinear step; and the filter's guarantees under
//! hostile inputs (r_l unit, ω_l ⊥ r_l, P symmetric positive semi-definite, refusals that
//! change nothing), the slack rope and its re-tension, and tracking a swinging load.

use nalgebra::{Matrix3, Rotation3, SMatrix, SVector, Vector3};
use proptest::prelude::*;
use slung_generated::rope_estimator::{self as gen, default as model};
use slung_runtime::estimator::{
    self, index, sphere, Input, Params, RopeEstimator, Sensor, Sigmas, State, ERROR_DIM,
};
use slung_runtime::EstimatorError;

const G: f64 = 9.81;

fn params() -> Params {
    let mut p = Params::new(G, 0.75, 0.15, 1.0);
    p.position_delay = 0.01;
    p
}

fn model_params() -> model::Params<f64> {
    model::Params {
        g: G,
        m: 0.75,
        m_l: 0.15,
        rope_length: 1.0,
        delay: 0.01,
    }
}

/// A state of the generated model: every field a smooth function of `k` (r_l unit, ω_l ⊥ r_l).
fn model_state(k: f64) -> gen::State<f64> {
    let r = Vector3::new(0.3 * k.sin(), -0.2 + 0.1 * k.cos(), 1.0).normalize();
    let w = sphere::tangent_part(&Vector3::new(0.4, -0.7 * k, 0.2 + k), &r);
    let rot = Rotation3::from_euler_angles(0.1 * k, -0.2, 0.3 + k);
    let mut rot_rows = [0.0; 9];
    for i in 0..3 {
        for j in 0..3 {
            rot_rows[3 * i + j] = rot[(i, j)];
        }
    }
    gen::State {
        p: [0.1, 0.2 * k, -0.3],
        v: [0.5, -0.1, 0.2 * k],
        r_l: r.into(),
        omega_l: w.into(),
        accel_bias: [0.02, -0.01, 0.03 * k],
        thrust_scale: 1.0 + 0.05 * k,
        d: [0.1 * k, -0.2, 0.05],
        thrust: 8.5 + k,
        rot: rot_rows,
        vehicle_accel: [0.0, 0.1 * k, -0.05],
    }
}

/// The Jacobians a model returns, by name, with the value outputs they differentiate and the
/// state component each differentiates by.
type Field = fn(&gen::State<f64>) -> Vec<f64>;

fn process(x: &gen::State<f64>) -> model::ProcessModel<f64> {
    model::eval_process_model(&model_params(), x)
}

fn acc(x: &gen::State<f64>) -> model::AccelerometerModel<f64> {
    model::eval_accelerometer_model(&model_params(), x)
}

fn pos(x: &gen::State<f64>) -> model::PositionModel<f64> {
    model::eval_position_model(&model_params(), x)
}

fn hook(x: &gen::State<f64>) -> model::HookModel<f64> {
    model::eval_hook_model(&model_params(), x)
}

fn load(x: &gen::State<f64>) -> model::LoadModel<f64> {
    model::eval_load_model(&model_params(), x)
}

fn slack(x: &gen::State<f64>) -> model::SlackModel<f64> {
    model::eval_slack_model(&model_params(), x)
}

fn set(x: &mut gen::State<f64>, by: &str, i: usize, h: f64) {
    match by {
        "r_l" => x.r_l[i] += h,
        "omega_l" => x.omega_l[i] += h,
        "v" => x.v[i] += h,
        "d" => x.d[i] += h,
        "vehicle_accel" => x.vehicle_accel[i] += h,
        "thrust_scale" => x.thrust_scale += h,
        _ => unreachable!("{by}"),
    }
}

/// Central differences of `value` by `by` against `jacobian` (row-major, rows = value's
/// components, columns = by's).
fn check(name: &str, value: Field, jacobian: Field, by: &str) {
    for k in [0.0, 0.7, -1.3] {
        let x = model_state(k);
        let jac = jacobian(&x);
        let cols = if by == "thrust_scale" { 1 } else { 3 };
        let rows = value(&x).len();
        assert_eq!(jac.len(), rows * cols, "{name}");
        let h = 1e-6;
        for j in 0..cols {
            let (mut xp, mut xm) = (x, x);
            set(&mut xp, by, j, h);
            set(&mut xm, by, j, -h);
            let (vp, vm) = (value(&xp), value(&xm));
            for i in 0..rows {
                let fd = (vp[i] - vm[i]) / (2.0 * h);
                let got = jac[i * cols + j];
                assert!(
                    (got - fd).abs() < 1e-6 * (1.0 + fd.abs()),
                    "{name}[{i}][{j}] at k = {k}: {got} vs finite differences {fd}"
                );
            }
        }
    }
}

#[test]
fn every_generated_jacobian_equals_central_differences() {
    let v_dot: Field = |x| process(x).v_dot.to_vec();
    let r_dot: Field = |x| process(x).r_l_dot.to_vec();
    let w_dot: Field = |x| process(x).omega_l_dot.to_vec();
    check(
        "v_dot_wrt_r_l",
        v_dot,
        |x| process(x).v_dot_wrt_r_l.to_vec(),
        "r_l",
    );
    check(
        "v_dot_wrt_omega_l",
        v_dot,
        |x| process(x).v_dot_wrt_omega_l.to_vec(),
        "omega_l",
    );
    check(
        "v_dot_wrt_thrust_scale",
        v_dot,
        |x| process(x).v_dot_wrt_thrust_scale.to_vec(),
        "thrust_scale",
    );
    check(
        "v_dot_wrt_d",
        v_dot,
        |x| process(x).v_dot_wrt_d.to_vec(),
        "d",
    );
    check(
        "v_dot_wrt_vehicle_accel",
        v_dot,
        |x| process(x).v_dot_wrt_vehicle_accel.to_vec(),
        "vehicle_accel",
    );
    check(
        "r_l_dot_wrt_r_l",
        r_dot,
        |x| process(x).r_l_dot_wrt_r_l.to_vec(),
        "r_l",
    );
    check(
        "r_l_dot_wrt_omega_l",
        r_dot,
        |x| process(x).r_l_dot_wrt_omega_l.to_vec(),
        "omega_l",
    );
    check(
        "omega_l_dot_wrt_r_l",
        w_dot,
        |x| process(x).omega_l_dot_wrt_r_l.to_vec(),
        "r_l",
    );
    check(
        "omega_l_dot_wrt_thrust_scale",
        w_dot,
        |x| process(x).omega_l_dot_wrt_thrust_scale.to_vec(),
        "thrust_scale",
    );
    check(
        "omega_l_dot_wrt_d",
        w_dot,
        |x| process(x).omega_l_dot_wrt_d.to_vec(),
        "d",
    );
    check(
        "omega_l_dot_wrt_vehicle_accel",
        w_dot,
        |x| process(x).omega_l_dot_wrt_vehicle_accel.to_vec(),
        "vehicle_accel",
    );

    let sf: Field = |x| acc(x).specific_force.to_vec();
    check(
        "specific_force_wrt_r_l",
        sf,
        |x| acc(x).specific_force_wrt_r_l.to_vec(),
        "r_l",
    );
    check(
        "specific_force_wrt_omega_l",
        sf,
        |x| acc(x).specific_force_wrt_omega_l.to_vec(),
        "omega_l",
    );
    check(
        "specific_force_wrt_thrust_scale",
        sf,
        |x| acc(x).specific_force_wrt_thrust_scale.to_vec(),
        "thrust_scale",
    );
    check(
        "specific_force_wrt_d",
        sf,
        |x| acc(x).specific_force_wrt_d.to_vec(),
        "d",
    );

    let fix: Field = |x| pos(x).position_fix.to_vec();
    check(
        "position_fix_wrt_v",
        fix,
        |x| pos(x).position_fix_wrt_v.to_vec(),
        "v",
    );
    check(
        "position_fix_wrt_r_l",
        fix,
        |x| pos(x).position_fix_wrt_r_l.to_vec(),
        "r_l",
    );
    check(
        "position_fix_wrt_omega_l",
        fix,
        |x| pos(x).position_fix_wrt_omega_l.to_vec(),
        "omega_l",
    );
    check(
        "position_fix_wrt_thrust_scale",
        fix,
        |x| pos(x).position_fix_wrt_thrust_scale.to_vec(),
        "thrust_scale",
    );
    check(
        "position_fix_wrt_d",
        fix,
        |x| pos(x).position_fix_wrt_d.to_vec(),
        "d",
    );

    let dir: Field = |x| hook(x).rope_dir_body.to_vec();
    check(
        "rope_dir_body_wrt_r_l",
        dir,
        |x| hook(x).rope_dir_body_wrt_r_l.to_vec(),
        "r_l",
    );
    let lp: Field = |x| load(x).load_position.to_vec();
    let lv: Field = |x| load(x).load_velocity.to_vec();
    check(
        "load_position_wrt_r_l",
        lp,
        |x| load(x).load_position_wrt_r_l.to_vec(),
        "r_l",
    );
    check(
        "load_velocity_wrt_r_l",
        lv,
        |x| load(x).load_velocity_wrt_r_l.to_vec(),
        "r_l",
    );
    check(
        "load_velocity_wrt_omega_l",
        lv,
        |x| load(x).load_velocity_wrt_omega_l.to_vec(),
        "omega_l",
    );

    let vs: Field = |x| slack(x).v_dot_slack.to_vec();
    let ss: Field = |x| slack(x).specific_force_slack.to_vec();
    let ps: Field = |x| slack(x).position_fix_slack.to_vec();
    check(
        "v_dot_slack_wrt_thrust_scale",
        vs,
        |x| slack(x).v_dot_slack_wrt_thrust_scale.to_vec(),
        "thrust_scale",
    );
    check(
        "specific_force_slack_wrt_thrust_scale",
        ss,
        |x| slack(x).specific_force_slack_wrt_thrust_scale.to_vec(),
        "thrust_scale",
    );
    check(
        "position_fix_slack_wrt_thrust_scale",
        ps,
        |x| slack(x).position_fix_slack_wrt_thrust_scale.to_vec(),
        "thrust_scale",
    );
}

/// Newton's laws for the two bodies with the rope's constraint, solved as one linear system in
/// (v̇, v̇_l, T): m v̇ + T r = F, m_l v̇_l − T r = m_l (d − g e₃), rᵀ(v̇ − v̇_l) = −L‖ṙ‖².
fn newton(x: &gen::State<f64>) -> (Vector3<f64>, Vector3<f64>, f64) {
    let (m, m_l, l) = (0.75, 0.15, 1.0);
    let r = Vector3::from(x.r_l);
    let w = Vector3::from(x.omega_l);
    let rot = Matrix3::from_row_slice(&x.rot);
    let force = rot.column(2) * (x.thrust_scale * x.thrust) + Vector3::from(x.vehicle_accel) * m
        - Vector3::new(0.0, 0.0, m * G);
    let d = Vector3::from(x.d);
    let mut a = SMatrix::<f64, 7, 7>::zeros();
    let mut b = SVector::<f64, 7>::zeros();
    for i in 0..3 {
        a[(i, i)] = m;
        a[(i, 6)] = r[i];
        b[i] = force[i];
        a[(3 + i, 3 + i)] = m_l;
        a[(3 + i, 6)] = -r[i];
        b[3 + i] = m_l * (d[i] - if i == 2 { G } else { 0.0 });
        a[(6, i)] = r[i];
        a[(6, 3 + i)] = -r[i];
    }
    b[6] = -l * w.cross(&r).norm_squared();
    let s = a.lu().solve(&b).expect("a regular system");
    let v_dot = Vector3::new(s[0], s[1], s[2]);
    let v_dot_l = Vector3::new(s[3], s[4], s[5]);
    (v_dot, v_dot_l, s[6])
}

#[test]
fn the_process_model_is_newtons_laws_for_the_two_bodies() {
    for k in [0.0, 0.4, -0.9, 2.1] {
        let x = model_state(k);
        let o = process(&x);
        let (v_dot, v_dot_l, tension) = newton(&x);
        let r = Vector3::from(x.r_l);
        // ω̇_l = r_l × r̈_l, r̈_l = (v̇ − v̇_l)/L.
        let omega_dot = r.cross(&(v_dot - v_dot_l));
        assert!(
            (o.tension - tension).abs() < 1e-12 * tension.abs().max(1.0),
            "T at {k}"
        );
        for i in 0..3 {
            assert!((o.v_dot[i] - v_dot[i]).abs() < 1e-12 * 10.0, "v̇ at {k}");
            assert!((o.omega_l_dot[i] - omega_dot[i]).abs() < 1e-11, "ω̇ at {k}");
        }
        // The accelerometer: Rᵀ(v̇ + g e₃) + b_a.
        let rot = Matrix3::from_row_slice(&x.rot);
        let sf =
            rot.transpose() * (v_dot + Vector3::new(0.0, 0.0, G)) + Vector3::from(x.accel_bias);
        let a = acc(&x);
        assert!(
            (Vector3::from(a.specific_force) - sf).amax() < 1e-11,
            "a_m at {k}"
        );
    }
}

#[test]
fn the_f32_models_follow_the_f64_ones() {
    let x = model_state(0.6);
    let p32 = model::Params {
        g: G as f32,
        m: 0.75,
        m_l: 0.15,
        rope_length: 1.0,
        delay: 0.01,
    };
    let x32 = gen::State {
        p: x.p.map(|a| a as f32),
        v: x.v.map(|a| a as f32),
        r_l: x.r_l.map(|a| a as f32),
        omega_l: x.omega_l.map(|a| a as f32),
        accel_bias: x.accel_bias.map(|a| a as f32),
        thrust_scale: x.thrust_scale as f32,
        d: x.d.map(|a| a as f32),
        thrust: x.thrust as f32,
        rot: x.rot.map(|a| a as f32),
        vehicle_accel: x.vehicle_accel.map(|a| a as f32),
    };
    let (a, b) = (process(&x), model::eval_process_model_f32(&p32, &x32));
    for (u, v) in a.v_dot_wrt_r_l.iter().zip(&b.v_dot_wrt_r_l) {
        assert!(
            (u - f64::from(*v)).abs() < 1e-4 * (1.0 + u.abs()),
            "{u} {v}"
        );
    }
    let (a, b) = (acc(&x), model::eval_accelerometer_model_f32(&p32, &x32));
    for (u, v) in a
        .specific_force_wrt_r_l
        .iter()
        .zip(&b.specific_force_wrt_r_l)
    {
        assert!(
            (u - f64::from(*v)).abs() < 1e-4 * (1.0 + u.abs()),
            "{u} {v}"
        );
    }
}

proptest! {
    #[test]
    fn the_tangent_basis_is_orthonormal_and_right_handed(
        x in -1.0f64..1.0, y in -1.0f64..1.0, z in -1.0f64..1.0,
    ) {
        let v = Vector3::new(x, y, z);
        prop_assume!(v.norm() > 1e-3);
        let r = v.normalize();
        let b = sphere::tangent_basis(&r);
        let (b1, b2) = (b.column(0).into_owned(), b.column(1).into_owned());
        prop_assert!((b1.norm() - 1.0).abs() < 1e-12 && (b2.norm() - 1.0).abs() < 1e-12);
        prop_assert!(b1.dot(&b2).abs() < 1e-12 && b1.dot(&r).abs() < 1e-12 && b2.dot(&r).abs() < 1e-12);
        prop_assert!((b1.cross(&b2) - r).amax() < 1e-12);
        let phi = b * nalgebra::Vector2::new(0.3 * x, -0.2 * y);
        let turned = sphere::rotate(&r, &phi);
        prop_assert!((turned.norm() - 1.0).abs() < 1e-15);
        prop_assert!((sphere::rotation_between(&r, &turned) - phi).amax() < 1e-12);
    }
}

fn hover_input() -> Input {
    Input::new((0.75 + 0.15) * G, Matrix3::identity())
}

fn sigmas() -> Sigmas {
    Sigmas {
        p: 0.01,
        v: 0.05,
        rope_angle: 0.05,
        rope_rate: 0.1,
        accel_bias: 0.05,
        thrust_scale: 0.03,
        d: 0.2,
        d_vertical: 0.0,
        vehicle_accel: 0.0,
    }
}

fn filter_at(state: State) -> RopeEstimator {
    RopeEstimator::new(params(), state, RopeEstimator::diagonal(&sigmas())).unwrap()
}

fn swinging() -> State {
    let mut x = State::hanging(Vector3::new(0.2, -0.1, 1.5));
    x.r_l = Vector3::new(0.3, 0.1, 1.0).normalize();
    x.omega_l = sphere::tangent_part(&Vector3::new(0.2, -0.5, 0.1), &x.r_l);
    x.v = Vector3::new(0.3, 0.0, -0.1);
    x.accel_bias = Vector3::new(0.01, -0.02, 0.03);
    x.thrust_scale = 1.03;
    x.d = Vector3::new(0.1, 0.0, -0.05);
    x
}

/// With no process noise and P₀ = ε²I, the predicted P is ε²ΦΦᵀ: compare Φ's with the
/// transition of the nonlinear step by finite differences in the filter's own coordinates.
#[test]
fn the_covariance_step_is_the_transition_of_the_nonlinear_step() {
    let mut p = params();
    let n = &mut p.noise;
    n.vehicle_accel = 0.0;
    n.load_accel = 0.0;
    n.accel_bias_walk = 0.0;
    n.thrust_scale_walk = 0.0;
    n.disturbance_walk = 0.0;
    let x0 = swinging();
    let input = Input::new(9.3, *Rotation3::from_euler_angles(0.05, -0.1, 0.4).matrix());
    let dt = 0.004;
    let eps = 1e-3;
    let mut f = RopeEstimator::new(p, x0, SMatrix::identity() * (eps * eps)).unwrap();
    let base = f.clone();
    f.predict(&input, dt).unwrap();
    let mut phi_fd = SMatrix::<f64, ERROR_DIM, ERROR_DIM>::zeros();
    let h = 1e-6;
    for j in 0..ERROR_DIM {
        let mut delta = SVector::<f64, ERROR_DIM>::zeros();
        delta[j] = h;
        let mut plus = RopeEstimator::new(p, base.retract(&delta), SMatrix::identity()).unwrap();
        delta[j] = -h;
        let mut minus = RopeEstimator::new(p, base.retract(&delta), SMatrix::identity()).unwrap();
        plus.predict(&input, dt).unwrap();
        minus.predict(&input, dt).unwrap();
        let column = (f.error_to(plus.state()) - f.error_to(minus.state())) / (2.0 * h);
        phi_fd.set_column(j, &column);
    }
    let expected = phi_fd * phi_fd.transpose() * (eps * eps);
    let got = f.covariance();
    let worst = (got - expected).amax() / (eps * eps);
    // Second order in dt: what is left is ~(‖F‖ dt)³/6 (the first-order step was 1.9e-4 off).
    assert!(
        worst < 1e-5,
        "P vs ε²ΦΦᵀ by finite differences: worst {worst:e}"
    );
}

/// The invariants after any call, and a refused call leaves the filter as it was.
fn assert_invariants(f: &RopeEstimator) {
    let x = f.state();
    assert!(
        (x.r_l.norm() - 1.0).abs() < 1e-12,
        "‖r_l‖ = {}",
        x.r_l.norm()
    );
    assert!(
        x.omega_l.dot(&x.r_l).abs() < 1e-12 * x.omega_l.norm().max(1.0),
        "ω_l·r_l = {:e}",
        x.omega_l.dot(&x.r_l)
    );
    let p = f.covariance();
    assert_eq!(*p, p.transpose(), "P is not symmetric");
    let smallest = p.symmetric_eigenvalues().min();
    assert!(
        smallest >= -1e-12 * p.amax(),
        "P has eigenvalue {smallest:e}"
    );
}

#[derive(Clone, Debug)]
enum Step {
    Predict { thrust: f64, tilt: f64, dt: f64 },
    Accel { a: [f64; 3] },
    Position { p: [f64; 3] },
    Hook { about_x: f64, about_y: f64 },
    Load { p: [f64; 3] },
}

fn hostile() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -20.0f64..20.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(1e300),
        1 => Just(-1e-300),
    ]
}

fn step() -> impl Strategy<Value = Step> {
    prop_oneof![
        (
            0.0f64..30.0,
            -1.0f64..1.0,
            prop_oneof![
                Just(0.002),
                Just(0.004),
                Just(-1.0),
                Just(f64::NAN),
                Just(0.5)
            ]
        )
            .prop_map(|(thrust, tilt, dt)| Step::Predict { thrust, tilt, dt }),
        [hostile(), hostile(), hostile()].prop_map(|a| Step::Accel { a }),
        [hostile(), hostile(), hostile()].prop_map(|p| Step::Position { p }),
        (-1.5f64..1.5, -1.5f64..1.5).prop_map(|(about_x, about_y)| Step::Hook { about_x, about_y }),
        [hostile(), hostile(), hostile()].prop_map(|p| Step::Load { p }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]
    #[test]
    fn hostile_sequences_keep_the_invariants(steps in prop::collection::vec(step(), 1..60)) {
        let mut f = filter_at(swinging());
        for s in steps {
            let before = f.clone();
            let input = |thrust: f64, tilt: f64| {
                Input::new(thrust, *Rotation3::from_euler_angles(tilt, 0.5 * tilt, 0.0).matrix())
            };
            let result = match s {
                Step::Predict { thrust, tilt, dt } => f.predict(&input(thrust, tilt), dt).map(|_| ()),
                Step::Accel { a } => f.update_accelerometer(&hover_input(), &Vector3::from(a)).map(|_| ()),
                Step::Position { p } => f.update_position(&hover_input(), &Vector3::from(p)).map(|_| ()),
                Step::Hook { about_x, about_y } => f
                    .update_hook(&hover_input(), &estimator::hook_direction(about_x, about_y))
                    .map(|_| ()),
                Step::Load { p } => f.update_load_position(&Vector3::from(p)).map(|_| ()),
            };
            if result.is_err() {
                prop_assert_eq!(&f, &before, "a refused call changed the filter: {:?}", result);
            }
            assert_invariants(&f);
        }
    }
}

#[test]
fn non_finite_and_inconsistent_measurements_are_refused_and_change_nothing() {
    let mut f = filter_at(swinging());
    let before = f.clone();
    let e = f
        .update_position(&hover_input(), &Vector3::new(0.0, f64::NAN, 0.0))
        .unwrap_err();
    assert!(matches!(e, EstimatorError::Input(_)), "{e}");
    let e = f
        .update_position(&hover_input(), &Vector3::new(100.0, 0.0, 0.0))
        .unwrap_err();
    assert!(
        matches!(e, EstimatorError::Rejected { sensor: Sensor::Position, nis, .. } if nis > 1e4),
        "{e}"
    );
    let not_a_rotation = Input::new(9.0, Matrix3::identity() * 2.0);
    assert!(f.predict(&not_a_rotation, 0.004).is_err());
    assert!(matches!(
        f.predict(&hover_input(), 0.0),
        Err(EstimatorError::Step { .. })
    ));
    assert_eq!(f, before);
    // And a good measurement is taken.
    let fix = f.state().p - f.state().v * 0.01;
    let i = f.update_position(&hover_input(), &fix).unwrap();
    assert!(i.nis < 1.0, "{}", i.nis);
}

/// The truth for the filter's tests: the two bodies integrated with Newton's laws (the linear
/// system above) at a fine step, the accelerometer their specific force plus noise.
struct Truth {
    x: gen::State<f64>,
}

impl Truth {
    /// `dt` in ten semi-implicit Euler steps, with white accelerations of intensity q on the
    /// vehicle (σ √(q/h) per step of h) and on the load.
    fn step(&mut self, dt: f64, noise: &mut Noise, q_vehicle: f64, q_load: f64) {
        let n = 10;
        let h = dt / f64::from(n);
        for _ in 0..n {
            self.x.vehicle_accel = noise.vector((q_vehicle / h).sqrt()).into();
            self.x.d = noise.vector((q_load / h).sqrt()).into();
            let (v_dot, v_dot_l, _) = newton(&self.x);
            let r = Vector3::from(self.x.r_l);
            let w = Vector3::from(self.x.omega_l);
            let w_dot = r.cross(&(v_dot - v_dot_l));
            // r kept unit and ω ⊥ r.
            let v = Vector3::from(self.x.v) + v_dot * h;
            let p = Vector3::from(self.x.p) + v * h;
            let w = sphere::tangent_part(&(w + w_dot * h), &r);
            let r = sphere::rotate(&r, &(w * h));
            let w = sphere::tangent_part(&w, &r);
            self.x.v = v.into();
            self.x.p = p.into();
            self.x.r_l = r.into();
            self.x.omega_l = w.into();
        }
        self.x.vehicle_accel = [0.0; 3];
        self.x.d = [0.0; 3];
    }

    fn specific_force(&self) -> Vector3<f64> {
        let (v_dot, _, _) = newton(&self.x);
        let rot = Matrix3::from_row_slice(&self.x.rot);
        rot.transpose() * (v_dot + Vector3::new(0.0, 0.0, G)) + Vector3::from(self.x.accel_bias)
    }

    fn state(&self) -> State {
        State {
            p: self.x.p.into(),
            v: self.x.v.into(),
            r_l: self.x.r_l.into(),
            omega_l: self.x.omega_l.into(),
            accel_bias: self.x.accel_bias.into(),
            thrust_scale: self.x.thrust_scale,
            d: self.x.d.into(),
            vehicle_accel: Vector3::zeros(),
        }
    }
}

/// A seeded normal sample (Box–Muller on a xorshift).
struct Noise(u64);

impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }

    fn vector(&mut self, sigma: f64) -> Vector3<f64> {
        Vector3::new(self.normal(), self.normal(), self.normal()) * sigma
    }
}

/// What a run of [`swinging`] measured over its second half.
struct Tracked {
    rms_deg: f64,
    worst_deg: f64,
    nees: f64,
    load_error_m: f64,
}

/// A swinging load below a hovering vehicle, both pushed by white accelerations, watched
/// through the accelerometer at 500 Hz and a mocap fix at 100 Hz (no delay), and, if asked, a
/// hook encoder (σ 0.01 rad) and a load position fix (σ 1 mm), each at 100 Hz; the filter
/// starts wrong (r_l 6° off, ω_l and b_a zero). 10 s at 2 ms.
fn swinging_run(hook: bool, load_fix: bool) -> Tracked {
    let mut p = params();
    p.position_delay = 0.0;
    // The truth's unmodelled accelerations, which the filter is told (d is white here, so
    // its random walk is small).
    let (q_vehicle, q_load) = (0.05f64.powi(2), 0.05f64.powi(2));
    p.noise.vehicle_accel = q_vehicle.sqrt();
    p.noise.load_accel = q_load.sqrt();
    p.noise.accel_bias_walk = 1e-4;
    p.noise.thrust_scale_walk = 1e-4;
    p.noise.disturbance_walk = 1e-3;
    let mut truth = Truth {
        x: model_state(0.0),
    };
    truth.x.p = [0.0, 0.0, 2.0];
    truth.x.v = [0.0; 3];
    let r0 = Vector3::new(0.25, -0.1, 1.0).normalize();
    truth.x.r_l = r0.into();
    truth.x.omega_l = sphere::tangent_part(&Vector3::new(0.3, 0.4, 0.0), &r0).into();
    truth.x.accel_bias = [0.02, -0.01, 0.03];
    truth.x.thrust_scale = 1.0;
    truth.x.d = [0.0; 3];
    truth.x.thrust = (0.75 + 0.15) * G;
    truth.x.rot = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    truth.x.vehicle_accel = [0.0; 3];
    let mut start = truth.state();
    start.r_l = Vector3::new(0.3, 0.0, 1.0).normalize();
    start.omega_l = Vector3::zeros();
    start.accel_bias = Vector3::zeros();
    let s = Sigmas {
        rope_angle: 0.15,
        rope_rate: 0.5,
        d: 0.05,
        ..sigmas()
    };
    let mut f = RopeEstimator::new(p, start, RopeEstimator::diagonal(&s)).unwrap();
    let input = Input::new(truth.x.thrust, Matrix3::identity());
    let mut noise = Noise(0x5eed);
    let dt = 0.002;
    let (mut worst, mut square_sum, mut nees_sum, mut n) = (0.0f64, 0.0, 0.0, 0);
    for k in 0..5000 {
        truth.step(dt, &mut noise, q_vehicle, q_load);
        f.predict(&input, dt).unwrap();
        let a_m = truth.specific_force() + noise.vector(p.noise.accel);
        f.update_accelerometer(&input, &a_m).unwrap();
        if k % 5 == 0 {
            let fix = Vector3::from(truth.x.p) + noise.vector(p.noise.position);
            f.update_position(&input, &fix).unwrap();
            let r = Vector3::from(truth.x.r_l);
            if hook {
                // The direction turned by σ per axis in its tangent plane.
                let turn = sphere::tangent_basis(&r)
                    * nalgebra::Vector2::new(noise.normal(), noise.normal())
                    * p.noise.hook;
                f.update_hook(&input, &sphere::rotate(&r, &turn)).unwrap();
            }
            if load_fix {
                let at = Vector3::from(truth.x.p) - r + noise.vector(p.noise.load_position);
                f.update_load_position(&at).unwrap();
            }
        }
        assert_invariants(&f);
        let angle = sphere::rotation_between(&f.state().r_l, &truth.state().r_l).norm();
        if k > 2500 {
            worst = worst.max(angle.to_degrees());
            square_sum += angle.to_degrees().powi(2);
            // d's vertical component is held (zero variance): the NEES of the other 14.
            nees_sum += f.nees_of::<14>(&truth.state(), 0).unwrap();
            n += 1;
        }
    }
    assert!(!f.is_slack());
    let truth_load = Vector3::from(truth.x.p) - Vector3::from(truth.x.r_l);
    Tracked {
        rms_deg: (square_sum / f64::from(n)).sqrt(),
        worst_deg: worst,
        nees: nees_sum / f64::from(n),
        load_error_m: (f.load().p_l - truth_load).norm(),
    }
}

/// From the vehicle alone the filter finds the rope and follows it near the limit the noise
/// sets, and its covariance is honest (the NEES averaged over the run near the dimension).
#[test]
fn the_filter_follows_a_swinging_load_from_the_vehicle_alone() {
    let t = swinging_run(false, false);
    println!(
        "rope angle error over 5–10 s: RMS {:.3}°, worst {:.3}°; mean NEES {:.1} (14)",
        t.rms_deg, t.worst_deg, t.nees
    );
    // The limit: per axis, θ̈ = w (intensity q/L² from the load's noise) seen through the
    // accelerometer with angle noise m σ_a /(T √500 Hz) ≈ 1.1e-3 rad/√Hz (T = m_l g): the
    // steady-state Kalman variance √2 q_θ^¼ r^¾ gives σ ≈ 0.20° per axis, 0.28° in all, from
    // the load's noise alone (measured 0.32° with the vehicle's too).
    assert!(
        t.rms_deg < 0.4 && t.worst_deg < 1.0,
        "rope angle error RMS {}°, worst {}°",
        t.rms_deg,
        t.worst_deg
    );
    // One run, time-correlated errors: a band around the 14 dimensions (s stays near its
    // prior, so below; the 50-run test of the consistency is the simulator's).
    assert!((6.0..25.0).contains(&t.nees), "mean NEES {} for 14", t.nees);
    assert!(t.load_error_m < 0.01, "{}", t.load_error_m);
}

/// A load-side sensor through the same filter: a hook encoder (σ 0.01 rad at 100 Hz) or a load
/// position fix (σ 1 mm) sees the rope directly and beats the accelerometer's inference, with
/// the covariance still honest.
#[test]
fn a_hook_encoder_or_a_load_fix_sharpens_the_rope() {
    let alone = swinging_run(false, false);
    for (what, t) in [
        ("hook encoder", swinging_run(true, false)),
        ("load position fix", swinging_run(false, true)),
    ] {
        println!(
            "{what}: rope angle RMS {:.3}° (vehicle alone {:.3}°), NEES {:.1}",
            t.rms_deg, alone.rms_deg, t.nees
        );
        assert!(
            t.rms_deg < 0.7 * alone.rms_deg,
            "{what}: {}° against {}° alone",
            t.rms_deg,
            alone.rms_deg
        );
        assert!((6.0..25.0).contains(&t.nees), "{what}: NEES {}", t.nees);
    }
}

/// A rope gone slack (the accelerometer reads the thrust alone): the filter says slack, stops
/// pretending to know r_l (its covariance grows), and at re-tension takes r_l from the pull.
#[test]
fn a_slack_rope_is_reported_and_recovered() {
    let mut f = filter_at(State::hanging(Vector3::zeros()));
    let input = hover_input();
    let free = Vector3::new(0.0, 0.0, input.thrust / 0.75); // no rope pull
    let samples = f.params().mode_samples;
    for _ in 1..samples {
        f.update_accelerometer(&input, &free).unwrap();
        assert!(!f.is_slack(), "slack before {samples} samples in a row");
    }
    f.update_accelerometer(&input, &free).unwrap();
    assert!(f.is_slack() && f.load().slack && f.load().tension == 0.0);
    let angle_var = |f: &RopeEstimator| f.covariance()[(index::ROPE, index::ROPE)];
    let before = angle_var(&f);
    for _ in 0..250 {
        f.predict(&input, 0.004).unwrap();
        f.update_accelerometer(&input, &free).unwrap();
        assert_invariants(&f);
    }
    assert!(
        angle_var(&f) > 4.0 * before,
        "{} vs {before}",
        angle_var(&f)
    );
    // Re-tension with the rope 20° off the vertical, at rest: the pull gives the direction.
    let r = Vector3::new(20f64.to_radians().sin(), 0.0, 20f64.to_radians().cos());
    let mut x = model_state(0.0);
    (x.r_l, x.omega_l, x.accel_bias, x.thrust_scale, x.d) =
        (r.into(), [0.0; 3], [0.0; 3], 1.0, [0.0; 3]);
    (x.thrust, x.rot, x.vehicle_accel) = (
        input.thrust,
        [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        [0.0; 3],
    );
    let a_m = Vector3::from(acc(&x).specific_force);
    for _ in 1..samples {
        f.update_accelerometer(&input, &a_m).unwrap();
        assert!(f.is_slack());
    }
    f.update_accelerometer(&input, &a_m).unwrap();
    assert!(!f.is_slack());
    let off = sphere::rotation_between(&f.state().r_l, &r)
        .norm()
        .to_degrees();
    assert!(off < 1.0, "r_l {off}° off after re-tension");
    assert_invariants(&f);
}

/// A client that keeps the filter's memory (state, covariance, mode) and rebuilds the filter
/// each period gets the filter it would have had: here across the slack transition, where
/// the mode and the streak matter.
#[test]
fn a_filter_rebuilt_from_its_state_covariance_and_mode_runs_the_same() {
    let input = hover_input();
    let free = Vector3::new(0.0, 0.0, input.thrust / 0.75);
    let mut kept = filter_at(State::hanging(Vector3::zeros()));
    let mut rebuilt = kept.clone();
    for k in 0..12 {
        let z = if k < 3 {
            Vector3::new(0.0, 0.0, 9.81)
        } else {
            free
        };
        kept.predict(&input, 0.004).unwrap();
        kept.update_accelerometer(&input, &z).unwrap();
        let mut f = RopeEstimator::new(params(), *rebuilt.state(), *rebuilt.covariance())
            .unwrap()
            .with_mode(rebuilt.mode())
            .unwrap();
        f.predict(&input, 0.004).unwrap();
        f.update_accelerometer(&input, &z).unwrap();
        rebuilt = f;
        assert_eq!(kept.mode(), rebuilt.mode(), "sample {k}");
        assert_eq!(kept.state(), rebuilt.state(), "sample {k}");
    }
    assert!(kept.is_slack() && rebuilt.is_slack());
    // A mode the filter could not have reached is refused.
    let mut bad = kept.mode();
    bad.streak = kept.params().mode_samples;
    assert!(kept.clone().with_mode(bad).is_err());
    bad = kept.mode();
    bad.tension = f64::NAN;
    assert!(kept.clone().with_mode(bad).is_err());
}

/// The covariance check's threshold: an eigenvalue of −1e-14 of the largest entry is rounding
/// (accepted), one of −1e-10 is a covariance that is not one (refused, naming it).
#[test]
fn a_covariance_is_refused_below_its_rounding_threshold_only() {
    let with_eigenvalue = |lambda: f64| {
        let mut p = RopeEstimator::diagonal(&sigmas());
        let scale = p.amax();
        // A rotated pair of components (5, 6) with eigenvalues scale and λ·scale.
        let (c, s) = (0.6f64, 0.8f64);
        let (a, b) = (scale, lambda * scale);
        p[(5, 5)] = c * c * a + s * s * b;
        p[(6, 6)] = s * s * a + c * c * b;
        p[(5, 6)] = c * s * (a - b);
        p[(6, 5)] = p[(5, 6)];
        RopeEstimator::new(params(), State::hanging(Vector3::zeros()), p)
    };
    assert!(with_eigenvalue(-1e-14).is_ok());
    assert!(with_eigenvalue(0.0).is_ok());
    match with_eigenvalue(-1e-10) {
        Err(EstimatorError::Covariance {
            smallest_eigenvalue,
            ..
        }) => assert!(
            (smallest_eigenvalue + 1e-10).abs() < 1e-12,
            "{smallest_eigenvalue}"
        ),
        other => panic!("{other:?}"),
    }
}
