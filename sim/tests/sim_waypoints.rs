//! The reference through waypoints (`Waypoints`):
//!
//! - every jet entry against a fourth-order central difference of the one below, inside the
//!   segments of a random 3-D path with durations from 0.5 to 3 s (a wrong chain factor 1/Tʲ
//!   is off by a factor of up to 3);
//! - continuity: the jet to p*⁽⁶⁾ across every knot, the ends with their holds included; the
//!   segment polynomials C¹² at the interior knots (the minimizer's natural conditions) and
//!   p*⁽¹³⁾ jumping there; the waypoints hit;
//! - optimality: ∫ p*⁽⁷⁾·δ⁽⁷⁾ = 0 for admissible variations δ (vanishing at every knot), so no
//!   admissible p* + εδ costs less, while a δ that moves a waypoint is seen; with two
//!   waypoints the minimizer is the C⁶ smoothstep (`transition_c6`);
//! - errors: too few points, NaN and infinity, times not increasing, a bad speed limit, a
//!   repeated point, CSV lines that are not rows or whose waypoint is wrong (named by line);
//! - the speed limit: durations in proportion to the leg lengths, the top speed = v_max;
//! - closed loop: the load below the acceptance quadrotor (rotor plant, rates interface)
//!   through a 3-D path of six waypoints timed at 0.5 m/s passes every waypoint within 2 cm.
//!
//! Every test prints its figures (`-- --nocapture`).

mod common;

use common::{acceptance_params, hanging_at, max_tilt, opts_250hz, plant, quadrotor_law};
use nalgebra::Vector3;
use slung_runtime::load_quadrotor::Interface;
use slung_runtime::Shaping;
use slung_sim::driver::simulate;
use slung_sim::trajectory::{transition_c6, Offset, Sum, Trajectory, JET_LEN};
use slung_sim::{Rotors, WaypointError, Waypoints};
use slung_testkit::{amax, central_difference, MaxErr, Rng};

/// A random 3-D path of `n` waypoints: steps of up to 2 m along each axis, durations in
/// [0.5, 3] s, starting at t = −1.
fn random_path(rng: &mut Rng, n: usize) -> Vec<(f64, Vector3<f64>)> {
    let mut t = -1.0;
    let mut p = rng.box_vec::<3>(1.0);
    let mut out = vec![(t, p)];
    for _ in 1..n {
        t += rng.uniform(0.5, 3.0);
        p += rng.box_vec::<3>(2.0);
        out.push((t, p));
    }
    out
}

fn path(seed: u64) -> (Vec<(f64, Vector3<f64>)>, Waypoints) {
    let points = random_path(&mut Rng::new(seed), 7);
    let w = Waypoints::new(&points).unwrap();
    (points, w)
}

/// max |p*⁽ᵏ⁾| per derivative k = 0 … 13 over each segment (the scale errors are relative to),
/// from 200 samples a segment of the segment polynomials.
fn scales(w: &Waypoints) -> [f64; 14] {
    let mut s = [0.0f64; 14];
    for i in 0..w.segments().len() {
        for n in 0..=200 {
            for (k, s) in s.iter_mut().enumerate() {
                let d = w.segment_derivative(i, n as f64 / 200.0, k).unwrap();
                *s = s.max(amax(d.as_slice()));
            }
        }
    }
    s
}

#[test]
fn derivatives_match_finite_differences() {
    for seed in [1, 2, 3] {
        let (_, w) = path(seed);
        let s = scales(&w);
        let mut rng = Rng::new(100 + seed);
        let mut checks: Vec<MaxErr> = (1..JET_LEN)
            .map(|k| {
                MaxErr::new(
                    format!("seed {seed}: p*⁽{k}⁾ against FD of p*⁽{}⁾", k - 1),
                    1e-8,
                )
            })
            .collect();
        for (i, (t0, t1)) in w.segments().enumerate() {
            // The stencil t ± 2h stays inside the segment.
            let h = 1e-3 * (t1 - t0);
            for _ in 0..40 {
                let t = rng.uniform(t0 + 3.0 * h, t1 - 3.0 * h);
                let jet = w.jet(t);
                for (k, check) in (1..JET_LEN).zip(&mut checks) {
                    for (axis, &analytic) in jet[k].iter().enumerate() {
                        let fd = central_difference(|dt| w.jet(t + dt)[k - 1][axis], h);
                        check.close(fd, analytic, s[k], || {
                            format!("segment {i}, t = {t}, axis {axis}")
                        });
                    }
                }
            }
        }
        checks.iter().for_each(MaxErr::check);
    }
}

