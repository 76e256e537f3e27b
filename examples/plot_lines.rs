//! The plotting module of the binary (`src/plot.rs`) on its own: a two-panel figure, linear and
//! logarithmic, to PNG and SVG, with text from the embedded font (no system fonts needed).
//!
//!     cargo run --example plot_lines -- out/example
//!
//! writes `out/example/oscillator.png` and `.svg`: a damped oscillator x(t) = e^{−ζt} cos t
//! integrated by explicit Euler against the exact solution, and the error of each step size.

#[allow(dead_code)]
#[path = "../src/plot.rs"]
mod plot;

use plot::{Dash, Figure, Legend, Panel, Series};
use std::path::PathBuf;

fn main() {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "out/example".into()),
    );
    std::fs::create_dir_all(&dir).expect("output folder");
    let zeta = 0.1;
    let exact = |t: f64| (-zeta * t).exp() * t.cos();
    let mut upper = Panel::new("time (s)", "x")
        .caption("damped oscillator, explicit Euler")
        .legend(Legend::UpperRight);
    let mut lower = Panel::new("time (s)", "|x − x_exact|")
        .caption("error")
        .log_y()
        .legend(Legend::LowerRight);
    for h in [0.1, 0.01, 0.001] {
        let (mut t, mut x, mut v) = (0.0, 1.0, -zeta);
        let (mut ts, mut xs, mut es) = (vec![t], vec![x], vec![0.0]);
        while t < 30.0 {
            // x″ + 2ζx′ + (1 + ζ²)x = 0 has the solution e^{−ζt} cos t.
            let a = -2.0 * zeta * v - (1.0 + zeta * zeta) * x;
            (x, v, t) = (x + h * v, v + h * a, t + h);
            ts.push(t);
            xs.push(x);
            es.push((x - exact(t)).abs());
        }
        upper = upper.series(Series::new(format!("h = {h}"), &ts, &xs));
        lower = lower.series(Series::new(format!("h = {h}"), &ts, &es));
    }
    let ts: Vec<f64> = (0..=3000).map(|i| i as f64 * 0.01).collect();
    let xs: Vec<f64> = ts.iter().map(|&t| exact(t)).collect();
    upper = upper.series(
        Series::new("exact", &ts, &xs)
            .color(plotters::style::RGBColor(0, 0, 0))
            .dash(Dash::Dotted),
    );
    let files = Figure::new("plot.rs example")
        .size(1000, 700)
        .panel(upper)
        .panel(lower)
        .save(&dir, "oscillator")
        .unwrap_or_else(|e| panic!("{e}"));
    for f in files {
        println!("wrote {}", f.display());
    }
}
