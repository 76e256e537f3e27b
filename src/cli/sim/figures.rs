//! The plots of `slung sim`, built on [`super::plot`]:
//!
//! - `fig6_1_tracking`: Fig. 6.1 — upper, each coordinate of the tracked position against the
//!   desired one (dotted); lower, V and V̇.
//! - `fig6_2_offsets` (offsets scenario): Fig. 6.2 — the first coordinate from each initial
//!   offset along b₁, and below it |x − x*| on a log scale.
//! - `tension`, `vehicle_force`, `position_error` (log scale), one series per run where there
//!   are several.
//! - On the rotors plant: `thrust`, `torque` or `body_rates` (what the vehicle is commanded
//!   with), `rotor_forces` (with f_max; the largest per run where there are several) and
//!   `tilt`.
//! - For a team (load_team): `team_paths` — every vehicle's path and the load's from above
//!   (x–y) and from the side (x–z), with the ropes drawn at a few instants — and
//!   `rope_tensions`, each rope's tension over time (one pair per run, `_<run>` where there are
//!   several).

use crate::plot::{decimate, Dash, Figure, Legend, Panel, PlotError, Series, PALETTE};
use plotters::style::RGBColor;
use slung_sim::experiment::{Plan, RotorCommand, RotorTrace, TeamTrace, Trace};
use std::path::{Path, PathBuf};

const AXIS: [&str; 3] = ["x", "y", "z"];
const TIME: &str = "time (s)";

/// y against t, thinned as the figure would draw it: a long run's series are not copied whole
/// into every figure (the figures' default of 2400 points, min/max per bucket).
fn thin(label: impl Into<String>, t: &[f64], y: &[f64]) -> Series {
    let points: Vec<(f64, f64)> = t.iter().copied().zip(y.iter().copied()).collect();
    Series::from_points(label, decimate(&points, Figure::new("").max_points))
}
const BLACK: RGBColor = RGBColor(20, 20, 20);

fn body(st: &Plan) -> &'static str {
    match st.cfg.system {
        slung_sim::experiment::config::SystemKind::Load
        | slung_sim::experiment::config::SystemKind::LoadQuadrotor
        | slung_sim::experiment::config::SystemKind::LoadTeam => "load",
        _ => "vehicle",
    }
}

/// One series per run of `f` of its rotors' trace, coloured as elsewhere.
fn per_run(mut p: Panel, traces: &[Trace], f: impl Fn(&RotorTrace) -> Vec<f64>) -> Panel {
    for (k, tr) in traces.iter().enumerate() {
        if let Some(r) = &tr.rotors {
            p = p.series(thin(&tr.label, &tr.t, &f(r)).color(PALETTE[k % PALETTE.len()]));
        }
    }
    p
}

/// The rotors plant's plots.
fn rotor_figures(traces: &[Trace], subtitle: &str, save: &mut Save<'_>) -> Result<(), PlotError> {
    let Some((tr, r)) = traces
        .first()
        .and_then(|t| t.rotors.as_ref().map(|r| (t, r)))
    else {
        return Ok(());
    };
    let many = traces.len() > 1;

    let p = per_run(
        Panel::new(TIME, "thrust f (N)").caption("commanded thrust along b3"),
        traces,
        |r| r.thrust_n.clone(),
    );
    save(
        Figure::new(format!("Thrust — {subtitle}")).panel(p),
        "thrust",
    )?;

    let (stem, title, unit) = match r.kind {
        RotorCommand::Torque => ("torque", "Body torque", "M (N m)"),
        RotorCommand::Rates => ("body_rates", "Body rates", "Ω* (rad/s)"),
    };
    let mut p = Panel::new(TIME, unit).caption(match r.kind {
        RotorCommand::Torque => "body torque demanded of the rotors (body frame)",
        RotorCommand::Rates => "body rates commanded to the vehicle's rate loop (body frame)",
    });
    if many {
        p = per_run(p, traces, |r| r.command.iter().map(|c| c.norm()).collect());
    } else {
        for a in 0..3 {
            let c: Vec<f64> = r.command.iter().map(|c| c[a]).collect();
            p = p.series(thin(AXIS[a], &tr.t, &c).color(PALETTE[a]));
        }
    }
    save(Figure::new(format!("{title} — {subtitle}")).panel(p), stem)?;

    let mut p = Panel::new(TIME, "rotor force (N)").caption(if many {
        "the largest rotor force of each run (dashed: f_max)"
    } else {
        "force of each rotor, each within [0, f_max] (dashed: f_max)"
    });
    if many {
        p = per_run(p, traces, |r| {
            r.forces
                .iter()
                .map(|f| f.iter().copied().fold(f64::NEG_INFINITY, f64::max))
                .collect()
        });
    } else {
        for i in 0..4 {
            let f: Vec<f64> = r.forces.iter().map(|f| f[i]).collect();
            p = p.series(thin(format!("f{}", i + 1), &tr.t, &f).color(PALETTE[i]));
        }
    }
    if r.max_force.is_finite() {
        let limit = vec![r.max_force; tr.t.len()];
        p = p.series(thin("f_max", &tr.t, &limit).color(BLACK).dash(Dash::Dashed));
    }
    save(
        Figure::new(format!("Rotor forces — {subtitle}")).panel(p),
        "rotor_forces",
    )?;

    let p = per_run(
        Panel::new(TIME, "tilt (deg)").caption("angle of the thrust axis R e3 from e3"),
        traces,
        |r| r.tilt_deg.clone(),
    );
    save(Figure::new(format!("Tilt — {subtitle}")).panel(p), "tilt")
}