#[test]
fn continuous_jet_at_every_knot_and_c12_inside() {
    let (points, w) = path(4);
    let s = scales(&w);
    let n = points.len();
    // The public jet across each knot, t_k ± ε: p* … p*⁽⁶⁾ move by ~2ε |p*⁽ᵏ⁺¹⁾| (10⁻⁹ of the
    // scale); a jump would be of the order of the scale.
    let mut jet_check = MaxErr::new("jet(t_k + ε) − jet(t_k − ε), ε = 1e-9 s, / scale", 1e-7);
    for (k, &(t, _)) in points.iter().enumerate() {
        let eps = 1e-9 * t.abs().max(1.0);
        let (before, after) = (w.jet(t - eps), w.jet(t + eps));
        for m in 0..JET_LEN {
            jet_check.add(amax((after[m] - before[m]).as_slice()) / s[m], || {
                format!("knot {k}, p*⁽{m}⁾")
            });
        }
    }
    jet_check.check();
    // The segment polynomials at their ends: p⁽⁰⁾ … p⁽¹²⁾ continuous at the interior knots,
    // ṗ … p⁽⁶⁾ zero at the two ends. Up to p⁽⁶⁾ the knot data are shared (rounding only);
    // p⁽⁷⁾ … p⁽¹²⁾ are the solved conditions, as accurate as the degree-13 coefficients let
    // the high derivatives be (1e-9 measured for p⁽¹²⁾).
    let mut inner = MaxErr::new(
        "interior knots: |p⁽ᵐ⁾(t_k⁺) − p⁽ᵐ⁾(t_k⁻)|, m ≤ 6, / scale",
        1e-13,
    );
    let mut optimal = MaxErr::new(
        "interior knots: |p⁽ᵐ⁾(t_k⁺) − p⁽ᵐ⁾(t_k⁻)|, m = 7 … 12, / scale",
        1e-8,
    );
    let mut jumps = MaxErr::new("interior knots: p⁽¹³⁾ jump / scale ≥ 1e-6 (not C¹³)", 0.0);
    for k in 1..n - 1 {
        for (m, scale) in s.iter().enumerate() {
            let left = w.segment_derivative(k - 1, 1.0, m).unwrap();
            let right = w.segment_derivative(k, 0.0, m).unwrap();
            let jump = amax((right - left).as_slice()) / scale;
            if m < JET_LEN {
                inner.add(jump, || format!("knot {k}, m = {m}"));
            } else if m <= 12 {
                optimal.add(jump, || format!("knot {k}, m = {m}"));
            } else {
                jumps.holds(jump >= 1e-6, || format!("knot {k}: jump {jump:e}"));
            }
        }
    }
    inner.check();
    optimal.check();
    jumps.check();
    let mut ends = MaxErr::new("ends: |p⁽ᵐ⁾|, m = 1 … 6, / scale", 1e-12);
    for (segment, tau) in [(0, 0.0), (n - 2, 1.0)] {
        for (m, scale) in s.iter().enumerate().take(JET_LEN).skip(1) {
            let d = w.segment_derivative(segment, tau, m).unwrap();
            ends.add(amax(d.as_slice()) / scale, || {
                format!("segment {segment}, m = {m}")
            });
        }
    }
    ends.check();
    // Through every waypoint: the jet at tᵢ and both segment polynomials that meet there.
    let mut hit = MaxErr::new("|p*(tᵢ) − pᵢ| / extent", 1e-13);
    for (i, &(t, p)) in points.iter().enumerate() {
        hit.add(amax((w.jet(t)[0] - p).as_slice()) / s[0], || {
            format!("waypoint {i}")
        });
        for (segment, tau) in [(i.wrapping_sub(1), 1.0), (i, 0.0)] {
            if let Some(q) = w.segment_derivative(segment, tau, 0) {
                hit.add(amax((q - p).as_slice()) / s[0], || {
                    format!("waypoint {i}, segment {segment}")
                });
            }
        }
    }
    hit.check();
    let listed: Vec<_> = w.waypoints().collect();
    assert_eq!(listed, points);
    assert_eq!(w.times().len(), w.segments().len() + 1);
    for (i, (t0, t1)) in w.segments().enumerate() {
        assert_eq!((t0, t1), (points[i].0, points[i + 1].0));
        assert_eq!(w.segment_at(0.5 * (t0 + t1)), Some(i));
        assert_eq!(w.segment_at(t0), Some(i));
    }
    assert_eq!(w.segment_at(w.end()), Some(n - 2));
    assert_eq!(w.segment_at(w.start() - 1e-9), None);
    assert_eq!(w.segment_at(f64::NAN), None);
}

