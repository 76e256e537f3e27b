//! The team plant (`slung_sim::team`): N quadrotors carrying one point-mass load on N ropes.
//! Hover statics, free flight (momentum and constraint drift), slack and re-tension with the
//! joint impulse, simultaneous events, and N = 2, 3, 4 on the driver. With the `team` feature,
//! `acceptance`: the team controllers in the closed loop (`cargo test -p slung-sim --features
//! team --test sim sim_team`).

use crate::common::Script;
use core::f64::consts::PI;
use nalgebra::{Matrix3, Vector3};
use slung_sim::driver::{simulate, Method, SimOptions};
use slung_sim::ode::integrate_rk4;
use slung_sim::ode::Adaptive;
use slung_sim::plant::{EventKind, Plant};
use slung_sim::team::{
    lcp, min_vehicle_separation, ForceTeam, Team, TeamEvent, TeamForces, TeamInput, TeamState,
    TeamWind, VehicleParams, VehicleState,
};
use slung_sim::trajectory::Setpoint;
use slung_sim::{so3, RotorQuadInput, Rotors};
use slung_testkit::Rng;

const G: f64 = 9.81;
const M_L: f64 = 0.3;
const MASSES: [f64; 4] = [0.7, 0.9, 1.1, 0.8];
const LENGTHS: [f64; 4] = [1.0, 1.2, 0.9, 1.1];

fn inertia() -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(0.0053, 0.0049, 0.0098))
}

fn rotors() -> Rotors {
    Rotors {
        max_force: 1e3,
        ..Rotors::default()
    }
}

fn team<const N: usize>(masses: [f64; N], lengths: [f64; N]) -> Team<N> {
    let vehicles =
        core::array::from_fn(|i| VehicleParams::new(masses[i], lengths[i], inertia(), rotors()));
    Team::new(G, M_L, vehicles).unwrap()
}

fn first<const N: usize>(a: &[f64; 4]) -> [f64; N] {
    core::array::from_fn(|i| a[i])
}

/// The corners of a regular polygon on a cone of half-angle β about e₃.
fn directions<const N: usize>(beta: f64) -> [Vector3<f64>; N] {
    core::array::from_fn(|i| {
        let phi = 2.0 * PI * i as f64 / N as f64;
        Vector3::new(beta.sin() * phi.cos(), beta.sin() * phi.sin(), beta.cos())
    })
}

/// The rotation turning e₃ onto b/‖b‖ about e₃ × b.
fn rotation_to(b: &Vector3<f64>) -> Matrix3<f64> {
    let b = b.normalize();
    let axis = Vector3::z().cross(&b);
    let s = axis.norm();
    if s < 1e-15 {
        return Matrix3::identity();
    }
    so3::exp(&(axis * (s.atan2(b.z) / s)))
}

/// At rest on taut ropes in the directions `dirs` with the tensions `tensions` (N): each
/// vehicle's thrust vector by hand, mᵢ g e₃ + Tᵢ rᵢ − wᵢ, its attitude along it and its
/// thrust ‖·‖ with zero torque.
fn hover<const N: usize>(
    team: &Team<N>,
    p_l: Vector3<f64>,
    dirs: &[Vector3<f64>; N],
    tensions: &[f64; N],
    wind: &[Vector3<f64>; N],
) -> (TeamState<N>, TeamInput<N>) {
    let mut inputs = [RotorQuadInput::Torque {
        thrust: 0.0,
        torque: Vector3::zeros(),
    }; N];
    let vehicles = core::array::from_fn(|i| {
        let vp = &team.vehicles[i];
        let b = Vector3::z() * (vp.m * G) + dirs[i] * tensions[i] - wind[i];
        inputs[i] = RotorQuadInput::Torque {
            thrust: b.norm(),
            torque: Vector3::zeros(),
        };
        VehicleState {
            p: p_l + dirs[i] * vp.rope_length,
            v: Vector3::zeros(),
            rot: rotation_to(&b),
            omega: Vector3::zeros(),
            rotors: [b.norm() / 4.0; 4],
        }
    });
    let state = TeamState {
        p_l,
        v_l: Vector3::zeros(),
        vehicles,
        taut: [true; N],
        slack_events: [0; N],
        retensions: [0; N],
    };
    (state, inputs)
}

/// The symmetric hover on a regular polygon: Tᵢ = m_l g/(N cos β).
fn polygon_hover<const N: usize>(team: &Team<N>, beta: f64) -> (TeamState<N>, TeamInput<N>) {
    let t = M_L * G / (N as f64 * beta.cos());
    hover(
        team,
        Vector3::new(0.2, -0.1, 1.5),
        &directions(beta),
        &[t; N],
        &[Vector3::zeros(); N],
    )
}

fn thrust_of(u: &RotorQuadInput) -> f64 {
    match *u {
        RotorQuadInput::Torque { thrust, .. } | RotorQuadInput::Rates { thrust, .. } => thrust,
        RotorQuadInput::Force(f) => f.norm(),
    }
}

