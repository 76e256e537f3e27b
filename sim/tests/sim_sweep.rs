//! The robustness sweep of `slung_sim::sweep` on tiny studies (a few seconds in a
//! debug build):
//!
//! - the same seed gives the same tables, whatever the number of threads; another seed with
//!   noise gives other ones;
//! - no mismatch, noise, delay or wind: every run succeeds on both plants;
//! - absurd settings (+300 % load mass, a 0.4 s delay, a plant mass below zero) fail with their
//!   reason, without a panic; invalid configurations are refused with the key;
//! - the wrappers really perturb: the noise is reproducible per instant with the requested
//!   standard deviation, the delay applies the command of k periods before, the wind moves the
//!   centre of mass by f/(m + m_l) and leaves the rope's constraint alone, the inertia mismatch
//!   changes only the rotational dynamics;
//! - curves of the error against each factor come out of a one-at-a-time design;
//! - shards (run k in shard k mod N + 1) partition the runs evenly, and their runs written as
//!   records and read back give the tables of the whole study exactly; putting together a
//!   missing, doubled or misplaced run is refused.
//! - the load_quadrotor plant: its runs are `slung sim`'s (the experiment's final error and
//!   estimation figures, truth-fed and on mocap); the sensors factor's truth level is the study
//!   without it to the bit, its mocap level carries the estimator's figures into the outcomes,
//!   tables (with the levels' names) and shard records; bad levels and combinations are refused
//!   with their key.
//!
//! The figures are printed (`-- --nocapture`).

use nalgebra::{Matrix3, Vector3};
use slung_runtime::{ControlError, Estimates};
use slung_sim::driver::Law;
use slung_sim::plant::Plant;
use slung_sim::sweep::*;
use slung_sim::trajectory::{Jet, JET_LEN};
use slung_sim::*;
use slung_testkit::{amax, nan_max};

/// Both plants, 6 s at 500 Hz from 0.3 m off the setpoint, 2 samples, 5 cm in the last 20 %.
fn tiny() -> SweepConfig {
    SweepConfig {
        seed: 7,
        samples: 2,
        duration: 6.0,
        tolerance: 0.05,
        baseline: Levels::default()
            .with(Factor::Offset, 0.3)
            .with(Factor::Rate, 500.0),
        ..SweepConfig::default()
    }
}

fn noisy_tiny() -> SweepConfig {
    SweepConfig {
        duration: 3.0,
        plants: vec![PlantKind::Rope],
        factors: vec![
            (Factor::NoisePosition, vec![0.002]),
            (Factor::Gust, vec![0.05]),
        ],
        ..tiny()
    }
}

#[test]
fn same_seed_same_tables_whatever_the_threads() {
    let c = noisy_tiny();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let a = one.install(|| run_sweep(&c, &|| {}).unwrap());
    // The progress callback is called once per run.
    let count = std::sync::atomic::AtomicUsize::new(0);
    let b = run_sweep(&c, &|| {
        count.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    })
    .unwrap();
    assert_eq!(count.into_inner(), b.runs.len());
    assert_eq!(b.runs.len(), run_count(&c));
    assert_eq!(a.settings_table(), b.settings_table());
    assert_eq!(a.runs_table(), b.runs_table());
    assert_eq!(a.markdown(), b.markdown());
    println!("{}", a.markdown());
    // Another seed draws other noise: the errors differ.
    let other = run_sweep(&SweepConfig { seed: 8, ..c }, &|| {}).unwrap();
    assert_ne!(a.runs_table(), other.runs_table());
}

#[test]
fn nominal_settings_succeed_on_both_plants() {
    let r = run_sweep(&tiny(), &|| {}).unwrap();
    assert_eq!(r.settings.len(), 2);
    for s in &r.summaries {
        println!(
            "{}: {}/{} succeeded, mean e {:.2e} m, max e {:.2e} m, min tension {:.2} m/s²",
            s.setting.plant.name(),
            s.successes,
            s.runs,
            s.mean_error,
            s.max_error,
            s.min_tension
        );
        assert_eq!(s.successes, s.runs);
        assert!(s.failures.is_empty());
        assert!(s.max_error < 0.05 && s.min_tension > 0.0);
        assert_eq!(s.slack_runs, 0);
    }
    for run in &r.runs {
        assert!(run.success() && run.completed());
        assert!((run.t_reached - 6.0).abs() < 1e-12);
    }
}

#[test]
fn absurd_settings_fail_with_a_reason_and_never_panic() {
    let c = SweepConfig {
        samples: 1,
        duration: 3.0,
        design: Design::List(vec![
            Levels::default().with(Factor::MismatchLoadMass, 3.0),
            Levels::default().with(Factor::Delay, 200.0),
        ]),
        ..tiny()
    };
    let r = run_sweep(&c, &|| {}).unwrap();
    assert_eq!(r.runs.len(), 4);
    for run in &r.runs {
        let s = &r.settings[run.setting];
        let f = run.failure.as_ref().expect("an absurd setting fails");
        println!(
            "{} (m_l {:+.0} %, delay {}): {} — {f}",
            s.plant.name(),
            100.0 * s.levels.get(Factor::MismatchLoadMass),
            s.levels.get(Factor::Delay),
            f.label()
        );
        assert!(Failure::LABELS.contains(&f.label()));
    }
    for s in &r.summaries {
        assert_eq!(s.successes, 0);
        assert!(!s.failures.is_empty());
    }
    // The tables hold the reasons.
    let t = r.runs_table();
    let reason = t.header.iter().position(|h| h == "reason").unwrap();
    assert!(t.rows.iter().all(|row| !row[reason].is_empty()));

    // A plant parameter below zero (reachable through the jitter) is an invalid plant.
    let setting = Setting {
        plant: PlantKind::Quadrotor,
        levels: Levels::default().with(Factor::MismatchVehicleMass, -1.5),
    };
    let out = run_one(&tiny(), 0, &setting, 0);
    assert!(
        matches!(out.failure, Some(Failure::InvalidPlant(_))),
        "{out:?}"
    );
    assert!(!out.completed() && out.mean_error.is_nan());
    let setting = Setting {
        plant: PlantKind::Quadrotor,
        levels: Levels::default().with(Factor::MismatchInertia, -1.5),
    };
    assert_eq!(
        run_one(&tiny(), 0, &setting, 0).failure.unwrap().label(),
        "invalid plant"
    );
}