/// The coefficients of s (1 − s²)⁸ (`odd`) or (1 − s²)⁸, lowest power first: C⁷ bumps on
/// [−1, 1] (an 8-fold zero at ±1), in H⁷ as the cost needs.
fn bump(odd: bool) -> Vec<f64> {
    let mut c = vec![0.0; 18];
    let mut binomial = 1.0;
    for i in 0..=8 {
        let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
        c[2 * i + usize::from(odd)] = sign * binomial;
        binomial *= (8 - i) as f64 / (i + 1) as f64;
    }
    c
}

/// The 7th derivative at s of the polynomial with coefficients c.
fn seventh(c: &[f64], s: f64) -> f64 {
    c.iter()
        .enumerate()
        .skip(7)
        .rev()
        .fold(0.0, |acc, (k, ck)| {
            acc * s + ck * (k - 6..=k).map(|m| m as f64).product::<f64>()
        })
}

/// ∫ p*⁽⁷⁾·e δ⁽⁷⁾, ∫‖p*⁽⁷⁾‖² and ∫ (δ⁽⁷⁾)² over the support [c − a, c + a] of
/// δ(t) = a⁷ P((t − c)/a) e (so δ⁽⁷⁾ = P⁽⁷⁾), by composite Simpson on 4000 intervals (p*⁽⁷⁾ is
/// C⁵ across a knot, so the rule keeps its order there).
fn inner_products(w: &Waypoints, c: f64, a: f64, poly: &[f64], e: Vector3<f64>) -> [f64; 3] {
    let n = 4000;
    let mut acc = [0.0; 3];
    for i in 0..=n {
        let s = -1.0 + 2.0 * i as f64 / n as f64;
        let t = c + a * s;
        let seg = w.segment_at(t).unwrap();
        let (t0, t1) = w.segments().nth(seg).unwrap();
        let g = w.segment_derivative(seg, (t - t0) / (t1 - t0), 7).unwrap();
        let d = seventh(poly, s);
        let weight = simpson_weight(i, n) * 2.0 * a / n as f64;
        acc[0] += weight * g.dot(&e) * d;
        acc[1] += weight * g.norm_squared();
        acc[2] += weight * d * d;
    }
    acc
}

