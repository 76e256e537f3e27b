//! How rest at the waypoints, the cost order and the time allocation shape a reference through
//! waypoints (`Waypoints::with_speed_limit_and`): on the box of the closed-loop test and on 20
//! seeded random 3-D paths, the worst distance of p* from the polyline, that distance over the
//! shortest adjacent leg, the top speed over the average, and the total time under the same
//! limits.
//!
//! `cargo run -p slung-sim --release --example waypoint_study`

use nalgebra::Vector3;
use slung_sim::{TimeAllocation, WaypointOptions, Waypoints};
use slung_testkit::Rng;

/// The limits every reference is timed by.
const V_MAX: f64 = 1.0;
const A_MAX: f64 = 1.0;
const RANDOM_PATHS: u64 = 20;
/// The rounds of the speed iteration (each segment's duration times its own top speed over
/// the largest, then solved again).
const SPEED_ITERATIONS: usize = 3;

/// The box with climbs of the closed-loop test (1.5 m legs, 90° turns).
fn box_path() -> Vec<Vector3<f64>> {
    vec![
        Vector3::new(0.0, 0.0, 2.0),
        Vector3::new(1.5, 0.0, 2.0),
        Vector3::new(1.5, 1.5, 2.5),
        Vector3::new(0.0, 1.5, 3.0),
        Vector3::new(0.0, 0.0, 2.5),
        Vector3::new(1.0, 0.5, 2.0),
    ]
}

/// Eight waypoints: legs of 0.3 to 4 m (log-uniform), each turning 30° to 170° left or right
/// from the one before, climbing or descending at up to 35°.
fn random_path(seed: u64) -> Vec<Vector3<f64>> {
    let mut rng = Rng::new(seed);
    let mut p = Vector3::new(0.0, 0.0, 2.0);
    let mut azimuth = rng.uniform(-std::f64::consts::PI, std::f64::consts::PI);
    let mut out = vec![p];
    for leg in 0..7 {
        if leg > 0 {
            azimuth += rng.sign() * rng.uniform(30.0, 170.0).to_radians();
        }
        let elevation = rng.uniform(-35.0, 35.0).to_radians();
        let length = 0.3 * (4.0f64 / 0.3).powf(rng.unit());
        let direction = Vector3::new(
            elevation.cos() * azimuth.cos(),
            elevation.cos() * azimuth.sin(),
            elevation.sin(),
        );
        p += direction * length;
        out.push(p);
    }
    out
}

/// How a row's references are made.
#[derive(Clone, Copy)]
enum Method {
    /// `with_speed_limit_and` with these options (their a_max replaced by `A_MAX` or none).
    Options(WaypointOptions),
    /// Durations ∝ √d, then `SPEED_ITERATIONS` rounds of the speed iteration, by `with_options`.
    SpeedIteration(usize),
}

/// The figures of one reference.
struct Figures {
    /// max distance of p* from the polyline (m).
    deviation: f64,
    /// max over segments of its deviation over the shortest of its leg and the two beside it.
    relative: f64,
    /// Total time under v_max alone (s), and under v_max and a_max.
    time_v: f64,
    time_va: f64,
    /// Top speed over the average (polyline length over total time), under v_max alone.
    speed_ratio: f64,
}

/// The reference of `method` through `points` with the limits (`a_max` or none).
fn reference(
    points: &[Vector3<f64>],
    method: Method,
    a_max: Option<f64>,
) -> Result<Waypoints, String> {
    match method {
        Method::Options(options) => {
            let options = WaypointOptions { a_max, ..options };
            Waypoints::with_speed_limit_and(0.0, points, V_MAX, &options)
                .map_err(|e| format!("{options:?}: {e}"))
        }
        Method::SpeedIteration(cost_order) => {
            let options = WaypointOptions {
                stop_at_waypoints: false,
                cost_order,
                ..WaypointOptions::default()
            };
            let mut durations: Vec<f64> = points
                .windows(2)
                .map(|p| (p[1] - p[0]).norm().sqrt())
                .collect();
            let mut round = 0;
            loop {
                let mut t = 0.0;
                let mut timed = vec![(t, points[0])];
                for (d, p) in durations.iter().zip(&points[1..]) {
                    t += d;
                    timed.push((t, *p));
                }
                let w = Waypoints::with_options(&timed, &options)
                    .map_err(|e| format!("speed iteration r = {cost_order}, round {round}: {e}"))?;
                if round == SPEED_ITERATIONS {
                    return Ok(w);
                }
                let top = w.max_speed();
                for (i, d) in durations.iter_mut().enumerate() {
                    *d *= w.peak(i, 1).unwrap().1 / top;
                }
                round += 1;
            }
        }
    }
}