#[test]
fn invalid_configurations_are_refused_with_the_key() {
    let bad = |c: SweepConfig| c.validate().unwrap_err().key;
    assert_eq!(
        bad(SweepConfig {
            samples: 0,
            ..tiny()
        }),
        "samples"
    );
    assert_eq!(
        bad(SweepConfig {
            factors: vec![(Factor::Delay, vec![1.5])],
            ..tiny()
        }),
        "factors.delay"
    );
    assert_eq!(
        bad(SweepConfig {
            factors: vec![(Factor::MismatchLoadMass, vec![-1.0])],
            ..tiny()
        }),
        "factors.mismatch_m_l"
    );
    assert_eq!(
        bad(SweepConfig {
            window: 0.0,
            ..tiny()
        }),
        "criteria.window"
    );
    assert_eq!(
        bad(SweepConfig {
            plants: vec![],
            ..tiny()
        }),
        "plants"
    );
    let e = run_sweep(
        &SweepConfig {
            baseline: Levels::default().with(Factor::Rate, 0.0),
            ..tiny()
        },
        &|| {},
    )
    .unwrap_err();
    assert_eq!(e.key, "baseline.rate");
    println!("{e}");
}

#[test]
fn designs_and_curves() {
    let c = SweepConfig {
        samples: 1,
        duration: 2.0,
        factors: vec![
            (Factor::MismatchInertia, vec![-0.2, 0.2]),
            (Factor::Offset, vec![0.1, 0.3, 0.6]),
        ],
        ..tiny()
    };
    // One at a time: the baseline, then each level; the inertia only on the quadrotor, the
    // baseline offset 0.3 not repeated.
    let s = c.settings();
    assert_eq!(s.len(), 2 + 2 + 2 * 2);
    assert_eq!(
        c.varied_factors(),
        vec![Factor::MismatchInertia, Factor::Offset]
    );
    // The grid: 3 × 3 combinations, the rope plant only at the baseline inertia.
    let g = SweepConfig {
        design: Design::Grid,
        ..c.clone()
    };
    assert_eq!(g.settings().len(), 2 * 3 + 3);
    let r = run_sweep(&c, &|| {}).unwrap();
    let curves = r.curves();
    for cv in &curves {
        println!(
            "{} on {}: {:?}",
            cv.factor.key(),
            cv.plant.name(),
            cv.points
                .iter()
                .map(|p| (p.level, p.mean_error))
                .collect::<Vec<_>>()
        );
        assert!(cv.slice);
        assert!(cv.points.windows(2).all(|w| w[0].level < w[1].level));
    }
    let keys: Vec<_> = curves.iter().map(|c| (c.factor, c.plant)).collect();
    assert_eq!(
        keys,
        vec![
            (Factor::MismatchInertia, PlantKind::Quadrotor),
            (Factor::Offset, PlantKind::Rope),
            (Factor::Offset, PlantKind::Quadrotor),
        ]
    );
    assert_eq!(curves[0].points.len(), 3);
    assert_eq!(curves[1].points.len(), 3);
    // The Markdown table shows the varied factors only.
    let md = r.markdown_table();
    assert_eq!(md.header[2..4], ["mismatch_inertia", "offset"]);
    assert_eq!(md.rows.len(), r.settings.len());
}

// ---------------------------------------------------------------------------------------------
// The wrappers
// ---------------------------------------------------------------------------------------------

fn model() -> RopeModel {
    RopeModel {
        g: 9.81,
        m: 1.0,
        m_l: 0.3,
        rope_length: 1.0,
    }
}

fn hanging() -> RopeState {
    RopeState::from_load(
        &model(),
        &slung_runtime::load::State {
            p_l: Vector3::new(0.0, 0.0, 2.0),
            v_l: Vector3::zeros(),
            r_l: Vector3::z(),
            omega_l: Vector3::zeros(),
        },
    )
}