/// Saves a figure under a stem (PNG and SVG).
type Save<'a> = dyn FnMut(Figure, &str) -> Result<(), PlotError> + 'a;

/// Writes every plot of the runs into `dir`; returns the files written.
pub fn write(
    st: &Plan,
    traces: &[Trace],
    dir: &Path,
    subtitle: &str,
) -> Result<Vec<PathBuf>, PlotError> {
    let (w, h) = (st.cfg.output.width, st.cfg.output.height);
    let mut files = Vec::new();
    let mut save = |fig: Figure, stem: &str| -> Result<(), PlotError> {
        files.extend(fig.size(w, h).save(dir, stem)?);
        Ok(())
    };
    let body = body(st);
    if traces.len() > 1 {
        offsets_figure(traces, body, subtitle, &mut save)?;
    } else if let Some(tr) = traces.first() {
        tracking_figure(tr, body, subtitle, &mut save)?;
        if let Some(w) = &st.waypoints {
            path_figure(tr, w, body, subtitle, &mut save)?;
        }
    }
    if traces.iter().any(|t| t.tension_n.is_some()) {
        tension_figure(st, traces, subtitle, &mut save)?;
    }
    force_figure(st, traces, subtitle, &mut save)?;
    error_figure(traces, body, subtitle, &mut save)?;
    rotor_figures(traces, subtitle, &mut save)?;
    for tr in traces {
        if let Some(team) = &tr.team {
            let suffix = match (traces.len() > 1, &tr.offset) {
                (true, Some(d)) => format!("_{}", format!("{d}").replace(['.', '-'], "_")),
                _ => String::new(),
            };
            team_figures(tr, team, subtitle, &suffix, &mut save)?;
        }
    }
    Ok(files)
}

/// The instants at which a team figure draws the ropes: the start, the end, and evenly between.
const ROPE_INSTANTS: usize = 6;

/// A team run: the paths from above and from the side with the ropes at a few instants, and
/// the ropes' tensions.
fn team_figures(
    tr: &Trace,
    team: &TeamTrace,
    subtitle: &str,
    suffix: &str,
    save: &mut Save<'_>,
) -> Result<(), PlotError> {
    let n = team.samples();
    if n == 0 {
        return Ok(());
    }
    let stride = n.div_ceil(Figure::new("").max_points).max(1);
    let instants: Vec<usize> = (0..ROPE_INSTANTS)
        .map(|k| k * (n - 1) / (ROPE_INSTANTS - 1).max(1))
        .collect();
    let view = |a: usize, b: usize, caption: &str| {
        let plane = |pts: &[nalgebra::Vector3<f64>]| -> Vec<(f64, f64)> {
            pts.iter().step_by(stride).map(|p| (p[a], p[b])).collect()
        };
        let mut p = Panel::new(format!("{} (m)", AXIS[a]), format!("{} (m)", AXIS[b]))
            .caption(caption)
            .series(Series::from_points("load", plane(&team.load)).color(BLACK));
        for (i, path) in team.vehicles.iter().enumerate() {
            p = p.series(
                Series::from_points(format!("vehicle {}", i + 1), plane(path))
                    .color(PALETTE[i % PALETTE.len()]),
            );
        }
        for (k, &s) in instants.iter().enumerate() {
            for (i, path) in team.vehicles.iter().enumerate() {
                let label = if k == 0 && i == 0 {
                    format!("ropes at {} instants", instants.len())
                } else {
                    String::new()
                };
                let (l, v) = (team.load[s], path[s]);
                p = p.series(
                    Series::from_points(label, vec![(l[a], l[b]), (v[a], v[b])])
                        .color(PALETTE[7])
                        .dash(Dash::Dashed)
                        .width(1),
                );
            }
        }
        p
    };
    let times: Vec<String> = instants
        .iter()
        .map(|&k| format!("{:.3}", tr.t[k]))
        .collect();
    let at = format!("ropes dashed at t = {} s", times.join(", "));
    save(
        Figure::new(format!("Team paths — {subtitle}"))
            .panel(view(0, 1, &format!("from above; {at}")))
            .panel(view(0, 2, &format!("from the side; {at}"))),
        &format!("team_paths{suffix}"),
    )?;
    let mut p = Panel::new(TIME, "rope tension (N)").caption("each rope's tension (0 while slack)");
    for (i, tn) in team.tension_n.iter().enumerate() {
        p = p.series(thin(format!("rope {}", i + 1), &tr.t, tn).color(PALETTE[i % PALETTE.len()]));
    }
    save(
        Figure::new(format!("Rope tensions — {subtitle}")).panel(p),
        &format!("rope_tensions{suffix}"),
    )
}

