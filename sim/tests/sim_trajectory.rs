//! Reference trajectories: every derivative of the jet, to p*⁽⁶⁾, against a central difference
//! of the one below it, for every kind of trajectory; the continuity order of smooth
//! transitions at their joins (the default C⁵ with the jump of p*⁽⁶⁾ its smoothstep predicts,
//! the C⁶ transitions continuous through the whole jet); the shapes (radius of the circle, the
//! figure eight's crossing, setpoint-to-setpoint transitions); and the first five entries of
//! every jet against those recorded before the jet grew past p⁗*.

use nalgebra::Vector3;
use slung_sim::trajectory::{
    self, Blend, Circle, FigureEight, Jet, Offset, Sequence, Setpoint, Smoothstep, Sum, TimeShift,
    Trajectory, C6_SMOOTHSTEP_ORDER, DEFAULT_SMOOTHSTEP_ORDER, JET_LEN,
};
use slung_testkit::{amax, nan_max, rel_err_slice};

/// Joins of a trajectory at which it is only C^order.
struct Joins<'a> {
    at: &'a [f64],
    order: usize,
}

const SMOOTH: Joins<'static> = Joins {
    at: &[],
    order: JET_LEN,
};

/// Worst relative error, for each d = 1 … 6, of jet[d] against the fourth-order central
/// difference (step h) of jet[d − 1], on 401 sample times in [t0, t1]; and how many
/// comparisons were left out. The difference is accurate to O(h⁴) only where p^(d−1) is C⁵
/// over the stencil [t − 2h, t + 2h]: where the stencil holds a join at which the trajectory
/// is only C^order, the derivatives d with d + 4 > order are left out (the continuity at the
/// joins is checked by `continuity_order`).
fn fd_errors(tr: &dyn Trajectory, t0: f64, t1: f64, h: f64, joins: &Joins) -> ([f64; 6], usize) {
    let mut worst = [0.0f64; JET_LEN - 1];
    let mut skipped = 0;
    let n = 400;
    for i in 0..=n {
        let t = t0 + (t1 - t0) * i as f64 / n as f64;
        let near_join = joins.at.iter().any(|&j| (t - j).abs() <= 2.0 * h);
        let j = tr.jet(t);
        let jp = tr.jet(t + h);
        let jm = tr.jet(t - h);
        let jpp = tr.jet(t + 2.0 * h);
        let jmm = tr.jet(t - 2.0 * h);
        for k in 0..JET_LEN - 1 {
            if near_join && k + 5 > joins.order {
                skipped += 1;
                continue;
            }
            let fd = (jmm[k] - jpp[k] + (jp[k] - jm[k]) * 8.0) / (12.0 * h);
            let err = rel_err_slice(fd.as_slice(), j[k + 1].as_slice(), 1.0);
            worst[k] = nan_max(worst[k], err);
        }
    }
    (worst, skipped)
}

fn check_fd(name: &str, tr: &dyn Trajectory, t0: f64, t1: f64, joins: &Joins) {
    let (e, skipped) = fd_errors(tr, t0, t1, 1e-4, joins);
    let row: Vec<String> = e.iter().map(|x| format!("{x:.1e}")).collect();
    println!(
        "{name}: worst relative FD error of p⁽¹⁾ … p⁽⁶⁾: {} ({skipped} comparisons at joins left out)",
        row.join(" ")
    );
    assert!(
        skipped < 120,
        "{name}: {skipped} of 2406 comparisons left out"
    );
    for (d, e) in e.iter().enumerate() {
        assert!(*e < 1e-8, "{name}: p⁽{}⁾ off by {e:e}", d + 1);
    }
}

/// max |p⁽ᵏ⁾(t + δ) − p⁽ᵏ⁾(t − δ)| for each k.
fn jumps(tr: &dyn Trajectory, t: f64, delta: f64) -> [f64; JET_LEN] {
    let (a, b) = (tr.jet(t - delta), tr.jet(t + delta));
    core::array::from_fn(|k| amax((b[k] - a[k]).as_slice()))
}

/// The continuity order seen at t: the largest m such that p*, …, p*⁽ᵐ⁾ are continuous there
/// (JET_LEN − 1 if the whole jet is). p⁽ᵏ⁾ counts as continuous when its difference across t
/// shrinks at least fivefold from δ = 1e-4 to δ = 1e-5 (a jump stays), or is at rounding level.
fn continuity_order(tr: &dyn Trajectory, t: f64) -> usize {
    let (big, small) = (jumps(tr, t, 1e-4), jumps(tr, t, 1e-5));
    let j = tr.jet(t + 1e-4);
    (0..JET_LEN)
        .position(|k| {
            let scale = amax(j[k].as_slice()).max(1.0);
            !(small[k] <= 0.2 * big[k] || small[k] <= 1e-12 * scale)
        })
        .map_or(JET_LEN - 1, |k| {
            assert!(k > 0, "p* itself jumps at {t}");
            k - 1
        })
}

