//! A progress bar over the simulated seconds of every run of a command, shown only once the
//! command has taken more than a second and only when both stdout and stderr are terminals.
//!
//! The driver has no callback; the bar is fed by the reference trajectory, which the driver
//! asks for p*(t) at every controller evaluation ([`Watched`]).

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use slung_sim::{Jet, Trajectory};
use std::cell::Cell;
use std::io::IsTerminal;
use std::time::{Duration, Instant};

pub struct Progress {
    bar: ProgressBar,
    /// Whether the bar may ever be drawn.
    enabled: bool,
    shown: Cell<bool>,
    start: Instant,
    /// Simulated seconds of the runs already finished.
    base: Cell<f64>,
    /// The next simulated time (of the whole command) at which to update.
    next: Cell<f64>,
    stride: f64,
}

const SCALE: f64 = 1000.0;

impl Progress {
    /// A bar over `total` simulated seconds.
    pub fn new(total: f64, quiet: bool) -> Self {
        let enabled = !quiet && std::io::stdout().is_terminal() && std::io::stderr().is_terminal();
        let bar = ProgressBar::with_draw_target(
            Some((total * SCALE).max(1.0) as u64),
            ProgressDrawTarget::hidden(),
        );
        if let Ok(style) = ProgressStyle::with_template(
            "{msg:<34} [{wide_bar}] {percent:>3}%  {elapsed_precise} (eta {eta})",
        ) {
            bar.set_style(style.progress_chars("=> "));
        }
        Progress {
            bar,
            enabled,
            shown: Cell::new(false),
            start: Instant::now(),
            base: Cell::new(0.0),
            next: Cell::new(0.0),
            stride: total / 400.0,
        }
    }

    /// Names the run that starts now.
    pub fn begin(&self, what: &str) {
        self.bar.set_message(what.to_owned());
    }

    fn observe(&self, t: f64) {
        let x = self.base.get() + t;
        if x < self.next.get() {
            return;
        }
        self.next.set(x + self.stride);
        if self.enabled && !self.shown.get() && self.start.elapsed() > Duration::from_secs(1) {
            self.shown.set(true);
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
        }
        self.bar.set_position((x * SCALE) as u64);
    }

    /// A run of `t_end` simulated seconds has ended.
    pub fn complete(&self, t_end: f64) {
        let b = self.base.get() + t_end;
        self.base.set(b);
        self.next.set(b);
        self.bar.set_position((b * SCALE) as u64);
    }

    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// A trajectory that reports the times it is asked for to a [`Progress`].
pub struct Watched<'a> {
    inner: &'a dyn Trajectory,
    progress: &'a Progress,
}

impl<'a> Watched<'a> {
    pub fn new(inner: &'a dyn Trajectory, progress: &'a Progress) -> Self {
        Watched { inner, progress }
    }
}

impl Trajectory for Watched<'_> {
    fn jet(&self, t: f64) -> Jet {
        self.progress.observe(t);
        self.inner.jet(t)
    }
}
