//! `slung bench`: generated (f64, f32) against hand-written against num-dual, in one process, on
//! the same inputs, interleaved trial by trial; ns per call and ratios.

use clap::{Args, ValueEnum};
use serde_json::{json, Map, Value};
use slung_reference::bench::{
    growth_operations, measure, measure_estimator, measure_growth, Case, EstimatorTiming, Growth,
    TeamGrowth, Timed, Timing, TEAM_SIZES, TEAM_TARGETS,
};
use std::time::Duration;

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Milliseconds per trial of each implementation.
    #[arg(long, default_value_t = 20)]
    pub trial_ms: u64,
    /// Rounds, each timing every implementation once (medians are reported).
    #[arg(long, default_value_t = 25)]
    pub trials: usize,
    /// What every implementation computes per call.
    #[arg(long, value_enum, default_value_t = Outputs::Command)]
    pub outputs: Outputs,
}

/// `--outputs`: the command only (state → τ, U, T_l; thrust, ω), or every output with the
/// Lyapunov diagnostics V, V̇.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Outputs {
    Command,
    All,
}

impl Outputs {
    fn timed(self) -> Timed {
        match self {
            Outputs::Command => Timed::Command,
            Outputs::All => Timed::AllOutputs,
        }
    }
}

pub fn run(a: &BenchArgs) -> i32 {
    if cfg!(debug_assertions) {
        eprintln!("note: a debug build; run `cargo run --release -- bench` for meaningful figures");
    }
    let per_trial = Duration::from_millis(a.trial_ms.max(1));
    let results: Result<Vec<(Case, Timing)>, _> = Case::ALL
        .iter()
        .map(|&c| measure(c, a.outputs.timed(), per_trial, a.trials.max(1)).map(|t| (c, t)))
        .collect();
    let results = match results {
        Ok(r) => r,
        Err(e) => {
            eprintln!("slung bench: {e}");
            return 1;
        }
    };
    let growth = measure_growth(per_trial, a.trials.max(1));
    let team = team_growth(per_trial, a.trials.max(1));
    let estimator = match measure_estimator(per_trial, a.trials.max(1)) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("slung bench: the rope estimator refused its inputs: {e}");
            return 1;
        }
    };
    if a.json {
        print_json(&results, &growth, &estimator, team.as_ref());
    } else {
        print_table(a, &results, &growth, &estimator, team.as_ref());
    }
    0
}

/// With the `team` feature, the team's rates commands against the single vehicle's.
#[cfg(feature = "team")]
fn team_growth(per_trial: Duration, trials: usize) -> Option<TeamGrowth> {
    let team = slung_reference::bench::measure_team_growth(per_trial, trials);
    if team.is_none() {
        eprintln!(
            "slung bench: slung-reference is built without its `team` feature: no load_team figures"
        );
    }
    team
}

/// Without the `team` feature the team is not compiled in (and not timed).
#[cfg(not(feature = "team"))]
fn team_growth(_: Duration, _: usize) -> Option<TeamGrowth> {
    None
}

