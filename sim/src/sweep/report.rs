//! Tables and curves of a study: per setting and law (CSV and Markdown), per run (CSV), and the
//! error against each factor (for plots).
//!
//! A study of the thesis's law alone without a wind step writes the tables of before the laws
//! (no `law` column, no estimates, no settling times), byte for byte.

use super::SweepResult;
use super::{max_estimate, Factor, LawKind, PlantKind, RunOutcome, Setting, SettingSummary};
use super::{EstimationFigures, SensorSet};
use std::fmt::Write as _;

/// A table of strings: a header and rows of the same length.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Table {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// GitHub-flavoured Markdown (cells with `|` escaped).
    pub fn to_markdown(&self) -> String {
        let cell = |s: &String| s.replace('|', "\\|");
        let line = |cells: &[String]| {
            let mut l = String::from("|");
            for c in cells {
                let _ = write!(l, " {} |", cell(c));
            }
            l.push('\n');
            l
        };
        let mut out = line(&self.header);
        out.push('|');
        for _ in &self.header {
            out.push_str("---|");
        }
        out.push('\n');
        for r in &self.rows {
            out.push_str(&line(r));
        }
        out
    }
}

/// A number for CSV: shortest round-trip form, `NaN` for not available.
fn num(x: f64) -> String {
    format!("{x}")
}

/// A length in millimetres with about three significant digits, `–` for not available.
fn mm(x: f64) -> String {
    if x.is_nan() {
        return "–".into();
    }
    let v = x * 1e3;
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if a >= 1e5 {
        format!("{v:.2e}")
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 10.0 {
        format!("{v:.1}")
    } else if a >= 1.0 {
        format!("{v:.2}")
    } else if a >= 1e-3 {
        format!("{v:.3}")
    } else {
        format!("{v:.1e}")
    }
}

/// A factor level as written in the Markdown table.
fn level(f: Factor, v: f64) -> String {
    match f {
        Factor::MismatchLoadMass
        | Factor::MismatchVehicleMass
        | Factor::MismatchRopeLength
        | Factor::MismatchInertia => {
            let p = v * 100.0;
            if p == 0.0 {
                "0".into()
            } else {
                format!("{p:+} %")
            }
        }
        Factor::Delay | Factor::Rate => format!("{v}"),
        Factor::Sensors => sensor_name(v),
        _ => format!("{v}"),
    }
}

/// The name of a sensors level (`truth`, `mocap`, `rtk`).
pub fn sensor_name(v: f64) -> String {
    SensorSet::of_level(v).map_or_else(|| format!("{v}"), |s| s.name().to_string())
}

/// A factor's level in a CSV cell: the number, or the sensor set's name.
fn cell(f: Factor, v: f64) -> String {
    if f == Factor::Sensors {
        sensor_name(v)
    } else {
        num(v)
    }
}

/// The estimation's cells for CSV (rope angle RMS, load position RMS, NEES mean), NaN for a
/// truth-fed run.
fn estimation_cells(e: Option<EstimationFigures>) -> [String; 3] {
    let e = e.unwrap_or(EstimationFigures {
        rope_angle_rms_deg: f64::NAN,
        load_position_rms_m: f64::NAN,
        nees_mean: f64::NAN,
    });
    [
        num(e.rope_angle_rms_deg),
        num(e.load_position_rms_m),
        num(e.nees_mean),
    ]
}

/// The estimation's columns of the CSV tables.
const ESTIMATION_HEADER: [&str; 3] = ["rope_angle_rms_deg", "load_position_rms_m", "nees_mean"];

/// The rope angle RMS (°) and NEES for reading, `–` for a truth-fed setting.
fn estimation_markdown(e: Option<EstimationFigures>) -> [String; 2] {
    let fmt = |x: f64, digits: usize| {
        if x.is_nan() {
            "–".to_string()
        } else {
            format!("{x:.digits$}")
        }
    };
    match e {
        None => ["–".into(), "–".into()],
        Some(e) => [fmt(e.rope_angle_rms_deg, 3), fmt(e.nees_mean, 1)],
    }
}

/// An estimate's norm for reading, `–` for not available.
fn norm(x: Option<f64>) -> String {
    x.map_or("–".into(), |v| format!("{v:.3}"))
}

/// A time in seconds for reading, `–` for not available.
fn seconds(x: f64) -> String {
    if x.is_nan() {
        "–".into()
    } else {
        format!("{x:.2}")
    }
}

/// "k/n (p %)".
fn rate(k: usize, n: usize) -> String {
    format!("{k}/{n} ({:.0} %)", 100.0 * k as f64 / n.max(1) as f64)
}

fn failures(s: &SettingSummary) -> String {
    s.failures
        .iter()
        .map(|(label, n)| format!("{n} {label}"))
        .collect::<Vec<_>>()
        .join("; ")
}

/// The mean error, the max error and the success rate at one level of a factor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurvePoint {
    pub level: f64,
    /// Mean over the completed runs of the mean final-window error (m).
    pub mean_error: f64,
    /// Max over the completed runs of the max final-window error (m).
    pub max_error: f64,
    pub success_rate: f64,
    pub runs: usize,
}

