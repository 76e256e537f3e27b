//! The plants of `slung_sim` under scripted inputs, against closed forms:
//! the 3-D and planar quadcopters at constant rates, the rope as a two-body pendulum (period,
//! energy, centre of mass), slack and re-tensioning with the analytic event times and closing
//! speed, momentum conservation of the impulse, constraint drift, and the quadrotor's inner loop.

use crate::common;

use common::Script;
use nalgebra::{Matrix3, Vector2, Vector3};
use slung_runtime::{load, quad2d, quad3d};
use slung_sim::driver::{simulate, SimOptions};
use slung_sim::plant::{EventKind, Plant};
use slung_sim::trajectory::Setpoint;
use slung_sim::*;
use slung_testkit::{amax, nan_max};

const G: f64 = 9.81;
const M: f64 = 1.0;
const M_L: f64 = 0.3;
const L: f64 = 1.0;

fn model() -> RopeModel {
    RopeModel {
        g: G,
        m: M,
        m_l: M_L,
        rope_length: L,
    }
}

fn opts(t_end: f64, dt: f64) -> SimOptions {
    SimOptions {
        t_end,
        dt,
        ..SimOptions::default()
    }
}

fn origin() -> Setpoint {
    Setpoint::new(Vector3::zeros())
}

// ---------------------------------------------------------------------------------------------
// Quadcopters
// ---------------------------------------------------------------------------------------------

#[test]
fn quad3d_constant_rate_matches_closed_form_and_stays_on_so3() {
    // ω = w e₂ (body), T constant, R₀ = I: r(t) = (sin wt, 0, cos wt),
    // v(t) = (T/w)(1 − cos wt, 0, sin wt) − g t e₃,
    // p(t) = (T/w)(t − sin(wt)/w, 0, (1 − cos wt)/w) − ½ g t² e₃.
    let (w, thrust) = (0.7, 12.0);
    let law = Script(move |_t: f64, _x: &quad3d::State| Quad3dInput {
        thrust,
        omega: Vector3::new(0.0, w, 0.0),
    });
    let x0 = quad3d::State {
        p: Vector3::zeros(),
        v: Vector3::zeros(),
        rot: Matrix3::identity(),
    };
    let t1 = 60.0;
    let run = simulate(&Quad3dPlant { g: G }, &law, &origin(), x0, &opts(t1, 1e-3)).unwrap();
    let x = run.samples.last().unwrap().state;
    let (s, c) = (w * t1).sin_cos();
    let p = Vector3::new(thrust / w * (t1 - s / w), 0.0, thrust / w * (1.0 - c) / w)
        - Vector3::z() * (0.5 * G * t1 * t1);
    let v = Vector3::new(thrust / w * (1.0 - c), 0.0, thrust / w * s) - Vector3::z() * (G * t1);
    let r = Vector3::new(s, 0.0, c);
    let dev = so3::orthonormality_error(&x.rot);
    println!(
        "quad3d 60 s: |p − p_exact| {:.2e}, |v − v_exact| {:.2e}, |r − r_exact| {:.2e}, \
         SO(3) drift per step {:.2e}, RᵀR − I at the end {dev:.2e}",
        amax((x.p - p).as_slice()),
        amax((x.v - v).as_slice()),
        amax((x.rot.column(2) - r).as_slice()),
        run.summary.drift.so3
    );
    assert!(amax((x.p - p).as_slice()) < 1e-9 * amax(p.as_slice()));
    assert!(amax((x.v - v).as_slice()) < 1e-10 * amax(v.as_slice()));
    assert!(amax((x.rot.column(2) - r).as_slice()) < 1e-11);
    assert!(run.summary.drift.so3 < 1e-12, "{:e}", run.summary.drift.so3);
    assert!(dev < 1e-15);
}