#[test]
fn noise_is_reproducible_with_the_requested_deviation() {
    for kind in [NoiseKind::Gaussian, NoiseKind::Uniform] {
        let noise = MeasurementNoise {
            kind,
            position: 0.01,
            velocity: 0.1,
            seed: 3,
        };
        assert_eq!(noise.errors(0.25), noise.errors(0.25));
        assert_ne!(noise.errors(0.25), noise.errors(0.251));
        let n = 20_000;
        let (mut sp, mut sv, mut mean, mut max) = (0.0, 0.0, 0.0, 0.0f64);
        for k in 0..n {
            let e = noise.errors(k as f64 * 1e-3);
            sp += e.p.norm_squared() + e.p_l.norm_squared();
            sv += e.v.norm_squared() + e.v_l.norm_squared();
            mean += e.p.x;
            max = nan_max(max, amax(e.p.as_slice()));
        }
        let (sp, sv) = ((sp / (6 * n) as f64).sqrt(), (sv / (6 * n) as f64).sqrt());
        println!(
            "{kind:?}: σ_p {sp:.5} m, σ_v {sv:.4} m/s, mean {:.1e}, max |e_p| {max:.4}",
            mean / n as f64
        );
        assert!((sp / 0.01 - 1.0).abs() < 0.02 && (sv / 0.1 - 1.0).abs() < 0.02);
        assert!((mean / n as f64).abs() < 3e-4);
        if kind == NoiseKind::Uniform {
            assert!(max <= 0.01 * 3f64.sqrt());
        }
    }

    // Through the law: the controller sees the noisy state, the command changes, the same
    // instant gives the same command.
    let controller = slung_runtime::load::Controller::new(SweepConfig::default().params).unwrap();
    let plant = RopePlant::new(model()).unwrap();
    let mut jet: Jet = [Vector3::zeros(); JET_LEN];
    jet[0] = Vector3::new(0.0, 0.0, 2.0);
    let noisy = Noisy {
        law: controller,
        noise: MeasurementNoise {
            kind: NoiseKind::Gaussian,
            position: 0.01,
            velocity: 0.0,
            seed: 1,
        },
    };
    let x = hanging();
    let clean = controller
        .command(&plant, 0.5, &x, &Estimates::ZERO, &jet)
        .unwrap();
    let a = noisy
        .command(&plant, 0.5, &x, &Estimates::ZERO, &jet)
        .unwrap();
    let b = noisy
        .command(&plant, 0.5, &x, &Estimates::ZERO, &jet)
        .unwrap();
    assert_eq!(a, b);
    let d = (a.vehicle_force - clean.vehicle_force).norm();
    println!("1 cm position noise changes U by {d:.3} N");
    assert!(d > 1e-3);
    // Zero noise is the law itself.
    let quiet = Noisy {
        law: controller,
        noise: MeasurementNoise {
            position: 0.0,
            ..noisy.noise
        },
    };
    assert_eq!(
        quiet
            .command(&plant, 0.5, &x, &Estimates::ZERO, &jet)
            .unwrap(),
        clean
    );
}

/// A "controller" whose input is (t, 0, 0) (the rope plant's vehicle force).
struct Clock;

impl Law<RopePlant> for Clock {
    type Command = Vector3<f64>;
    fn command(
        &self,
        _: &RopePlant,
        t: f64,
        _: &RopeState,
        _: &slung_runtime::Estimates,
        _: &Jet,
    ) -> Result<Vector3<f64>, ControlError> {
        Ok(Vector3::new(t, 0.0, 0.0))
    }
    fn input(&self, c: &Vector3<f64>) -> Vector3<f64> {
        *c
    }
    fn lyapunov(_: &Vector3<f64>) -> (f64, f64) {
        (0.0, 0.0)
    }
}

#[test]
fn delay_applies_the_command_of_k_periods_before() {
    let plant = RopePlant::new(model()).unwrap();
    let jet: Jet = [Vector3::zeros(); JET_LEN];
    let x = hanging();
    let dt = 0.01;
    let delayed = Delayed::new(Clock, 3);
    for k in 0..10 {
        let t = k as f64 * dt;
        let c = delayed
            .command(&plant, t, &x, &Estimates::ZERO, &jet)
            .unwrap();
        // A second evaluation at the same instant (a rope event) replaces the first.
        let c2 = delayed
            .command(&plant, t, &x, &Estimates::ZERO, &jet)
            .unwrap();
        assert_eq!(c, c2);
        assert_eq!(c.command.x, t);
        let expect = if k < 3 { 0.0 } else { (k - 3) as f64 * dt };
        assert_eq!(Law::<RopePlant>::input(&delayed, &c).x, expect, "k = {k}");
    }
    let none = Delayed::new(Clock, 0);
    let c = none
        .command(&plant, 0.7, &x, &Estimates::ZERO, &jet)
        .unwrap();
    assert_eq!(c.input.x, 0.7);

    // In closed loop: a delay changes the run, and at 0 it does not.
    let base = tiny();
    let setting = |delay: f64| Setting {
        plant: PlantKind::Rope,
        levels: base.baseline.with(Factor::Delay, delay),
    };
    let r0 = run_one(&base, 0, &setting(0.0), 0);
    let r10 = run_one(&base, 0, &setting(10.0), 0);
    println!(
        "rope, 0.3 m offset, 6 s: mean final-window error {:.2e} m without delay, {:.2e} m \
         with 10 periods (20 ms)",
        r0.mean_error, r10.mean_error
    );
    assert_ne!(r0.mean_error, r10.mean_error);
    assert!(r10.success());
}