/// The error against one factor on one plant.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    pub factor: Factor,
    pub plant: PlantKind,
    pub law: LawKind,
    /// True: the settings with every other factor at its baseline (a slice through the
    /// baseline); false: no such slice has two levels (a grid without the baseline, a list), and
    /// the points average over the other factors (marginal means, runs weighted equally).
    pub slice: bool,
    /// By increasing level.
    pub points: Vec<CurvePoint>,
}

impl SweepResult {
    fn factor_cells(factors: &[Factor], s: &Setting) -> Vec<String> {
        factors.iter().map(|&f| cell(f, s.levels.get(f))).collect()
    }

    fn factor_keys(factors: &[Factor]) -> Vec<String> {
        factors.iter().map(|f| f.key().to_string()).collect()
    }

    /// One row per setting: its plant and factor levels (SI units, relative mismatches), the
    /// runs, successes, success rate, the mean and max final-window error (m), the minimum
    /// taut-rope tension (m/s²), the runs with slack, and the failures by reason.
    pub fn settings_table(&self) -> Table {
        let c = &self.config;
        let mut header: Vec<String> = vec!["setting".into(), "plant".into()];
        if c.shows_laws() {
            header.push("law".into());
        }
        let factors = c.table_factors();
        header.extend(Self::factor_keys(&factors));
        header.extend(
            [
                "runs",
                "successes",
                "success_rate",
                "mean_error_m",
                "max_error_m",
                "min_tension_m_s2",
                "slack_runs",
                "failures",
            ]
            .map(String::from),
        );
        if c.shows_estimates() {
            header.extend(["max_d_hat_m_s2", "max_a_hat_1_s2"].map(String::from));
        }
        if c.wind_step.is_some() {
            header.extend(
                [
                    "settled_after_step",
                    "max_settle_after_step_s",
                    "max_error_after_step_m",
                ]
                .map(String::from),
            );
        }
        let estimation = c.shows_estimation();
        if estimation {
            header.extend(ESTIMATION_HEADER.map(String::from));
        }
        let laws = c.laws.len();
        let rows = self
            .summaries
            .iter()
            .enumerate()
            .map(|(k, s)| {
                let mut r = vec![(k / laws).to_string(), s.setting.plant.name().to_string()];
                if c.shows_laws() {
                    r.push(s.law.name().to_string());
                }
                r.extend(Self::factor_cells(&factors, &s.setting));
                r.extend([
                    s.runs.to_string(),
                    s.successes.to_string(),
                    num(s.success_rate()),
                    num(s.mean_error),
                    num(s.max_error),
                    num(s.min_tension),
                    s.slack_runs.to_string(),
                    failures(s),
                ]);
                if c.shows_estimates() {
                    r.extend(estimate_cells(s.max_estimate));
                }
                if c.wind_step.is_some() {
                    r.extend([
                        s.settled.to_string(),
                        num(s.max_settle),
                        num(s.max_peak_after_step),
                    ]);
                }
                if estimation {
                    r.extend(estimation_cells(s.estimation));
                }
                r
            })
            .collect();
        Table { header, rows }
    }

