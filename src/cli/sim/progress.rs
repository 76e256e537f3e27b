//! A progress bar over the simulated seconds of every run of a command, shown only once the
//! command has taken more than a second and only when both stdout and stderr are terminals.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::cell::Cell;
use std::io::IsTerminal;
use std::time::{Duration, Instant};

pub struct Progress {
    bar: ProgressBar,
    /// Whether the bar may ever be drawn.
    enabled: bool,
    shown: Cell<bool>,
    start: Instant,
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
        }
    }

    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

impl slung_sim::experiment::Progress for Progress {
    fn begin(&self, what: &str) {
        self.bar.set_message(what.to_owned());
    }

    fn update(&self, done: f64, _total: f64) {
        if self.enabled && !self.shown.get() && self.start.elapsed() > Duration::from_secs(1) {
            self.shown.set(true);
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
        }
        self.bar.set_position((done * SCALE) as u64);
    }
}