/// p*⁽⁷⁾ is orthogonal (in L²) to δ⁽⁷⁾ for every admissible δ, so J(p* + εδ) − J(p*) =
/// ε² ∫(δ⁽⁷⁾)² > 0: the first-order condition of the minimum, tested with bumps across each
/// interior knot (zero at the knot) and inside each segment, along random directions e. A
/// bump that moves waypoint k (δ(t_k) = a⁷ e) is not orthogonal: integrating by parts seven
/// times, ∫p*⁽⁷⁾·e δ⁽⁷⁾ = −a⁷ e·[p*⁽¹³⁾] with [p*⁽¹³⁾] the jump of p*⁽¹³⁾ at t_k (the force of
/// the interpolation constraint), checked along the jump's direction to the same 1e-9 of
/// ‖p*⁽⁷⁾‖ ‖δ⁽⁷⁾‖ as the orthogonality, and at least 100 times that tolerance.
#[test]
fn no_admissible_variation_lowers_the_cost() {
    let (points, w) = path(5);
    let mut rng = Rng::new(55);
    let mut orthogonal = MaxErr::new("|∫p⁽⁷⁾·δ⁽⁷⁾| / (‖p⁽⁷⁾‖ ‖δ⁽⁷⁾‖), admissible δ", 1e-9);
    let mut lower = MaxErr::new("J(p* + εδ) > J(p*), ε = ±1e-3", 0.0);
    let mut moving = MaxErr::new(
        "δ moving a waypoint: |∫p⁽⁷⁾·δ⁽⁷⁾ + a⁷ e·[p⁽¹³⁾]| / (‖p⁽⁷⁾‖ ‖δ⁽⁷⁾‖)",
        1e-9,
    );
    let mut least_gain = f64::INFINITY;
    let mut least_moving = f64::INFINITY;
    let durations: Vec<f64> = w.segments().map(|(t0, t1)| t1 - t0).collect();
    for k in 1..points.len() - 1 {
        let a = 0.8 * durations[k - 1].min(durations[k]);
        let t = points[k].0;
        let e = rng.unit_vec::<3>();
        let [cross, gg, dd] = inner_products(&w, t, a, &bump(true), e);
        orthogonal.add(cross.abs() / (gg * dd).sqrt(), || {
            format!("odd bump across knot {k}")
        });
        for eps in [1e-3, -1e-3] {
            let eps = eps * (gg / dd).sqrt();
            let gain = 2.0 * eps * cross + eps * eps * dd;
            least_gain = least_gain.min(gain / gg);
            lower.holds(gain > 0.0, || format!("knot {k}: ΔJ = {gain:e}"));
        }
        let jump = w.segment_derivative(k, 0.0, 13).unwrap()
            - w.segment_derivative(k - 1, 1.0, 13).unwrap();
        let e = jump.normalize();
        let [cross, gg, dd] = inner_products(&w, t, a, &bump(false), e);
        let predicted = -a.powi(7) * e.dot(&jump);
        let norms = (gg * dd).sqrt();
        least_moving = least_moving.min(cross.abs() / norms);
        moving.add((cross - predicted).abs() / norms, || {
            format!("even bump on knot {k}")
        });
        moving.holds(cross.abs() >= 1e-7 * norms, || {
            format!("knot {k}: {cross:e}")
        });
    }
    for (i, d) in durations.iter().enumerate() {
        let (t0, _) = w.segments().nth(i).unwrap();
        let e = rng.unit_vec::<3>();
        let [cross, gg, dd] = inner_products(&w, t0 + 0.5 * d, 0.45 * d, &bump(false), e);
        orthogonal.add(cross.abs() / (gg * dd).sqrt(), || {
            format!("bump inside segment {i}")
        });
    }
    // Another admissible interpolant: a C⁶ smoothstep from each waypoint to the next, at rest
    // at every waypoint; its cost is Σ ‖Δpᵢ‖² J₁/Tᵢ¹³ with J₁ the cost of the unit step over
    // 1 s (the two-waypoint minimizer, `two_waypoints_give_the_c6_smoothstep`).
    let unit = cost(&Waypoints::new(&[(0.0, Vector3::zeros()), (1.0, Vector3::x())]).unwrap());
    let chain: f64 = w
        .segments()
        .zip(points.windows(2))
        .map(|((t0, t1), p)| (p[1].1 - p[0].1).norm_squared() * unit / (t1 - t0).powi(13))
        .sum();
    let j = cost(&w);
    println!("J = {j:.6e}, the chain of smoothsteps at rest at every waypoint {chain:.6e}");
    assert!(j < chain, "{j} ≥ {chain}");
    orthogonal.check();
    lower.check();
    moving.check();
    println!(
        "least relative cost increase ΔJ/J_support at ε = ±1e-3: {least_gain:.3e}; \
         a bump moving a waypoint: |∫p⁽⁷⁾·δ⁽⁷⁾| / (‖p⁽⁷⁾‖ ‖δ⁽⁷⁾‖) ≥ {least_moving:.3e}"
    );
}

/// J = ∫‖p*⁽⁷⁾‖² by composite Simpson, 2000 intervals a segment.
fn cost(w: &Waypoints) -> f64 {
    let n = 2000;
    let mut j = 0.0;
    for (i, (t0, t1)) in w.segments().enumerate() {
        for q in 0..=n {
            let g = w.segment_derivative(i, q as f64 / n as f64, 7).unwrap();
            j += simpson_weight(q, n) * (t1 - t0) / n as f64 * g.norm_squared();
        }
    }
    j
}

/// The weight of node q of n (even) in composite Simpson, per unit step: 1, 4, 2, …, 4, 1 over 3.
fn simpson_weight(q: usize, n: usize) -> f64 {
    let w = if q == 0 || q == n {
        1.0
    } else if q % 2 == 1 {
        4.0
    } else {
        2.0
    };
    w / 3.0
}