#[test]
fn quad3d_so3_never_drifts_with_a_tumbling_rate() {
    // A fast, time-varying body rate for 60 s: the per-step deviation from SO(3) (before the
    // re-orthonormalisation) stays at rounding.
    let law = Script(|t: f64, _x: &quad3d::State| Quad3dInput {
        thrust: G,
        omega: Vector3::new(3.0 * t.sin(), 5.0 * (0.7 * t).cos(), 2.0),
    });
    let x0 = quad3d::State {
        p: Vector3::zeros(),
        v: Vector3::zeros(),
        rot: so3::from_euler(0.3, -0.2, 1.0),
    };
    let run = simulate(
        &Quad3dPlant { g: G },
        &law,
        &origin(),
        x0,
        &opts(60.0, 1e-3),
    )
    .unwrap();
    println!(
        "tumbling 60 s: max per-step SO(3) drift {:.2e}",
        run.summary.drift.so3
    );
    assert!(run.summary.drift.so3 < 1e-12);
    for s in &run.samples {
        assert!(so3::orthonormality_error(&s.state.rot) < 1e-12);
    }
}

#[test]
fn quad2d_constant_rate_matches_closed_form() {
    // θ = θ₀ + ωt, r = (−sin θ, cos θ): v = (T/ω)(cos θ − cos θ₀, sin θ − sin θ₀) − g t e₂.
    let (w, thrust, th0) = (0.5, 11.0, 0.2);
    let law = Script(move |_t: f64, _x: &quad2d::State| Quad2dInput { thrust, omega: w });
    let x0 = quad2d::State {
        p: Vector2::zeros(),
        v: Vector2::zeros(),
        theta: th0,
    };
    let t1 = 20.0;
    let run = simulate(&Quad2dPlant { g: G }, &law, &origin(), x0, &opts(t1, 1e-3)).unwrap();
    let x = run.samples.last().unwrap().state;
    let th = th0 + w * t1;
    let v = Vector2::new(th.cos() - th0.cos(), th.sin() - th0.sin()) * (thrust / w)
        - Vector2::new(0.0, G * t1);
    let p = Vector2::new(
        (th.sin() - th0.sin()) / w - th0.cos() * t1,
        -(th.cos() - th0.cos()) / w - th0.sin() * t1,
    ) * (thrust / w)
        - Vector2::new(0.0, 0.5 * G * t1 * t1);
    println!(
        "quad2d 20 s: |v − v_exact| {:.2e}, |p − p_exact| {:.2e}",
        amax((x.v - v).as_slice()),
        amax((x.p - p).as_slice())
    );
    assert!((x.theta - th).abs() < 1e-12);
    assert!(amax((x.v - v).as_slice()) < 1e-9);
    assert!(amax((x.p - p).as_slice()) < 1e-8);
}

// ---------------------------------------------------------------------------------------------
// Nominal load model
// ---------------------------------------------------------------------------------------------

#[test]
fn nominal_load_keeps_its_constraints() {
    // Constant tension and a torque: r_l swings and spins; ‖r_l‖ = 1, ω_l ⊥ r_l are kept by
    // the flow to the step's local error, and restored by the projection.
    let law = Script(|t: f64, _x: &load::State| LoadInput {
        tension: G,
        tau: Vector3::new(0.3 * t.cos(), -0.2, 0.1),
    });
    let x0 = load::State {
        p_l: Vector3::zeros(),
        v_l: Vector3::zeros(),
        r_l: Vector3::new(0.6, 0.0, 0.8),
        omega_l: Vector3::new(0.0, 1.0, 0.0),
    };
    let run = simulate(
        &NominalLoad { g: G },
        &law,
        &origin(),
        x0,
        &opts(60.0, 1e-3),
    )
    .unwrap();
    let d = run.summary.drift;
    println!(
        "nominal load 60 s: per-step |‖r‖ − 1| ≤ {:.2e}, |ω·r| ≤ {:.2e}, projection ≤ {:.2e}",
        d.constraint, d.rate, d.projection
    );
    assert!(d.constraint < 1e-12 && d.rate < 1e-12 && d.projection < 1e-12);
    for s in &run.samples {
        assert!((s.state.r_l.norm() - 1.0).abs() < 1e-15);
        assert!(s.state.omega_l.dot(&s.state.r_l).abs() < 1e-14);
    }
}

// ---------------------------------------------------------------------------------------------
// Rope plant
// ---------------------------------------------------------------------------------------------

fn hover_force() -> Vector3<f64> {
    Vector3::z() * ((M + M_L) * G)
}

