//! Reference trajectories: every derivative of the jet against a central difference of the one
//! below it, continuity of the jet at the ends of smooth transitions, and the shapes
//! (radius of the circle, the figure eight's crossing, setpoint-to-setpoint transitions).

use nalgebra::Vector3;
use slung_sim::trajectory::{
    self, Blend, Circle, FigureEight, Jet, Offset, Sequence, Setpoint, Smoothstep, Sum, TimeShift,
    Trajectory, JET_LEN,
};
use slung_testkit::{amax, nan_max, rel_err_slice};

/// Worst relative error of d/dt jet[k] against jet[k+1] (fourth-order central differences
/// with step h, on sample times in [t0, t1]).
fn fd_error(tr: &dyn Trajectory, t0: f64, t1: f64, h: f64) -> f64 {
    let mut worst: f64 = 0.0;
    let n = 400;
    for i in 0..=n {
        let t = t0 + (t1 - t0) * i as f64 / n as f64;
        let j = tr.jet(t);
        let jp = tr.jet(t + h);
        let jm = tr.jet(t - h);
        let jpp = tr.jet(t + 2.0 * h);
        let jmm = tr.jet(t - 2.0 * h);
        for k in 0..JET_LEN - 1 {
            let fd = (jmm[k] - jpp[k] + (jp[k] - jm[k]) * 8.0) / (12.0 * h);
            let err = rel_err_slice(fd.as_slice(), j[k + 1].as_slice(), 1.0);
            worst = nan_max(worst, err);
        }
    }
    worst
}

fn check_fd(name: &str, tr: &dyn Trajectory, t0: f64, t1: f64) {
    let e = fd_error(tr, t0, t1, 1e-4);
    println!("{name}: worst relative FD error {e:.2e}");
    assert!(e < 1e-8, "{name}: {e:e}");
}

#[test]
fn setpoint_has_zero_derivatives() {
    let s = Setpoint::new(Vector3::new(1.0, -2.0, 3.0));
    let j = s.jet(7.0);
    assert_eq!(j[0], Vector3::new(1.0, -2.0, 3.0));
    assert!(j[1..].iter().all(|d| amax(d.as_slice()) == 0.0));
}

#[test]
fn circle_derivatives_and_shape() {
    let c = Circle {
        center: Vector3::new(0.5, -1.0, 2.0),
        radius: 1.5,
        rate: 0.8,
        phase: 0.3,
    };
    check_fd("circle", &c, 0.0, 20.0);
    for t in [0.0, 1.0, 5.5] {
        let j = c.jet(t);
        let rel = j[0] - c.center;
        assert!((rel.norm() - 1.5).abs() < 1e-14);
        assert_eq!(rel.z, 0.0);
        // Speed ρΩ, acceleration ρΩ² towards the centre.
        assert!((j[1].norm() - 1.2).abs() < 1e-14);
        assert!(amax((j[2] + rel * 0.64).as_slice()) < 1e-14);
    }
}

#[test]
fn figure_eight_derivatives_and_shape() {
    let f = FigureEight {
        center: Vector3::new(0.0, 0.0, 1.0),
        a: 2.0,
        b: 1.0,
        rate: 0.5,
        phase: 0.0,
    };
    check_fd("figure eight", &f, 0.0, 30.0);
    // Lemniscate of Gerono: x⁴ = a²(x² − y²)·(2/b)²·… — check y = (b/a²) x √(a² − x²).
    for t in [0.3, 1.7, 2.9] {
        let p = f.jet(t)[0] - f.center;
        let th = 0.5 * t;
        assert!((p.x - 2.0 * th.sin()).abs() < 1e-15);
        assert!((p.y - th.sin() * th.cos()).abs() < 1e-15);
    }
    // It crosses itself at the centre every half period.
    let p = f.jet(std::f64::consts::TAU)[0];
    assert!(amax((p - f.center).as_slice()) < 1e-14);
}