/// With two waypoints the minimizer is the rest-to-rest polynomial of degree 13, the C⁶
/// smoothstep 1716 s⁷ − 9009 s⁸ + … + 924 s¹³.
#[test]
fn two_waypoints_give_the_c6_smoothstep() {
    let (a, b) = (Vector3::new(0.3, -1.0, 2.0), Vector3::new(1.8, 0.5, 1.2));
    for (t0, t1) in [(0.0, 1.0), (2.0, 6.5), (-3.0, -2.75)] {
        let w = Waypoints::new(&[(t0, a), (t1, b)]).unwrap();
        let blend = transition_c6(a, b, t0, t1 - t0).unwrap();
        let scale: Vec<f64> = (0..JET_LEN)
            .map(|k| {
                (0..=400)
                    .map(|i| amax(blend.jet(t0 + (t1 - t0) * i as f64 / 400.0)[k].as_slice()))
                    .fold(0.0, f64::max)
            })
            .collect();
        let mut check = MaxErr::new(
            format!("[{t0}, {t1}]: Waypoints − transition_c6, / scale"),
            1e-12,
        );
        for i in -20..=420 {
            let t = t0 + (t1 - t0) * i as f64 / 400.0;
            let (p, q) = (w.jet(t), blend.jet(t));
            for k in 0..JET_LEN {
                check.add(amax((p[k] - q[k]).as_slice()) / scale[k], || {
                    format!("t = {t}, p*⁽{k}⁾")
                });
            }
        }
        check.check();
    }
}

#[test]
fn invalid_waypoints_are_refused() {
    let p = |x: f64| Vector3::new(x, 0.0, 1.0);
    let too_few = |r| matches!(r, Err(WaypointError::TooFew { .. }));
    assert!(too_few(Waypoints::new(&[])));
    assert!(too_few(Waypoints::new(&[(0.0, p(0.0))])));
    assert!(too_few(Waypoints::with_speed_limit(0.0, &[p(1.0)], 1.0)));
    let e = Waypoints::new(&[(0.0, p(0.0)), (1.0, Vector3::new(1.0, f64::NAN, 0.0))]);
    assert!(
        matches!(
            e,
            Err(WaypointError::NonFinite {
                index: 1,
                coordinate: "y",
                ..
            })
        ),
        "{e:?}"
    );
    let e = Waypoints::new(&[(0.0, p(0.0)), (f64::INFINITY, p(1.0))]);
    assert!(matches!(
        e,
        Err(WaypointError::NonFinite {
            index: 1,
            coordinate: "t",
            ..
        })
    ));
    let e = Waypoints::new(&[(0.0, p(0.0)), (1.0, p(f64::NEG_INFINITY))]);
    assert!(matches!(
        e,
        Err(WaypointError::NonFinite {
            index: 1,
            coordinate: "x",
            ..
        })
    ));
    for t in [1.0, 0.5] {
        let e = Waypoints::new(&[(0.0, p(0.0)), (1.0, p(1.0)), (t, p(2.0))]);
        assert!(
            matches!(e, Err(WaypointError::TimesNotIncreasing { index: 2, .. })),
            "{e:?}"
        );
    }
    // Times whose differences overflow.
    let e = Waypoints::new(&[(-1e308, p(0.0)), (1e308, p(1.0))]);
    assert!(
        matches!(e, Err(WaypointError::Solve { index: 1, .. })),
        "{e:?}"
    );
    let points = [p(0.0), p(1.0), p(2.0)];
    for v in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = Waypoints::with_speed_limit(0.0, &points, v);
        assert!(
            matches!(e, Err(WaypointError::SpeedLimit { .. })),
            "{v}: {e:?}"
        );
    }
    let e = Waypoints::with_speed_limit(f64::NAN, &points, 1.0);
    assert!(matches!(e, Err(WaypointError::StartTime { .. })));
    let e = Waypoints::with_speed_limit(0.0, &[p(0.0), p(1.0), p(1.0), p(2.0)], 1.0);
    assert!(
        matches!(e, Err(WaypointError::RepeatedPoint { index: 2 })),
        "{e:?}"
    );
    let e = Waypoints::with_speed_limit(0.0, &[p(0.0), Vector3::new(0.0, 0.0, f64::NAN)], 1.0);
    assert!(matches!(
        e,
        Err(WaypointError::NonFinite {
            index: 1,
            coordinate: "z",
            ..
        })
    ));
    // Every message names what is wrong.
    let msg = Waypoints::new(&[(0.0, p(0.0)), (0.0, p(1.0))])
        .unwrap_err()
        .to_string();
    assert_eq!(
        msg,
        "waypoint 1: t = 0 is not after the previous waypoint's t = 0"
    );
}