#[test]
fn wind_pushes_the_centre_of_mass_and_keeps_the_rope_constraint() {
    let m = model();
    let rope = RopePlant::new(m).unwrap();
    let quad = Quadrotor::new(m, AttitudeLoop::default()).unwrap();
    let hover = Vector3::z() * ((m.m + m.m_l) * m.g);
    let f = Vector3::new(0.6, -0.2, 0.1);
    let x = {
        // Swinging, so that the rope's velocity terms are not zero.
        let mut x = hanging();
        x.bodies.v_l = Vector3::new(0.3, 0.1, 0.0);
        x
    };
    // The rope plant without wind is the plant; with wind the centre of mass accelerates by
    // f/(m + m_l) more, and z̈ᵀz + ‖ż‖² stays 0.
    let windy = Windy { plant: rope };
    let still = WindInput {
        input: hover,
        load_force: Vector3::zeros(),
        vehicle_force: Vector3::zeros(),
    };
    let blown = WindInput {
        input: hover,
        load_force: f,
        vehicle_force: Vector3::zeros(),
    };
    let d0 = rope.derivative(0.0, &x, &hover);
    assert_eq!(windy.derivative(0.0, &x, &still), d0);
    let d1 = windy.derivative(0.0, &x, &blown);
    let acc = |d: &nalgebra::SVector<f64, 12>| {
        (
            Vector3::new(d[3], d[4], d[5]),
            Vector3::new(d[9], d[10], d[11]),
        )
    };
    let ((a0, al0), (a1, al1)) = (acc(&d0), acc(&d1));
    let cm = |a: Vector3<f64>, al: Vector3<f64>| (a * m.m + al * m.m_l) / (m.m + m.m_l);
    let extra = cm(a1, al1) - cm(a0, al0);
    assert!(
        amax((extra - f / (m.m + m.m_l)).as_slice()) < 1e-12,
        "{extra}"
    );
    let b = &x.bodies;
    let (z, zd) = (b.p - b.p_l, b.v - b.v_l);
    assert!(((a1 - al1).dot(&z) + zd.norm_squared()).abs() < 1e-12);
    // The tension and the event function see the wind: pulling the load down raises it.
    let down = WindInput {
        input: hover,
        load_force: -Vector3::z(),
        vehicle_force: Vector3::zeros(),
    };
    let t0 = windy.tension(&x, &still).unwrap();
    let t1 = windy.tension(&x, &down).unwrap();
    println!("tension {t0:.4} m/s² without wind, {t1:.4} m/s² with 1 N down on the load");
    assert!(t1 > t0);
    assert_eq!(windy.event_value(&x, &still), rope.event_value(&x, &hover));

    // The quadrotor the same way.
    let qx = QuadrotorState::from_load(&m, &rope_load(&x), 0.0);
    let wq = Windy { plant: quad };
    assert_eq!(
        wq.derivative(0.0, &qx, &still),
        quad.derivative(0.0, &qx, &hover)
    );
    let q0 = quad.derivative(0.0, &qx, &hover);
    let q1 = wq.derivative(0.0, &qx, &blown);
    let qa = |d: &nalgebra::SVector<f64, 18>| {
        (
            Vector3::new(d[3], d[4], d[5]),
            Vector3::new(d[15], d[16], d[17]),
        )
    };
    let ((a0, al0), (a1, al1)) = (qa(&q0), qa(&q1));
    assert!(amax((cm(a1, al1) - cm(a0, al0) - f / (m.m + m.m_l)).as_slice()) < 1e-12);
    // Rotation unaffected by the wind at this instant.
    assert_eq!(q0.fixed_rows::<6>(6), q1.fixed_rows::<6>(6));

    // In closed loop a constant wind leaves a steady-state error the controller does not
    // remove (it has no integral action).
    let base = tiny();
    let setting = Setting {
        plant: PlantKind::Rope,
        levels: base.baseline.with(Factor::Wind, 0.05),
    };
    let r = run_one(&base, 0, &setting, 0);
    println!(
        "0.05 N constant wind on the load: final error {:.1} mm",
        r.final_error * 1e3
    );
    assert!(r.final_error > 0.01);
}

fn rope_load(x: &RopeState) -> slung_runtime::load::State {
    model().load_state(&x.bodies)
}

#[test]
fn inertia_mismatch_changes_only_the_rotation() {
    let m = model();
    let quad = Quadrotor::new(m, AttitudeLoop::default()).unwrap();
    let j = AttitudeLoop::default().inertia;
    assert_eq!(quad.vehicle_inertia(), j);
    let same = quad.with_vehicle_inertia(j).unwrap();
    assert_eq!(same, quad);
    let heavy = quad.with_vehicle_inertia(j * 1.3).unwrap();
    let mut x = QuadrotorState::from_load(&m, &rope_load(&hanging()), 0.0);
    x.omega = Vector3::new(0.5, -0.3, 0.2);
    let u = Vector3::new(1.0, 0.5, 13.0);
    let (d0, d1) = (quad.derivative(0.0, &x, &u), heavy.derivative(0.0, &x, &u));
    assert_eq!(d0.fixed_rows::<9>(0), d1.fixed_rows::<9>(0));
    assert_eq!(d0.fixed_rows::<6>(12), d1.fixed_rows::<6>(12));
    assert!((d0.fixed_rows::<3>(9) - d1.fixed_rows::<3>(9)).norm() > 1e-3);
    assert!(quad.with_vehicle_inertia(-Matrix3::identity()).is_err());
}

// ---------------------------------------------------------------------------------------------
// The adaptive law beside the thesis's (issue 12)
// ---------------------------------------------------------------------------------------------

/// The rope plant, 8 s at 250 Hz from 0.3 m off the setpoint, 2 samples, 2 cm in the last 20 %,
/// under both laws.
fn two_laws() -> SweepConfig {
    SweepConfig {
        seed: 5,
        samples: 2,
        duration: 8.0,
        tolerance: 0.02,
        plants: vec![PlantKind::Rope],
        laws: vec![LawKind::Thesis, LawKind::Adaptive],
        baseline: Levels::default()
            .with(Factor::Offset, 0.3)
            .with(Factor::Rate, 250.0),
        ..SweepConfig::default()
    }
}

/// A run without the field that names its law, as text (NaN fields compare equal).
fn lawless(r: &RunOutcome) -> String {
    format!(
        "{:?}",
        RunOutcome {
            law: LawKind::Thesis,
            ..r.clone()
        }
    )
}