/// Hanging at rest at the origin, swung by `angle` about b₂.
fn swung(angle: f64) -> RopeState {
    let r = Vector3::new(angle.sin(), 0.0, angle.cos());
    let s = load::State {
        p_l: Vector3::zeros(),
        v_l: Vector3::zeros(),
        r_l: r,
        omega_l: Vector3::zeros(),
    };
    RopeState::from_load(&model(), &s)
}

#[test]
fn rope_small_oscillation_period() {
    // Under the constant hover force U = (m + m_l) g e₃ the relative position z = p − p_l is a
    // pendulum in the field U/m: period 2π √(L m/((m + m_l) g)).
    let plant = RopePlant::new(model()).unwrap();
    let law = Script(|_t: f64, _x: &RopeState| hover_force());
    let run = simulate(&plant, &law, &origin(), swung(1e-3), &opts(20.0, 1e-3)).unwrap();
    // Zero crossings of z_x, linearly interpolated.
    let zx: Vec<(f64, f64)> = run
        .samples
        .iter()
        .map(|s| (s.t, s.state.bodies.p.x - s.state.bodies.p_l.x))
        .collect();
    let mut crossings = Vec::new();
    for w in zx.windows(2) {
        if w[0].1 > 0.0 && w[1].1 <= 0.0 || w[0].1 < 0.0 && w[1].1 >= 0.0 {
            let f = w[0].1 / (w[0].1 - w[1].1);
            crossings.push(w[0].0 + f * (w[1].0 - w[0].0));
        }
    }
    let n = crossings.len();
    let period = 2.0 * (crossings[n - 1] - crossings[0]) / (n - 1) as f64;
    let exact = std::f64::consts::TAU * (L * M / ((M + M_L) * G)).sqrt();
    println!("rope pendulum: period {period:.9} s, small-angle theory {exact:.9} s");
    assert!((period / exact - 1.0).abs() < 1e-6);
    assert_eq!(run.summary.slack_count(), 0);
}

#[test]
fn rope_conserves_energy_and_centre_of_mass_motion() {
    // Constant U: E = ½m|v|² + ½m_l|v_l|² + g(m p_z + m_l p_l,z) − Uᵀp is conserved (the rope
    // does no work), the centre of mass accelerates at U/(m + m_l) − g e₃.
    let u = hover_force() + Vector3::new(0.4, 0.0, 0.5);
    let plant = RopePlant::new(model()).unwrap();
    let law = Script(move |_t: f64, _x: &RopeState| u);
    let x0 = swung(0.8);
    let run = simulate(&plant, &law, &origin(), x0, &opts(20.0, 1e-3)).unwrap();
    let energy = |b: &Bodies| {
        0.5 * M * b.v.norm_squared()
            + 0.5 * M_L * b.v_l.norm_squared()
            + G * (M * b.p.z + M_L * b.p_l.z)
            - u.dot(&b.p)
    };
    let e0 = energy(&x0.bodies);
    let mut worst: f64 = 0.0;
    for s in &run.samples {
        worst = nan_max(worst, (energy(&s.state.bodies) - e0).abs());
    }
    let last = run.samples.last().unwrap();
    let b = &last.state.bodies;
    let com = (b.p * M + b.p_l * M_L) / (M + M_L);
    let com0 = (x0.bodies.p * M + x0.bodies.p_l * M_L) / (M + M_L);
    let a = u / (M + M_L) - Vector3::z() * G;
    let com_exact = com0 + a * (0.5 * last.t * last.t);
    let d = run.summary.drift;
    println!(
        "rope 20 s, swing 0.8 rad: energy error {worst:.2e} J, centre of mass error {:.2e} m; \
         drift per step |‖z‖ − L| ≤ {:.2e}, |zᵀż|/L ≤ {:.2e}",
        amax((com - com_exact).as_slice()),
        d.constraint,
        d.rate
    );
    assert!(worst < 1e-9);
    assert!(amax((com - com_exact).as_slice()) < 1e-10);
    assert!(d.constraint < 1e-12 && d.rate < 1e-11);
    assert_eq!(run.summary.slack_count(), 0);
    assert!(run.summary.min_taut_tension.unwrap() > 0.0);
}

