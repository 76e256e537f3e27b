//! The reference through waypoints (`Waypoints`):
//!
//! - every jet entry against a fourth-order central difference of the one below, inside the
//!   segments of a random 3-D path with durations from 0.5 to 3 s (a wrong chain factor 1/Tʲ
//!   is off by a factor of up to 3), for snap, the seventh derivative and rest at the waypoints;
//! - continuity: the jet to p*⁽⁶⁾ across every knot, the ends with their holds included, for
//!   every cost order and at rest; for r = 7 the segment polynomials C¹² at the interior knots
//!   (the minimizer's natural conditions) and p*⁽¹³⁾ jumping there; the waypoints hit;
//! - optimality: for r = 7, ∫ p*⁽⁷⁾·δ⁽⁷⁾ = 0 for smooth admissible variations δ (vanishing at
//!   every knot), so no admissible p* + εδ costs less, while a δ that moves a waypoint is seen;
//!   for every r, ∫ p*⁽ʳ⁾·δ⁽ʳ⁾ = 0 for the variations of the degree-13 C⁶ class, and the
//!   minimizer of another order fails it; with two waypoints every shape is the C⁶ smoothstep
//!   (`transition_c6`); r = 7 gives the jets recorded on the solve before the order was a
//!   choice;
//! - rest at every waypoint: each segment `transition_c6` from one waypoint to the next, no
//!   deviation from the legs;
//! - `deviation`, `max_deviation` against a dense sampling of the distance to the polyline;
//! - errors: too few points, NaN and infinity, times not increasing, a bad speed limit, a
//!   repeated point, bad options (cost order, a_max, a trapezoid without a_max), CSV lines
//!   that are not rows or whose waypoint is wrong (named by line);
//! - the speed limit: each allocation's durations, the top speed = v_max, with a_max the top
//!   acceleration ≤ a_max (= where it binds), at rest each leg at its own limit;
//! - closed loop: the load below the acceptance quadrotor (rotor plant, rates interface)
//!   through a 3-D path of six waypoints, with the default options at 0.5 m/s, passes every
//!   waypoint within 2 cm.
//!
//! Every test prints its figures (`-- --nocapture`).

use crate::common;

use common::{acceptance_params, hanging_at, max_tilt, opts_250hz, plant, quadrotor_law};
use nalgebra::Vector3;
use slung_runtime::load_quadrotor::Interface;
use slung_runtime::Shaping;
use slung_sim::driver::simulate;
use slung_sim::trajectory::{transition_c6, Offset, Sum, Trajectory, JET_LEN};
use slung_sim::waypoints::COST_ORDERS;
use slung_sim::{Rotors, TimeAllocation, WaypointError, WaypointOptions, Waypoints};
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

/// Passing through the waypoints, minimizing ∫‖p*⁽ʳ⁾‖².
fn passing(cost_order: usize) -> WaypointOptions {
    WaypointOptions {
        stop_at_waypoints: false,
        cost_order,
        ..WaypointOptions::default()
    }
}

/// At rest at every waypoint.
fn stopping() -> WaypointOptions {
    WaypointOptions {
        stop_at_waypoints: true,
        ..WaypointOptions::default()
    }
}

/// Every shape: each cost order passing through, and at rest at the waypoints.
fn shapes() -> Vec<(String, WaypointOptions)> {
    let mut out: Vec<_> = COST_ORDERS
        .map(|r| (format!("r = {r}"), passing(r)))
        .collect();
    out.push(("at rest".into(), stopping()));
    out
}

/// The random path of `seed` (7 waypoints) and its minimizer of ∫‖p*⁽⁷⁾‖².
fn path(seed: u64) -> (Vec<(f64, Vector3<f64>)>, Waypoints) {
    path_with(seed, &passing(7))
}