#[test]
fn jets_are_finite_for_finite_times_and_nan_does_not_panic() {
    let (points, w) = path(6);
    let (first, last) = (points[0].1, points[points.len() - 1].1);
    for t in [
        -1e300,
        -1e3,
        w.start(),
        w.end(),
        1e3,
        1e300,
        f64::MAX,
        f64::MIN,
    ] {
        let j = w.jet(t);
        assert!(j.iter().all(|d| d.iter().all(|x| x.is_finite())), "t = {t}");
    }
    for (t, p) in [
        (f64::NEG_INFINITY, first),
        (-1e9, first),
        (f64::INFINITY, last),
        (1e9, last),
    ] {
        let j = w.jet(t);
        assert_eq!(j[0], p);
        assert!(j[1..].iter().all(|d| *d == Vector3::zeros()));
    }
    assert!(w.jet(f64::NAN).iter().all(|d| d.iter().all(|x| x.is_nan())));
    assert_eq!(w.segment_derivative(points.len(), 0.5, 1), None);
    assert_eq!(w.peak(points.len(), 1), None);
}

const CSV: &str = "\
# a box with a climb
t, x, y, z
0, 0, 0, 2

# the first leg
2.5, 1.5, 0, 2
5.0,1.5,1.5,2.5
 7.5 , 0 , 1.5 , 3
";

#[test]
fn csv_rows_with_header_comments_and_blank_lines() {
    let w = Waypoints::from_csv_reader(CSV.as_bytes()).unwrap();
    let expected = [
        (0.0, Vector3::new(0.0, 0.0, 2.0)),
        (2.5, Vector3::new(1.5, 0.0, 2.0)),
        (5.0, Vector3::new(1.5, 1.5, 2.5)),
        (7.5, Vector3::new(0.0, 1.5, 3.0)),
    ];
    assert_eq!(w, Waypoints::new(&expected).unwrap());
    // Without the header, from a file.
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"));
    let file = dir.join("sim_waypoints.csv");
    std::fs::write(&file, "0,0,0,2\n2.5,1.5,0,2\n").unwrap();
    let w = Waypoints::from_csv_path(&file).unwrap();
    assert_eq!(w, Waypoints::new(&expected[..2]).unwrap());
    let e = Waypoints::from_csv_path(dir.join("no_such_file.csv")).unwrap_err();
    assert!(matches!(e, WaypointError::Io { .. }), "{e:?}");
    assert!(e.to_string().contains("no_such_file.csv"), "{e}");
}

#[test]
fn csv_errors_name_the_line() {
    // (the text, the error's line, a part of its message)
    let cases = [
        (
            CSV.replace("5.0,1.5,1.5,2.5", "5.0,1.5,one,2.5"),
            7,
            "y = \"one\" is not a number",
        ),
        (
            CSV.replace("5.0,1.5,1.5,2.5", "5.0,1.5,1.5"),
            7,
            "expected 4 fields t, x, y, z, found 3",
        ),
        (
            CSV.replace("5.0,1.5,1.5,2.5", "2.0,1.5,1.5,2.5"),
            7,
            "waypoint 2: t = 2 is not after",
        ),
        (
            CSV.replace(" 7.5 , 0 ,", "7.5, nan,"),
            8,
            "waypoint 3: x = NaN is not finite",
        ),
        (
            CSV.replace("t, x, y, z", "time, x, y, z"),
            2,
            "t = \"time\" is not a number",
        ),
        (
            "# only a comment\n0, 1, 2, 3\n".to_string(),
            0,
            "at least 2 waypoints, got 1",
        ),
    ];
    for (text, line, part) in cases {
        let e = Waypoints::from_csv_reader(text.as_bytes()).unwrap_err();
        let msg = e.to_string();
        println!("{msg}");
        assert!(msg.contains(part), "{msg}");
        if line > 0 {
            assert!(msg.starts_with(&format!("line {line}: ")), "{msg}");
        }
    }
}