/// The largest |component| of every acceleration and rate in a derivative.
fn max_acceleration<const N: usize>(team: &Team<N>, x: &TeamState<N>, u: &TeamInput<N>) -> f64 {
    let d = team.derivative(0.0, x, u);
    let mut m = d.load.fixed_rows::<3>(3).amax();
    for v in &d.vehicles {
        m = m
            .max(v.fixed_rows::<3>(3).amax())
            .max(v.fixed_rows::<3>(9).amax());
        // ṗ = v = 0 and Ω = 0 at rest, so the rest is zero by construction.
        m = m
            .max(v.fixed_rows::<3>(0).amax())
            .max(v.fixed_rows::<3>(6).amax());
    }
    m
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

fn check_polygon_hover<const N: usize>() {
    let team = team::<N>(first(&MASSES), first(&LENGTHS));
    let beta = 0.5;
    let (x, u) = polygon_hover(&team, beta);
    let acc = max_acceleration(&team, &x, &u);
    let expected = M_L * G / (N as f64 * beta.cos());
    let tensions = team.tensions_at(0.0, &x, &u);
    let worst = tensions
        .iter()
        .map(|t| rel(*t, expected))
        .fold(0.0, f64::max);
    println!("N = {N}: max |acceleration| {acc:.2e}, tensions {tensions:?} (statics {expected:.12}), worst rel {worst:.2e}");
    assert!(acc < 1e-12, "N = {N}: acceleration {acc:e}");
    assert!(
        worst < 1e-12,
        "N = {N}: tensions {tensions:?} vs {expected}"
    );
    // The trait's tension is the least one per unit load mass.
    let least = team.tension_at(0.0, &x, &u).unwrap();
    assert!(rel(least, expected / M_L) < 1e-12);
    assert_eq!(team.rope_taut(&x), Some(true));
    assert!(team.event_value_at(0.0, &x, &u).unwrap() > 0.0);
}

#[test]
fn hover_on_a_regular_polygon_is_an_equilibrium_with_the_static_tensions() {
    check_polygon_hover::<2>();
    check_polygon_hover::<3>();
    check_polygon_hover::<4>();
}

#[test]
fn hover_in_wind_with_unequal_ropes_matches_the_statics() {
    // Three unequal directions, wind on the load and on each vehicle, the rate interface:
    // Σ Tᵢ rᵢ = m_l g e₃ − w_l solved by hand (3×3), each vehicle's thrust vector from its own
    // balance mᵢ g e₃ + Tᵢ rᵢ − wᵢ.
    let w_l = Vector3::new(0.4, -0.2, 0.1);
    let w = [
        Vector3::new(0.3, 0.1, 0.0),
        Vector3::new(-0.2, 0.5, 0.05),
        Vector3::new(0.1, -0.3, -0.1),
    ];
    let team = team::<3>(first(&MASSES), first(&LENGTHS))
        .with_wind(TeamWind::constant(w_l, w))
        .unwrap();
    let dirs = [
        Vector3::new(0.5, 0.1, 0.9).normalize(),
        Vector3::new(-0.3, 0.6, 0.8).normalize(),
        Vector3::new(-0.2, -0.7, 0.75).normalize(),
    ];
    let a = Matrix3::from_columns(&dirs);
    let t = a.try_inverse().unwrap() * (Vector3::z() * (M_L * G) - w_l);
    assert!(t.iter().all(|t| *t > 0.0), "{t}");
    let (x, u) = hover(
        &team,
        Vector3::new(1.0, 2.0, 3.0),
        &dirs,
        &[t.x, t.y, t.z],
        &w,
    );
    let u = u.map(|u| RotorQuadInput::Rates {
        thrust: thrust_of(&u),
        body_rates: Vector3::zeros(),
    });
    let acc = max_acceleration(&team, &x, &u);
    let tensions = team.tensions_at(0.0, &x, &u);
    let worst = (0..3).map(|i| rel(tensions[i], t[i])).fold(0.0, f64::max);
    println!("wind hover: max |acceleration| {acc:.2e}, tensions {tensions:?}, statics {t}, worst rel {worst:.2e}");
    assert!(acc < 1e-12, "acceleration {acc:e}");
    assert!(worst < 1e-12);
    // Without the wind the same inputs do not hold it.
    let calm = team.with_wind(TeamWind::default()).unwrap();
    assert!(max_acceleration(&calm, &x, &u) > 0.1);
}

/// Σ mᵢ v̇ᵢ + m_l v̇_l, which must equal the external force: the rope forces are internal.
fn momentum_rate<const N: usize>(
    team: &Team<N>,
    x: &TeamState<N>,
    u: &TeamInput<N>,
) -> Vector3<f64> {
    let d = team.derivative(0.0, x, u);
    let mut p = d.load.fixed_rows::<3>(3) * team.m_l;
    for (v, vp) in d.vehicles.iter().zip(&team.vehicles) {
        p += v.fixed_rows::<3>(3) * vp.m;
    }
    p
}

fn external_force<const N: usize>(
    team: &Team<N>,
    x: &TeamState<N>,
    u: &TeamInput<N>,
) -> Vector3<f64> {
    let w = team.wind().at(0.0);
    team.thrust_forces(x, u)
        .iter()
        .zip(&w.vehicles)
        .fold(w.load, |acc, (f, wv)| acc + f + wv)
        - Vector3::z() * (team.total_mass() * G)
}

/// The polygon hover, swinging: the load moving, each rope turning at ωᵢ ⊥ rᵢ, thrusts ×`k`.
fn swinging<const N: usize>(team: &Team<N>, beta: f64, k: f64) -> (TeamState<N>, TeamInput<N>) {
    let (x, u) = polygon_hover(team, beta);
    let mut view = x.view(team);
    view.v_l = Vector3::new(0.3, -0.2, 0.1);
    for (i, w) in view.omega_rope.iter_mut().enumerate() {
        let a = Vector3::new(0.4, -0.3 + 0.1 * i as f64, 0.2);
        *w = a - view.r[i] * view.r[i].dot(&a);
    }
    let mut x = TeamState::from_view(team, &view);
    for (v, v0) in x
        .vehicles
        .iter_mut()
        .zip(&polygon_hover(team, beta).0.vehicles)
    {
        v.rot = v0.rot;
    }
    let u = u.map(|u| RotorQuadInput::Torque {
        thrust: k * thrust_of(&u),
        torque: Vector3::zeros(),
    });
    (x, u)
}

#[test]
fn free_flight_conserves_momentum_and_keeps_the_ropes() {
    let team = team::<3>(first(&MASSES), first(&LENGTHS))
        .with_wind(TeamWind::constant(
            Vector3::new(0.2, 0.0, 0.0),
            [Vector3::new(0.0, 0.1, 0.0); 3],
        ))
        .unwrap();
    let (x0, u) = swinging(&team, 0.7, 1.2);
    // The momentum rate is the external force at every state, taut or slack.
    let mut slack = x0;
    slack.taut = [true, false, true];
    for x in [&x0, &slack] {
        let e = (momentum_rate(&team, x, &u) - external_force(&team, x, &u)).amax();
        println!("momentum rate − external force: {e:.2e}");
        assert!(e < 1e-12, "{e:e}");
    }
    // Integrated without any projection: the ropes' lengths stay (RK4, h = 1 ms, 3 s) and the
    // momentum grows at exactly the (constant: Ω = 0, no torque) external force.
    let f_ext = external_force(&team, &x0, &u);
    let mut x = x0;
    let (mut worst, mut min_tension) = (0.0f64, f64::INFINITY);
    let h = 1e-3;
    for step in 0..3000 {
        let t = step as f64 * h;
        x = integrate_rk4(
            &mut |t: f64, x: &TeamState<3>| Ok::<_, ()>(team.derivative(t, x, &u)),
            t,
            &x,
            t + h,
            1,
        )
        .unwrap();
        for (i, d) in x.distances().iter().enumerate() {
            worst = worst.max((d - team.vehicles[i].rope_length).abs());
        }
        let tensions = team.tensions_at(t + h, &x, &u);
        min_tension = tensions.iter().copied().fold(min_tension, f64::min);
    }
    let p_exact = x0.momentum(&team) + f_ext * 3.0;
    let p_err = (x.momentum(&team) - p_exact).amax() / p_exact.amax();
    println!("3 s free flight: max |‖pᵢ − p_l‖ − Lᵢ| {worst:.2e}, momentum rel err {p_err:.2e}, min tension {min_tension:.3} N");
    assert!(
        min_tension > 0.0,
        "a rope went slack: the test needs them taut"
    );
    assert!(worst < 1e-9, "{worst:e}");
    assert!(p_err < 1e-12, "{p_err:e}");
    // On the driver (with its projection): the drift per step and none left after.
    let law = Script(move |_t: f64, _x: &TeamState<3>| u);
    let opts = SimOptions {
        t_end: 3.0,
        dt: 1e-3,
        ..SimOptions::default()
    };
    let run = simulate(&team, &law, &Setpoint::new(Vector3::zeros()), x0, &opts).unwrap();
    let last = run.samples.last().unwrap().state;
    let left = (0..3)
        .map(|i| (last.distances()[i] - team.vehicles[i].rope_length).abs())
        .fold(0.0, f64::max);
    let rates = last
        .separating_speeds()
        .iter()
        .fold(0.0f64, |m, s| m.max(s.abs()));
    let p_err = (last.momentum(&team) - p_exact).amax() / p_exact.amax();
    println!(
        "driver: drift {:?}, after projection {left:.2e} m, {rates:.2e} m/s, momentum rel err {p_err:.2e}",
        run.summary.drift
    );
    assert!(run.summary.events.is_empty(), "{:?}", run.summary.events);
    assert!(run.summary.drift.constraint < 1e-11 && run.summary.drift.rate < 1e-11);
    assert!(left < 1e-14 && rates < 1e-14);
    assert!(p_err < 1e-12, "{p_err:e}");
}

fn kinetic<const N: usize>(team: &Team<N>, x: &TeamState<N>) -> f64 {
    0.5 * (team.m_l * x.v_l.norm_squared()
        + x.vehicles
            .iter()
            .zip(&team.vehicles)
            .map(|(v, p)| p.m * v.v.norm_squared())
            .sum::<f64>())
}

/// Rope 0 slack at its length, vehicle 0 separating at `speed` along it; resolve; the events.
fn snatch(beta: f64, speed: f64) -> (Team<3>, TeamState<3>, TeamState<3>, Vec<TeamEvent>) {
    let team = team::<3>(first(&MASSES), first(&LENGTHS));
    let (mut x, u) = polygon_hover(&team, beta);
    x.taut[0] = false;
    let r0 = x.view(&team).r[0];
    x.vehicles[0].v += r0 * speed;
    let before = x;
    let mut log = Vec::new();
    team.resolve(0.0, &mut x, &u, &TeamForces::zero(), &mut log);
    (team, before, x, log)
}

fn momentum_error<const N: usize>(team: &Team<N>, a: &TeamState<N>, b: &TeamState<N>) -> f64 {
    let (pa, pb) = (a.momentum(team), b.momentum(team));
    (pa - pb).amax() / pa.amax()
}

#[test]
fn retension_impulse_is_joint_conserves_momentum_and_never_pushes() {
    // A wide cone: the snatch of rope 0 drags the load away from vehicles 1 and 2, so all three
    // ropes take an impulse and stay taut.
    let (team, before, x, log) = snatch(1.05, 1.5);
    println!("wide cone: {log:?}");
    let s = x.separating_speeds();
    let impulses: [f64; 3] = core::array::from_fn(|i| {
        let dv = x.vehicles[i].v - before.vehicles[i].v;
        -team.vehicles[i].m * before.view(&team).r[i].dot(&dv)
    });
    let dp = momentum_error(&team, &before, &x);
    println!("impulses {impulses:?} N·s, separating speeds after {s:?}, momentum rel err {dp:.2e}");
    assert!(dp < 1e-12, "{dp:e}");
    assert_eq!(x.taut, [true; 3]);
    assert!(s.iter().all(|s| s.abs() < 1e-12), "{s:?}");
    assert!(impulses.iter().all(|p| *p > 0.0), "{impulses:?}");
    assert!(kinetic(&team, &x) < kinetic(&team, &before));
    assert_eq!(log.len(), 1);
    assert_eq!(log[0].rope, 0);
    let EventKind::Retension {
        closing_speed,
        impulse,
    } = log[0].kind
    else {
        panic!("{log:?}");
    };
    assert!((closing_speed - 1.5).abs() < 1e-12);
    assert!(rel(impulse, impulses[0]) < 1e-9);
    assert_eq!((x.retensions, x.slack_events), ([1, 0, 0], [0; 3]));

    // A narrow cone: the load is jerked up towards vehicles 1 and 2 as well, whose ropes
    // cannot push: they go slack (closing), rope 0 alone takes the impulse.
    let (team, before, x, log) = snatch(0.3, 1.5);
    println!("narrow cone: {log:?}");
    let s = x.separating_speeds();
    let dp = momentum_error(&team, &before, &x);
    println!("separating speeds after {s:?}, momentum rel err {dp:.2e}");
    assert!(dp < 1e-12, "{dp:e}");
    assert_eq!(x.taut, [true, false, false]);
    assert!(s[0].abs() < 1e-12 && s[1] < -1e-3 && s[2] < -1e-3, "{s:?}");
    for i in 1..3 {
        assert!(x.vehicles[i].v == before.vehicles[i].v, "rope {i} pushed");
    }
    let ropes: Vec<(usize, bool)> = log
        .iter()
        .map(|e| (e.rope, matches!(e.kind, EventKind::Retension { .. })))
        .collect();
    assert_eq!(ropes, [(0, true), (1, false), (2, false)]);
    assert_eq!(x.slack_events, [0, 1, 1]);
    // The slack ropes are slack by the event function too (closing, at their length).
    let u = polygon_hover(&team, 0.3).1;
    assert!(team.event_value(&x, &u).unwrap() >= 0.0);
}

#[test]
fn two_ropes_retensioning_at_once_share_the_impulse() {
    // N = 2, mirror-symmetric: both ropes slack at their length, both vehicles separating at
    // 1 m/s. By symmetry P₀ = P₁ = s/(1/m + (1 + cos 2β)/m_l) (the load moves vertically).
    let team = team::<2>([0.8, 0.8], [1.0, 1.0]);
    let beta = 0.6;
    let (mut x, u) = polygon_hover(&team, beta);
    x.taut = [false; 2];
    let r = x.view(&team).r;
    for (v, r) in x.vehicles.iter_mut().zip(&r) {
        v.v += r;
    }
    let before = x;
    let mut log = Vec::new();
    team.resolve(0.0, &mut x, &u, &TeamForces::zero(), &mut log);
    println!("{log:?}");
    let impulse = |e: &TeamEvent| match e.kind {
        EventKind::Retension { impulse, .. } => impulse,
        _ => panic!("{e:?}"),
    };
    assert_eq!(log.len(), 2);
    let (p0, p1) = (impulse(&log[0]), impulse(&log[1]));
    let exact = 1.0 / (1.0 / 0.8 + (1.0 + (2.0 * beta).cos()) / M_L);
    let dp = momentum_error(&team, &before, &x);
    let s = x.separating_speeds();
    println!("impulses {p0:.15} {p1:.15} (exact {exact:.15}), momentum rel err {dp:.2e}, s {s:?}");
    assert!(rel(p0, p1) < 1e-12 && rel(p0, exact) < 1e-12);
    assert!(dp < 1e-12, "{dp:e}");
    assert!(s.iter().all(|s| s.abs() < 1e-12));
    assert_eq!(x.taut, [true; 2]);
    // One after the other would not do: rope 0's impulse alone, then rope 1's, leaves rope 0
    // separating again.
    let mut seq = before;
    seq.vehicles[1].p -= r[1] * 1e-3; // rope 1 not yet at its length
    let mut log = Vec::new();
    team.resolve(0.0, &mut seq, &u, &TeamForces::zero(), &mut log);
    assert_eq!(log.len(), 1);
    seq.vehicles[1].p += r[1] * 1e-3;
    let mut log = Vec::new();
    team.resolve(0.0, &mut seq, &u, &TeamForces::zero(), &mut log);
    let s_seq = seq.separating_speeds();
    println!("sequential: {log:?}, s {s_seq:?}");
    assert!(s_seq[0].abs() > 1e-3 || !seq.taut[0], "{s_seq:?}");
}

/// Vehicle thrusts scaled per vehicle on a schedule (zero-order hold on the grid).
fn scheduled<const N: usize>(
    hover_u: TeamInput<N>,
    scale: impl Fn(f64, usize) -> f64,
) -> impl Fn(f64, &TeamState<N>) -> TeamInput<N> {
    move |t: f64, _x: &TeamState<N>| {
        core::array::from_fn(|i| RotorQuadInput::Torque {
            thrust: scale(t, i) * thrust_of(&hover_u[i]),
            torque: Vector3::zeros(),
        })
    }
}

/// ∫ external force dt on the 1 ms grid for a thrust schedule (Ω = 0, no torque: R constant).
fn momentum_change<const N: usize>(
    team: &Team<N>,
    x: &TeamState<N>,
    input: &impl Fn(f64, &TeamState<N>) -> TeamInput<N>,
    steps: usize,
    dt: f64,
) -> Vector3<f64> {
    (0..steps).fold(Vector3::zeros(), |acc, k| {
        acc + external_force(team, x, &input(k as f64 * dt, x)) * dt
    })
}

#[test]
fn a_vehicle_dropped_slackens_its_rope_and_snatches_it_taut_again() {
    // N = 3 hovering; vehicle 0's rotors cut on [0.1, 0.2) s, then 1.6× its hover thrust.
    let team = team::<3>(first(&MASSES), first(&LENGTHS));
    let (x0, hover_u) = polygon_hover(&team, 0.5);
    let input = scheduled(hover_u, |t, i| match (i, t) {
        (0, t) if (0.1 - 1e-9..0.2 - 1e-9).contains(&t) => 0.0,
        (0, t) if t >= 0.2 - 1e-9 => 1.6,
        _ => 1.0,
    });
    let opts = SimOptions {
        t_end: 0.6,
        dt: 1e-3,
        ..SimOptions::default()
    };
    let law = Script(&input);
    let run = simulate(&team, &law, &Setpoint::new(Vector3::zeros()), x0, &opts).unwrap();
    let events = &run.summary.events;
    println!("events: {events:?}");
    let last = run.samples.last().unwrap().state;
    println!(
        "slack events {:?}, re-tensions {:?}",
        last.slack_events, last.retensions
    );
    assert!(matches!(events[0].kind, EventKind::Slack { tension } if tension < 0.0));
    assert!((events[0].t - 0.1).abs() < 1e-9);
    assert_eq!(last.slack_events[0], 1);
    assert_eq!(last.retensions[0], 1);
    let re = events
        .iter()
        .find(|e| matches!(e.kind, EventKind::Retension { .. }))
        .unwrap();
    let EventKind::Retension { closing_speed, .. } = re.kind else {
        unreachable!()
    };
    println!(
        "re-tension at {:.6} s closing at {closing_speed:.4} m/s",
        re.t
    );
    assert!(re.t > 0.2 && closing_speed > 0.1);
    // Right after it rope 0 is taut at its length with no separating speed.
    let after = run.samples.iter().find(|s| s.t > re.t).unwrap().state;
    assert!(after.taut[0]);
    // Momentum: the impulses are internal; the external force is piecewise constant.
    let p_exact = x0.momentum(&team) + momentum_change(&team, &x0, &input, 600, 1e-3);
    let p_err = (last.momentum(&team) - p_exact).amax() / p_exact.amax();
    println!("momentum at 0.6 s: rel err {p_err:.2e}");
    assert!(p_err < 1e-10, "{p_err:e}");
    // The per-rope figures of the run.
    let stats = team.rope_stats(run.samples.iter().map(|s| (s.t, &s.state, &s.command)));
    println!("{stats:?}");
    assert!(stats[0].slack_samples > 50 && stats[0].slack_events == 1);
    assert!(stats
        .iter()
        .all(|s| s.min_tension >= 0.0 && s.max_tension > s.min_tension));
}

#[test]
fn two_ropes_slacken_and_retension_at_the_same_instant_on_the_driver() {
    // N = 2, mirror-symmetric, a steady 1 N up on the load (so that the free fall is not
    // one of the whole team): both vehicles' rotors cut on [0.1, 0.2) s, then 1.5× hover.
    let w_l = Vector3::z();
    let team = team::<2>([0.8, 0.8], [1.0, 1.0])
        .with_wind(TeamWind::constant(w_l, [Vector3::zeros(); 2]))
        .unwrap();
    let beta: f64 = 0.6;
    let t = (M_L * G - w_l.z) / (2.0 * beta.cos());
    let (x0, hover_u) = hover(
        &team,
        Vector3::new(0.2, -0.1, 1.5),
        &directions(beta),
        &[t; 2],
        &[Vector3::zeros(); 2],
    );
    assert!(max_acceleration(&team, &x0, &hover_u) < 1e-12);
    let input = scheduled(hover_u, |t, _| {
        if (0.1 - 1e-9..0.2 - 1e-9).contains(&t) {
            0.0
        } else if t >= 0.2 - 1e-9 {
            1.5
        } else {
            1.0
        }
    });
    let opts = SimOptions {
        t_end: 0.6,
        dt: 1e-3,
        ..SimOptions::default()
    };
    let run = simulate(
        &team,
        &Script(&input),
        &Setpoint::new(Vector3::zeros()),
        x0,
        &opts,
    )
    .unwrap();
    let ev = &run.summary.events;
    println!("events: {ev:?}");
    let last = run.samples.last().unwrap().state;
    assert!(ev.len() >= 4, "{ev:?}");
    assert!(
        matches!(ev[0].kind, EventKind::Slack { .. })
            && matches!(ev[1].kind, EventKind::Slack { .. })
    );
    assert_eq!(ev[0].t, ev[1].t);
    let (EventKind::Retension { impulse: p0, .. }, EventKind::Retension { impulse: p1, .. }) =
        (ev[2].kind, ev[3].kind)
    else {
        panic!("{ev:?}");
    };
    assert_eq!(ev[2].t, ev[3].t);
    println!(
        "joint re-tension at {:.9} s: impulses {p0:.12}, {p1:.12}",
        ev[2].t
    );
    assert!(rel(p0, p1) < 1e-9 && p0 > 0.0);
    assert_eq!(last.retensions, [1, 1]);
    let p_exact = x0.momentum(&team) + momentum_change(&team, &x0, &input, 600, 1e-3);
    let p_err = (last.momentum(&team) - p_exact).amax() / p_exact.amax();
    println!("momentum at 0.6 s: rel err {p_err:.2e}");
    assert!(p_err < 1e-10, "{p_err:e}");
    // Adaptive Dormand–Prince finds the same events.
    let adaptive = SimOptions {
        method: Method::Dopri5(Adaptive::with_tolerances(1e-11, 1e-13)),
        ..opts
    };
    let run_a = simulate(
        &team,
        &Script(&input),
        &Setpoint::new(Vector3::zeros()),
        x0,
        &adaptive,
    )
    .unwrap();
    let ev_a = &run_a.summary.events;
    let dt = (ev_a[2].t - ev[2].t).abs();
    println!(
        "Dormand–Prince: {} events, joint re-tension {dt:.2e} s from RK4's",
        ev_a.len()
    );
    assert_eq!(ev_a.len(), ev.len());
    assert_eq!(ev_a[2].t, ev_a[3].t);
    assert!(dt < 1e-8);
}

fn stepped<const N: usize>(beta: f64) {
    // Every interface: vehicle 0 torque, vehicle 1 rates (with rotor lag), the rest force.
    let mut vehicles: [VehicleParams; N] =
        core::array::from_fn(|i| VehicleParams::new(MASSES[i], 1.0, inertia(), rotors()));
    vehicles[1 % N].rotors.lag = 0.02;
    let team = Team::new(G, M_L, vehicles).unwrap();
    let (x0, u0) = polygon_hover(&team, beta);
    let side = 2.0 * beta.sin() * (PI / N as f64).sin();
    let sep = min_vehicle_separation(&x0);
    println!("N = {N}: min separation {sep:.12} (polygon side {side:.12})");
    assert!(rel(sep, side) < 1e-12);
    let u: TeamInput<N> = core::array::from_fn(|i| match i {
        0 => u0[0],
        1 => RotorQuadInput::Rates {
            thrust: thrust_of(&u0[1]),
            body_rates: Vector3::new(0.01, 0.0, 0.0),
        },
        _ => RotorQuadInput::Force(x0.vehicles[i].rot.column(2) * thrust_of(&u0[i])),
    });
    let law = Script(move |_t: f64, _x: &TeamState<N>| u);
    let opts = SimOptions {
        t_end: 0.5,
        dt: 2e-3,
        ..SimOptions::default()
    };
    let run = simulate(&team, &law, &Setpoint::new(Vector3::zeros()), x0, &opts).unwrap();
    let last = run.samples.last().unwrap().state;
    let moved = (last.p_l - x0.p_l).norm();
    println!(
        "N = {N}: {} samples, load moved {moved:.3e} m, drift {:?}",
        run.samples.len(),
        run.summary.drift
    );
    assert_eq!(run.samples.len(), 251);
    assert!(run.summary.events.is_empty(), "{:?}", run.summary.events);
    assert!(moved > 0.0 && moved < 0.5);
    assert!(run.summary.drift.constraint < 1e-9 && run.summary.drift.so3 < 1e-12);
    assert!(run.summary.min_taut_tension.unwrap() > 0.0);
    let view = last.view(&team);
    for i in 0..N {
        assert!(
            (view.r[i].norm() - 1.0).abs() < 1e-14
                && view.r[i].dot(&view.omega_rope[i]).abs() < 1e-12
        );
    }
    // The view round-trips to the state's bodies.
    let back = TeamState::from_view(&team, &view);
    for i in 0..N {
        assert!((back.vehicles[i].p - last.vehicles[i].p).amax() < 1e-12);
        assert!((back.vehicles[i].v - last.vehicles[i].v).amax() < 1e-12);
    }
}

#[test]
fn teams_of_two_three_and_four_are_built_and_stepped() {
    stepped::<2>(0.6);
    stepped::<3>(0.5);
    stepped::<4>(0.5);
}

#[test]
fn invalid_team_parameters_are_refused() {
    let v = VehicleParams::new(1.0, 1.0, inertia(), rotors());
    assert!(Team::<0>::new(G, M_L, []).is_err());
    assert!(Team::new(G, 0.0, [v]).is_err());
    assert!(Team::new(
        G,
        M_L,
        [
            v,
            VehicleParams {
                rope_length: -1.0,
                ..v
            }
        ]
    )
    .is_err());
    assert!(Team::new(G, M_L, [v, VehicleParams { m: f64::NAN, ..v }]).is_err());
    let team = Team::new(G, M_L, [v, v]).unwrap();
    let mut wind = TeamWind::<2>::default();
    wind.vehicles[1].constant.x = f64::INFINITY;
    assert!(team.with_wind(wind).is_err());
}

/// K = diag(1/mᵢ) + G/m_l of random directions (upper half-space) and masses.
fn random_k(rng: &mut Rng) -> ([f64; 4], [Vector3<f64>; 4], lcp::Mat<4>) {
    let m: [f64; 4] = core::array::from_fn(|_| rng.uniform(0.3, 2.0));
    let r: [Vector3<f64>; 4] = core::array::from_fn(|_| {
        let mut v: Vector3<f64> = rng.unit_vec();
        v.z = v.z.abs() + 0.1;
        v.normalize()
    });
    let m_l = rng.uniform(0.1, 1.0);
    let k = core::array::from_fn(|i| {
        core::array::from_fn(|j| if i == j { 1.0 / m[i] } else { 0.0 } + r[i].dot(&r[j]) / m_l)
    });
    (m, r, k)
}

#[test]
fn the_rope_lcp_matches_enumeration_and_is_complementary() {
    // Murty's pivoting against every active set, on random K and q (some entries negative, so
    // that removing one rope can turn another's force negative), from every start.
    let mut rng = Rng::new(23);
    let (mut worst, mut pivots, mut mixed) = (0.0f64, 0usize, 0usize);
    for case in 0..2000 {
        let (_, _, k) = random_k(&mut rng);
        let q: [f64; 4] = core::array::from_fn(|_| rng.uniform(-1.0, 1.0));
        let within = [true, true, case % 3 != 0, true];
        let start: [bool; 4] = core::array::from_fn(|_| rng.unit() < 0.5);
        let sol = lcp::lcp(&k, &q, &within, &start);
        pivots = pivots.max(sol.pivots);
        let scale = q.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let w = lcp::residual(&k, &sol.x, &q, &within);
        for i in 0..4 {
            if !within[i] {
                assert_eq!(sol.x[i], 0.0);
                continue;
            }
            assert!(
                sol.x[i] >= 0.0 && w[i] >= -1e-12 * scale,
                "case {case}: {sol:?}"
            );
            worst = worst.max((sol.x[i] * w[i]).abs() / (scale * scale));
        }
        // The one solution of a P-matrix LCP: the active set that satisfies every sign.
        let mut found = 0;
        for mask in 0..16u32 {
            let active: [bool; 4] = core::array::from_fn(|i| within[i] && mask >> i & 1 == 1);
            if (0..4).any(|i| !within[i] && mask >> i & 1 == 1) {
                continue;
            }
            let x = lcp::solve_on(&k, &active, &q);
            let w = lcp::residual(&k, &x, &q, &within);
            if (0..4).all(|i| !within[i] || if active[i] { x[i] >= 0.0 } else { w[i] >= 0.0 }) {
                found += 1;
                let d = (0..4).map(|i| (x[i] - sol.x[i]).abs()).fold(0.0, f64::max);
                assert!(d < 1e-12 * scale.max(1.0), "case {case}: {x:?} vs {sol:?}");
            }
        }
        assert!(found >= 1, "case {case}");
        if sol.active.iter().any(|&a| a) && sol.active.iter().zip(&within).any(|(a, w)| *w && !a) {
            mixed += 1;
        }
    }
    println!("2000 LCPs: worst |xᵢwᵢ|/q² {worst:.2e}, at most {pivots} pivots, {mixed} with both taut and slack ropes");
    assert!(worst < 1e-12);
    assert!(mixed > 500);
}

#[test]
fn random_snatches_conserve_momentum_and_leave_no_rope_separating() {
    // N = 4 in random directions with random velocities; a random set of ropes slack at their
    // length and separating: after the joint resolve no rope at its length separates, every
    // impulse pulls (vehicle i's velocity changes by −Pᵢ rᵢ/mᵢ with Pᵢ ≥ 0), the momentum is
    // unchanged and the kinetic energy does not grow.
    let mut rng = Rng::new(7);
    let (mut worst_p, mut worst_s) = (0.0f64, 0.0f64);
    let mut jerked = 0;
    for case in 0..300 {
        let (m, r, _) = random_k(&mut rng);
        let lengths: [f64; 4] = core::array::from_fn(|_| rng.uniform(0.5, 1.5));
        let team = team::<4>(m, lengths);
        let team = Team::new(G, rng.uniform(0.1, 1.0), team.vehicles).unwrap();
        let mut view = TeamState::from_view(&team, &{
            let (x, _) = polygon_hover(&team, 0.5);
            let mut v = x.view(&team);
            v.r = r;
            v.v_l = rng.unit_vec::<3>() * rng.uniform(0.0, 2.0);
            for (w, r) in v.omega_rope.iter_mut().zip(&r) {
                let a: Vector3<f64> = rng.unit_vec();
                *w = (a - r * r.dot(&a)) * rng.uniform(0.0, 2.0);
            }
            v
        });
        let slack: [bool; 4] = core::array::from_fn(|_| rng.unit() < 0.5);
        for i in 0..4 {
            if slack[i] {
                view.taut[i] = false;
                view.vehicles[i].v += r[i] * rng.uniform(0.1, 3.0);
            }
        }
        let before = view;
        let u = [RotorQuadInput::Torque {
            thrust: 10.0,
            torque: Vector3::zeros(),
        }; 4];
        let mut x = before;
        let mut log = Vec::new();
        team.resolve(0.0, &mut x, &u, &TeamForces::zero(), &mut log);
        worst_p = worst_p.max(momentum_error(&team, &before, &x));
        let s = x.separating_speeds();
        let d = x.distances();
        for i in 0..4 {
            let dv = x.vehicles[i].v - before.vehicles[i].v;
            let p = -team.vehicles[i].m * r[i].dot(&dv);
            assert!(p >= -1e-14, "case {case}: rope {i} pushed ({p})");
            assert!((dv + r[i] * (p / team.vehicles[i].m)).amax() < 1e-14);
            if (d[i] - lengths[i]).abs() < 1e-12 {
                worst_s = worst_s.max(s[i]);
            }
            if x.taut[i] {
                assert!(s[i].abs() < 1e-12 && (d[i] - lengths[i]).abs() < 1e-12);
            }
            if !slack[i] && !x.taut[i] {
                jerked += 1;
            }
        }
        assert!(kinetic(&team, &x) <= kinetic(&team, &before) * (1.0 + 1e-14));
        // Consistent with the event function: nothing fires again at once.
        assert!(
            team.event_value(&x, &u).unwrap() >= -1e-9,
            "case {case}: {log:?}"
        );
    }
    println!("300 random snatches: momentum rel err ≤ {worst_p:.2e}, separating speed ≤ {worst_s:.2e} m/s, {jerked} taut ropes jerked slack");
    assert!(worst_p < 1e-12 && worst_s < 1e-12);
    assert!(jerked > 0);
}

#[test]
fn masses_other_than_the_controllers_are_the_plants() {
    // The hover inputs of the nominal masses on a plant whose load is 20 % heavier and whose
    // vehicles are 10 % lighter: the team accelerates at (Σ fᵢ Rᵢe₃ − M' g e₃)/M' as a whole,
    // and the tensions follow the plant's masses, not the statics of the nominal ones.
    let nominal = team::<3>(first(&MASSES), first(&LENGTHS));
    let (x, u) = polygon_hover(&nominal, 0.5);
    let actual = Team::new(
        G,
        1.2 * M_L,
        nominal
            .vehicles
            .map(|v| VehicleParams { m: 0.9 * v.m, ..v }),
    )
    .unwrap();
    let rate = momentum_rate(&actual, &x, &u);
    let force = external_force(&actual, &x, &u);
    let expected_z = MASSES[..3].iter().map(|m| 0.1 * m * G).sum::<f64>() - 0.2 * M_L * G;
    println!(
        "momentum rate {rate}, external force z {:.12} (by hand {expected_z:.12})",
        force.z
    );
    assert!((rate - force).amax() < 1e-12);
    assert!((force.z - expected_z).abs() < 1e-12 && force.xy().amax() < 1e-12);
    let t_nominal = nominal.tensions_at(0.0, &x, &u);
    let t_actual = actual.tensions_at(0.0, &x, &u);
    println!("tensions nominal {t_nominal:?}, actual {t_actual:?}");
    assert!((0..3).all(|i| (t_actual[i] - t_nominal[i]).abs() > 1e-3));
}

#[test]
fn fully_actuated_team_agrees_with_the_rotor_team_and_snatches_alike() {
    // The point-mass plant under the rotor plant's thrust forces Uᵢ = fᵢ Rᵢ e₃ gives the same
    // load and vehicle accelerations and tensions (a swinging state with wind).
    let wind = TeamWind::constant(
        Vector3::new(0.2, 0.1, 0.0),
        [Vector3::new(0.0, 0.3, -0.1); 3],
    );
    let rotor = team::<3>(first(&MASSES), first(&LENGTHS))
        .with_wind(wind)
        .unwrap();
    let point = ForceTeam::new(rotor);
    let (x, u) = swinging(&rotor, 0.7, 1.1);
    let forces = rotor.thrust_forces(&x, &u);
    let (dr, dp) = (
        rotor.derivative(0.3, &x, &u),
        point.derivative(0.3, &x, &forces),
    );
    let mut e = (dr.load - dp.load).amax();
    for (a, b) in dr.vehicles.iter().zip(&dp.vehicles) {
        e = e.max((a.fixed_rows::<6>(0) - b.fixed_rows::<6>(0)).amax());
    }
    let (tr, tp) = (
        rotor.tensions_at(0.3, &x, &u),
        point.tensions_at(0.3, &x, &forces),
    );
    println!("rotor vs point-mass team: accelerations differ by {e:.2e}, tensions {tr:?} / {tp:?}");
    assert!(e < 1e-13);
    assert!((0..3).all(|i| (tr[i] - tp[i]).abs() < 1e-13));
    assert!(dp
        .vehicles
        .iter()
        .all(|v| v.fixed_rows::<10>(6).amax() == 0.0));

    // Hover of point masses, vehicle 0 pushed down at 5 N on [0.1, 0.2) s, then 1.5× its hover
    // force: slack at 0.1, one re-tension, and the momentum ∫(Σ Uᵢ − M g e₃) dt exactly.
    let point = ForceTeam::point_masses(G, M_L, first(&MASSES), first(&LENGTHS)).unwrap();
    let beta: f64 = 0.5;
    let t = M_L * G / (3.0 * beta.cos());
    let (x0, _) = hover(
        &point.team,
        Vector3::new(0.0, 0.0, 2.0),
        &directions(beta),
        &[t; 3],
        &[Vector3::zeros(); 3],
    );
    let dirs = directions::<3>(beta);
    let hover_force: [Vector3<f64>; 3] =
        core::array::from_fn(|i| Vector3::z() * (MASSES[i] * G) + dirs[i] * t);
    assert!(point.derivative(0.0, &x0, &hover_force).load.amax() < 1e-12);
    let input = move |t: f64, _x: &TeamState<3>| -> [Vector3<f64>; 3] {
        let mut u = hover_force;
        if (0.1 - 1e-9..0.2 - 1e-9).contains(&t) {
            u[0] = Vector3::z() * -5.0;
        } else if t >= 0.2 - 1e-9 {
            u[0] *= 1.5;
        }
        u
    };
    let opts = SimOptions {
        t_end: 0.6,
        dt: 1e-3,
        ..SimOptions::default()
    };
    let run = simulate(
        &point,
        &Script(input),
        &Setpoint::new(Vector3::zeros()),
        x0,
        &opts,
    )
    .unwrap();
    let last = run.samples.last().unwrap().state;
    println!("point masses: events {:?}", run.summary.events);
    assert!(matches!(
        run.summary.events[0].kind,
        EventKind::Slack { .. }
    ));
    assert!((run.summary.events[0].t - 0.1).abs() < 1e-9);
    assert_eq!((last.slack_events[0], last.retensions[0]), (1, 1));
    let impulse = (0..600).fold(Vector3::zeros(), |acc, k| {
        let u = input(k as f64 * 1e-3, &x0);
        acc + (u.iter().sum::<Vector3<f64>>() - Vector3::z() * (point.team.total_mass() * G)) * 1e-3
    });
    let p_exact = x0.momentum(&point.team) + impulse;
    let p_err = (last.momentum(&point.team) - p_exact).amax() / p_exact.amax();
    println!("momentum at 0.6 s: rel err {p_err:.2e}");
    assert!(p_err < 1e-10);
}

/// The largest difference of positions and velocities of two team states.
fn state_diff<const N: usize>(a: &TeamState<N>, b: &TeamState<N>) -> f64 {
    let mut d = (a.p_l - b.p_l).amax().max((a.v_l - b.v_l).amax());
    for (x, y) in a.vehicles.iter().zip(&b.vehicles) {
        d = d
            .max((x.p - y.p).amax())
            .max((x.v - y.v).amax())
            .max((x.rot - y.rot).amax())
            .max((x.omega - y.omega).amax());
    }
    d
}

#[test]
fn rk4_on_the_team_converges_at_fourth_order() {
    // Swinging, the vehicles tumbling slowly (Ω ≠ 0 with zero torque: the thrust directions
    // turn), in a gusty wind; 1 s at h, h/2, h/4 without projection: the differences shrink 16×.
    let wind = TeamWind::uniform(&slung_sim::Wind::new(
        Vector3::new(0.1, 0.0, 0.0),
        0.2,
        Vector3::new(0.0, 0.05, 0.0),
        0.1,
    ));
    let team = team::<3>(first(&MASSES), first(&LENGTHS))
        .with_wind(wind)
        .unwrap();
    let (mut x0, u) = swinging(&team, 0.6, 1.1);
    for (i, v) in x0.vehicles.iter_mut().enumerate() {
        v.omega = Vector3::new(0.3, -0.2 + 0.1 * i as f64, 0.4);
    }
    let run = |n: usize| {
        integrate_rk4(
            &mut |t: f64, x: &TeamState<3>| Ok::<_, ()>(team.derivative(t, x, &u)),
            0.0,
            &x0,
            1.0,
            n,
        )
        .unwrap()
    };
    let (a, b, c) = (run(100), run(200), run(400));
    let (e1, e2) = (state_diff(&a, &b), state_diff(&b, &c));
    let tensions = team.tensions_at(1.0, &c, &u);
    println!("RK4 differences {e1:.3e}, {e2:.3e}: ratio {:.2} (order {:.2}); tensions at 1 s {tensions:?}", e1 / e2, (e1 / e2).log2());
    assert!(tensions.iter().all(|t| *t > 0.0));
    assert!((e1 / e2).log2() > 3.7, "{e1:e} {e2:e}");
}

/// The team's closed loop: the team controllers (`slung_runtime::load_team`) flying the team
/// plant (`slung_sim::team::TeamLaw`, feature `team`). Each vehicle the acceptance
/// quadrotor (0.75 kg, J = (0.0053, 0.0049, 0.0098) kg m²) on four rotors of 0–4 N at 0.17 m
/// in X (no lag; rate loop τ 20 ms), the load 1 kg on ropes of 1 m, control at 250 Hz under
/// zero-order hold, the rates interface unless said otherwise; the single vehicle's acceptance
/// gains unchanged (bounded c5, k = 1), the spread s = tan 30° m_l g/N (ropes 30° from
/// vertical at hover: vehicles 0.5 m from the load's vertical, 1.0 / 0.87 / 0.71 m apart for
/// N = 2 / 3 / 4). Each test prints its figures (`-- --nocapture`); all of them together take
/// ~3 s in a debug build.
#[cfg(feature = "team")]
mod acceptance {
    use super::G;
    use nalgebra::{Matrix3, Vector3};
    use slung_runtime::load_team::{n2, n3, n4, Interface, Reference, State};
    use slung_runtime::ControlError;
    use slung_runtime::Observer;
    use slung_sim::driver::{simulate, ControlMode, Method, Run, SimError, SimOptions};
    use slung_sim::ode::Tangent;
    use slung_sim::team::law::rotor_inputs;
    use slung_sim::team::setup::{self, Build, TeamSetup};
    use slung_sim::team::{
        min_vehicle_separation, ForceTeam, Observed, ObservedTeam, TeamCommand, TeamController,
        TeamEstimates, TeamFlight, TeamLaw, TeamState, TeamWind,
    };
    use slung_sim::trajectory::{Setpoint, Trajectory};
    use slung_sim::Circle;

    /// The acceptance team and controllers (`slung_sim::team::setup`): each vehicle the single
    /// vehicle's acceptance quadrotor with rotors of 0–4 N, the 1 kg load on 1 m ropes.
    const START: Vector3<f64> = Vector3::new(0.0, 0.0, 2.0);

    fn plant<const N: usize>(wind: TeamWind<N>) -> ObservedTeam<N> {
        Observed::new(setup::acceptance(G, wind).unwrap())
    }

    type Setup = TeamSetup;

    fn acceptance() -> Setup {
        TeamSetup::acceptance(G)
    }

    /// Control at 250 Hz under zero-order hold, four RK4 steps a period.
    fn opts(t_end: f64) -> SimOptions {
        SimOptions {
            t_end,
            dt: 0.004,
            method: Method::Rk4 { substeps: 4 },
            record_every: 1,
            ..SimOptions::default()
        }
    }

    type TeamRun<const N: usize> = Run<(TeamState<N>, TeamEstimates<N>), TeamCommand<N>>;

    /// What a run did.
    #[derive(Debug)]
    struct Figures {
        /// RMS of ‖p_l − p*‖ over t ≥ `from` (m).
        rmse: f64,
        /// The last time ‖p_l − p*‖ > 1 cm (s).
        settled: f64,
        final_error: f64,
        /// Samples after 2 s with a slack rope, and slack events over the run.
        slack_samples_after_2s: usize,
        slack_events: usize,
        min_separation: f64,
        /// The largest commanded thrust of a vehicle (N; the rotors give ≤ 16 N).
        max_thrust: f64,
        /// The fraction of the samples with a rotor command outside [0, 4 N].
        saturated_fraction: f64,
        max_tilt_deg: f64,
        min_tension: f64,
    }

    fn figures<const N: usize>(plant: &ObservedTeam<N>, run: &TeamRun<N>, from: f64) -> Figures {
        let team = &plant.plant;
        let err = |s: &slung_sim::Sample<_, _>| {
            let x: &(TeamState<N>, TeamEstimates<N>) = &s.state;
            (x.0.p_l - s.reference[0]).norm()
        };
        let late: Vec<f64> = run
            .samples
            .iter()
            .filter(|s| s.t >= from)
            .map(|s| err(s).powi(2))
            .collect();
        let mut f = Figures {
            rmse: (late.iter().sum::<f64>() / late.len() as f64).sqrt(),
            settled: 0.0,
            final_error: err(run.samples.last().unwrap()),
            slack_samples_after_2s: 0,
            slack_events: run.summary.slack_count(),
            min_separation: f64::INFINITY,
            max_thrust: 0.0,
            saturated_fraction: 0.0,
            max_tilt_deg: 0.0,
            min_tension: f64::INFINITY,
        };
        let mut saturated = 0;
        for s in &run.samples {
            let x = &s.state.0;
            let u = rotor_inputs(&s.command.flight);
            if err(s) > 0.01 {
                f.settled = s.t;
            }
            if s.t >= 2.0 && !x.taut.iter().all(|&t| t) {
                f.slack_samples_after_2s += 1;
            }
            f.min_separation = f.min_separation.min(min_vehicle_separation(x));
            if let TeamFlight::Rates { thrust, .. } | TeamFlight::Torque { thrust, .. } =
                s.command.flight
            {
                f.max_thrust = thrust.iter().copied().fold(f.max_thrust, f64::max);
            }
            if (0..N).any(|i| team.saturated(i, &x.vehicles[i], &u[i])) {
                saturated += 1;
            }
            for v in &x.vehicles {
                let tilt = v.rot[(2, 2)].clamp(-1.0, 1.0).acos().to_degrees();
                f.max_tilt_deg = f.max_tilt_deg.max(tilt);
            }
            let t = team.tensions_at(s.t, x, &u);
            f.min_tension = t.iter().copied().fold(f.min_tension, f64::min);
        }
        f.saturated_fraction = saturated as f64 / run.samples.len() as f64;
        f
    }

    /// The load on `traj` from p*(0) + `offset` at p*'s velocity, settled onto the
    /// controller's hover there (ropes along rᵢ*, thrust axes along Uᵢ), the observers at 0.
    fn fly_law<C: TeamController<N>, const N: usize>(
        law: &TeamLaw<C>,
        traj: &dyn Trajectory,
        offset: Vector3<f64>,
        wind: TeamWind<N>,
        t_end: f64,
        from: f64,
    ) -> Result<Figures, SimError> {
        let plant = plant::<N>(wind);
        let jet = traj.jet(0.0);
        let x0 = law
            .settled(&plant.plant, jet[0] + offset, jet[1], &jet)
            .unwrap();
        let run = simulate(&plant, law, traj, (x0, TeamEstimates::ZERO), &opts(t_end))?;
        Ok(figures(&plant, &run, from))
    }

    fn fly<C: Build<N>, const N: usize>(
        setup: &Setup,
        interface: Interface,
        traj: &dyn Trajectory,
        offset: Vector3<f64>,
        wind: TeamWind<N>,
        t_end: f64,
        from: f64,
    ) -> Figures {
        let law = TeamLaw::new(C::build(setup).unwrap(), interface);
        fly_law(&law, traj, offset, wind, t_end, from).unwrap_or_else(|e| panic!("N = {N}: {e}"))
    }

    /// The 1 m circle of period 8 s about [`START`].
    fn circle() -> Circle {
        Circle::new(START, 1.0, 2.0 * core::f64::consts::PI / 8.0)
    }

    /// The circle's bounds (measured: rates RMSE 1.3–1.8e-4 m, torque 3.6–4.3e-5 m, separation
    /// ≥ 0.69 m, thrust ≤ 12.8 N (N = 2: its hover alone takes 12.6 N), no slack, no saturation).
    fn circle_bounds(f: &Figures) -> Result<(), String> {
        let ok = f.rmse <= 1e-3
            && f.slack_samples_after_2s == 0
            && f.slack_events == 0
            && f.min_separation >= 0.6
            && f.max_thrust <= 14.0
            && f.saturated_fraction == 0.0;
        if ok {
            Ok(())
        } else {
            Err(format!("{f:?}"))
        }
    }

    /// 8 s on the circle then its second period: the load's RMSE over 8–16 s.
    fn circle_of<C: Build<N>, const N: usize>(interface: Interface) {
        let f = fly::<C, N>(
            &acceptance(),
            interface,
            &circle(),
            Vector3::zeros(),
            TeamWind::default(),
            16.0,
            8.0,
        );
        println!("N = {N}, circle, {interface}: {f:?}");
        circle_bounds(&f).unwrap();
    }

    #[test]
    fn circle_on_the_rates_interface_within_a_millimetre() {
        circle_of::<n2::Controller, 2>(Interface::Rates);
        circle_of::<n3::Controller, 3>(Interface::Rates);
        circle_of::<n4::Controller, 4>(Interface::Rates);
    }

    #[test]
    fn circle_on_the_torque_interface_within_a_millimetre() {
        circle_of::<n2::Controller, 2>(Interface::Torque);
        circle_of::<n3::Controller, 3>(Interface::Torque);
        circle_of::<n4::Controller, 4>(Interface::Torque);
    }

    /// From `d` m along x of [`START`] to it (a step of the setpoint), 20 s.
    fn offset_of<C: Build<N>, const N: usize>(d: f64) -> Figures {
        let f = fly::<C, N>(
            &acceptance(),
            Interface::Rates,
            &Setpoint::new(START),
            Vector3::x() * d,
            TeamWind::default(),
            20.0,
            15.0,
        );
        println!("N = {N}, {d} m step, rates: {f:?}");
        f
    }

    /// An offset of `d` m settles within 1 cm by `settled` s without a flip, the vehicles apart,
    /// no slack, no saturation, and ends on the setpoint.
    fn offset_settles<C: Build<N>, const N: usize>(d: f64, settled: f64) {
        let f = offset_of::<C, N>(d);
        let ok = f.settled <= settled
            && f.final_error < 1e-6
            && f.max_tilt_deg < 45.0
            && f.min_separation >= 0.6
            && f.slack_events == 0
            && f.saturated_fraction == 0.0;
        assert!(ok, "{f:?}");
    }

    /// Measured: settled within 1 cm after 2.4–3.3 s, tilt ≤ 23°, separation ≥ 0.67 m,
    /// thrust ≤ 13.5 N, no slack, no saturation.
    fn step_of<C: Build<N>, const N: usize>() {
        offset_settles::<C, N>(1.0, 6.0);
    }

    #[test]
    fn one_metre_step_settles_within_a_centimetre() {
        step_of::<n2::Controller, 2>();
        step_of::<n3::Controller, 3>();
        step_of::<n4::Controller, 4>();
    }

    /// Measured: settled within 1 cm after 5.4–6.3 s, tilt ≤ 27°, separation ≥ 0.66 m,
    /// thrust ≤ 13.6 N, no slack, no saturation.
    fn five_metres_of<C: Build<N>, const N: usize>() {
        offset_settles::<C, N>(5.0, 10.0);
    }

    #[test]
    fn five_metre_offset_converges_without_a_flip() {
        five_metres_of::<n2::Controller, 2>();
        five_metres_of::<n3::Controller, 3>();
        five_metres_of::<n4::Controller, 4>();
    }

    /// 0.3 N on the load (x) and 0.5 N on vehicle 0 (y) on the circle: the observers
    /// (`Observer::DEFAULT`) bring the RMSE over 8–16 s from 11–12 cm to 2.2–2.5 mm (measured).
    fn wind_of<C: Build<N>, const N: usize>() {
        let mut w = [Vector3::zeros(); N];
        w[0] = Vector3::new(0.0, 0.5, 0.0);
        let wind = TeamWind::constant(Vector3::new(0.3, 0.0, 0.0), w);
        let off = acceptance();
        let on = Setup {
            observer: Observer::DEFAULT,
            ..off
        };
        let c = circle();
        let z = Vector3::zeros();
        let blind = fly::<C, N>(&off, Interface::Rates, &c, z, wind, 16.0, 8.0);
        let f = fly::<C, N>(&on, Interface::Rates, &c, z, wind, 16.0, 8.0);
        println!("N = {N}, circle in wind, observers off: {blind:?}");
        println!("N = {N}, circle in wind, observers on: {f:?}");
        assert!(blind.rmse > 0.05, "{blind:?}");
        let ok = f.rmse <= 1e-2
            && f.slack_samples_after_2s == 0
            && f.min_separation >= 0.6
            && f.max_thrust <= 14.0
            && f.saturated_fraction == 0.0;
        assert!(ok, "{f:?}");
    }

    #[test]
    fn wind_on_the_load_and_one_vehicle_is_rejected_by_the_observers() {
        wind_of::<n2::Controller, 2>();
        wind_of::<n3::Controller, 3>();
        wind_of::<n4::Controller, 4>();
    }

    /// Point-mass vehicles on the force interface ([`ForceTeam`]): the circle, N = 3.
    #[test]
    fn fully_actuated_team_on_the_force_interface() {
        let plant = Observed::new(ForceTeam::new(plant::<3>(TeamWind::default()).plant));
        let law = TeamLaw::new(
            n3::Controller::build(&acceptance()).unwrap(),
            Interface::Force,
        );
        let c = circle();
        let jet = c.jet(0.0);
        let x0 = law
            .settled(&plant.plant.team, jet[0], jet[1], &jet)
            .unwrap();
        let run = simulate(&plant, &law, &c, (x0, TeamEstimates::ZERO), &opts(16.0)).unwrap();
        let late: Vec<f64> = run
            .samples
            .iter()
            .filter(|s| s.t >= 8.0)
            .map(|s| (s.state.0.p_l - s.reference[0]).norm_squared())
            .collect();
        let rmse = (late.iter().sum::<f64>() / late.len() as f64).sqrt();
        let separation = run
            .samples
            .iter()
            .map(|s| min_vehicle_separation(&s.state.0))
            .fold(f64::INFINITY, f64::min);
        println!(
            "N = 3, circle, force on point masses: RMSE {rmse:.3e} m, separation {separation:.3} m, {} slack events",
            run.summary.slack_count()
        );
        assert!(rmse <= 1e-3 && separation >= 0.6 && run.summary.slack_count() == 0);
    }

    /// A controller fed a wrong view of the team: the ropes' rates with the wrong sign, or
    /// every vehicle level (Rᵢ = I).
    struct Broken<C> {
        inner: C,
        wrong_rate_sign: bool,
    }

    impl<C: TeamController<N>, const N: usize> TeamController<N> for Broken<C> {
        fn command(
            &self,
            interface: Interface,
            s: &State<N>,
            z: &TeamEstimates<N>,
            reference: &Reference,
        ) -> Result<TeamCommand<N>, ControlError> {
            let mut s = *s;
            if self.wrong_rate_sign {
                s.omega = s.omega.map(|w| -w);
            } else {
                s.rot = [Matrix3::identity(); N];
            }
            self.inner.command(interface, &s, z, reference)
        }
    }

    /// The circle's bounds catch a broken controller (N = 3): a wrong state mapping (measured:
    /// the ropes chatter slack, over 10,000 events by 1.7 s) and a wrong load mass (flies,
    /// RMSE 0.17 m) each fail them.
    #[test]
    fn the_circle_bounds_fail_broken_controllers() {
        for wrong_rate_sign in [true, false] {
            let law = TeamLaw::new(
                Broken {
                    inner: n3::Controller::build(&acceptance()).unwrap(),
                    wrong_rate_sign,
                },
                Interface::Rates,
            );
            let f = fly_law(
                &law,
                &circle(),
                Vector3::zeros(),
                TeamWind::default(),
                16.0,
                8.0,
            );
            println!("N = 3, circle, broken (wrong rate sign: {wrong_rate_sign}): {f:?}");
            assert!(f.map_or(true, |f| circle_bounds(&f).is_err()));
        }
        // The controller told a 10 % heavier load: flies, but off the circle's RMSE bound.
        let mut setup = acceptance();
        setup.gains.m_l *= 1.1;
        let law = TeamLaw::new(n3::Controller::build(&setup).unwrap(), Interface::Rates);
        let f = fly_law(
            &law,
            &circle(),
            Vector3::zeros(),
            TeamWind::default(),
            16.0,
            8.0,
        );
        println!("N = 3, circle, the controller's m_l 10 % high: {f:?}");
        assert!(f.map_or(true, |f| circle_bounds(&f).is_err()));
    }

    /// The observers' states ride beside the plant's (`Observed`): held over each control
    /// period (forward Euler) or evaluated in every RK4 stage (continuous mode), the two runs
    /// agree (N = 3, observers on, the calm circle; measured: RMSE 2.7e-4 and 3.0e-4 m, the
    /// final z within 3.0e-3 of each other, ‖z_d‖ ≈ 3.9 m/s²).
    #[test]
    fn observers_integrate_alike_held_and_continuous() {
        let plant = plant::<3>(TeamWind::default());
        let on = Setup {
            observer: Observer::DEFAULT,
            ..acceptance()
        };
        let law = TeamLaw::new(n3::Controller::build(&on).unwrap(), Interface::Rates);
        let c = circle();
        let jet = c.jet(0.0);
        let x0 = law.settled(&plant.plant, jet[0], jet[1], &jet).unwrap();
        let z = [ControlMode::ZeroOrderHold, ControlMode::Continuous].map(|mode| {
            let o = SimOptions { mode, ..opts(16.0) };
            let run = simulate(&plant, &law, &c, (x0, TeamEstimates::ZERO), &o).unwrap();
            let f = figures(&plant, &run, 8.0);
            println!("N = 3, circle, observers on, {mode:?}: {f:?}");
            circle_bounds(&f).unwrap();
            run.samples.last().unwrap().state.1
        });
        let diff = (0..12)
            .map(|k| (z[0].component(k) - z[1].component(k)).abs())
            .fold(0.0, f64::max);
        println!("final z: {:?}; largest difference {diff:.2e}", z[0]);
        assert!(z[0].z_d.norm() > 1.0 && diff < 1e-2, "{z:?}");
    }
}