    /// One row per run: setting, sample, plant, factor levels, success, the failure's label
    /// and message, the final-window errors (m), the final error (m), the minimum tension
    /// (m/s²), the slack events and the time reached (s).
    pub fn runs_table(&self) -> Table {
        let c = &self.config;
        let mut header: Vec<String> = vec!["setting".into(), "sample".into(), "plant".into()];
        if c.shows_laws() {
            header.push("law".into());
        }
        let factors = c.table_factors();
        header.extend(Self::factor_keys(&factors));
        header.extend(
            [
                "success",
                "reason",
                "detail",
                "mean_error_m",
                "max_error_m",
                "final_error_m",
                "min_tension_m_s2",
                "slack_events",
                "t_reached_s",
            ]
            .map(String::from),
        );
        if c.shows_estimates() {
            header.extend(["max_d_hat_m_s2", "max_a_hat_1_s2"].map(String::from));
        }
        if c.wind_step.is_some() {
            header.extend(["settle_after_step_s", "max_error_after_step_m"].map(String::from));
        }
        let estimation = c.shows_estimation();
        if estimation {
            header.extend(ESTIMATION_HEADER.map(String::from));
        }
        let rows = self
            .runs
            .iter()
            .map(|r| {
                let s = &self.settings[r.setting];
                let mut row = vec![
                    r.setting.to_string(),
                    r.sample.to_string(),
                    s.plant.name().to_string(),
                ];
                if c.shows_laws() {
                    row.push(r.law.name().to_string());
                }
                row.extend(Self::factor_cells(&factors, s));
                row.extend([
                    r.success().to_string(),
                    r.failure
                        .as_ref()
                        .map_or(String::new(), |f| f.label().to_string()),
                    r.failure.as_ref().map_or(String::new(), |f| f.to_string()),
                    num(r.mean_error),
                    num(r.max_error),
                    num(r.final_error),
                    num(r.min_tension),
                    r.slack_events.to_string(),
                    num(r.t_reached),
                ]);
                if c.shows_estimates() {
                    row.extend(estimate_cells(r.max_estimate));
                }
                if c.wind_step.is_some() {
                    row.push(num(r.settle_after_step.unwrap_or(f64::NAN)));
                    row.push(num(r.peak_after_step));
                }
                if estimation {
                    row.extend(estimation_cells(r.estimation));
                }
                row
            })
            .collect();
        Table { header, rows }
    }