#[test]
fn slack_and_retension_at_the_analytic_times() {
    // Hanging at rest under the hover force; at t₀ = 0.1 the vehicle is pushed down by
    // F₁ = −5 e₃ N: the tension would be negative at once, so the rope goes slack and both
    // bodies fly free, z̈ = F₁/m. At t₀ + 0.2 the force becomes F₂ = +20 e₃ N: z̈ = F₂/m, and
    // ‖z‖ is back to L when 10τ² − τ − 0.1 = 0, τ = (1 + √5)/20, closing at −1 + 20τ = √5 m/s;
    // the impulse m m_l/(m + m_l) √5 removes it and the rope stays taut (F₂ pulls it).
    let plant = RopePlant::new(model()).unwrap();
    let law = Script(|t: f64, _x: &RopeState| {
        if t < 0.1 - 1e-12 {
            hover_force()
        } else if t < 0.3 - 1e-12 {
            Vector3::z() * -5.0
        } else {
            Vector3::z() * 20.0
        }
    });
    let run = simulate(&plant, &law, &origin(), swung(0.0), &opts(1.0, 1e-3)).unwrap();
    let ev = &run.summary.events;
    println!("events: {ev:?}");
    assert_eq!(ev.len(), 2, "{ev:?}");
    assert!(matches!(ev[0].kind, EventKind::Slack { tension } if tension < 0.0));
    assert!((ev[0].t - 0.1).abs() < 1e-12);
    let tau = (1.0 + 5f64.sqrt()) / 20.0;
    let t_re = 0.3 + tau;
    let EventKind::Retension {
        closing_speed,
        impulse,
    } = ev[1].kind
    else {
        panic!("expected a re-tensioning, got {:?}", ev[1]);
    };
    println!(
        "re-tension at {:.12} s (exact {t_re:.12}), closing speed {closing_speed:.10} (exact √5)",
        ev[1].t
    );
    assert!((ev[1].t - t_re).abs() < 1e-9);
    assert!((closing_speed - 5f64.sqrt()).abs() < 1e-8);
    let mu = M * M_L / (M + M_L);
    assert!((impulse - mu * 5f64.sqrt()).abs() < 1e-8);
    let intervals = run.summary.slack_intervals();
    assert_eq!(intervals.len(), 1);
    assert!((intervals[0].duration(1.0) - (0.2 + tau)).abs() < 1e-9);
    // Momentum: the impulse is internal, so total momentum = ∫(U − (m + m_l) g e₃) dt.
    let b = &run.samples.last().unwrap().state.bodies;
    let momentum = b.v * M + b.v_l * M_L;
    let weight = (M + M_L) * G;
    let exact = (hover_force().z - weight) * 0.1 + (-5.0 - weight) * 0.2 + (20.0 - weight) * 0.7;
    println!("momentum after 1 s: {:.12}, exact {exact:.12}", momentum.z);
    assert!((momentum.z - exact).abs() < 1e-9);
    assert!(momentum.x.abs() < 1e-15 && momentum.y.abs() < 1e-15);
    // Taut samples have positive tension, slack ones report zero.
    for s in &run.samples {
        let t = s.tension.unwrap();
        if s.state.taut {
            assert!(t > 0.0, "t = {}: tension {t}", s.t);
        } else {
            assert_eq!(t, 0.0);
        }
    }
}

#[test]
fn retension_impulse_conserves_momentum() {
    let m = model();
    let mut b = Bodies {
        p: Vector3::new(0.3, 0.4, 0.0) + Vector3::new(0.6, 0.0, 0.8),
        v: Vector3::new(1.0, -0.5, 2.0),
        p_l: Vector3::new(0.3, 0.4, 0.0),
        v_l: Vector3::new(-0.2, 0.1, -1.0),
    };
    let before = b;
    let p0 = b.v * M + b.v_l * M_L;
    let r = (b.p - b.p_l).normalize();
    let separating = r.dot(&(b.v - b.v_l));
    let kinetic = |b: &Bodies| 0.5 * (M * b.v.norm_squared() + M_L * b.v_l.norm_squared());
    let mut taut = false;
    let mut log = Vec::new();
    m.apply_event(0.0, &mut b, &mut taut, &Vector3::z(), &mut log);
    let p1 = b.v * M + b.v_l * M_L;
    assert!(amax((p1 - p0).as_slice()) < 1e-15);
    assert!(r.dot(&(b.v - b.v_l)).abs() < 1e-15);
    // The tangential relative velocity is untouched; the energy lost is ½ μ v_r².
    let tangential = |b: &Bodies| {
        let d = b.v - b.v_l;
        d - r * r.dot(&d)
    };
    assert!(amax((tangential(&b) - tangential(&before)).as_slice()) < 1e-15);
    let mu = M * M_L / (M + M_L);
    let lost = kinetic(&before) - kinetic(&b);
    assert!((lost - 0.5 * mu * separating * separating).abs() < 1e-14);
    assert!(taut);
    assert!(
        matches!(log[0].kind, EventKind::Retension { closing_speed, .. }
        if (closing_speed - separating).abs() < 1e-15)
    );
}