/// The figures as one JSON object.
fn print_json(
    results: &[(Case, Timing)],
    growth: &Growth,
    estimator: &EstimatorTiming,
    team: Option<&TeamGrowth>,
) {
    let mut m = Map::new();
    for (c, t) in results {
        m.insert(
            c.name().into(),
            json!({
                "generated_f64": t.generated_f64,
                "generated_f32": t.generated_f32,
                "hand": t.hand,
                "num_dual": t.num_dual,
            }),
        );
    }
    for (name, t, ratio) in [
        (
            "load_quadrotor_rates",
            growth.load_quadrotor_rates,
            growth.rates_ratio,
        ),
        (
            "load_quadrotor_torque",
            growth.load_quadrotor_torque,
            growth.torque_ratio,
        ),
    ] {
        m.insert(
            name.into(),
            json!({
                "generated_f64": t,
                "load_command": growth.load,
                "over_load_command": ratio,
            }),
        );
    }
    if let Some(t) = team {
        let mut sizes = Map::new();
        for (k, n) in TEAM_SIZES.iter().enumerate() {
            sizes.insert(
                format!("n{n}"),
                json!({
                    "generated_f64": t.team[k],
                    "over_load_quadrotor_rates": t.ratios[k],
                    "target": TEAM_TARGETS[k],
                    "operations": t.team_operations[k],
                }),
            );
        }
        m.insert(
            "load_team_rates".into(),
            json!({
                "instance": "bounded_c5",
                "observers": "on",
                "load_quadrotor_rates": {
                    "generated_f64": t.single,
                    "operations": t.single_operations,
                },
                "teams": sizes,
            }),
        );
    }
    m.insert(
        "rope_estimator_period".into(),
        json!({
            "generated_f64": estimator.generated,
            "num_dual": estimator.num_dual,
            "generated_over_num_dual": estimator.ratio,
            "models_generated_f64": estimator.models_generated,
            "models_num_dual": estimator.models_num_dual,
            "models_generated_over_num_dual": estimator.models_ratio,
            "model_operations": estimator.model_operations,
        }),
    );
    out!("{}", Value::Object(m));
}

/// The figures as a table, with the load_quadrotor commands against the load command.
fn print_table(
    a: &BenchArgs,
    results: &[(Case, Timing)],
    growth: &Growth,
    estimator: &EstimatorTiming,
    team: Option<&TeamGrowth>,
) {
    let (load_ops, rates_ops, torque_ops) = growth_operations();
    out!(
        "{:<16} {:>10} {:>10} {:>10} {:>10} {:>10} {:>12} {:>8}",
        "controller",
        "gen f64",
        "gen f32",
        "hand",
        "num-dual",
        "gen/hand",
        "gen/num-dual",
        "ops"
    );
    for (c, t) in results {
        out!(
            "{:<16} {:>10.1} {:>10.1} {:>10.1} {:>10.1} {:>10.3} {:>12.4} {:>8}",
            c.name(),
            t.generated_f64,
            t.generated_f32,
            t.hand,
            t.num_dual,
            t.generated_over_hand,
            t.generated_over_num_dual,
            c.operations(a.outputs.timed())
        );
    }
    for (interface, ratio, t, ops) in [
        (
            "rates",
            growth.rates_ratio,
            growth.load_quadrotor_rates,
            rates_ops,
        ),
        (
            "torque",
            growth.torque_ratio,
            growth.load_quadrotor_torque,
            torque_ops,
        ),
    ] {
        out!(
            "load_quadrotor ({interface}, bounded × smooth) against the load command (bounded × smooth): {ratio:.2}× ({t:.1} / {:.1} ns, {ops} / {load_ops} ops)",
            growth.load
        );
    }
    if let Some(t) = team {
        for (k, n) in TEAM_SIZES.iter().enumerate() {
            let target = TEAM_TARGETS[k].map_or(String::new(), |x| format!(", target ≤ {x}×"));
            out!(
                "load_team_n{n} (rates, bounded × c5, observers on) against load_quadrotor (rates, bounded × c5, observers on): {:.2}× ({:.1} / {:.1} ns, {} / {} ops{target})",
                t.ratios[k],
                t.team[k],
                t.single,
                t.team_operations[k],
                t.single_operations
            );
        }
    }
    out!(
        "rope estimator period (predict 2 ms + accelerometer + position update), generated models against num-dual Jacobians: {:.3}× ({:.0} / {:.0} ns; {} generated ops)",
        estimator.ratio,
        estimator.generated,
        estimator.num_dual,
        estimator.model_operations
    );
    out!(
        "  the models alone (process ×4, accelerometer, position): {:.3}× ({:.0} / {:.0} ns); the rest of the period, the filter's own arithmetic, is the same on both sides",
        estimator.models_ratio,
        estimator.models_generated,
        estimator.models_num_dual
    );
    let what = match a.outputs {
        Outputs::Command => "state to command",
        Outputs::All => "every output, V and V̇ included",
    };
    out!(
        "(ns per call, {what}; medians of {} rounds of {} ms per implementation, ratios within a round)",
        a.trials,
        a.trial_ms
    );
}