#[test]
fn smoothstep_is_c_n_with_the_right_end_values() {
    for n in 1..=trajectory::MAX_SMOOTHSTEP_ORDER {
        let s = Smoothstep::new(n).unwrap();
        let a = s.eval(0.0);
        let b = s.eval(1.0);
        let a_in = s.eval(1e-12);
        let b_in = s.eval(1.0 - 1e-12);
        assert_eq!(a[0], 0.0);
        assert_eq!(b[0], 1.0);
        // Inside, just after 0 and before 1, the derivatives the order promises vanish too.
        for d in 1..JET_LEN.min(n + 1) {
            assert!(a_in[d].abs() < 1e-6, "n = {n}, d = {d}: {}", a_in[d]);
            assert!(b_in[d].abs() < 1e-6, "n = {n}, d = {d}: {}", b_in[d]);
        }
        assert!((s.eval(0.5)[0] - 0.5).abs() < 1e-12, "symmetric about ½");
        // Monotone on [0, 1].
        let mut prev = 0.0;
        for i in 1..=1000 {
            let v = s.eval(i as f64 / 1000.0)[0];
            assert!(v >= prev - 1e-15, "n = {n}");
            prev = v;
        }
    }
    assert!(Smoothstep::new(0).is_err());
    assert!(Smoothstep::new(11).is_err());
}

#[test]
fn transition_between_setpoints() {
    let a = Vector3::new(0.0, 0.0, 1.0);
    let b = Vector3::new(3.0, -1.0, 2.0);
    let tr = trajectory::transition(a, b, 2.0, 4.0).unwrap();
    check_fd("transition", &tr, 1.0, 7.0);
    assert_eq!(tr.jet(1.0)[0], a);
    assert_eq!(tr.jet(6.5)[0], b);
    assert!(amax((tr.jet(4.0)[0] - (a + b) * 0.5).as_slice()) < 1e-14);
    // C⁴ at both ends: the jet just inside equals the one outside.
    for t in [2.0, 6.0] {
        let inside = tr.jet(t + if t == 2.0 { 1e-9 } else { -1e-9 });
        let outside = tr.jet(t + if t == 2.0 { -1e-9 } else { 1e-9 });
        for k in 0..JET_LEN {
            assert!(
                amax((inside[k] - outside[k]).as_slice()) < 1e-6,
                "t = {t}, order {k}"
            );
        }
    }
    assert!(trajectory::transition(a, b, 0.0, 0.0).is_err());
}

#[test]
fn blend_of_moving_trajectories() {
    let circle = Circle::new(Vector3::new(0.0, 0.0, 2.0), 1.0, 1.0);
    let eight = FigureEight::new(Vector3::new(1.0, 0.0, 2.0), 1.5, 1.0, 0.7);
    let b = Blend::with_order(circle, eight, 3.0, 2.0, 6).unwrap();
    check_fd("blend circle → eight", &b, 2.0, 6.0);
    assert_eq!(b.jet(1.0), circle.jet(1.0));
    assert_eq!(b.jet(5.5), eight.jet(5.5));
}

#[test]
fn compositions() {
    let sum = Sum(vec![
        Box::new(Circle::new(Vector3::zeros(), 1.0, 0.5)),
        Box::new(FigureEight::new(Vector3::new(0.0, 0.0, 1.0), 0.3, 0.2, 2.0)),
    ]);
    check_fd("sum", &sum, 0.0, 10.0);
    let off = Offset {
        inner: Circle::new(Vector3::zeros(), 1.0, 0.5),
        offset: Vector3::new(0.0, 0.0, 3.0),
    };
    assert!((off.jet(1.0)[0].z - 3.0).abs() < 1e-15);
    let shifted = TimeShift {
        inner: Circle::new(Vector3::zeros(), 1.0, 0.5),
        delay: 2.0,
    };
    assert_eq!(
        shifted.jet(3.0),
        Circle::new(Vector3::zeros(), 1.0, 0.5).jet(1.0)
    );
    check_fd("time shift", &shifted, 0.0, 10.0);
}