/// Durations in proportion to the leg lengths; the largest speed, sampled densely (10⁴
/// samples a segment), is v_max to 1e-6.
#[test]
fn speed_limit_sets_the_top_speed() {
    let mut rng = Rng::new(9);
    for v_max in [0.5, 2.0, 7.0] {
        let points: Vec<Vector3<f64>> = (0..6).map(|_| rng.box_vec::<3>(3.0)).collect();
        let w = Waypoints::with_speed_limit(1.5, &points, v_max).unwrap();
        assert_eq!(w.start(), 1.5);
        assert_eq!(w.points(), &points[..]);
        let per_metre: Vec<f64> = w
            .segments()
            .zip(points.windows(2))
            .map(|((t0, t1), p)| (t1 - t0) / (p[1] - p[0]).norm())
            .collect();
        for r in &per_metre {
            assert!((r / per_metre[0] - 1.0).abs() < 1e-12, "{per_metre:?}");
        }
        let mut sampled = 0.0f64;
        for (t0, t1) in w.segments() {
            for i in 0..=10_000 {
                sampled = sampled.max(w.jet(t0 + (t1 - t0) * i as f64 / 10_000.0)[1].norm());
            }
        }
        let (max, rel) = (w.max_speed(), sampled / v_max - 1.0);
        println!(
            "v_max {v_max}: sampled top speed {sampled:.9} (rel {rel:.1e}), max_speed() {max:.12}, {:.3} s a metre",
            per_metre[0]
        );
        assert!(rel.abs() < 1e-6, "{sampled} against {v_max}");
        assert!((max / v_max - 1.0).abs() < 1e-9, "{max}");
    }
}

/// The load below the acceptance vehicle (rotor plant, 20 ms rate loop, rates interface, c5)
/// through six waypoints of a box with climbs, timed at 0.5 m/s: the load is within 2 cm of
/// every waypoint at its time (the load position interpolated between the 4 ms samples).
#[test]
fn closed_loop_passes_every_waypoint_within_two_centimetres() {
    let points = BOX;
    let reference = Waypoints::with_speed_limit(0.0, &points, 0.5).unwrap();
    let rq = plant(Rotors::default());
    let law = quadrotor_law(acceptance_params(Shaping::C5), Interface::Rates);
    let t_end = reference.end() + 2.0;
    let run = simulate(
        &rq,
        &law,
        &reference,
        hanging_at(points[0]),
        &opts_250hz(t_end),
    )
    .unwrap_or_else(|e| panic!("{e:?}"));
    assert!(
        (run.summary.t - t_end).abs() < 1e-9,
        "ended at {}",
        run.summary.t
    );
    let mut misses = Vec::new();
    for (t, p) in reference.waypoints() {
        let after = run
            .samples
            .partition_point(|s| s.t < t)
            .min(run.samples.len() - 1);
        let (s1, s0) = (&run.samples[after], &run.samples[after.saturating_sub(1)]);
        let f = if s1.t > s0.t {
            (t - s0.t) / (s1.t - s0.t)
        } else {
            0.0
        };
        let p_l = s0.state.body.p_l + (s1.state.body.p_l - s0.state.body.p_l) * f;
        misses.push((p_l - p).norm());
    }
    let worst = misses.iter().copied().fold(0.0, f64::max);
    // How far p* strays from the straight legs: the minimizer of a high derivative turns
    // slowly and swings wide of the corners.
    let mut stray = 0.0f64;
    for (i, (t0, t1)) in reference.segments().enumerate() {
        let (a, b) = (points[i], points[i + 1]);
        for q in 0..=500 {
            let p = reference.jet(t0 + (t1 - t0) * q as f64 / 500.0)[0];
            let s = ((p - a).dot(&(b - a)) / (b - a).norm_squared()).clamp(0.0, 1.0);
            stray = stray.max((p - (a + (b - a) * s)).norm());
        }
    }
    println!("p* strays up to {stray:.3} m from the legs between the waypoints");
    println!(
        "waypoints at 0.5 m/s over {:.2} s: misses {:?} mm, worst {:.3} mm; tracking RMSE {:.3e} m, max tilt {:.1}°, {} slack events",
        reference.end(),
        misses.iter().map(|m| format!("{:.3}", m * 1e3)).collect::<Vec<_>>(),
        worst * 1e3,
        common::rmse(&run, 0.0),
        max_tilt(&run).to_degrees(),
        run.summary.slack_count()
    );
    assert!(worst < 0.02, "{misses:?}");
    assert_eq!(run.summary.slack_count(), 0);
}

