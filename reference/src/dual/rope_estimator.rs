//! The rope estimator's models (derivations/rope_estimator.rs) with their Jacobians by
//! automatic differentiation: the physics written once, generic over the scalar, and each
//! Jacobian's columns from forward passes at `Dual64`, one pass per input direction, every
//! output of a model read from the same pass (as a user without a generator would write it).
//! [`DualModels`] fills the generated structs, so the runtime's filter runs on it unchanged
//! (`RopeEstimator::<DualModels>`): the benchmark times the two filters, and
//! `reference/tests/` tests every field equal to the generated one.

use super::Scalar;
use nalgebra::{Matrix3, Vector3};
use num_dual::Dual64;
use slung_generated::rope_estimator::{self as gen, default as model};
use slung_runtime::estimator::Models;

/// The model's state and input at scalar D.
struct Point<D: Scalar> {
    p: Vector3<D>,
    v: Vector3<D>,
    r_l: Vector3<D>,
    omega_l: Vector3<D>,
    accel_bias: Vector3<D>,
    thrust_scale: D,
    d: Vector3<D>,
    vehicle_accel: Vector3<D>,
    thrust: D,
    rot: Matrix3<D>,
}

/// The inputs a Jacobian is taken by.
#[derive(Clone, Copy)]
enum By {
    V,
    RopeDir,
    RopeRate,
    Scale,
    Disturbance,
    VehicleAccel,
}

impl By {
    fn len(self) -> usize {
        match self {
            By::Scale => 1,
            _ => 3,
        }
    }
}

fn vec3<D: Scalar>(a: [f64; 3]) -> Vector3<D> {
    Vector3::new(D::from(a[0]), D::from(a[1]), D::from(a[2]))
}

/// The point at x, with the i-th component of `by` seeded (ε = 1), or none.
fn point(x: &gen::State<f64>, seed: Option<(By, usize)>) -> Point<Dual64> {
    let mut q = Point {
        p: vec3(x.p),
        v: vec3(x.v),
        r_l: vec3(x.r_l),
        omega_l: vec3(x.omega_l),
        accel_bias: vec3(x.accel_bias),
        thrust_scale: Dual64::from(x.thrust_scale),
        d: vec3(x.d),
        vehicle_accel: vec3(x.vehicle_accel),
        thrust: Dual64::from(x.thrust),
        rot: Matrix3::from_fn(|i, j| Dual64::from(x.rot[3 * i + j])),
    };
    if let Some((by, i)) = seed {
        let slot = match by {
            By::V => &mut q.v[i],
            By::RopeDir => &mut q.r_l[i],
            By::RopeRate => &mut q.omega_l[i],
            By::Scale => &mut q.thrust_scale,
            By::Disturbance => &mut q.d[i],
            By::VehicleAccel => &mut q.vehicle_accel[i],
        };
        slot.eps = 1.0;
    }
    q
}

/// F = s f b₃ + m a_v.
fn force<D: Scalar>(k: &model::Params<f64>, x: &Point<D>) -> Vector3<D> {
    x.rot.column(2) * (x.thrust_scale * x.thrust) + x.vehicle_accel * D::from(k.m)
}

fn gravity<D: Scalar>(k: &model::Params<f64>) -> Vector3<D> {
    Vector3::new(D::zero(), D::zero(), D::from(k.g))
}

/// T from r_lᵀ(v̇ − v̇_l) = −L‖ω_l‖², and v̇, ṙ_l, ω̇_l of the two bodies on a taut rope.
fn taut<D: Scalar>(k: &model::Params<f64>, x: &Point<D>) -> (D, [Vector3<D>; 3]) {
    let f = force(k, x);
    let m = D::from(k.m);
    let reduced_mass = D::from(k.m * k.m_l / (k.m + k.m_l));
    let tension = reduced_mass
        * (x.r_l.dot(&f) / m - x.r_l.dot(&x.d)
            + x.omega_l.dot(&x.omega_l) * D::from(k.rope_length));
    let v_dot = (f - x.r_l * tension) / m - gravity(k);
    let r_l_dot = x.omega_l.cross(&x.r_l);
    let omega_l_dot = x.r_l.cross(&(f / m - x.d)) / D::from(k.rope_length);
    (tension, [v_dot, r_l_dot, omega_l_dot])
}

/// The accelerometer Rᵀ(v̇ + g e₃) + b_a of a vehicle whose acceleration is `v_dot`.
fn specific_force<D: Scalar>(
    k: &model::Params<f64>,
    x: &Point<D>,
    v_dot: &Vector3<D>,
) -> Vector3<D> {
    x.rot.transpose() * (v_dot + gravity(k)) + x.accel_bias
}