#[test]
fn sequence_of_setpoints_and_a_circle() {
    let p0 = Vector3::new(0.0, 0.0, 1.0);
    let p1 = Vector3::new(2.0, 0.0, 1.5);
    let circle = Circle::new(Vector3::new(2.0, 1.0, 1.5), 1.0, 0.5);
    let seq = Sequence::new(Box::new(Setpoint::new(p0)))
        .then(1.0, 2.0, Box::new(Setpoint::new(p1)))
        .unwrap()
        .then(5.0, 3.0, Box::new(circle))
        .unwrap();
    check_fd("sequence", &seq, 0.0, 12.0);
    assert_eq!(seq.jet(0.5)[0], p0);
    assert_eq!(seq.jet(4.0)[0], p1);
    let j: Jet = seq.jet(9.0);
    assert_eq!(j, circle.jet(9.0));
    // Overlapping windows are refused.
    let bad = Sequence::new(Box::new(Setpoint::new(p0)))
        .then(1.0, 2.0, Box::new(Setpoint::new(p1)))
        .unwrap()
        .then(2.0, 1.0, Box::new(Setpoint::new(p0)));
    assert!(bad.is_err());

    let chain = Sequence::setpoints(&[p0, p1, p0], 1.0, 2.0).unwrap();
    check_fd("setpoint chain", &chain, 0.0, 8.0);
    assert_eq!(chain.jet(3.5)[0], p1);
    assert_eq!(chain.jet(7.5)[0], p0);
}

#[test]
fn truncation_and_planar_projection() {
    let c = Circle::new(Vector3::new(0.0, 0.0, 2.0), 1.0, 1.0);
    let j = c.jet(0.4);
    let four: [Vector3<f64>; 4] = trajectory::truncate(&j);
    assert_eq!(four, [j[0], j[1], j[2], j[3]]);
    let planar: [nalgebra::Vector2<f64>; 4] = trajectory::planar(&j);
    assert_eq!(planar[0], nalgebra::Vector2::new(j[0].x, j[0].z));
}

/// The trajectories whose first five jet entries were recorded by the code before the jets grew
/// to the sixth derivative (`tests/data/trajectory_jets_v5.txt`), with the times they were
/// sampled at: a grid over `[t0, t1]` and the joins of their transitions.
fn recorded_cases() -> Vec<(&'static str, Box<dyn Trajectory>, Vec<f64>)> {
    let grid = |t0: f64, t1: f64, joins: &[f64]| -> Vec<f64> {
        let mut ts: Vec<f64> = (0..=30).map(|i| t0 + (t1 - t0) * i as f64 / 30.0).collect();
        for &j in joins {
            ts.extend([j - 1e-3, j, j + 1e-3]);
        }
        ts
    };
    let p0 = Vector3::new(0.0, 0.0, 1.0);
    let p1 = Vector3::new(3.0, -1.0, 2.0);
    let circle = Circle {
        center: Vector3::new(0.5, -1.0, 2.0),
        radius: 1.5,
        rate: -0.8,
        phase: 0.3,
    };
    let eight = FigureEight {
        phase: 0.4,
        ..FigureEight::new(Vector3::new(1.0, 0.0, 2.0), 1.5, 1.0, 0.7)
    };
    let mut cases: Vec<(&'static str, Box<dyn Trajectory>, Vec<f64>)> = vec![
        ("setpoint", Box::new(Setpoint::new(p1)), grid(0.0, 5.0, &[])),
        ("circle", Box::new(circle), grid(-3.0, 20.0, &[])),
        (
            "cli circle",
            Box::new(Circle::new(Vector3::new(0.0, 0.0, 2.0), 1.0, 0.5)),
            grid(0.0, 60.0, &[]),
        ),
        ("figure eight", Box::new(eight), grid(-3.0, 30.0, &[])),
        (
            "transition",
            Box::new(trajectory::transition(p0, p1, 2.0, 4.0).unwrap()),
            grid(0.0, 8.0, &[2.0, 6.0]),
        ),
        (
            "sequence",
            Box::new(
                Sequence::new(Box::new(Setpoint::new(p0)))
                    .then(1.0, 2.0, Box::new(Setpoint::new(p1)))
                    .unwrap()
                    .then(5.0, 3.0, Box::new(circle))
                    .unwrap(),
            ),
            grid(0.0, 12.0, &[1.0, 3.0, 5.0, 8.0]),
        ),
        (
            "setpoint chain order 7",
            Box::new(
                Sequence::setpoints(&[p0, p1, p0], 1.0, 2.0)
                    .unwrap()
                    .with_order(7)
                    .unwrap(),
            ),
            grid(0.0, 8.0, &[1.0, 3.0, 4.0, 6.0]),
        ),
        (
            "sum",
            Box::new(Sum(vec![Box::new(circle), Box::new(eight)])),
            grid(0.0, 10.0, &[]),
        ),
        (
            "offset",
            Box::new(Offset {
                inner: eight,
                offset: Vector3::new(0.0, 0.0, 3.0),
            }),
            grid(0.0, 10.0, &[]),
        ),
        (
            "time shift",
            Box::new(TimeShift {
                inner: circle,
                delay: 2.0,
            }),
            grid(0.0, 10.0, &[]),
        ),
    ];
    for (name, order) in [
        ("blend order 1", 1),
        ("blend order 4", 4),
        ("blend order 5", 5),
        ("blend order 6", 6),
        ("blend order 10", 10),
    ] {
        cases.push((
            name,
            Box::new(Blend::with_order(circle, eight, 3.0, 2.0, order).unwrap()),
            grid(2.0, 6.0, &[3.0, 5.0]),
        ));
    }
    cases
}