#[test]
fn two_laws_in_one_sweep_share_the_random_draws() {
    let noisy = SweepConfig {
        duration: 3.0,
        factors: vec![
            (Factor::NoisePosition, vec![0.002]),
            (Factor::Gust, vec![0.05]),
            (Factor::MismatchLoadMass, vec![0.1]),
        ],
        ..two_laws()
    };
    let r = run_sweep(&noisy, &|| {}).unwrap();
    assert_eq!(r.runs.len(), r.settings.len() * 2 * noisy.samples);
    assert_eq!(r.runs.len(), run_count(&noisy));
    // Setting by setting, law by law, sample by sample.
    for (k, s) in r.summaries.iter().enumerate() {
        assert_eq!(s.law, noisy.laws[k % 2]);
        assert!(r.runs_of(k).iter().all(|run| run.law == s.law));
    }
    // The tables name the law; a thesis-only study's do not.
    for t in [r.settings_table(), r.runs_table()] {
        let law = t.header.iter().position(|h| h == "law").unwrap();
        assert!(t.header.iter().any(|h| h == "max_d_hat_m_s2"));
        let names: Vec<&str> = t.rows.iter().map(|row| row[law].as_str()).collect();
        assert!(names.contains(&"thesis") && names.contains(&"adaptive"));
    }
    assert!(r.markdown().contains("thesis: success") && r.markdown().contains("## Laws"));
    let alone = SweepConfig {
        laws: vec![LawKind::Thesis],
        ..noisy.clone()
    };
    let a = run_sweep(&alone, &|| {}).unwrap();
    assert!(!a.runs_table().header.iter().any(|h| h == "law"));
    assert!(!a.markdown().contains("## Laws"));
    // Adding a law leaves the thesis's runs as they were.
    let thesis: Vec<&RunOutcome> = r.runs.iter().filter(|x| x.law == LawKind::Thesis).collect();
    assert_eq!(thesis.len(), a.runs.len());
    for (x, y) in thesis.iter().zip(&a.runs) {
        assert_eq!(format!("{x:?}"), format!("{y:?}"));
    }
    // An "adaptive" law without gains is the thesis's: with the same noise, gusts and offsets
    // its runs are the thesis's bit for bit.
    let off = SweepConfig {
        adaptive: slung_runtime::Observer {
            k_d: 0.0,
            k_a: 0.0,
            ..ADAPTIVE_OBSERVER
        },
        ..noisy
    };
    let z = run_sweep(&off, &|| {}).unwrap();
    for pair in z.runs.chunks(2 * off.samples) {
        let (t, ad) = pair.split_at(off.samples);
        for (x, y) in t.iter().zip(ad) {
            assert_eq!((x.law, y.law), (LawKind::Thesis, LawKind::Adaptive));
            assert_eq!(lawless(x), lawless(y));
        }
    }
    // With the gains the noisy runs differ.
    assert_ne!(lawless(&r.runs[2 * 2]), lawless(&r.runs[2 * 2 + 2]));
}

#[test]
fn adaptive_law_removes_the_steady_error_of_a_constant_wind_on_the_load() {
    let c = SweepConfig {
        factors: vec![(Factor::Wind, vec![0.3])],
        ..two_laws()
    };
    let r = run_sweep(&c, &|| {}).unwrap();
    let windy = |law| {
        r.summaries
            .iter()
            .find(|s| s.law == law && s.setting.levels.get(Factor::Wind) == 0.3)
            .unwrap()
    };
    let (thesis, adaptive) = (windy(LawKind::Thesis), windy(LawKind::Adaptive));
    println!(
        "0.3 N on the load: steady error {:.1} mm (thesis), {:.3} mm (adaptive)",
        thesis.mean_error * 1e3,
        adaptive.mean_error * 1e3
    );
    // 0.3 N on 0.3 kg: the thesis's law settles about 0.35 m off; the observer takes d̂ ≈ 1 m/s².
    assert_eq!(thesis.successes, 0);
    assert!(thesis.mean_error > 0.2, "{}", thesis.mean_error);
    assert_eq!(adaptive.successes, adaptive.runs);
    assert!(adaptive.max_error < 0.02, "{}", adaptive.max_error);
    let (d, _) = adaptive.max_estimate.unwrap();
    assert!((0.9..1.2).contains(&d), "max ‖d̂‖ = {d}");
    assert_eq!(thesis.max_estimate, Some((0.0, 0.0)));
}

#[test]
fn estimates_stay_within_their_bounds() {
    // Winds beyond what the bounds can hold (1.5 N on 0.3 kg: 5 m/s² > d_max = 2.5 m/s²;
    // 4 N on the 1 kg vehicle > a_max) push the estimates onto their bounds.
    let c = SweepConfig {
        duration: 4.0,
        laws: vec![LawKind::Adaptive],
        plants: PlantKind::ALL.to_vec(),
        factors: vec![
            (Factor::Wind, vec![-1.5, 0.5]),
            (Factor::WindVehicle, vec![4.0]),
            (Factor::Gust, vec![0.5]),
            (Factor::MismatchLoadMass, vec![0.3]),
        ],
        ..two_laws()
    };
    let r = run_sweep(&c, &|| {}).unwrap();
    let (d, a) = max_estimate(&r.runs).unwrap();
    println!("max ‖d̂‖ = {d} (d_max = 2.5), max ‖â‖ = {a} (a_max = 3)");
    assert!(r.runs.iter().all(|run| run.max_estimate.is_some()));
    assert!(c.estimates_within_bounds((d, a)), "{d}, {a}");
    assert!(
        d > 0.9 * c.adaptive.d_max && a > 0.9 * c.adaptive.a_max,
        "{d}, {a}"
    );
    assert!(r.markdown().contains("within the bounds"));
    assert!(!c.estimates_within_bounds((c.adaptive.d_max * 1.001, 0.0)));
}