/// The position fix taken τ ago, to second order: p − τ v + ½ τ² v̇.
fn position_fix<D: Scalar>(k: &model::Params<f64>, x: &Point<D>, v_dot: &Vector3<D>) -> Vector3<D> {
    let tau = D::from(k.delay);
    x.p - x.v * tau + v_dot * (tau * tau * D::from(0.5))
}

/// The slack rope's v̇ = F/m − g e₃.
fn v_dot_slack<D: Scalar>(k: &model::Params<f64>, x: &Point<D>) -> Vector3<D> {
    force(k, x) / D::from(k.m) - gravity(k)
}

fn values(v: &Vector3<Dual64>) -> [f64; 3] {
    [v.x.re, v.y.re, v.z.re]
}

/// Writes the column i of a Jacobian (row-major, 3 rows, `cols` columns) from a pass.
fn column(jacobian: &mut [f64], cols: usize, i: usize, v: &Vector3<Dual64>) {
    for row in 0..3 {
        jacobian[row * cols + i] = v[row].eps;
    }
}

/// Runs `pass` once per component of `by`, and hands each seeded pass to `write` with the
/// component's index.
fn sweep<T>(
    x: &gen::State<f64>,
    by: By,
    pass: impl Fn(&Point<Dual64>) -> T,
    mut write: impl FnMut(usize, &T),
) {
    for i in 0..by.len() {
        write(i, &pass(&point(x, Some((by, i)))));
    }
}

/// The models with num-dual Jacobians.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DualModels;

impl Models for DualModels {
    fn process(k: &model::Params<f64>, x: &gen::State<f64>) -> model::ProcessModel<f64> {
        let (tension, [v_dot, r_l_dot, omega_l_dot]) = taut(k, &point(x, None));
        let mut o = model::ProcessModel {
            tension: tension.re,
            v_dot: values(&v_dot),
            r_l_dot: values(&r_l_dot),
            omega_l_dot: values(&omega_l_dot),
            v_dot_wrt_r_l: [0.0; 9],
            v_dot_wrt_omega_l: [0.0; 9],
            v_dot_wrt_thrust_scale: [0.0; 3],
            v_dot_wrt_d: [0.0; 9],
            v_dot_wrt_vehicle_accel: [0.0; 9],
            r_l_dot_wrt_r_l: [0.0; 9],
            r_l_dot_wrt_omega_l: [0.0; 9],
            omega_l_dot_wrt_r_l: [0.0; 9],
            omega_l_dot_wrt_thrust_scale: [0.0; 3],
            omega_l_dot_wrt_d: [0.0; 9],
            omega_l_dot_wrt_vehicle_accel: [0.0; 9],
        };
        let pass = |q: &Point<Dual64>| taut(k, q).1;
        sweep(x, By::RopeDir, pass, |i, [v, r, w]| {
            column(&mut o.v_dot_wrt_r_l, 3, i, v);
            column(&mut o.r_l_dot_wrt_r_l, 3, i, r);
            column(&mut o.omega_l_dot_wrt_r_l, 3, i, w);
        });
        sweep(x, By::RopeRate, pass, |i, [v, r, _]| {
            column(&mut o.v_dot_wrt_omega_l, 3, i, v);
            column(&mut o.r_l_dot_wrt_omega_l, 3, i, r);
        });
        sweep(x, By::Scale, pass, |i, [v, _, w]| {
            column(&mut o.v_dot_wrt_thrust_scale, 1, i, v);
            column(&mut o.omega_l_dot_wrt_thrust_scale, 1, i, w);
        });
        sweep(x, By::Disturbance, pass, |i, [v, _, w]| {
            column(&mut o.v_dot_wrt_d, 3, i, v);
            column(&mut o.omega_l_dot_wrt_d, 3, i, w);
        });
        sweep(x, By::VehicleAccel, pass, |i, [v, _, w]| {
            column(&mut o.v_dot_wrt_vehicle_accel, 3, i, v);
            column(&mut o.omega_l_dot_wrt_vehicle_accel, 3, i, w);
        });
        o
    }

    fn slack(k: &model::Params<f64>, x: &gen::State<f64>) -> model::SlackModel<f64> {
        let pass = |q: &Point<Dual64>| {
            let v_dot = v_dot_slack(k, q);
            [
                v_dot,
                specific_force(k, q, &v_dot),
                position_fix(k, q, &v_dot),
            ]
        };
        let [v_dot, f, p] = pass(&point(x, None));
        let mut o = model::SlackModel {
            v_dot_slack: values(&v_dot),
            v_dot_slack_wrt_thrust_scale: [0.0; 3],
            specific_force_slack: values(&f),
            specific_force_slack_wrt_thrust_scale: [0.0; 3],
            position_fix_slack: values(&p),
            position_fix_slack_wrt_thrust_scale: [0.0; 3],
            specific_force_slack_wrt_vehicle_accel: [0.0; 9],
            position_fix_slack_wrt_vehicle_accel: [0.0; 9],
        };
        sweep(x, By::Scale, pass, |i, [v, f, p]| {
            column(&mut o.v_dot_slack_wrt_thrust_scale, 1, i, v);
            column(&mut o.specific_force_slack_wrt_thrust_scale, 1, i, f);
            column(&mut o.position_fix_slack_wrt_thrust_scale, 1, i, p);
        });
        sweep(x, By::VehicleAccel, pass, |i, [_, f, p]| {
            column(&mut o.specific_force_slack_wrt_vehicle_accel, 3, i, f);
            column(&mut o.position_fix_slack_wrt_vehicle_accel, 3, i, p);
        });
        o
    }