    /// The per-setting table for reading: the varied factors only, errors in mm; with several
    /// laws, one row per setting with the laws side by side ([`Self::laws_side_by_side`]).
    pub fn markdown_table(&self) -> Table {
        if self.config.laws.len() > 1 {
            return self.laws_side_by_side();
        }
        let varied = self.config.varied_factors();
        let mut header: Vec<String> = vec!["#".into(), "plant".into()];
        header.extend(varied.iter().map(|f| f.key().to_string()));
        header.extend(
            [
                "success",
                "mean e (mm)",
                "max e (mm)",
                "min T_l (m/s²)",
                "slack runs",
                "failures",
            ]
            .map(String::from),
        );
        let estimation = self.config.shows_estimation();
        if estimation {
            header.extend(["rope angle RMS (°)", "NEES"].map(String::from));
        }
        let rows = self
            .summaries
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let mut r = vec![i.to_string(), s.setting.plant.name().to_string()];
                r.extend(varied.iter().map(|&f| level(f, s.setting.levels.get(f))));
                r.extend([
                    format!(
                        "{}/{} ({:.0} %)",
                        s.successes,
                        s.runs,
                        100.0 * s.success_rate()
                    ),
                    mm(s.mean_error),
                    mm(s.max_error),
                    if s.min_tension.is_nan() {
                        "–".into()
                    } else {
                        format!("{:.2}", s.min_tension)
                    },
                    s.slack_runs.to_string(),
                    failures(s),
                ]);
                if estimation {
                    r.extend(estimation_markdown(s.estimation));
                }
                r
            })
            .collect();
        Table { header, rows }
    }

    /// One row per setting: its varied factors, then for each law the success rate, the mean
    /// and max final-window error (mm) and the failures.
    fn laws_side_by_side(&self) -> Table {
        let c = &self.config;
        let varied = c.varied_factors();
        let mut header: Vec<String> = vec!["#".into(), "plant".into()];
        header.extend(varied.iter().map(|f| f.key().to_string()));
        for law in &c.laws {
            let n = law.name();
            header.extend([
                format!("{n}: success"),
                format!("{n}: mean e (mm)"),
                format!("{n}: max e (mm)"),
                format!("{n}: failures"),
            ]);
            if c.shows_estimation() {
                header.extend([format!("{n}: rope angle RMS (°)"), format!("{n}: NEES")]);
            }
        }
        let rows = self
            .summaries
            .chunks(c.laws.len())
            .enumerate()
            .map(|(i, by_law)| {
                let setting = &by_law[0].setting;
                let mut r = vec![i.to_string(), setting.plant.name().to_string()];
                r.extend(varied.iter().map(|&f| level(f, setting.levels.get(f))));
                for s in by_law {
                    r.extend([
                        rate(s.successes, s.runs),
                        mm(s.mean_error),
                        mm(s.max_error),
                        failures(s),
                    ]);
                    if c.shows_estimation() {
                        r.extend(estimation_markdown(s.estimation));
                    }
                }
                r
            })
            .collect();
        Table { header, rows }
    }

    /// The runs of a plant under a law.
    fn runs_on(&self, plant: PlantKind, law: LawKind) -> Vec<RunOutcome> {
        self.runs
            .iter()
            .filter(|r| r.law == law && self.settings[r.setting].plant == plant)
            .cloned()
            .collect()
    }

    /// The laws compared, one row per plant and law over all its settings: runs, successes,
    /// the mean and max final-window error (mm) over the completed runs, and with observers
    /// the largest estimates against their bounds.
    pub fn laws_table(&self) -> Table {
        let c = &self.config;
        let mut header: Vec<String> = ["plant", "law", "success", "mean e (mm)", "max e (mm)"]
            .map(String::from)
            .to_vec();
        if c.shows_estimates() {
            header.push(format!("max ‖d̂‖ (m/s², d_max = {})", c.adaptive.d_max));
            header.push(format!("max ‖â‖ (1/s², a_max = {})", c.adaptive.a_max));
        }
        let mut rows = Vec::new();
        for &plant in &c.plants {
            for &law in &c.laws {
                let runs = self.runs_on(plant, law);
                let done: Vec<&RunOutcome> = runs.iter().filter(|r| r.completed()).collect();
                let mean = done.iter().map(|r| r.mean_error).sum::<f64>() / done.len() as f64;
                let max = done.iter().map(|r| r.max_error).fold(f64::NAN, f64::max);
                let ok = runs.iter().filter(|r| r.success()).count();
                let mut row = vec![
                    plant.name().to_string(),
                    law.name().to_string(),
                    rate(ok, runs.len()),
                    mm(mean),
                    mm(max),
                ];
                if c.shows_estimates() {
                    let e = max_estimate(&runs);
                    row.push(norm(e.map(|e| e.0)));
                    row.push(norm(e.map(|e| e.1)));
                }
                rows.push(row);
            }
        }
        Table { header, rows }
    }

    /// The time to converge after the wind step, one row per setting with a constant wind:
    /// for each law, the runs that settled and the longest time (s).
    pub fn wind_step_table(&self) -> Table {
        let c = &self.config;
        let mut header: Vec<String> = vec!["#".into(), "plant".into()];
        let winds = [Factor::Wind, Factor::WindVehicle];
        header.extend(winds.iter().map(|f| format!("{} (N)", f.key())));
        for law in &c.laws {
            header.push(format!("{}: max e after (mm)", law.name()));
            header.push(format!("{}: settled", law.name()));
            header.push(format!("{}: max time (s)", law.name()));
        }
        let rows = self
            .summaries
            .chunks(c.laws.len())
            .enumerate()
            .filter(|(_, by_law)| {
                winds
                    .iter()
                    .any(|&f| by_law[0].setting.levels.get(f) != 0.0)
            })
            .map(|(i, by_law)| {
                let setting = &by_law[0].setting;
                let mut r = vec![i.to_string(), setting.plant.name().to_string()];
                r.extend(winds.iter().map(|&f| format!("{}", setting.levels.get(f))));
                for s in by_law {
                    r.push(mm(s.max_peak_after_step));
                    r.push(rate(s.settled, s.runs));
                    r.push(seconds(s.max_settle));
                }
                r
            })
            .collect();
        Table { header, rows }
    }

    /// The laws' section of the summary (empty for the thesis's law alone without a wind
    /// step).
    fn laws_markdown(&self) -> String {
        let c = &self.config;
        let mut out = String::new();
        if c.shows_laws() || c.shows_estimates() {
            out.push_str(
                "## Laws\n\nPer plant and law over all its settings: the runs that succeeded, the \
                 mean and max final-window error over the completed runs",
            );
            if c.shows_estimates() {
                let o = &c.adaptive;
                let _ = write!(
                    out,
                    ", and the largest estimates of the observers over every control step and \
                     run against their bounds (adaptive law: K_d = {}, d_max = {}, K_a = {}, \
                     a_max = {})",
                    o.k_d, o.d_max, o.k_a, o.a_max
                );
            }
            out.push_str(".\n\n");
            out.push_str(&self.laws_table().to_markdown());
            out.push('\n');
            if let Some((d, a)) = max_estimate(&self.runs) {
                let o = &c.adaptive;
                let _ = writeln!(
                    out,
                    "Estimates: max ‖d̂‖ = {d:.4} m/s² (d_max = {}), max ‖â‖ = {a:.4} 1/s² \
                     (a_max = {}): {}.\n",
                    o.d_max,
                    o.a_max,
                    if c.estimates_within_bounds((d, a)) {
                        "within the bounds (up to rounding)"
                    } else {
                        "**beyond a bound**"
                    }
                );
            }
        }
        if let Some(t_step) = c.wind_step {
            let _ = writeln!(
                out,
                "## Wind step\n\nThe constant wind switches on at t = {t_step} s (the gusts blow \
                 from t = 0). Per setting with a constant wind and per law: the largest \
                 ‖p_l − p*‖ after the step, the runs whose error stays within {} m from some time \
                 after the step to the end, and the longest of those times after the step (0: \
                 the error never left the tolerance).\n",
                c.tolerance
            );
            out.push_str(&self.wind_step_table().to_markdown());
            out.push('\n');
        }
        out
    }

    /// The robustness margins, one row per varied factor: for each plant, the range of levels
    /// around the baseline over which every run succeeded (on the factor's curve, contiguous
    /// from the level nearest the baseline), the largest mean final-window error within it,
    /// and the first level beyond it on either side with its success rate.
    pub fn margins_table(&self) -> Table {
        let curves = self.curves();
        let mut header: Vec<String> = vec!["factor".into(), "baseline".into()];
        let cases = self.cases();
        for (p, l) in &cases {
            let name = self.case_name(*p, *l);
            header.push(format!("{name}: all runs succeed"));
            header.push(format!("{name}: beyond (success)"));
        }
        let mut rows = Vec::new();
        for f in self.config.varied_factors() {
            let name = match f.unit() {
                "relative" => f.key().to_string(),
                unit => format!("{} ({unit})", f.key()),
            };
            let mut row = vec![name, level(f, self.config.baseline.get(f))];
            for &(p, law) in &cases {
                match curves
                    .iter()
                    .find(|c| c.factor == f && c.plant == p && c.law == law)
                {
                    None => row.extend(["n/a".to_string(), String::new()]),
                    Some(c) => {
                        let (inside, beyond) = margin(c, self.config.baseline.get(f));
                        row.push(inside);
                        row.push(beyond);
                    }
                }
            }
            rows.push(row);
        }
        Table { header, rows }
    }

    /// The plants and laws of the study, plant by plant.
    fn cases(&self) -> Vec<(PlantKind, LawKind)> {
        let c = &self.config;
        c.plants
            .iter()
            .flat_map(|&p| c.laws.iter().map(move |&l| (p, l)))
            .collect()
    }

    /// The name of a plant under a law in headers and legends: the plant's alone unless the
    /// tables show the laws.
    pub fn case_name(&self, plant: PlantKind, law: LawKind) -> String {
        if self.config.shows_laws() {
            format!("{} ({})", plant.name(), law.name())
        } else {
            plant.name().to_string()
        }
    }

    /// The Markdown summary: what was run, the success criteria, the baseline, the table.
    pub fn markdown(&self) -> String {
        let c = &self.config;
        let mut out = String::from("# Robustness sweep\n\n");
        let runs = self.runs.len();
        let ok = self.runs.iter().filter(|r| r.success()).count();
        let laws = if c.shows_laws() {
            let names: Vec<&str> = c.laws.iter().map(|l| l.name()).collect();
            format!(" × {} laws ({})", c.laws.len(), names.join(", "))
        } else {
            String::new()
        };
        let _ = writeln!(
            out,
            "{} settings{laws} × {} Monte Carlo samples = {runs} runs, seed {}; {ok} succeeded \
             ({:.1} %).\n",
            self.settings.len(),
            c.samples,
            c.seed,
            100.0 * ok as f64 / runs.max(1) as f64
        );
        let _ = writeln!(
            out,
            "Each run: {} s, zero-order hold at the setting's rate, RK4 ×{} per period. \
             **Success**: the run completes, no slack interval reaches into the final {:.0} % \
             of the run (t ≥ {:.2} s), and ‖p_l − p*‖ ≤ {} m over that whole window. \
             *mean e* / *max e*: mean over the completed runs of the mean final-window error / \
             max over them of the max final-window error; *min T_l*: the smallest taut-rope \
             tension per unit load mass over all runs.\n",
            c.duration,
            c.substeps,
            100.0 * c.window,
            c.duration * (1.0 - c.window),
            c.tolerance
        );
        if c.plants.contains(&PlantKind::LoadTeam) {
            out.push_str(
                "The plant load_team is `slung sim --system load_team`'s team (the acceptance \
                 vehicles, load and controller of `[team]`'s defaults, rates interface, RK4 ×4 \
                 per control period) of `vehicles` quadrotors (0: 3); the mismatches apply to \
                 every vehicle alike, the vehicle's wind blows on each.\n\n",
            );
        }
        if c.plants.contains(&PlantKind::LoadQuadrotor) {
            out.push_str(
                "The plant load_quadrotor is `configs/sim_load_quadrotor.toml`'s vehicle and \
                 controller (rates interface, RK4 ×4 per driver step; with the sensors the \
                 driver steps at the 500 Hz IMU and the controller at the setting's rate); its \
                 gust is the plant's own (four sinusoids in directions drawn per sample).\n\n",
            );
        }
        if c.shows_estimation() {
            let _ = writeln!(
                out,
                "*sensors*: truth (the controller reads the plant's state), mocap or rtk (the \
                 rope estimator on the vehicle's IMU and that position sensor, seeded per \
                 sample). *rope angle RMS*: the mean over the runs of the RMS error of the \
                 estimated rope direction (taut samples from {:.1} s on); *NEES*: the mean over \
                 the runs of the mean NEES over the last {:.1} s ({} components: consistent \
                 near {}).\n",
                2.0f64.min(0.5 * c.duration),
                c.duration - (c.duration - 10.0).max(2.0f64.min(0.5 * c.duration)),
                crate::estimation::NEES_DIMENSION,
                crate::estimation::NEES_DIMENSION
            );
        }
        let varied = c.varied_factors();
        let fixed: Vec<String> = c
            .table_factors()
            .iter()
            .filter(|f| !varied.contains(f))
            .map(|&f| format!("{} = {}", f.key(), level(f, c.baseline.get(f))))
            .collect();
        let base: Vec<String> = varied
            .iter()
            .map(|&f| format!("{} = {}", f.key(), level(f, c.baseline.get(f))))
            .collect();
        if !base.is_empty() {
            let _ = writeln!(out, "Baseline: {}.\n", base.join(", "));
        }
        if !fixed.is_empty() {
            let _ = writeln!(out, "Fixed: {}.\n", fixed.join(", "));
        }
        out.push_str(&self.laws_markdown());
        let margins = self.margins_table();
        if !margins.rows.is_empty() {
            out.push_str(
                "## Margins\n\nPer factor (the others at the baseline), the levels around the \
                 baseline at which every run succeeded, with the largest mean final-window error \
                 among them, and the first levels beyond with their success rate.\n\n",
            );
            out.push_str(&margins.to_markdown());
            out.push('\n');
        }
        out.push_str("## Settings\n\n");
        out.push_str(&self.markdown_table().to_markdown());
        out
    }

    /// The error against each varied factor, per plant (curves with fewer than two levels are
    /// left out).
    pub fn curves(&self) -> Vec<Curve> {
        let base = self.config.baseline;
        let mut out = Vec::new();
        for factor in self.config.varied_factors() {
            for (plant, law) in self.cases() {
                if !factor.applies_to(plant) {
                    continue;
                }
                let on_plant: Vec<(usize, &SettingSummary)> = self
                    .summaries
                    .iter()
                    .enumerate()
                    .filter(|(_, s)| s.setting.plant == plant && s.law == law)
                    .collect();
                let in_slice = |s: &SettingSummary| {
                    Factor::ALL
                        .iter()
                        .filter(|&&f| f != factor)
                        .all(|&f| s.setting.levels.get(f) == base.get(f))
                };
                let slice: Vec<(usize, &SettingSummary)> = on_plant
                    .iter()
                    .copied()
                    .filter(|(_, s)| in_slice(s))
                    .collect();
                let (chosen, is_slice) = if distinct_levels(&slice, factor) >= 2 {
                    (slice, true)
                } else {
                    (on_plant, false)
                };
                let points = self.points(&chosen, factor);
                if points.len() >= 2 {
                    out.push(Curve {
                        factor,
                        plant,
                        law,
                        slice: is_slice,
                        points,
                    });
                }
            }
        }
        out
    }

    /// Points by level, pooling the runs of the chosen settings at each level.
    fn points(&self, chosen: &[(usize, &SettingSummary)], factor: Factor) -> Vec<CurvePoint> {
        let mut levels: Vec<f64> = chosen
            .iter()
            .map(|(_, s)| s.setting.levels.get(factor))
            .collect();
        levels.sort_by(f64::total_cmp);
        levels.dedup();
        levels
            .into_iter()
            .map(|lv| {
                let runs: Vec<_> = chosen
                    .iter()
                    .filter(|(_, s)| s.setting.levels.get(factor) == lv)
                    .flat_map(|(i, _)| self.runs_of(*i))
                    .collect();
                let done: Vec<_> = runs.iter().filter(|r| r.completed()).collect();
                let mean_error = if done.is_empty() {
                    f64::NAN
                } else {
                    done.iter().map(|r| r.mean_error).sum::<f64>() / done.len() as f64
                };
                let max_error = if done.is_empty() {
                    f64::NAN
                } else {
                    done.iter().map(|r| r.max_error).fold(0.0, f64::max)
                };
                CurvePoint {
                    level: lv,
                    mean_error,
                    max_error,
                    success_rate: runs.iter().filter(|r| r.success()).count() as f64
                        / runs.len() as f64,
                    runs: runs.len(),
                }
            })
            .collect()
    }
}