#[test]
fn settling_time_after_a_step() {
    let trace = |errors: &[f64]| -> Vec<(f64, f64)> {
        errors
            .iter()
            .enumerate()
            .map(|(i, &e)| (i as f64, e))
            .collect()
    };
    // Out at t = 3 and 4 after a step at t = 2, within from t = 5 on.
    let t = trace(&[0.5, 0.0, 0.0, 0.3, 0.2, 0.01, 0.0]);
    assert_eq!(settle_time(&t, 2.0, 0.1), Some(3.0));
    // Never out after the step (before it does not count).
    assert_eq!(settle_time(&t, 5.0, 0.1), Some(0.0));
    // Out at the end: it never settles.
    assert_eq!(settle_time(&trace(&[0.0, 0.3, 0.0, 0.3]), 1.0, 0.1), None);
    assert_eq!(settle_time(&t, 10.0, 0.1), None);

    // In closed loop: 0.3 N switched on at t = 3 s, once the load has come to the setpoint; the
    // adaptive law gets back within 2 cm, the thesis's never does.
    let c = SweepConfig {
        duration: 10.0,
        wind_step: Some(3.0),
        factors: vec![(Factor::Wind, vec![0.3])],
        ..two_laws()
    };
    let r = run_sweep(&c, &|| {}).unwrap();
    for run in &r.runs {
        let windy = r.settings[run.setting].levels.get(Factor::Wind) != 0.0;
        match (windy, run.law) {
            (false, _) => assert_eq!(run.settle_after_step, Some(0.0)),
            (true, LawKind::Thesis) => assert_eq!(run.settle_after_step, None),
            (true, LawKind::Adaptive) => {
                let t = run.settle_after_step.unwrap();
                println!(
                    "adaptive: back within 2 cm {t:.2} s after the step (max error after it \
                     {:.1} mm)",
                    run.peak_after_step * 1e3
                );
                assert!(t > 0.5 && t < 5.0, "{t}");
                assert!(run.peak_after_step > 0.02);
            }
        }
    }
    let t = r.runs_table();
    assert!(t.header.iter().any(|h| h == "settle_after_step_s"));
    assert!(r.markdown().contains("## Wind step"));
    assert!(SweepConfig {
        wind_step: Some(10.0),
        ..c
    }
    .validate()
    .is_err());
}

#[test]
fn shards_partition_the_runs_evenly() {
    for n in 1..=5 {
        for total in 0..23 {
            let parts: Vec<Vec<usize>> = (1..=n)
                .map(|i| Shard::new(i, n).unwrap().runs(total))
                .collect();
            let mut all: Vec<usize> = parts.concat();
            all.sort();
            assert_eq!(
                all,
                (0..total).collect::<Vec<_>>(),
                "{n} shards, {total} runs"
            );
            let sizes: Vec<usize> = parts.iter().map(Vec::len).collect();
            let (lo, hi) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
            assert!(hi - lo <= 1, "{sizes:?}");
            for (i, p) in parts.iter().enumerate() {
                assert!(p.iter().all(|&k| Shard::new(i + 1, n).unwrap().contains(k)));
            }
        }
    }
    assert_eq!("2/3".parse::<Shard>(), Ok(Shard { index: 2, count: 3 }));
    assert_eq!(Shard::new(2, 3).unwrap().to_string(), "2/3");
    for bad in ["0/3", "4/3", "1/0", "3", "a/3", "1/3/1", "-1/3", ""] {
        assert!(bad.parse::<Shard>().is_err(), "{bad}");
    }
}

/// Both laws on the rope, a wind step, a setting that fails early: every kind of field.
fn shardable() -> SweepConfig {
    SweepConfig {
        duration: 3.0,
        wind_step: Some(1.0),
        design: Design::List(vec![
            Levels::default()
                .with(Factor::Offset, 0.3)
                .with(Factor::Rate, 250.0)
                .with(Factor::Wind, 0.3),
            Levels::default().with(Factor::Delay, 200.0),
        ]),
        ..two_laws()
    }
}

#[test]
fn shards_through_records_give_the_whole_study_exactly() {
    let c = shardable();
    let whole = run_sweep(&c, &|| {}).unwrap();
    assert!(
        whole.runs.iter().any(|r| !r.completed()),
        "a run ends early"
    );
    assert!(whole.runs.iter().any(|r| r.settle_after_step.is_some()));
    let total = run_count(&c);
    let mut records: Vec<Vec<String>> = Vec::new();
    for i in 1..=3 {
        let indices = Shard::new(i, 3).unwrap().runs(total);
        let runs = run_some(&c, &indices, &|| {}).unwrap();
        for (&k, r) in indices.iter().zip(&runs) {
            // As text: NaN fields compare equal.
            assert_eq!(format!("{r:?}"), format!("{:?}", whole.runs[k]), "run {k}");
            records.push(shard::record(k, r));
        }
    }
    let back: Vec<(usize, RunOutcome)> = records
        .iter()
        .map(|rec| shard::from_record(rec).unwrap())
        .collect();
    for ((k, r), rec) in back.iter().zip(&records) {
        assert_eq!(&shard::record(*k, r), rec, "a record reads back as itself");
        assert_eq!(r.completed(), whole.runs[*k].completed());
        assert_eq!(r.success(), whole.runs[*k].success());
    }
    let merged = shard::assemble(&c, back.clone()).unwrap();
    assert_eq!(merged.settings_table(), whole.settings_table());
    assert_eq!(merged.runs_table(), whole.runs_table());
    assert_eq!(merged.markdown(), whole.markdown());
    assert_eq!(
        format!("{:?}", merged.curves()),
        format!("{:?}", whole.curves())
    );

    let without = |k: usize| -> Vec<(usize, RunOutcome)> {
        back.iter().filter(|(j, _)| *j != k).cloned().collect()
    };
    let e = shard::assemble(&c, without(3)).err().unwrap();
    assert!(e.contains("run 3 of 8 is missing"), "{e}");
    let e = shard::assemble(&c, without(total - 1)).err().unwrap();
    assert!(e.contains("missing"), "{e}");
    let mut twice = back.clone();
    twice.push(back[0].clone());
    let e = shard::assemble(&c, twice).err().unwrap();
    assert!(e.contains("given twice"), "{e}");
    let mut moved = without(1);
    moved.push((1, back.iter().find(|(k, _)| *k == 0).unwrap().1.clone()));
    let e = shard::assemble(&c, moved).err().unwrap();
    assert!(e.contains("run 1 is not"), "{e}");
}

