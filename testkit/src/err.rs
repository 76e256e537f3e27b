//! Relative errors and the worst-error accumulator, NaN-propagating throughout.

/// The larger of `a` and `b`, NaN if either is NaN (`f64::max` returns the other one).
pub fn nan_max(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// max |xᵢ| (0 for an empty slice), NaN if any xᵢ is NaN.
pub fn amax(xs: &[f64]) -> f64 {
    xs.iter().fold(0.0, |m, x| nan_max(m, x.abs()))
}

/// Whether `err` ≤ `tol`: false when either is NaN, so a NaN never passes a check (write
/// `!within(err, tol)` for a failure, never `err > tol`, which a NaN passes).
pub fn within(err: f64, tol: f64) -> bool {
    err <= tol
}

/// Whether error `a` is worse than `b`: larger, or NaN where `b` is not.
pub fn worse(a: f64, b: f64) -> bool {
    a > b || (a.is_nan() && !b.is_nan())
}

/// |actual − expected| / scale, NaN if any of the three is NaN.
pub fn scaled_err(actual: f64, expected: f64, scale: f64) -> f64 {
    (actual - expected).abs() / scale
}

/// |actual − expected| / max(floor, |expected|), NaN if either side is NaN.
///
/// With `floor = 1` this is the relative error for large values and the absolute error for
/// small ones. Infinities give an infinite or NaN error, never a small one.
pub fn rel_err(actual: f64, expected: f64, floor: f64) -> f64 {
    scaled_err(actual, expected, nan_max(floor, expected.abs()))
}

/// max |aᵢ − eᵢ| / max(floor, max |eᵢ|) over the components, NaN if any component of either side
/// is NaN.
///
/// # Panics
///
/// When the slices differ in length.
pub fn rel_err_slice(actual: &[f64], expected: &[f64], floor: f64) -> f64 {
    assert_eq!(
        actual.len(),
        expected.len(),
        "rel_err_slice: {actual:?} against {expected:?}"
    );
    let diff = actual
        .iter()
        .zip(expected)
        .fold(0.0, |m, (a, e)| nan_max(m, (a - e).abs()));
    diff / nan_max(floor, amax(expected))
}

/// How many failing samples a [`MaxErr`] describes in its report.
const EXAMPLES: usize = 12;

/// The worst error of one named check over many samples, and where it happened.
///
/// Each [`add`](MaxErr::add) counts a sample; a sample fails when its error is above the
/// tolerance or NaN (`!(err <= tol)`), and once a NaN is added the worst error is NaN for good.
/// [`report`](MaxErr::report) prints a summary line and gives `Err` when a sample failed or
/// when nothing was checked (unless [`allow_empty`](MaxErr::allow_empty)).
#[derive(Clone, Debug)]
pub struct MaxErr {
    name: String,
    tol: f64,
    worst: f64,
    at: String,
    count: usize,
    compared: usize,
    failures: usize,
    examples: Vec<String>,
    allow_empty: bool,
}

impl MaxErr {
    /// A check called `name` whose errors must stay ≤ `tol` (`f64::INFINITY`: recorded and
    /// reported, failing only on NaN).
    pub fn new(name: impl Into<String>, tol: f64) -> Self {
        MaxErr {
            name: name.into(),
            tol,
            worst: 0.0,
            at: String::new(),
            count: 0,
            compared: 0,
            failures: 0,
            examples: Vec::new(),
            allow_empty: false,
        }
    }

    /// A check that may see no sample at all without failing.
    pub fn allow_empty(mut self) -> Self {
        self.allow_empty = true;
        self
    }

    /// Records the error of one sample; `at` describes it (called only when the sample is the
    /// worst so far or among the first failures). Returns whether the sample passed.
    pub fn add(&mut self, err: f64, at: impl FnOnce() -> String) -> bool {
        self.count += 1;
        self.compared += 1;
        let failed = !within(err, self.tol);
        let worst = worse(err, self.worst);
        if !failed && !worst {
            return true;
        }
        let at = at();
        if failed {
            self.failures += 1;
            if self.examples.len() < EXAMPLES {
                self.examples.push(format!("{at}: error {err:.3e}"));
            }
        }
        if worst {
            self.worst = err;
            self.at = at;
        }
        !failed
    }

    /// Records the sample [`scaled_err`]`(actual, expected, scale)`; a failure is described with
    /// both values. Returns whether the sample passed.
    pub fn close(
        &mut self,
        actual: f64,
        expected: f64,
        scale: f64,
        at: impl FnOnce() -> String,
    ) -> bool {
        let err = scaled_err(actual, expected, scale);
        self.add(err, || {
            format!("{}: got {actual:.12e}, want {expected:.12e}", at())
        })
    }

    /// Records a condition that must hold, counted like a sample.
    pub fn holds(&mut self, ok: bool, at: impl FnOnce() -> String) -> bool {
        self.count += 1;
        if !ok {
            self.failures += 1;
            if self.examples.len() < EXAMPLES {
                self.examples.push(at());
            }
        }
        ok
    }

    /// The worst error so far: 0 before any sample, NaN once a NaN was added.
    pub fn worst(&self) -> f64 {
        self.worst
    }

    /// Where the worst error happened (empty while it is 0).
    pub fn at(&self) -> &str {
        &self.at
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    pub fn tol(&self) -> f64 {
        self.tol
    }

    /// Samples and conditions recorded.
    pub fn count(&self) -> usize {
        self.count
    }

    /// Samples and conditions that failed.
    pub fn failures(&self) -> usize {
        self.failures
    }

    /// Whether every sample passed (and, unless empty ones are allowed, there was one).
    pub fn passed(&self) -> bool {
        self.failures == 0 && !self.worst.is_nan() && (self.allow_empty || self.count > 0)
    }

    /// One line: name, worst error, tolerance, count, failures and where the worst was.
    pub fn summary(&self) -> String {
        let tol = if self.tol == 0.0 {
            "exact".to_string()
        } else if self.tol.is_finite() {
            format!("tol {:.0e}", self.tol)
        } else {
            "not asserted".to_string()
        };
        let mut s = format!(
            "{:<48} worst {:9.2e} ({tol}), n = {}",
            self.name, self.worst, self.count
        );
        if self.compared < self.count {
            s += &format!(" ({} comparisons)", self.compared);
        }
        if self.failures > 0 {
            s += &format!(", FAILED {} times", self.failures);
        }
        if !self.passed() && !self.at.is_empty() {
            s += &format!("; worst at {}", self.at);
        }
        s
    }

    /// `Err` with the summary and the first failures when the check did not pass.
    pub fn result(&self) -> Result<(), String> {
        if self.passed() {
            return Ok(());
        }
        let mut msg = self.summary();
        if self.count == 0 && !self.allow_empty {
            msg += ": nothing was checked";
        }
        if !self.examples.is_empty() {
            msg += "\n  first failures:\n    ";
            msg += &self.examples.join("\n    ");
        }
        Err(msg)
    }

    /// Prints the summary line and returns [`result`](MaxErr::result).
    pub fn report(&self) -> Result<(), String> {
        println!("{}", self.summary());
        self.result()
    }

    /// Prints the summary line and panics if the check did not pass.
    #[track_caller]
    pub fn check(&self) {
        if let Err(e) = self.report() {
            panic!("{e}");
        }
    }
}

/// Named [`MaxErr`] checks of one test, each created (with its tolerance) at its first sample
/// and reported in that order.
#[derive(Clone, Debug)]
pub struct Checks {
    title: String,
    checks: Vec<MaxErr>,
}

impl Checks {
    pub fn new(title: impl Into<String>) -> Self {
        Checks {
            title: title.into(),
            checks: Vec::new(),
        }
    }

    /// Records `err` under the check called `name`, created with tolerance `tol` if new (a
    /// later `tol` for the same name is ignored). Returns whether the sample passed.
    pub fn add(&mut self, name: &str, tol: f64, err: f64, at: impl FnOnce() -> String) -> bool {
        let i = match self.checks.iter().position(|c| c.name == name) {
            Some(i) => i,
            None => {
                self.checks.push(MaxErr::new(name, tol));
                self.checks.len() - 1
            }
        };
        self.checks[i].add(err, at)
    }

    /// The checks, in the order of their first samples.
    pub fn checks(&self) -> &[MaxErr] {
        &self.checks
    }

    /// Prints the title and every summary line; `Err` with the failures of every check that did
    /// not pass, each under the title.
    pub fn report(&self) -> Result<(), String> {
        println!("{}", self.title);
        let failures: Vec<String> = self
            .checks
            .iter()
            .filter_map(|c| {
                println!("  {}", c.summary());
                c.result().err()
            })
            .map(|e| format!("{}: {e}", self.title))
            .collect();
        if failures.is_empty() {
            Ok(())
        } else {
            Err(failures.join("\n\n"))
        }
    }

    /// [`report`](Checks::report), panicking on a failure.
    #[track_caller]
    pub fn check(&self) {
        if let Err(e) = self.report() {
            panic!("{e}");
        }
    }
}

/// Panics with every failure among `results` (call after all summaries have been printed).
#[track_caller]
pub fn assert_all(results: impl IntoIterator<Item = Result<(), String>>) {
    let failures: Vec<String> = results.into_iter().filter_map(Result::err).collect();
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}