    fn accelerometer(
        k: &model::Params<f64>,
        x: &gen::State<f64>,
    ) -> model::AccelerometerModel<f64> {
        let pass = |q: &Point<Dual64>| specific_force(k, q, &taut(k, q).1[0]);
        let mut o = model::AccelerometerModel {
            specific_force: values(&pass(&point(x, None))),
            specific_force_wrt_r_l: [0.0; 9],
            specific_force_wrt_omega_l: [0.0; 9],
            specific_force_wrt_thrust_scale: [0.0; 3],
            specific_force_wrt_d: [0.0; 9],
            specific_force_wrt_vehicle_accel: [0.0; 9],
        };
        for (by, jacobian) in [
            (By::RopeDir, &mut o.specific_force_wrt_r_l[..]),
            (By::RopeRate, &mut o.specific_force_wrt_omega_l[..]),
            (By::Scale, &mut o.specific_force_wrt_thrust_scale[..]),
            (By::Disturbance, &mut o.specific_force_wrt_d[..]),
            (
                By::VehicleAccel,
                &mut o.specific_force_wrt_vehicle_accel[..],
            ),
        ] {
            sweep(x, by, pass, |i, f| column(jacobian, by.len(), i, f));
        }
        o
    }

    fn position(k: &model::Params<f64>, x: &gen::State<f64>) -> model::PositionModel<f64> {
        let pass = |q: &Point<Dual64>| position_fix(k, q, &taut(k, q).1[0]);
        let mut o = model::PositionModel {
            position_fix: values(&pass(&point(x, None))),
            position_fix_wrt_v: [0.0; 9],
            position_fix_wrt_r_l: [0.0; 9],
            position_fix_wrt_omega_l: [0.0; 9],
            position_fix_wrt_thrust_scale: [0.0; 3],
            position_fix_wrt_d: [0.0; 9],
            position_fix_wrt_vehicle_accel: [0.0; 9],
        };
        for (by, jacobian) in [
            (By::V, &mut o.position_fix_wrt_v[..]),
            (By::RopeDir, &mut o.position_fix_wrt_r_l[..]),
            (By::RopeRate, &mut o.position_fix_wrt_omega_l[..]),
            (By::Scale, &mut o.position_fix_wrt_thrust_scale[..]),
            (By::Disturbance, &mut o.position_fix_wrt_d[..]),
            (By::VehicleAccel, &mut o.position_fix_wrt_vehicle_accel[..]),
        ] {
            sweep(x, by, pass, |i, f| column(jacobian, by.len(), i, f));
        }
        o
    }

    fn hook(_: &model::Params<f64>, x: &gen::State<f64>) -> model::HookModel<f64> {
        let pass = |q: &Point<Dual64>| q.rot.transpose() * q.r_l;
        let mut o = model::HookModel {
            rope_dir_body: values(&pass(&point(x, None))),
            rope_dir_body_wrt_r_l: [0.0; 9],
        };
        sweep(x, By::RopeDir, pass, |i, f| {
            column(&mut o.rope_dir_body_wrt_r_l, 3, i, f)
        });
        o
    }

    fn load(k: &model::Params<f64>, x: &gen::State<f64>) -> model::LoadModel<f64> {
        let length = Dual64::from(k.rope_length);
        let pass =
            |q: &Point<Dual64>| [q.p - q.r_l * length, q.v - q.omega_l.cross(&q.r_l) * length];
        let [position, velocity] = pass(&point(x, None));
        let mut o = model::LoadModel {
            load_position: values(&position),
            load_velocity: values(&velocity),
            load_position_wrt_r_l: [0.0; 9],
            load_velocity_wrt_r_l: [0.0; 9],
            load_velocity_wrt_omega_l: [0.0; 9],
        };
        sweep(x, By::RopeDir, pass, |i, [p, v]| {
            column(&mut o.load_position_wrt_r_l, 3, i, p);
            column(&mut o.load_velocity_wrt_r_l, 3, i, v);
        });
        sweep(x, By::RopeRate, pass, |i, [_, v]| {
            column(&mut o.load_velocity_wrt_omega_l, 3, i, v)
        });
        o
    }
}