#[test]
fn the_config_hash_tells_studies_apart() {
    let c = shardable();
    assert_eq!(config_hash(&c), config_hash(&c.clone()));
    assert_eq!(config_hash(&c).len(), 16);
    let other = SweepConfig {
        seed: 6,
        ..c.clone()
    };
    assert_ne!(config_hash(&c), config_hash(&other));
    let other = SweepConfig {
        tolerance: c.tolerance * (1.0 + f64::EPSILON),
        ..c.clone()
    };
    assert_ne!(config_hash(&c), config_hash(&other));
}

/// The load_quadrotor plant on a circle at 250 Hz, 6 s from 0.1 m off, one sample.
fn sensing() -> SweepConfig {
    SweepConfig {
        seed: 3,
        samples: 1,
        duration: 6.0,
        window: 0.3,
        tolerance: 0.1,
        record_rate: 50.0,
        plants: vec![PlantKind::LoadQuadrotor],
        reference: Reference::Circle {
            center: Vector3::new(0.0, 0.0, 2.0),
            radius: 1.0,
            rate: 0.5,
        },
        baseline: Levels::default()
            .with(Factor::Offset, 0.1)
            .with(Factor::Rate, 250.0),
        factors: vec![(Factor::Sensors, vec![0.0, 1.0])],
        ..SweepConfig::default()
    }
}

#[test]
fn sensors_factor_runs_the_rope_estimator_and_reports_its_figures() {
    let c = sensing();
    let r = run_sweep(&c, &|| {}).unwrap();
    assert_eq!(r.settings.len(), 2, "truth (the baseline) and mocap");
    let (truth, mocap) = (&r.runs[0], &r.runs[1]);
    println!("truth: {truth:?}\nmocap: {mocap:?}");
    assert!(truth.success() && mocap.success(), "{truth:?}\n{mocap:?}");
    assert_eq!(truth.estimation, None, "a truth-fed run has no estimator");
    let e = mocap.estimation.expect("the estimator's figures");
    assert!(
        e.rope_angle_rms_deg > 0.0 && e.rope_angle_rms_deg < 2.0,
        "{e:?}"
    );
    assert!(
        e.load_position_rms_m > 0.0 && e.load_position_rms_m < 0.05,
        "{e:?}"
    );
    assert!(e.nees_mean.is_finite() && e.nees_mean > 0.0, "{e:?}");
    assert_eq!(r.summaries[1].estimation, Some(e), "one run: its figures");
    // The estimate is worse than the truth, but the load still follows.
    assert!(mocap.mean_error > truth.mean_error, "{mocap:?}");

    // The truth level is the study without the factor: the same numbers to the bit.
    let plain = SweepConfig {
        factors: Vec::new(),
        ..c.clone()
    };
    let p = run_sweep(&plain, &|| {}).unwrap();
    assert_eq!(p.runs.len(), 1);
    // (Debug: every number to the bit, NaN too.)
    assert_eq!(format!("{:?}", p.runs[0]), format!("{truth:?}"));
    assert!(!plain.shows_estimation() && c.shows_estimation());

    // The tables name the levels and carry the figures.
    let t = r.settings_table();
    let col = |name: &str| t.header.iter().position(|h| h == name).unwrap();
    assert_eq!(t.rows[0][col("sensors")], "truth");
    assert_eq!(t.rows[1][col("sensors")], "mocap");
    assert_eq!(t.rows[0][col("rope_angle_rms_deg")], "NaN");
    assert_eq!(
        t.rows[1][col("rope_angle_rms_deg")],
        format!("{}", e.rope_angle_rms_deg)
    );
    assert_eq!(t.rows[1][col("nees_mean")], format!("{}", e.nees_mean));
    let runs = r.runs_table();
    assert!(runs.header.iter().any(|h| h == "load_position_rms_m"));
    let md = r.markdown();
    assert!(md.contains("| mocap |") && md.contains("| truth |"), "{md}");
    assert!(
        md.contains("rope angle RMS (°)") && md.contains("NEES"),
        "{md}"
    );
    // A study without the sensors has none of it.
    let t = p.settings_table();
    assert!(!t.header.iter().any(|h| h == "sensors" || h == "nees_mean"));

    // Its records read back with the figures.
    for (k, run) in r.runs.iter().enumerate() {
        let rec = shard::record_of(&c, k, run);
        assert_eq!(rec.len(), shard::record_header(&c).len());
        let (k2, back) = shard::from_record(&rec).unwrap();
        assert_eq!((k2, back.estimation), (k, run.estimation));
    }
    assert_eq!(
        shard::record_header(&plain).len(),
        shard::RECORD_HEADER.len()
    );
}