fn path_with(seed: u64, options: &WaypointOptions) -> (Vec<(f64, Vector3<f64>)>, Waypoints) {
    let points = random_path(&mut Rng::new(seed), 7);
    let w = Waypoints::with_options(&points, options).unwrap();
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
    // (seed, options, tolerance): snap's higher derivatives are larger against the lower ones,
    // and so is the differences' truncation error (1.4e-8 and 1.1e-8 measured at seed 3).
    let cases = [
        (1, passing(7), 1e-8),
        (2, passing(7), 1e-8),
        (3, passing(4), 5e-8),
        (3, stopping(), 5e-8),
    ];
    for (seed, options, tolerance) in cases {
        let (_, w) = path_with(seed, &options);
        let s = scales(&w);
        let mut rng = Rng::new(100 + seed);
        let shape = if options.stop_at_waypoints {
            "at rest".to_string()
        } else {
            format!("r = {}", options.cost_order)
        };
        let mut checks: Vec<MaxErr> = (1..JET_LEN)
            .map(|k| {
                MaxErr::new(
                    format!("seed {seed}, {shape}: p*⁽{k}⁾ against FD of p*⁽{}⁾", k - 1),
                    tolerance,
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
    // The public jet across each knot, t_k ± ε: p* … p*⁽⁶⁾ move by up to 2ε |p*⁽ᵐ⁺¹⁾|, ε =
    // 1e-9 s (plus rounding); a jump would be of the order of |p*⁽ᵐ⁾|. And through every
    // waypoint.
    for (shape, options) in shapes() {
        let (points, w) = path_with(4, &options);
        let s = scales(&w);
        let mut jet_check = MaxErr::new(
            format!("{shape}: |jet(t_k + ε) − jet(t_k − ε)| / (3ε |p⁽ᵐ⁺¹⁾| + 1e-13 |p⁽ᵐ⁾|)"),
            1.0,
        );
        let mut hit = MaxErr::new(format!("{shape}: |p*(tᵢ) − pᵢ| / extent"), 1e-13);
        for (k, &(t, p)) in points.iter().enumerate() {
            let eps = 1e-9 * t.abs().max(1.0);
            let (before, after) = (w.jet(t - eps), w.jet(t + eps));
            for m in 0..JET_LEN {
                let bound = 3.0 * eps * s[m + 1] + 1e-13 * s[m];
                jet_check.add(amax((after[m] - before[m]).as_slice()) / bound, || {
                    format!("knot {k}, p*⁽{m}⁾")
                });
            }
            hit.add(amax((w.jet(t)[0] - p).as_slice()) / s[0], || {
                format!("waypoint {k}")
            });
        }
        jet_check.check();
        hit.check();
    }
    let (points, w) = path(4);
    let s = scales(&w);
    let n = points.len();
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
        let d = poly_derivative(poly, s, 7);
        add_products(&mut acc, simpson_weight(i, n) * 2.0 * a / n as f64, g, e, d);
    }
    acc
}

/// One quadrature node of (∫ g·e d, ∫‖g‖², ∫ d²).
fn add_products(acc: &mut [f64; 3], weight: f64, g: Vector3<f64>, e: Vector3<f64>, d: f64) {
    acc[0] += weight * g.dot(&e) * d;
    acc[1] += weight * g.norm_squared();
    acc[2] += weight * d * d;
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

/// With two waypoints every shape is the rest-to-rest polynomial of degree 13, the C⁶
/// smoothstep 1716 s⁷ − 9009 s⁸ + … + 924 s¹³ (there is nothing to minimize over).
#[test]
fn two_waypoints_give_the_c6_smoothstep() {
    let (a, b) = (Vector3::new(0.3, -1.0, 2.0), Vector3::new(1.8, 0.5, 1.2));
    for ((t0, t1), (shape, options)) in [(0.0, 1.0), (2.0, 6.5), (-3.0, -2.75)]
        .into_iter()
        .flat_map(|span| shapes().into_iter().map(move |shape| (span, shape)))
    {
        let w = Waypoints::with_options(&[(t0, a), (t1, b)], &options).unwrap();
        let blend = transition_c6(a, b, t0, t1 - t0).unwrap();
        let scale: Vec<f64> = (0..JET_LEN)
            .map(|k| {
                (0..=400)
                    .map(|i| amax(blend.jet(t0 + (t1 - t0) * i as f64 / 400.0)[k].as_slice()))
                    .fold(0.0, f64::max)
            })
            .collect();
        let mut check = MaxErr::new(
            format!("[{t0}, {t1}], {shape}: Waypoints − transition_c6, / scale"),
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
    // Bad options, refused by both constructors whether or not they would be used.
    let timed = [(0.0, p(0.0)), (1.0, p(1.0))];
    let refused = |options: WaypointOptions, expected: &dyn Fn(&WaypointError) -> bool| {
        for e in [
            Waypoints::with_options(&timed, &options).unwrap_err(),
            Waypoints::with_speed_limit_and(0.0, &points, 1.0, &options).unwrap_err(),
        ] {
            println!("{options:?}: {e}");
            assert!(expected(&e), "{options:?}: {e:?}");
        }
    };
    for value in [0, 3, 8, 13] {
        for stop_at_waypoints in [false, true] {
            let options = WaypointOptions {
                cost_order: value,
                stop_at_waypoints,
                ..WaypointOptions::default()
            };
            refused(
                options,
                &|e| matches!(e, WaypointError::CostOrder { value: v } if *v == value),
            );
        }
    }
    for value in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let options = WaypointOptions {
            a_max: Some(value),
            ..WaypointOptions::default()
        };
        refused(
            options,
            &|e| matches!(e, WaypointError::AccelerationLimit { value: v } if v.to_bits() == value.to_bits()),
        );
    }
    let options = WaypointOptions {
        allocation: TimeAllocation::Trapezoid,
        ..passing(4)
    };
    refused(options, &|e| {
        matches!(e, WaypointError::TrapezoidWithoutAcceleration)
    });
    assert_eq!(
        WaypointError::CostOrder { value: 8 }.to_string(),
        "cost order 8 is not one of 4 (snap) … 7: the cost ∫‖p*⁽ʳ⁾‖² needs r in 4 ..= 7"
    );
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

/// Each allocation's durations (their ratios: the one scaling keeps them), and the limits: the
/// largest speed, sampled densely (10⁴ samples a segment), at most v_max to 1e-6 and
/// `max_speed()` to 1e-9; with a_max, `max_acceleration()` at most a_max to 1e-9; one of the
/// two at its limit to 1e-9 (the speed without a_max).
#[test]
fn speed_limit_sets_the_top_speed() {
    let mut rng = Rng::new(9);
    let trapezoid = |a: f64| {
        move |d: f64, v: f64| {
            if d >= v * v / a {
                d / v + v / a
            } else {
                2.0 * (d / a).sqrt()
            }
        }
    };
    type Shape = Box<dyn Fn(f64, f64) -> f64>;
    // (name, options, the durations up to one factor from (d, v_max))
    let cases: Vec<(&str, WaypointOptions, Shape)> = vec![
        (
            "at rest (default)",
            WaypointOptions::default(),
            Box::new(|d, _| d),
        ),
        (
            "r = 4, ∝ d",
            WaypointOptions {
                allocation: TimeAllocation::Distance,
                ..passing(4)
            },
            Box::new(|d, _| d),
        ),
        ("r = 5, √d", passing(5), Box::new(|d, _| d.sqrt())),
        (
            "r = 4, √d, a_max 0.05",
            WaypointOptions {
                a_max: Some(0.05),
                ..passing(4)
            },
            Box::new(|d, _| d.sqrt()),
        ),
        (
            "r = 7, trapezoid a_max 0.8",
            WaypointOptions {
                allocation: TimeAllocation::Trapezoid,
                a_max: Some(0.8),
                ..passing(7)
            },
            Box::new(trapezoid(0.8)),
        ),
    ];
    for v_max in [0.5, 2.0, 7.0] {
        let points: Vec<Vector3<f64>> = (0..6).map(|_| rng.box_vec::<3>(3.0)).collect();
        for (name, options, shape) in &cases {
            let w = Waypoints::with_speed_limit_and(1.5, &points, v_max, options).unwrap();
            assert_eq!(w.start(), 1.5);
            assert_eq!(w.points(), &points[..]);
            let ratio: Vec<f64> = w
                .segments()
                .zip(points.windows(2))
                .map(|((t0, t1), p)| (t1 - t0) / shape((p[1] - p[0]).norm(), v_max))
                .collect();
            for r in &ratio {
                assert!((r / ratio[0] - 1.0).abs() < 1e-12, "{name}: {ratio:?}");
            }
            let mut sampled = 0.0f64;
            for segment in 0..w.segments().len() {
                for i in 0..=10_000 {
                    let tau = i as f64 / 10_000.0;
                    let v = w.segment_derivative(segment, tau, 1).unwrap();
                    sampled = sampled.max(v.norm());
                }
            }
            let (speed, rel) = (w.max_speed() / v_max, sampled / v_max - 1.0);
            let acceleration = options.a_max.map_or(0.0, |a| w.max_acceleration() / a);
            println!(
                "v_max {v_max}, {name}: sampled top speed {sampled:.9} (rel {rel:.1e}), \
                 max_speed()/v_max {speed:.12}, max_acceleration()/a_max {acceleration:.12}, \
                 {:.2} s",
                w.end() - w.start()
            );
            assert!(rel < 1e-6, "{name}: {sampled} against {v_max}");
            assert!(speed < 1.0 + 1e-9 && acceleration < 1.0 + 1e-9, "{name}");
            assert!((speed.max(acceleration) - 1.0).abs() < 1e-9, "{name}");
            if options.a_max.is_none() {
                assert!(rel.abs() < 1e-6, "{name}: {sampled} against {v_max}");
            }
        }
    }
}

/// The defaults: at rest at every waypoint, each leg timed by its own limits; passing
/// through, snap with durations ∝ √d; `new` and `with_speed_limit` use them.
#[test]
fn new_and_with_speed_limit_use_the_defaults() {
    let default = WaypointOptions::default();
    assert_eq!(
        default,
        WaypointOptions {
            stop_at_waypoints: true,
            cost_order: 4,
            allocation: TimeAllocation::SquareRoot,
            a_max: None,
        }
    );
    let (points, w) = path_with(8, &default);
    assert_eq!(Waypoints::new(&points).unwrap(), w);
    let positions: Vec<_> = points.iter().map(|p| p.1).collect();
    assert_eq!(
        Waypoints::with_speed_limit(0.5, &positions, 1.3).unwrap(),
        Waypoints::with_speed_limit_and(0.5, &positions, 1.3, &default).unwrap()
    );
    // At rest: no derivative at any knot (to rounding, 1e-12 of its scale).
    let s = scales(&w);
    for segment in 0..w.segments().len() {
        for (m, scale) in s.iter().enumerate().take(JET_LEN).skip(1) {
            for tau in [0.0, 1.0] {
                let d = w.segment_derivative(segment, tau, m).unwrap();
                assert!(
                    d.amax() < 1e-12 * scale,
                    "segment {segment}, τ = {tau}, p*⁽{m}⁾ = {d}"
                );
            }
        }
    }
}

/// At rest at every waypoint each segment is `transition_c6` from one waypoint to the next (to
/// 1e-12 of each derivative's scale), so p* stays on the legs (`max_deviation` 1e-12 of the
/// extent); passing through, the same waypoints are left by up to a leg's length.
#[test]
fn at_rest_every_segment_is_the_c6_smoothstep_along_its_leg() {
    let (points, w) = path_with(6, &stopping());
    let s = scales(&w);
    let mut check = MaxErr::new(
        "at rest: Waypoints − transition_c6 of its leg, / scale",
        1e-12,
    );
    for (i, (t0, t1)) in w.segments().enumerate() {
        let blend = transition_c6(points[i].1, points[i + 1].1, t0, t1 - t0).unwrap();
        for q in 0..=200 {
            let tau = q as f64 / 200.0;
            let t = t0 + (t1 - t0) * tau;
            let expected = blend.jet(t);
            for (k, e) in expected.iter().enumerate() {
                let got = w.segment_derivative(i, tau, k).unwrap();
                check.add(amax((got - e).as_slice()) / s[k], || {
                    format!("segment {i}, τ = {tau}, p*⁽{k}⁾")
                });
            }
        }
    }
    check.check();
    let deviation = w.max_deviation();
    let passing = path_with(6, &passing(4)).1.max_deviation();
    println!("at rest: max deviation {deviation:.2e} m; passing through (r = 4) {passing:.3} m");
    assert!(deviation < 1e-12 * s[0], "{deviation}");
    assert!(passing > 0.1, "{passing}");
}

/// At rest at every waypoint each leg is the fastest smoothstep within both limits: its own
/// top speed is v_max, or its top acceleration a_max, to 1e-9; the short legs (below
/// ŝ″/ŝ′² · v_max²/a_max = 1.53 m at 1 m/s and 1 m/s², ŝ′ = 2.93 and ŝ″ = 13.18 the unit
/// smoothstep's) at a_max, the long ones at v_max.
#[test]
fn at_rest_every_leg_reaches_its_own_limit() {
    let (v_max, a_max) = (1.0, 1.0);
    let lengths = [0.1, 0.5, 1.4, 1.7, 3.0, 6.0];
    let mut rng = Rng::new(21);
    let mut points = vec![Vector3::new(0.0, 0.0, 2.0)];
    for d in lengths {
        let last = points[points.len() - 1];
        points.push(last + rng.unit_vec::<3>() * d);
    }
    let options = WaypointOptions {
        a_max: Some(a_max),
        ..stopping()
    };
    let w = Waypoints::with_speed_limit_and(0.0, &points, v_max, &options).unwrap();
    let mut at_speed = 0;
    for (i, d) in lengths.iter().enumerate() {
        let speed = w.peak(i, 1).unwrap().1 / v_max;
        let acceleration = w.peak(i, 2).unwrap().1 / a_max;
        println!("leg {i}, {d} m: top speed/v_max {speed:.12}, top acceleration/a_max {acceleration:.12}");
        assert!((speed.max(acceleration) - 1.0).abs() < 1e-9, "leg {i}");
        assert!(speed < 1.0 + 1e-9 && acceleration < 1.0 + 1e-9, "leg {i}");
        let binding = if *d < 1.53 { acceleration } else { speed };
        assert!((binding - 1.0).abs() < 1e-9, "leg {i}");
        at_speed += usize::from(*d >= 1.53);
    }
    assert_eq!(at_speed, 3);
}

/// `deviation` and `max_deviation` against a dense sampling (2000 points a segment) of the
/// distance from p* to the nearest point of every leg, on a serpentine of 4 m legs 0.3 m apart
/// passed through (r = 7, durations ∝ d, so that it strays): the refined maximum is at least
/// the sampled one and above it by at most 1e-5 of it. There the nearest leg is not always the
/// segment's own (their maxima differ), which a distance to the own leg alone would miss.
#[test]
fn deviation_is_the_distance_to_the_nearest_leg() {
    let corners = [
        (0.0, 0.0),
        (4.0, 0.0),
        (4.0, 0.3),
        (0.0, 0.3),
        (0.0, 0.6),
        (4.0, 0.6),
    ];
    let positions: Vec<Vector3<f64>> = corners
        .iter()
        .map(|&(x, y)| Vector3::new(x, y, 2.0))
        .collect();
    let options = WaypointOptions {
        allocation: TimeAllocation::Distance,
        ..passing(7)
    };
    let w = Waypoints::with_speed_limit_and(0.0, &positions, 1.0, &options).unwrap();
    let points: Vec<(f64, Vector3<f64>)> = w.waypoints().collect();
    let legs: Vec<(Vector3<f64>, Vector3<f64>)> =
        points.windows(2).map(|p| (p[0].1, p[1].1)).collect();
    let to_leg = |p: Vector3<f64>, (a, b): (Vector3<f64>, Vector3<f64>)| {
        let s = ((p - a).dot(&(b - a)) / (b - a).norm_squared()).clamp(0.0, 1.0);
        (p - (a + (b - a) * s)).norm()
    };
    let mut own_differs = false;
    let mut worst = 0.0f64;
    for (i, (t0, t1)) in w.segments().enumerate() {
        let (mut sampled, mut own) = (0.0f64, 0.0f64);
        for q in 0..=2000 {
            let p = w.jet(t0 + (t1 - t0) * q as f64 / 2000.0)[0];
            let nearest = legs
                .iter()
                .map(|&l| to_leg(p, l))
                .fold(f64::INFINITY, f64::min);
            sampled = sampled.max(nearest);
            own = own.max(to_leg(p, legs[i]));
        }
        let (t, found) = w.deviation(i).unwrap();
        let p = w.jet(t)[0];
        let at_t = legs
            .iter()
            .map(|&l| to_leg(p, l))
            .fold(f64::INFINITY, f64::min);
        println!("segment {i}: deviation {found:.9} m at t = {t:.4} (sampled {sampled:.9}, own leg {own:.6})");
        assert!(
            found >= sampled * (1.0 - 1e-12) && found <= sampled * (1.0 + 1e-5),
            "segment {i}"
        );
        assert!(
            (at_t - found).abs() <= 1e-12 * found,
            "segment {i}: {at_t} at t"
        );
        assert!(t0 <= t && t <= t1);
        own_differs |= own > sampled * (1.0 + 1e-3);
        worst = worst.max(found);
    }
    assert!(own_differs);
    assert_eq!(w.max_deviation(), worst);
    assert_eq!(w.deviation(points.len()), None);
}

/// The load below the acceptance vehicle (rotor plant, 20 ms rate loop, rates interface, c5)
/// through six waypoints of a box with climbs, with the default options (at rest at every
/// waypoint) at 0.5 m/s: the load is within 2 cm of every waypoint at its time (the load
/// position interpolated between the 4 ms samples).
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
    println!(
        "p* strays up to {:.2e} m from the legs between the waypoints",
        reference.max_deviation()
    );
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
        Waypoints::with_speed_limit_and(
            0.0,
            &BOX,
            0.5,
            &WaypointOptions {
                allocation: TimeAllocation::Distance,
                ..passing(7)
            },
        )
        .unwrap(),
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
/// (`cargo test -p slung-sim --test sim -- --ignored sim_waypoints::record_order7_jets`); the knot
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

/// The cost order 7 of the Gram-matrix solve gives what the solve of the natural conditions
/// (p⁽⁷⁾ … p⁽¹²⁾ continuous) gave: the recorded knot times to 1e-11 of the span (the top speed
/// they were scaled by, measured again), and every recorded jet entry to 1e-8 of that
/// derivative's largest recorded value in its case. The two differ by up to 7.6e-9 (measured):
/// against an exact rational solve of the same problem (done once, outside the tests) the
/// recorded jets are off by up to 7.5e-9, those of the Gram-matrix solve by up to 3.8e-9.
#[test]
fn order_7_gives_the_recorded_jets() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(RECORDED_ORDER7);
    let text = std::fs::read_to_string(path).unwrap();
    let value = |s: &str| f64::from_bits(u64::from_str_radix(s, 16).unwrap());
    let options = WaypointOptions {
        allocation: TimeAllocation::Distance,
        ..passing(7)
    };
    let mut knots = MaxErr::new("recorded knot times − now, / duration", 1e-11);
    let mut jets: Vec<MaxErr> = (0..JET_LEN)
        .map(|k| MaxErr::new(format!("recorded p*⁽{k}⁾ − now, / largest recorded"), 1e-8))
        .collect();
    for (name, _, _) in recorded_order7() {
        let rows: Vec<Vec<&str>> = text
            .lines()
            .filter(|l| l.split('\t').next() == Some(name.as_str()))
            .map(|l| l.split('\t').collect())
            .collect();
        let times: Vec<f64> = rows
            .iter()
            .filter(|r| r[2] == "knot")
            .map(|r| value(r[1]))
            .collect();
        let now = if name.starts_with("box") {
            let w = Waypoints::with_speed_limit_and(0.0, &BOX, 0.5, &options).unwrap();
            let span = w.end() - w.start();
            for (a, b) in w.times().iter().zip(&times) {
                knots.add((a - b).abs() / span, || format!("{name}: t = {b}"));
            }
            w
        } else {
            let points: Vec<_> = times.iter().copied().zip(path_points(&name)).collect();
            Waypoints::with_options(&points, &options).unwrap()
        };
        let samples: Vec<(f64, usize, Vector3<f64>)> = rows
            .iter()
            .filter(|r| r[2] != "knot")
            .map(|r| {
                let v = Vector3::new(value(r[3]), value(r[4]), value(r[5]));
                (value(r[1]), r[2].parse().unwrap(), v)
            })
            .collect();
        let mut scale = [0.0f64; JET_LEN];
        for (_, k, v) in &samples {
            scale[*k] = scale[*k].max(v.amax());
        }
        assert!(samples.len() > 400, "{name}: {} samples", samples.len());
        for (t, k, v) in samples {
            jets[k].add((now.jet(t)[k] - v).amax() / scale[k], || {
                format!("{name}: t = {t}, p*⁽{k}⁾")
            });
        }
    }
    knots.check();
    jets.iter().for_each(MaxErr::check);
}

/// The positions of recorded case `name` ("random <seed>").
fn path_points(name: &str) -> Vec<Vector3<f64>> {
    let seed = name.trim_start_matches("random ").parse().unwrap();
    path(seed).0.into_iter().map(|(_, p)| p).collect()
}

/// A polynomial in s with coefficients c (lowest power first): its `order`-th derivative at s.
fn poly_derivative(c: &[f64], s: f64, order: usize) -> f64 {
    c.iter()
        .enumerate()
        .skip(order)
        .rev()
        .fold(0.0, |acc, (k, ck)| {
            acc * s + ck * (k + 1 - order..=k).map(|m| m as f64).product::<f64>()
        })
}

/// The product of two polynomials (coefficients lowest power first).
fn poly_mul(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut c = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            c[i + j] += x * y;
        }
    }
    c
}

/// The two pieces of a variation inside the class the solve minimizes over, in s = (t − t_k)/h:
/// on [−l, 0] the polynomial (s + l)⁷ P(s) and on [0, r] the polynomial (r − s)⁷ Q(s) (degree
/// 13, their value and derivatives to the 6th zero at −l and r), with P, Q of degree 6 such
/// that both start with the Taylor coefficients `jet` = (0, j₁, …, j₆) at s = 0. So the
/// variation is C⁶, zero at every waypoint and at rest at the ends, like the difference of two
/// admissible references: δ moves only the derivatives of knot k.
fn knot_variation(jet: &[f64; 7], l: f64, r: f64) -> [Vec<f64>; 2] {
    let binomial =
        |n: usize, k: usize| (0..k).fold(1.0, |b, i| b * (n - i) as f64 / (i + 1) as f64);
    // (s + l)⁷ and (r − s)⁷; their inverses as series to s⁶: (s + l)⁻⁷ = l⁻⁷ Σ C(6+m, m) (−s/l)ᵐ.
    let power = |a: f64, sign: f64| -> Vec<f64> {
        (0..=7)
            .map(|i| binomial(7, i) * a.powi(7 - i as i32) * sign.powi(i as i32))
            .collect()
    };
    let inverse = |a: f64, sign: f64| -> Vec<f64> {
        (0..7)
            .map(|m| binomial(6 + m, m) * (-sign / a).powi(m as i32) / a.powi(7))
            .collect()
    };
    [(l, 1.0), (r, -1.0)].map(|(a, sign)| {
        let mut p = poly_mul(jet, &inverse(a, sign));
        p.truncate(7);
        poly_mul(&power(a, sign), &p)
    })
}

/// ∫ p*⁽ʳ⁾·e δ⁽ʳ⁾, ∫‖p*⁽ʳ⁾‖² and ∫ (δ⁽ʳ⁾)² over the two segments beside knot k, for the
/// variation δ(t) = e [`knot_variation`]((t − t_k)/h), by composite Simpson on 2000 intervals a
/// segment (the integrands are polynomials of degree ≤ 18 there).
fn knot_inner_products(
    w: &Waypoints,
    k: usize,
    order: usize,
    pieces: &[Vec<f64>; 2],
    h: f64,
    e: Vector3<f64>,
) -> [f64; 3] {
    let n = 2000;
    let mut acc = [0.0; 3];
    for (segment, piece) in [(k - 1, &pieces[0]), (k, &pieces[1])] {
        let (t0, t1) = w.segments().nth(segment).unwrap();
        let tk = w.times()[k];
        for q in 0..=n {
            let tau = q as f64 / n as f64;
            let t = t0 + (t1 - t0) * tau;
            let g = w.segment_derivative(segment, tau, order).unwrap();
            let d = poly_derivative(piece, (t - tk) / h, order) / h.powi(order as i32);
            add_products(
                &mut acc,
                simpson_weight(q, n) * (t1 - t0) / n as f64,
                g,
                e,
                d,
            );
        }
    }
    acc
}

/// For every cost order r: p*⁽ʳ⁾ is orthogonal (in L²) to δ⁽ʳ⁾ for the variations δ that move
/// one interior knot's derivatives ṗ … p⁽⁶⁾ along a random direction (`knot_variation`): these
/// span the class the solve minimizes over (degree 13, C⁶, through the waypoints, at rest at the
/// ends), so J(p* + εδ) − J(p*) = ε² ∫(δ⁽ʳ⁾)² > 0 for all of them. The test sees a wrong order:
/// the minimizer of another order is not orthogonal (at least 1e-3 where 1e-9 is allowed).
#[test]
fn no_variation_in_the_class_lowers_the_cost_of_any_order() {
    let (points, _) = path(5);
    let mut rng = Rng::new(57);
    let durations: Vec<f64> = points.windows(2).map(|w| w[1].0 - w[0].0).collect();
    // (knot, jet, direction) shared by every order.
    let variations: Vec<(usize, [f64; 7], Vector3<f64>)> = (1..points.len() - 1)
        .flat_map(|k| [k, k])
        .map(|k| {
            let mut jet = [0.0; 7];
            for j in jet.iter_mut().skip(1) {
                *j = rng.uniform(-1.0, 1.0);
            }
            (k, jet, rng.unit_vec::<3>())
        })
        .collect();
    let orthogonality = |w: &Waypoints, order: usize| {
        let mut worst = 0.0f64;
        let mut least_gain = f64::INFINITY;
        for &(k, jet, e) in &variations {
            let h = durations[k - 1].min(durations[k]);
            let pieces = knot_variation(&jet, durations[k - 1] / h, durations[k] / h);
            let [cross, gg, dd] = knot_inner_products(w, k, order, &pieces, h, e);
            worst = worst.max(cross.abs() / (gg * dd).sqrt());
            for eps in [1e-3, -1e-3] {
                let eps = eps * (gg / dd).sqrt();
                least_gain = least_gain.min((2.0 * eps * cross + eps * eps * dd) / gg);
            }
        }
        (worst, least_gain)
    };
    let solved: Vec<(usize, Waypoints)> = COST_ORDERS
        .map(|r| (r, Waypoints::with_options(&points, &passing(r)).unwrap()))
        .collect();
    for (r, w) in &solved {
        let (worst, least_gain) = orthogonality(w, *r);
        println!(
            "r = {r}: |∫p⁽ʳ⁾·δ⁽ʳ⁾| / (‖p⁽ʳ⁾‖ ‖δ⁽ʳ⁾‖) ≤ {worst:.2e}; least ΔJ/J at ε = ±1e-3 {least_gain:.3e}"
        );
        assert!(worst < 1e-9, "r = {r}: {worst:e}");
        assert!(least_gain > 0.0, "r = {r}: {least_gain:e}");
        for (other, v) in &solved {
            if other != r {
                let (wrong, _) = orthogonality(v, *r);
                println!(
                    "    the minimizer of order {other} against order {r}'s cost: {wrong:.2e}"
                );
                assert!(wrong > 1e-3, "r = {r}, order {other}: {wrong:e}");
            }
        }
    }
}