/// Fig. 6.2: the first coordinate from each offset, and its distance to the setpoint.
fn offsets_figure(
    traces: &[Trace],
    body: &str,
    subtitle: &str,
    save: &mut Save<'_>,
) -> Result<(), PlotError> {
    let mut upper = Panel::new(TIME, format!("{body} position x (m)")).caption(format!(
        "first coordinate of the {body} position, from offsets along b1"
    ));
    let mut lower = Panel::new(TIME, "|x − x*| (m)")
        .caption("distance to the setpoint along b1")
        .log_y()
        .legend(Legend::LowerLeft);
    for (k, tr) in traces.iter().enumerate() {
        let c = PALETTE[k % PALETTE.len()];
        let x: Vec<f64> = tr.pos.iter().map(|p| p.x).collect();
        let e: Vec<f64> = tr
            .pos
            .iter()
            .zip(&tr.pos_ref)
            .map(|(p, r)| (p.x - r.x).abs())
            .collect();
        upper = upper.series(thin(&tr.label, &tr.t, &x).color(c));
        lower = lower.series(thin(&tr.label, &tr.t, &e).color(c));
    }
    if let Some(tr) = traces.first() {
        let xr: Vec<f64> = tr.pos_ref.iter().map(|p| p.x).collect();
        upper = upper.series(
            thin("desired x*", &tr.t, &xr)
                .color(BLACK)
                .dash(Dash::Dotted),
        );
    }
    save(
        Figure::new(format!("Fig. 6.2 — {subtitle}"))
            .panel(upper)
            .panel(lower),
        "fig6_2_offsets",
    )
}

/// Fig. 6.1: each coordinate against the desired one; V and V̇.
fn tracking_figure(
    tr: &Trace,
    body: &str,
    subtitle: &str,
    save: &mut Save<'_>,
) -> Result<(), PlotError> {
    let mut upper = Panel::new(TIME, format!("{body} position (m)"))
        .caption(format!("{body} position per axis (dotted: desired)"));
    for &a in tr.axes {
        let c = PALETTE[a];
        let p: Vec<f64> = tr.pos.iter().map(|p| p[a]).collect();
        let r: Vec<f64> = tr.pos_ref.iter().map(|p| p[a]).collect();
        upper = upper.series(thin(AXIS[a], &tr.t, &p).color(c)).series(
            thin(format!("{}*", AXIS[a]), &tr.t, &r)
                .color(c)
                .dash(Dash::Dotted),
        );
    }
    let lower = Panel::new(TIME, "V, dV/dt")
        .caption("Lyapunov function V and its derivative along the closed loop")
        .series(thin("V", &tr.t, &tr.lyap).color(PALETTE[0]))
        .series(thin("dV/dt", &tr.t, &tr.lyap_dot).color(PALETTE[3]));
    save(
        Figure::new(format!("Fig. 6.1 — {subtitle}"))
            .panel(upper)
            .panel(lower),
        "fig6_1_tracking",
    )
}