#[test]
fn sensors_levels_and_combinations_are_refused_with_the_key() {
    let err = |c: SweepConfig| c.validate().unwrap_err();
    let c = sensing();
    let e = err(SweepConfig {
        factors: vec![(Factor::Sensors, vec![0.0, 3.0])],
        ..c.clone()
    });
    assert_eq!(e.key, "factors.sensors", "{e}");
    assert!(e.message.contains("0 (truth), 1 (mocap) or 2 (rtk)"), "{e}");
    let e = err(SweepConfig {
        factors: vec![(Factor::Sensors, vec![0.5])],
        ..c.clone()
    });
    assert_eq!(e.key, "factors.sensors", "{e}");
    // The sensors are the load_quadrotor plant's.
    let e = err(SweepConfig {
        plants: vec![PlantKind::Rope],
        ..c.clone()
    });
    assert_eq!(e.key, "factors.sensors", "{e}");
    let e = err(SweepConfig {
        plants: vec![PlantKind::Rope, PlantKind::LoadQuadrotor],
        baseline: c.baseline.with(Factor::Sensors, 1.0),
        ..c.clone()
    });
    assert_eq!(e.key, "baseline.sensors", "{e}");
    // Noise and delay are the truth-fed runs'.
    for f in [Factor::NoisePosition, Factor::NoiseVelocity, Factor::Delay] {
        let e = err(SweepConfig {
            design: Design::Grid,
            factors: vec![(Factor::Sensors, vec![1.0]), (f, vec![1.0])],
            ..c.clone()
        });
        assert_eq!(e.key, "factors.sensors", "{e}");
        assert!(e.message.contains(f.key()), "{e}");
    }
    // The estimator's 500 Hz IMU needs a control rate that divides it.
    let e = err(SweepConfig {
        baseline: c.baseline.with(Factor::Rate, 300.0),
        ..c.clone()
    });
    assert_eq!(e.key, "rate", "{e}");
    // Truth-fed: any rate, noise and delay.
    SweepConfig {
        design: Design::Grid,
        baseline: c.baseline.with(Factor::Rate, 300.0),
        factors: vec![
            (Factor::NoisePosition, vec![0.001]),
            (Factor::Delay, vec![2.0]),
        ],
        ..c.clone()
    }
    .validate()
    .unwrap();
}

/// The sweep's load_quadrotor runs are `slung sim`'s: the experiment of
/// `configs/sim_load_quadrotor.toml` from the sweep's start (at rest on p*(0), no offset) with
/// its wind, on the truth and on the mocap estimator seeded as the sweep's sample 0, gives the
/// same final error and estimation figures.
#[test]
fn load_quadrotor_runs_are_the_experiments() {
    let c = SweepConfig {
        duration: 3.0,
        baseline: sensing()
            .baseline
            .with(Factor::Offset, 0.0)
            .with(Factor::Wind, 0.3),
        factors: vec![(Factor::Sensors, vec![1.0])],
        ..sensing()
    };
    let r = run_sweep(&c, &|| {}).unwrap();
    let seed = Draw::new(&c, 0).sensor_seed;
    for (run, ekf) in [(&r.runs[0], false), (&r.runs[1], true)] {
        // The vehicle's file ends in its [sim] table.
        assert!(LOAD_QUADROTOR_VEHICLE.trim_end().ends_with("substeps = 4"));
        let mut text = format!(
            "scenario = \"circle\"\nduration = 3.0\n{LOAD_QUADROTOR_VEHICLE}control_rate = 250.0\n\
             [initial]\nposition = [1.0, 0.0, 2.0]\n[disturbance]\nwind_load = [0.3, 0.0, 0.0]\n\
             [consistency]\nenabled = false\n"
        );
        if ekf {
            text += &format!("[estimator]\nkind = \"ekf\"\nsensors = \"mocap\"\nseed = {seed}\n");
        }
        let e = experiment::Experiment::from_toml(&text, "test").unwrap();
        let plan = experiment::Plan::resolve(e).unwrap();
        let out = experiment::run(plan, &mut experiment::Discard, &experiment::Quiet).unwrap();
        let s = out.summary(&[], 0.0, 0.0);
        let final_error = s["final_position_error_m"].as_f64().unwrap();
        println!(
            "ekf {ekf}: sweep {} m, sim {final_error} m",
            run.final_error
        );
        assert!(
            (run.final_error - final_error).abs() <= 1e-12 * final_error,
            "ekf {ekf}: {} against {final_error}",
            run.final_error
        );
        if ekf {
            let est = &s["estimation"];
            let e = run.estimation.unwrap();
            println!("{est}\n{e:?}");
            let angle = est["rope_angle_rms_deg"].as_f64().unwrap();
            assert!(
                (e.rope_angle_rms_deg - angle).abs() <= 1e-12 * angle,
                "{e:?} {est}"
            );
            let nees = est["nees_mean"].as_f64().unwrap();
            assert!((e.nees_mean - nees).abs() <= 1e-12 * nees, "{e:?} {est}");
        }
    }
}

/// The sweep's load_quadrotor plant is the acceptance vehicle of
/// `configs/sim_load_quadrotor.toml`: every key of `LOAD_QUADROTOR_VEHICLE` has the file's
/// value (a change of the file's vehicle fails here until the sweep's copy follows).
#[test]
fn the_load_quadrotor_plant_is_the_config_files_vehicle() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/sim_load_quadrotor.toml");
    let file: toml::Table = std::fs::read_to_string(path).unwrap().parse().unwrap();
    let ours: toml::Table = LOAD_QUADROTOR_VEHICLE.parse().unwrap();
    let mut keys = 0;
    for (key, value) in &ours {
        match value {
            toml::Value::Table(t) => {
                for (k, v) in t {
                    assert_eq!(file[key].get(k), Some(v), "{key}.{k}");
                    keys += 1;
                }
            }
            v => {
                assert_eq!(file.get(key), Some(v), "{key}");
                keys += 1;
            }
        }
    }
    assert!(keys >= 8, "{keys} keys compared");
}