/// max ‖d̂‖ and max ‖â‖ for CSV, NaN if not available.
fn estimate_cells(e: Option<(f64, f64)>) -> [String; 2] {
    let (d, a) = e.unwrap_or((f64::NAN, f64::NAN));
    [num(d), num(a)]
}

/// The success range of a curve around `baseline` ("lo … hi (mean e ≤ x mm)") and the first
/// failing levels on either side ("level: rate").
fn margin(c: &Curve, baseline: f64) -> (String, String) {
    let f = c.factor;
    let pts = &c.points;
    let start = (0..pts.len())
        .min_by(|&i, &j| {
            (pts[i].level - baseline)
                .abs()
                .total_cmp(&(pts[j].level - baseline).abs())
        })
        .unwrap_or(0);
    let ok = |i: usize| pts[i].success_rate == 1.0;
    let beyond = |i: usize| {
        format!(
            "{}: {:.0} %",
            level(f, pts[i].level),
            100.0 * pts[i].success_rate
        )
    };
    if pts.is_empty() || !ok(start) {
        let first = pts.get(start).map(|_| beyond(start)).unwrap_or_default();
        return ("none".into(), first);
    }
    let (mut lo, mut hi) = (start, start);
    while lo > 0 && ok(lo - 1) {
        lo -= 1;
    }
    while hi + 1 < pts.len() && ok(hi + 1) {
        hi += 1;
    }
    let worst = pts[lo..=hi]
        .iter()
        .map(|p| p.mean_error)
        .fold(0.0, f64::max);
    let range = if lo == hi {
        level(f, pts[lo].level)
    } else {
        format!("{} … {}", level(f, pts[lo].level), level(f, pts[hi].level))
    };
    let inside = format!("{range} (mean e ≤ {} mm)", mm(worst));
    let mut out = Vec::new();
    if lo > 0 {
        out.push(beyond(lo - 1));
    }
    if hi + 1 < pts.len() {
        out.push(beyond(hi + 1));
    }
    let beyond = if out.is_empty() {
        "all levels succeed".to_string()
    } else {
        out.join(", ")
    };
    (inside, beyond)
}

fn distinct_levels(settings: &[(usize, &SettingSummary)], f: Factor) -> usize {
    let mut v: Vec<f64> = settings
        .iter()
        .map(|(_, s)| s.setting.levels.get(f))
        .collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v.len()
}