/// (2n+1)!/n!: the jump of S⁽ⁿ⁺¹⁾ of the order-n smoothstep at 0.
fn smoothstep_jump(n: usize) -> f64 {
    (n + 1..=2 * n + 1).map(|m| m as f64).product()
}

/// `seq`, then the setpoint p1 blended in over [1, 3] s, then `circle` over [5, 8] s.
fn setpoint_then_circle(seq: Sequence, p1: Vector3<f64>, circle: Circle) -> Sequence {
    seq.then(1.0, 2.0, Box::new(Setpoint::new(p1)))
        .unwrap()
        .then(5.0, 3.0, Box::new(circle))
        .unwrap()
}

#[test]
fn setpoint_has_zero_derivatives() {
    let s = Setpoint::new(Vector3::new(1.0, -2.0, 3.0));
    let j = s.jet(7.0);
    assert_eq!(j.len(), 7);
    assert_eq!(j[0], Vector3::new(1.0, -2.0, 3.0));
    assert!(j[1..].iter().all(|d| amax(d.as_slice()) == 0.0));
    check_fd("setpoint", &s, 0.0, 10.0, &SMOOTH);
}

#[test]
fn circle_derivatives_and_shape() {
    let c = Circle {
        center: Vector3::new(0.5, -1.0, 2.0),
        radius: 1.5,
        rate: 0.8,
        phase: 0.3,
    };
    check_fd("circle", &c, 0.0, 20.0, &SMOOTH);
    check_fd(
        "circle, clockwise and fast",
        &Circle { rate: -2.5, ..c },
        0.0,
        5.0,
        &SMOOTH,
    );
    for t in [0.0, 1.0, 5.5] {
        let j = c.jet(t);
        let rel = j[0] - c.center;
        assert!((rel.norm() - 1.5).abs() < 1e-14);
        assert_eq!(rel.z, 0.0);
        // Speed ρΩ, acceleration ρΩ² towards the centre, and p⁽ᵏ⁺²⁾ = −Ω² p⁽ᵏ⁾ up to p⁽⁶⁾.
        assert!((j[1].norm() - 1.2).abs() < 1e-14);
        assert!(amax((j[2] + rel * 0.64).as_slice()) < 1e-14);
        for k in 1..JET_LEN - 2 {
            assert!(amax((j[k + 2] + j[k] * 0.64).as_slice()) < 1e-14, "k = {k}");
        }
        assert!((j[6].norm() - 1.5 * 0.8f64.powi(6)).abs() < 1e-14);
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
    check_fd("figure eight", &f, 0.0, 30.0, &SMOOTH);
    check_fd(
        "figure eight, phase and fast",
        &FigureEight {
            rate: -1.7,
            phase: 0.9,
            ..f
        },
        0.0,
        8.0,
        &SMOOTH,
    );
    // Lemniscate of Gerono: x⁴ = a²(x² − y²)·(2/b)²·… — check y = (b/a²) x √(a² − x²).
    for t in [0.3, 1.7, 2.9] {
        let p = f.jet(t)[0] - f.center;
        let th = 0.5 * t;
        assert!((p.x - 2.0 * th.sin()).abs() < 1e-15);
        assert!((p.y - th.sin() * th.cos()).abs() < 1e-15);
        // p⁽⁶⁾ = (−aΩ⁶ sin θ, −(b/2)(2Ω)⁶ sin 2θ, 0).
        let six = f.jet(t)[6];
        let want = Vector3::new(
            -2.0 * 0.5f64.powi(6) * th.sin(),
            -0.5 * 1.0f64.powi(6) * (2.0 * th).sin(),
            0.0,
        );
        assert!(amax((six - want).as_slice()) < 1e-15);
    }
    // It crosses itself at the centre every half period.
    let p = f.jet(std::f64::consts::TAU)[0];
    assert!(amax((p - f.center).as_slice()) < 1e-14);
}

#[test]
fn smoothstep_is_exactly_c_n_with_the_right_end_values() {
    for n in 1..=trajectory::MAX_SMOOTHSTEP_ORDER {
        let s = Smoothstep::new(n).unwrap();
        assert_eq!(s.order(), n);
        let a = s.eval(0.0);
        let b = s.eval(1.0);
        let eps = 1e-9;
        let a_in = s.eval(eps);
        let b_in = s.eval(1.0 - eps);
        assert_eq!(a[0], 0.0);
        assert_eq!(b[0], 1.0);
        assert!(a[1..].iter().chain(&b[1..]).all(|&d| d == 0.0));
        // Inside, just after 0 and before 1, the derivatives the order promises vanish like
        // ε^(n+1−d) (at most (2n+1)!/n! ε for d = n) …
        let jump = smoothstep_jump(n);
        for d in 1..JET_LEN.min(n + 1) {
            assert!(
                a_in[d].abs() < 2.0 * jump * eps,
                "n = {n}, d = {d}: {}",
                a_in[d]
            );
            assert!(
                b_in[d].abs() < 2.0 * jump * eps,
                "n = {n}, d = {d}: {}",
                b_in[d]
            );
        }
        // … and the next one does not: S⁽ⁿ⁺¹⁾ → (2n+1)!/n! at 0⁺, (−1)ⁿ (2n+1)!/n! at 1⁻.
        if n + 1 < JET_LEN {
            let sign = if n % 2 == 0 { 1.0 } else { -1.0 };
            assert!(
                (a_in[n + 1] / jump - 1.0).abs() < 1e-6,
                "n = {n}: {}",
                a_in[n + 1]
            );
            assert!(
                (b_in[n + 1] / jump - sign).abs() < 1e-6,
                "n = {n}: {}",
                b_in[n + 1]
            );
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
    assert_eq!(Smoothstep::default().order(), DEFAULT_SMOOTHSTEP_ORDER);
    assert_eq!(Smoothstep::c6().order(), C6_SMOOTHSTEP_ORDER);
    assert_eq!(C6_SMOOTHSTEP_ORDER, JET_LEN - 1);
    assert!(Smoothstep::new(0).is_err());
    assert!(Smoothstep::new(11).is_err());
}

#[test]
fn transition_between_setpoints() {
    let a = Vector3::new(0.0, 0.0, 1.0);
    let b = Vector3::new(3.0, -1.0, 2.0);
    let tr = trajectory::transition(a, b, 2.0, 4.0).unwrap();
    let joins = Joins {
        at: &[2.0, 6.0],
        order: DEFAULT_SMOOTHSTEP_ORDER,
    };
    check_fd("transition", &tr, 1.0, 7.0, &joins);
    // The sample grid runs through the joins, so some comparisons were left out.
    assert!(fd_errors(&tr, 0.0, 8.0, 1e-4, &joins).1 > 0);
    assert_eq!(tr.jet(1.0)[0], a);
    assert_eq!(tr.jet(6.5)[0], b);
    assert!(amax((tr.jet(4.0)[0] - (a + b) * 0.5).as_slice()) < 1e-14);
    // C⁵ at both ends: p*, …, p*⁽⁵⁾ continuous, p*⁽⁶⁾ jumps.
    for t in [2.0, 6.0] {
        assert_eq!(continuity_order(&tr, t), 5, "t = {t}");
    }
    assert!(trajectory::transition(a, b, 0.0, 0.0).is_err());
    assert!(trajectory::transition_c6(a, b, 0.0, -1.0).is_err());
}

/// Every order of the polynomial blend: the continuity seen at the joins is the order it
/// reports, and p*⁽ⁿ⁺¹⁾ jumps by (2n+1)!/(n! Dⁿ⁺¹) (b − a) at the start and by −(−1)ⁿ times that
/// at the end, as the documentation of `Smoothstep` says.
#[test]
fn blend_order_matches_the_jumps_at_its_joins() {
    let a = Vector3::new(0.0, 0.0, 1.0);
    let b = Vector3::new(3.0, -1.0, 2.0);
    let (start, duration) = (2.0, 4.0);
    for n in 1..=trajectory::MAX_SMOOTHSTEP_ORDER {
        let tr = Blend::with_order(Setpoint::new(a), Setpoint::new(b), start, duration, n).unwrap();
        assert_eq!(tr.step.order(), n);
        for t in [start, start + duration] {
            assert_eq!(
                continuity_order(&tr, t),
                n.min(JET_LEN - 1),
                "n = {n}, t = {t}"
            );
        }
        if n + 1 < JET_LEN {
            let want = (b - a) * (smoothstep_jump(n) / duration.powi(n as i32 + 1));
            let sign = if n % 2 == 0 { -1.0 } else { 1.0 };
            for (t, want) in [(start, want), (start + duration, want * sign)] {
                let d = 1e-9;
                let jump = tr.jet(t + d)[n + 1] - tr.jet(t - d)[n + 1];
                let e = rel_err_slice(jump.as_slice(), want.as_slice(), 0.0);
                assert!(e < 1e-6, "n = {n}, t = {t}: {jump:?} against {want:?}");
            }
        }
    }
    // The default: the jump of p*⁽⁶⁾ at a 4 s transition is 332640/4⁶ = 81.2 per metre.
    let tr = trajectory::transition(a, b, start, duration).unwrap();
    let jump = tr.jet(start + 1e-9)[6] - tr.jet(start - 1e-9)[6];
    assert!((jump.x / 3.0 - 332640.0 / 4096.0).abs() < 1e-6);
}

#[test]
fn c6_transitions_keep_the_whole_jet_continuous() {
    let a = Vector3::new(0.0, 0.0, 1.0);
    let b = Vector3::new(3.0, -1.0, 2.0);
    let joins = Joins {
        at: &[2.0, 6.0],
        order: C6_SMOOTHSTEP_ORDER,
    };
    let tr = trajectory::transition_c6(a, b, 2.0, 4.0).unwrap();
    assert_eq!(tr.step.order(), 6);
    check_fd("C⁶ transition", &tr, 0.0, 8.0, &joins);
    assert_eq!(tr.jet(1.0)[0], a);
    assert_eq!(tr.jet(6.5)[0], b);
    assert!(amax((tr.jet(4.0)[0] - (a + b) * 0.5).as_slice()) < 1e-14);
    for t in [2.0, 6.0] {
        assert_eq!(continuity_order(&tr, t), 6, "t = {t}");
        // p*⁽⁶⁾ just inside is O(δ) (the 7th derivative jumps, by 15!/6!/4⁷ per metre).
        let j = jumps(&tr, t, 1e-9);
        assert!(
            j[6] < 1e-9 * 2.0 * 3.0 * smoothstep_jump(6) / 4f64.powi(7),
            "{j:?}"
        );
    }

    let circle = Circle::new(Vector3::new(0.0, 0.0, 2.0), 1.0, 1.0);
    let eight = FigureEight::new(Vector3::new(1.0, 0.0, 2.0), 1.5, 1.0, 0.7);
    let blend = Blend::c6(circle, eight, 3.0, 2.0).unwrap();
    check_fd(
        "C⁶ blend circle → eight",
        &blend,
        2.0,
        6.0,
        &Joins {
            at: &[3.0, 5.0],
            order: 6,
        },
    );
    for t in [3.0, 5.0] {
        assert_eq!(continuity_order(&blend, t), 6, "t = {t}");
    }

    let p1 = Vector3::new(2.0, 0.0, 1.5);
    let seq = setpoint_then_circle(Sequence::c6(Box::new(Setpoint::new(a))), p1, circle);
    let seq_joins = [1.0, 3.0, 5.0, 8.0];
    check_fd(
        "C⁶ sequence",
        &seq,
        0.0,
        12.0,
        &Joins {
            at: &seq_joins,
            order: 6,
        },
    );
    for t in seq_joins {
        assert_eq!(continuity_order(&seq, t), 6, "t = {t}");
    }
    let chain = Sequence::setpoints(&[a, p1, a], 1.0, 2.0)
        .unwrap()
        .with_order(C6_SMOOTHSTEP_ORDER)
        .unwrap();
    for t in [1.0, 3.0, 4.0, 6.0] {
        assert_eq!(continuity_order(&chain, t), 6, "t = {t}");
    }
}

#[test]
fn blend_of_moving_trajectories() {
    let circle = Circle::new(Vector3::new(0.0, 0.0, 2.0), 1.0, 1.0);
    let eight = FigureEight::new(Vector3::new(1.0, 0.0, 2.0), 1.5, 1.0, 0.7);
    for n in [4, DEFAULT_SMOOTHSTEP_ORDER, 6, 10] {
        let b = Blend::with_order(circle, eight, 3.0, 2.0, n).unwrap();
        let joins = Joins {
            at: &[3.0, 5.0],
            order: n,
        };
        check_fd(
            &format!("blend circle → eight, order {n}"),
            &b,
            2.0,
            6.0,
            &joins,
        );
        for t in [3.0, 5.0] {
            assert_eq!(continuity_order(&b, t), n.min(6), "n = {n}, t = {t}");
        }
        assert_eq!(b.jet(1.0), circle.jet(1.0));
        assert_eq!(b.jet(5.5), eight.jet(5.5));
    }
    let b = Blend::new(circle, eight, 3.0, 2.0).unwrap();
    assert_eq!(b.step.order(), DEFAULT_SMOOTHSTEP_ORDER);
}

#[test]
fn compositions() {
    let sum = Sum(vec![
        Box::new(Circle::new(Vector3::zeros(), 1.0, 0.5)),
        Box::new(FigureEight::new(Vector3::new(0.0, 0.0, 1.0), 0.3, 0.2, 2.0)),
        Box::new(trajectory::transition_c6(Vector3::zeros(), Vector3::x(), 3.0, 2.0).unwrap()),
    ]);
    check_fd(
        "sum",
        &sum,
        0.0,
        10.0,
        &Joins {
            at: &[3.0, 5.0],
            order: 6,
        },
    );
    let parts = [
        Circle::new(Vector3::zeros(), 1.0, 0.5).jet(4.2),
        FigureEight::new(Vector3::new(0.0, 0.0, 1.0), 0.3, 0.2, 2.0).jet(4.2),
        trajectory::transition_c6(Vector3::zeros(), Vector3::x(), 3.0, 2.0)
            .unwrap()
            .jet(4.2),
    ];
    let s = sum.jet(4.2);
    for k in 0..JET_LEN {
        assert_eq!(s[k], parts[0][k] + parts[1][k] + parts[2][k], "k = {k}");
    }
    let off = Offset {
        inner: Circle::new(Vector3::zeros(), 1.0, 0.5),
        offset: Vector3::new(0.0, 0.0, 3.0),
    };
    assert!((off.jet(1.0)[0].z - 3.0).abs() < 1e-15);
    assert_eq!(
        off.jet(1.0)[1..],
        Circle::new(Vector3::zeros(), 1.0, 0.5).jet(1.0)[1..]
    );
    check_fd("offset", &off, 0.0, 10.0, &SMOOTH);
    let shifted = TimeShift {
        inner: Circle::new(Vector3::zeros(), 1.0, 0.5),
        delay: 2.0,
    };
    assert_eq!(
        shifted.jet(3.0),
        Circle::new(Vector3::zeros(), 1.0, 0.5).jet(1.0)
    );
    check_fd("time shift", &shifted, 0.0, 10.0, &SMOOTH);
    let shifted_step = TimeShift {
        inner: trajectory::transition(Vector3::zeros(), Vector3::y(), 1.0, 2.0).unwrap(),
        delay: 1.5,
    };
    check_fd(
        "time-shifted transition",
        &shifted_step,
        0.0,
        6.0,
        &Joins {
            at: &[2.5, 4.5],
            order: 5,
        },
    );
    assert_eq!(continuity_order(&shifted_step, 2.5), 5);
}

#[test]
fn sequence_of_setpoints_and_a_circle() {
    let p0 = Vector3::new(0.0, 0.0, 1.0);
    let p1 = Vector3::new(2.0, 0.0, 1.5);
    let circle = Circle::new(Vector3::new(2.0, 1.0, 1.5), 1.0, 0.5);
    let seq = setpoint_then_circle(Sequence::new(Box::new(Setpoint::new(p0))), p1, circle);
    let seq_joins = [1.0, 3.0, 5.0, 8.0];
    let joins = Joins {
        at: &seq_joins,
        order: DEFAULT_SMOOTHSTEP_ORDER,
    };
    check_fd("sequence", &seq, 0.0, 12.0, &joins);
    for t in seq_joins {
        assert_eq!(continuity_order(&seq, t), 5, "t = {t}");
    }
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
    let chain_joins = Joins {
        at: &[1.0, 3.0, 4.0, 6.0],
        order: DEFAULT_SMOOTHSTEP_ORDER,
    };
    check_fd("setpoint chain", &chain, 0.0, 8.0, &chain_joins);
    assert_eq!(chain.jet(3.5)[0], p1);
    assert_eq!(chain.jet(7.5)[0], p0);
}

#[test]
fn truncation_and_planar_projection() {
    let c = Circle::new(Vector3::new(0.0, 0.0, 2.0), 1.0, 1.0);
    let j = c.jet(0.4);
    let five: [Vector3<f64>; 5] = trajectory::truncate(&j);
    assert_eq!(five, [j[0], j[1], j[2], j[3], j[4]]);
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
            Box::new(setpoint_then_circle(
                Sequence::new(Box::new(Setpoint::new(p0))),
                p1,
                circle,
            )),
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

/// Writes the recording. It was run once, on the code before the jets grew (committed with the
/// recording in 2f7025b, on the trajectories of 951fb1f):
/// `cargo test -p slung-sim --test sim -- --ignored sim_trajectory::record_old_jets`. Run now, it
/// would only rewrite the file with the current values.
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