const RECORDED: &str = "tests/data/trajectory_jets_v5.txt";

/// One line per (case, time, derivative k < 5): the name, then t and the three components as
/// the hexadecimal bits of the f64.
fn record_lines() -> Vec<String> {
    let mut lines = Vec::new();
    for (name, tr, ts) in recorded_cases() {
        for t in ts {
            let five: [Vector3<f64>; 5] = trajectory::truncate(&tr.jet(t));
            for (k, d) in five.iter().enumerate() {
                lines.push(format!(
                    "{name}\t{:016x}\t{k}\t{:016x}\t{:016x}\t{:016x}",
                    t.to_bits(),
                    d.x.to_bits(),
                    d.y.to_bits(),
                    d.z.to_bits()
                ));
            }
        }
    }
    lines
}

/// Writes the recording (run once, on the code before the jets grew:
/// `cargo test -p slung-sim --test sim_trajectory -- --ignored record_old_jets`).
#[test]
#[ignore]
fn record_old_jets() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(RECORDED);
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    let mut text = String::from(
        "# p*, ṗ*, p̈*, p⃛*, p⁗* of sim/tests/sim_trajectory.rs recorded_cases(), as written by\n\
         # record_old_jets on the code before the jets grew to p*⁽⁶⁾: case, t, k, x, y, z (f64 bits)\n",
    );
    for l in record_lines() {
        text.push_str(&l);
        text.push('\n');
    }
    std::fs::write(path, text).unwrap();
}

#[test]
fn truncation_gives_the_recorded_old_jets() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(RECORDED);
    let text = std::fs::read_to_string(path).unwrap();
    let recorded: Vec<&str> = text.lines().filter(|l| !l.starts_with('#')).collect();
    let now = record_lines();
    assert_eq!(recorded.len(), now.len());
    let differ: Vec<_> = recorded
        .iter()
        .zip(&now)
        .filter(|(a, b)| *a != *b)
        .collect();
    assert!(
        differ.is_empty(),
        "{} of {} differ, first {:?}",
        differ.len(),
        now.len(),
        differ.first()
    );
    // The quadcopters' four entries are the first four of the five, the planar ones their b₁, b₃.
    for (_, tr, ts) in recorded_cases() {
        for t in ts {
            let j = tr.jet(t);
            let five: [Vector3<f64>; 5] = trajectory::truncate(&j);
            let four: [Vector3<f64>; 4] = trajectory::truncate(&j);
            assert_eq!(four[..], five[..4]);
            let planar: [nalgebra::Vector2<f64>; 4] = trajectory::planar(&j);
            for k in 0..4 {
                assert_eq!(planar[k], nalgebra::Vector2::new(five[k].x, five[k].z));
            }
        }
    }
}