/// A pause: one `Waypoints` ending at p, another starting there later, summed less p, is the
/// first, then p at rest, then the second, with the whole jet continuous.
#[test]
fn a_pause_joins_two_waypoint_references() {
    let (p0, p1, p2) = (Vector3::zeros(), Vector3::new(1.0, 0.5, 0.0), Vector3::z());
    let a = Waypoints::with_speed_limit(0.0, &[p0, p1], 1.0).unwrap();
    let b = Waypoints::with_speed_limit(a.end() + 2.0, &[p1, p2], 1.0).unwrap();
    let (t_a, t_b) = (a.end(), b.start());
    let joined = Sum(vec![
        Box::new(a.clone()),
        Box::new(Offset {
            inner: b.clone(),
            offset: -p1,
        }),
    ]);
    for i in 0..=400 {
        let t = -1.0 + (b.end() + 2.0) * i as f64 / 400.0;
        let want = if t <= t_b { a.jet(t) } else { b.jet(t) };
        let got = joined.jet(t);
        for k in 0..JET_LEN {
            assert!((got[k] - want[k]).amax() <= 1e-12, "t = {t}, p*⁽{k}⁾");
        }
    }
    for t in [t_a, t_b] {
        let (before, after) = (joined.jet(t - 1e-9), joined.jet(t + 1e-9));
        assert!((before[0] - p1).amax() < 1e-12 && (after[0] - p1).amax() < 1e-12);
        assert!((1..JET_LEN).all(|k| before[k].amax() < 1e-5 && after[k].amax() < 1e-5));
    }
}

/// The references whose jets were recorded on the code that minimized ∫‖p*⁽⁷⁾‖² alone
/// (`tests/data/waypoints_order7_jets.txt`): three random paths with given times and the box
/// of the closed-loop test timed in proportion to its legs at 0.5 m/s; each with the times it
/// was sampled at (12 a segment, the knots and ±1e-3 s about them).
fn recorded_order7() -> Vec<(String, Waypoints, Vec<f64>)> {
    let mut cases: Vec<(String, Waypoints)> = (1..=3)
        .map(|seed| (format!("random {seed}"), path(seed).1))
        .collect();
    cases.push((
        "box at 0.5 m/s".into(),
        Waypoints::with_speed_limit(0.0, &BOX, 0.5).unwrap(),
    ));
    cases
        .into_iter()
        .map(|(name, w)| {
            let mut ts = Vec::new();
            for (t0, t1) in w.segments() {
                ts.extend((0..12).map(|i| t0 + (t1 - t0) * i as f64 / 12.0));
                ts.extend([t0 - 1e-3, t1 + 1e-3]);
            }
            ts.push(w.end());
            (name, w, ts)
        })
        .collect()
}

const RECORDED_ORDER7: &str = "tests/data/waypoints_order7_jets.txt";

/// Writes the recording: run once on the code before the cost order became a choice
/// (`cargo test -p slung-sim --test sim_waypoints -- --ignored record_order7_jets`); the knot
/// times first (k = `knot`), then p* … p*⁽⁶⁾ at each sample: case, t, k, x, y, z (f64 bits).
#[test]
#[ignore]
fn record_order7_jets() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(RECORDED_ORDER7);
    let mut text = String::from(
        "# p* … p*⁽⁶⁾ of sim/tests/sim_waypoints.rs recorded_order7(), as written by\n\
         # record_order7_jets on the code that minimized ∫‖p*⁽⁷⁾‖² alone: case, t, k, x, y, z\n\
         # (f64 bits); rows with k = knot give the knot times\n",
    );
    let bits = |x: f64| format!("{:016x}", x.to_bits());
    for (name, w, ts) in recorded_order7() {
        for &t in w.times() {
            text.push_str(&format!("{name}\t{}\tknot\t0\t0\t0\n", bits(t)));
        }
        for t in ts {
            for (k, d) in w.jet(t).iter().enumerate() {
                text.push_str(&format!(
                    "{name}\t{}\t{k}\t{}\t{}\t{}\n",
                    bits(t),
                    bits(d.x),
                    bits(d.y),
                    bits(d.z)
                ));
            }
        }
    }
    std::fs::write(path, text).unwrap();
}

/// The box with climbs of the closed-loop test.
const BOX: [Vector3<f64>; 6] = [
    Vector3::new(0.0, 0.0, 2.0),
    Vector3::new(1.5, 0.0, 2.0),
    Vector3::new(1.5, 1.5, 2.5),
    Vector3::new(0.0, 1.5, 3.0),
    Vector3::new(0.0, 0.0, 2.5),
    Vector3::new(1.0, 0.5, 2.0),
];