/// Through waypoints: the path from above (b₁–b₂) and from the side (b₁–b₃), the reference
/// dotted and the straight legs between the waypoints dashed, so a swing wide of them shows.
fn path_figure(
    tr: &Trace,
    w: &slung_sim::Waypoints,
    body: &str,
    subtitle: &str,
    save: &mut Save<'_>,
) -> Result<(), PlotError> {
    let stride = tr.t.len().div_ceil(Figure::new("").max_points).max(1);
    let plane = |pts: &[nalgebra::Vector3<f64>], a: usize, b: usize| -> Vec<(f64, f64)> {
        pts.iter().step_by(stride).map(|p| (p[a], p[b])).collect()
    };
    let view = |a: usize, b: usize, caption: &str| {
        let legs: Vec<(f64, f64)> = w.points().iter().map(|p| (p[a], p[b])).collect();
        Panel::new(format!("{} (m)", AXIS[a]), format!("{} (m)", AXIS[b]))
            .caption(caption)
            .series(Series::from_points(body, plane(&tr.pos, a, b)).color(PALETTE[0]))
            .series(
                Series::from_points("desired", plane(&tr.pos_ref, a, b))
                    .color(BLACK)
                    .dash(Dash::Dotted),
            )
            .series(
                Series::from_points("legs between the waypoints", legs)
                    .color(PALETTE[7])
                    .dash(Dash::Dashed),
            )
    };
    save(
        Figure::new(format!("Path — {subtitle}"))
            .panel(view(0, 1, &format!("{body} path from above")))
            .panel(view(0, 2, &format!("{body} path from the side"))),
        "path",
    )
}

/// The rope tension (or, on the nominal model, the tension it asks for), per run.
fn tension_figure(
    st: &Plan,
    traces: &[Trace],
    subtitle: &str,
    save: &mut Save<'_>,
) -> Result<(), PlotError> {
    let nominal = st.plant == slung_sim::experiment::config::PlantKind::Nominal;
    let y = if nominal {
        "commanded tension T_l·m_l (N)"
    } else {
        "rope tension (N)"
    };
    let mut p = Panel::new(TIME, y).caption(if nominal {
        "rope tension the nominal model asks for (≤ 0: a real rope would go slack)"
    } else {
        "rope tension (0 while slack)"
    });
    for (k, tr) in traces.iter().enumerate() {
        if let Some(tn) = &tr.tension_n {
            let label = if traces.len() > 1 {
                tr.label.as_str()
            } else {
                "tension"
            };
            p = p.series(thin(label, &tr.t, tn).color(PALETTE[k % PALETTE.len()]));
        }
    }
    save(
        Figure::new(format!("Rope tension — {subtitle}")).panel(p),
        "tension",
    )
}

/// The commanded vehicle force: its components and norm, or the norm per run.
fn force_figure(
    st: &Plan,
    traces: &[Trace],
    subtitle: &str,
    save: &mut Save<'_>,
) -> Result<(), PlotError> {
    use slung_sim::experiment::config::SystemKind;
    let force_label = match st.cfg.system {
        SystemKind::Load => "force on the vehicle U (N)",
        SystemKind::LoadQuadrotor => "force U* asked of the vehicle (N)",
        SystemKind::LoadTeam => "the largest vehicle force U_i (N)",
        _ => "vehicle force m·U (N)",
    };
    let mut p = Panel::new(TIME, force_label).caption("commanded vehicle force");
    if traces.len() > 1 {
        for (k, tr) in traces.iter().enumerate() {
            let n: Vec<f64> = tr.force_n.iter().map(|f| f.norm()).collect();
            p = p.series(thin(&tr.label, &tr.t, &n).color(PALETTE[k % PALETTE.len()]));
        }
    } else if let Some(tr) = traces.first() {
        for &a in tr.axes {
            let f: Vec<f64> = tr.force_n.iter().map(|f| f[a]).collect();
            p = p.series(thin(format!("U_{}", AXIS[a]), &tr.t, &f).color(PALETTE[a]));
        }
        let n: Vec<f64> = tr.force_n.iter().map(|f| f.norm()).collect();
        p = p.series(thin("‖U‖", &tr.t, &n).color(BLACK).dash(Dash::Dashed));
    }
    save(
        Figure::new(format!("Vehicle force — {subtitle}")).panel(p),
        "vehicle_force",
    )
}

/// ‖p − p*‖ on a log scale, per run.
fn error_figure(
    traces: &[Trace],
    body: &str,
    subtitle: &str,
    save: &mut Save<'_>,
) -> Result<(), PlotError> {
    let mut p = Panel::new(TIME, "‖p − p*‖ (m)")
        .caption(format!("{body} position error"))
        .log_y()
        .legend(Legend::LowerLeft);
    for (k, tr) in traces.iter().enumerate() {
        let e: Vec<f64> = (0..tr.t.len()).map(|i| tr.error_norm(i)).collect();
        let label = if traces.len() > 1 {
            tr.label.as_str()
        } else {
            "‖e_p‖"
        };
        p = p.series(thin(label, &tr.t, &e).color(PALETTE[k % PALETTE.len()]));
    }
    save(
        Figure::new(format!("Position error — {subtitle}")).panel(p),
        "position_error",
    )
}