#[test]
fn rope_state_conversion() {
    let m = model();
    let s = load::State {
        p_l: Vector3::new(1.0, 2.0, 3.0),
        v_l: Vector3::new(0.1, -0.2, 0.3),
        r_l: Vector3::new(0.0, 0.6, 0.8),
        omega_l: Vector3::new(0.5, 0.0, 0.0),
    };
    let b = m.bodies_from_load(&s);
    assert!(((b.p - b.p_l).norm() - L).abs() < 1e-15);
    assert!((b.p - b.p_l).dot(&(b.v - b.v_l)).abs() < 1e-15);
    let back = m.load_state(&b);
    assert!(amax((back.r_l - s.r_l).as_slice()) < 1e-15);
    assert!(amax((back.omega_l - s.omega_l).as_slice()) < 1e-15);
    assert!(back.omega_l.dot(&back.r_l).abs() < 1e-15);
}

// ---------------------------------------------------------------------------------------------
// Quadrotor
// ---------------------------------------------------------------------------------------------

#[test]
fn quadrotor_inner_loop_tracks_force_direction_and_yaw() {
    // A constant commanded force tilted 0.3 rad towards b₁ and ψ* = 0.5: the thrust axis turns
    // to U/‖U‖ and the yaw settles at ψ*.
    let att = AttitudeLoop {
        yaw_ref: 0.5,
        ..AttitudeLoop::default()
    };
    let quad = Quadrotor::new(model(), att).unwrap();
    let dir = Vector3::new(0.3f64.sin(), 0.0, 0.3f64.cos());
    let u = dir * ((M + M_L) * G);
    let law = Script(move |_t: f64, _x: &QuadrotorState| u);
    let s = load::State {
        p_l: Vector3::zeros(),
        v_l: Vector3::zeros(),
        r_l: Vector3::z(),
        omega_l: Vector3::zeros(),
    };
    let x0 = QuadrotorState::from_load(&model(), &s, -0.4);
    let run = simulate(&quad, &law, &origin(), x0, &opts(10.0, 1e-3)).unwrap();
    let x = run.samples.last().unwrap().state;
    let r = x.rot.column(2).into_owned();
    let tilt_err = r.cross(&dir).norm();
    let yaw = so3::yaw(&x.rot);
    println!(
        "inner loop after 10 s: |r × U/‖U‖| {tilt_err:.2e}, ψ − ψ* {:.2e}, SO(3) drift {:.2e}",
        yaw - 0.5,
        run.summary.drift.so3
    );
    assert!(tilt_err < 1e-6);
    assert!((yaw - 0.5).abs() < 1e-3);
    assert!(run.summary.drift.so3 < 1e-12);
    assert!(quad.derivative(0.0, &x, &u).iter().all(|v| v.is_finite()));
}

#[test]
fn invalid_plant_parameters_are_refused() {
    let mut m = model();
    m.m_l = -1.0;
    assert!(RopePlant::new(m).is_err());
    let bad = AttitudeLoop {
        inertia: Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0)),
        ..AttitudeLoop::default()
    };
    assert!(Quadrotor::new(model(), bad).is_err());
    let bad = AttitudeLoop {
        k_rate: 0.0,
        ..AttitudeLoop::default()
    };
    assert!(RateQuad::new(G, bad).is_err());
}