fn figures(points: &[Vector3<f64>], method: Method) -> Result<Figures, String> {
    let w = reference(points, method, Some(A_MAX))?;
    let legs: Vec<f64> = points.windows(2).map(|p| (p[1] - p[0]).norm()).collect();
    let length: f64 = legs.iter().sum();
    let relative = (0..legs.len())
        .map(|i| {
            let near = legs[i.saturating_sub(1)..(i + 2).min(legs.len())]
                .iter()
                .fold(f64::INFINITY, |m, &l| m.min(l));
            w.deviation(i).unwrap().1 / near
        })
        .fold(0.0, f64::max);
    // Uniform scaling: any timing of the same shape gives the time at the limits from its top
    // speed and acceleration.
    let at_limits = |w: &Waypoints, a_max: Option<f64>| {
        let over =
            (w.max_speed() / V_MAX).max(a_max.map_or(0.0, |a| (w.max_acceleration() / a).sqrt()));
        (w.end() - w.start()) * over
    };
    let time_va = at_limits(&w, Some(A_MAX));
    // The shape under v_max alone: the same but where the allocation itself uses a_max.
    let time_v = match method {
        Method::Options(o) if o.stop_at_waypoints => {
            at_limits(&reference(points, method, None)?, None)
        }
        _ => at_limits(&w, None),
    };
    Ok(Figures {
        deviation: w.max_deviation(),
        relative,
        time_v,
        time_va,
        speed_ratio: time_v * V_MAX / length,
    })
}

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    let n = xs.len();
    0.5 * (xs[(n - 1) / 2] + xs[n / 2])
}

fn main() {
    let mut rows: Vec<(String, Method)> = vec![(
        "stop (default)".into(),
        Method::Options(WaypointOptions::default()),
    )];
    let allocations = [
        ("distance", TimeAllocation::Distance),
        ("sqrt", TimeAllocation::SquareRoot),
        ("trapezoid", TimeAllocation::Trapezoid),
    ];
    for cost_order in 4..=7 {
        for (name, allocation) in allocations {
            let options = WaypointOptions {
                stop_at_waypoints: false,
                cost_order,
                allocation,
                a_max: None,
            };
            rows.push((format!("r={cost_order} {name}"), Method::Options(options)));
        }
        rows.push((
            format!("r={cost_order} sqrt+{SPEED_ITERATIONS} speed it."),
            Method::SpeedIteration(cost_order),
        ));
    }
    let randoms: Vec<Vec<Vector3<f64>>> = (1..=RANDOM_PATHS).map(random_path).collect();
    println!(
        "v_max = {V_MAX} m/s, a_max = {A_MAX} m/s². box: 6 waypoints, 1.5 m legs, 90° turns, \
         7.46 m. random: {RANDOM_PATHS} paths of 8 waypoints, legs 0.3–4 m, turns 30–170°, \
         climbs ≤ 35°.\ndev: max distance from the polyline; rel: max over segments of dev over \
         the shortest adjacent leg; top/av: top speed over the average at v_max alone; T_v: \
         total time at v_max alone, T_va: at v_max and a_max (Σ over the random paths)."
    );
    let header = |a: [&str; 11]| {
        println!(
            "| {:<40} | {:>7} | {:>6} | {:>6} | {:>6} | {:>6} | {:>10} | {:>7} | {:>10} | {:>6} | {:>9} | {:>9} |",
            "", a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], a[9], a[10]
        )
    };
    header([
        "box dev",
        "rel",
        "top/av",
        "T_v",
        "T_va",
        "worst dev",
        "med rel",
        "max rel",
        "top/av",
        "ΣT_v",
        "ΣT_va",
    ]);
    header(["m", "", "", "s", "s", "m", "", "", "median", "s", "s"]);
    for (name, method) in &rows {
        // The box first, then the random paths; those whose solve fails are counted (the
        // speed iteration diverges) and left out of the figures.
        let mut all = core::iter::once(box_path()).chain(randoms.iter().cloned());
        let b = figures(&all.next().unwrap(), *method);
        let (r, failed): (Vec<_>, Vec<_>) =
            all.map(|p| figures(&p, *method)).partition(Result::is_ok);
        let r: Vec<Figures> = r.into_iter().map(Result::unwrap).collect();
        let failures = failed.len() + usize::from(b.is_err());
        let name = if failures > 0 {
            format!("{name} ({failures} of {} failed)", randoms.len() + 1)
        } else {
            name.clone()
        };
        let Ok(b) = b else {
            let e = b.err().unwrap_or_default();
            println!("| {name:<40} | box failed: {e}");
            continue;
        };
        let rel: Vec<f64> = r.iter().map(|f| f.relative).collect();
        println!(
            "| {:<40} | {:>7.3} | {:>6.3} | {:>6.2} | {:>6.1} | {:>6.1} | {:>10.3} | {:>7.3} | {:>10.3} | {:>6.2} | {:>9.1} | {:>9.1} |",
            name,
            b.deviation,
            b.relative,
            b.speed_ratio,
            b.time_v,
            b.time_va,
            r.iter().map(|f| f.deviation).fold(0.0, f64::max),
            median(rel.clone()),
            rel.iter().copied().fold(0.0, f64::max),
            median(r.iter().map(|f| f.speed_ratio).collect()),
            r.iter().map(|f| f.time_v).sum::<f64>(),
            r.iter().map(|f| f.time_va).sum::<f64>(),
        );
    }
}
