//! `system = "load_team"`: the team controllers (`slung_runtime::load_team`) on the team plants
//! (`crate::team`), as the rest of the experiment sees them — what they record
//! ([`RecordedPlant`], [`RecordedCommand`]) and their row of the dispatch table, one generic
//! function for every N.

use super::channels::{Channel, RecordedCommand, RecordedPlant, TeamSample};
use super::config::{InterfaceKind, PlantKind, SystemKind};
use super::dispatch::{param, Visit};
use super::plan::{Plan, RunSpec};
use super::ExperimentError;
use crate::team::setup::{self, Build, TeamSetup};
use crate::team::{
    ForceTeam, Observed, ObservedForceTeam, ObservedTeam, Team, TeamCommand, TeamEstimates,
    TeamLaw, TeamState, TeamWind, VehicleParams,
};
use crate::{Jet, Rotors};
use nalgebra::{Matrix3, Vector3};
use slung_runtime::error::ParamError;
use slung_runtime::load_team::{n2, n3, n4, Interface};

fn v3(prefix: &str, unit: &'static str) -> [Channel; 3] {
    ["x", "y", "z"].map(|a| Channel::new(format!("{prefix}_{a}"), unit))
}

fn flag(b: bool) -> f64 {
    f64::from(u8::from(b))
}

fn tilt_deg(axis: &Vector3<f64>) -> f64 {
    (axis.z / axis.norm()).clamp(-1.0, 1.0).acos().to_degrees()
}

/// A team refusal under `[team]`'s key where the parameter is one of the team's.
fn team_param(e: ParamError) -> ExperimentError {
    let key = match e.name() {
        "m" => "team.m",
        "m_l" => "team.m_l",
        "L" | "rope_length" => "team.L",
        "inertia" => "team.inertia",
        "arm" => "team.arm",
        "max_force" => "team.max_force",
        _ => return param(e),
    };
    ExperimentError::invalid(key, e.to_string())
}

/// The load, then per vehicle i (from 1) its position, velocity, thrust axis's tilt, thrust,
/// saturation, and its rope's mode and tension.
fn team_channels(n: usize) -> Vec<Channel> {
    let mut c = [v3("p_l", "m"), v3("v_l", "m/s")].concat();
    for i in 1..=n {
        c.extend(v3(&format!("p_{i}"), "m"));
        c.extend(v3(&format!("v_{i}"), "m/s"));
        c.extend([
            Channel::new(format!("tilt_{i}_deg"), "deg"),
            Channel::new(format!("thrust_{i}_n"), "N"),
            Channel::new(format!("saturated_{i}"), "1"),
            Channel::new(format!("taut_{i}"), "1"),
            Channel::new(format!("tension_{i}_n"), "N"),
        ]);
    }
    c
}

fn push_team(s: &TeamSample, v_l: &Vector3<f64>, vehicles_v: &[Vector3<f64>], out: &mut Vec<f64>) {
    out.extend_from_slice(s.load.as_slice());
    out.extend_from_slice(v_l.as_slice());
    for (i, v) in vehicles_v.iter().enumerate() {
        out.extend_from_slice(s.vehicles[i].as_slice());
        out.extend_from_slice(v.as_slice());
        out.extend([
            s.tilt_deg[i],
            s.thrust_n[i],
            flag(s.saturated[i]),
            flag(s.taut[i]),
            s.tension_n[i],
        ]);
    }
}

/// The sample of a team state, with each vehicle's (thrust, tilt, saturated) from `vehicle`.
fn sample<const N: usize>(
    x: &TeamState<N>,
    tension: [f64; N],
    vehicle: impl Fn(usize) -> (f64, f64, bool),
) -> TeamSample {
    let each: Vec<(f64, f64, bool)> = (0..N).map(vehicle).collect();
    TeamSample {
        load: x.p_l,
        vehicles: x.vehicles.iter().map(|v| v.p).collect(),
        thrust_n: each.iter().map(|e| e.0).collect(),
        tilt_deg: each.iter().map(|e| e.1).collect(),
        saturated: each.iter().map(|e| e.2).collect(),
        tension_n: tension.to_vec(),
        taut: x.taut.to_vec(),
        slack_events: x.slack_events.to_vec(),
        retensions: x.retensions.to_vec(),
    }
}

/// The sample of a team plant at a time (the wind is a function of time).
trait SampleAt<const N: usize> {
    type Input;
    fn sample_at(&self, t: f64, x: &TeamState<N>, u: &Self::Input) -> TeamSample;
    /// Whether some vehicle's commanded rotor forces leave [0, f_max]; `None` without rotors.
    fn any_saturated(&self, _x: &TeamState<N>, _u: &Self::Input) -> Option<bool> {
        None
    }
}

impl<const N: usize> SampleAt<N> for ObservedTeam<N> {
    type Input = crate::team::TeamInput<N>;
    fn sample_at(&self, t: f64, x: &TeamState<N>, u: &Self::Input) -> TeamSample {
        let team = &self.plant;
        sample(x, team.tensions_at(t, x, u), |i| {
            let v = &x.vehicles[i];
            let (thrust, _) = team.demanded_wrench(i, v, &u[i]);
            let tilt = tilt_deg(&v.rot.column(2).into_owned());
            (thrust, tilt, team.saturated(i, v, &u[i]))
        })
    }
    fn any_saturated(&self, x: &TeamState<N>, u: &Self::Input) -> Option<bool> {
        Some((0..N).any(|i| self.plant.saturated(i, &x.vehicles[i], &u[i])))
    }
}

impl<const N: usize> SampleAt<N> for ObservedForceTeam<N> {
    type Input = crate::team::ForceInput<N>;
    fn sample_at(&self, t: f64, x: &TeamState<N>, u: &Self::Input) -> TeamSample {
        sample(x, self.plant.tensions_at(t, x, u), |i| {
            (u[i].norm(), tilt_deg(&u[i]), false)
        })
    }
}

macro_rules! recorded_team {
    ($plant:ident, $m_l:expr) => {
        impl<const N: usize> RecordedPlant for $plant<N> {
            fn channels(&self) -> Vec<Channel> {
                team_channels(N)
            }
            /// Under the steady wind: [`RecordedPlant::record_at`] is what a run records.
            fn record(&self, x: &Self::State, u: &Self::Input, out: &mut Vec<f64>) {
                self.record_at(0.0, x, u, out);
            }
            fn record_at(&self, t: f64, x: &Self::State, u: &Self::Input, out: &mut Vec<f64>) {
                let s = self.sample_at(t, &x.0, &u.0);
                let v: Vec<Vector3<f64>> = x.0.vehicles.iter().map(|v| v.v).collect();
                push_team(&s, &x.0.v_l, &v, out);
            }
            fn tracked(&self, x: &Self::State) -> Vector3<f64> {
                x.0.p_l
            }
            fn tension_mass(&self, _: f64) -> Option<f64> {
                let m_l: fn(&Self) -> f64 = $m_l;
                Some(m_l(self))
            }
            fn team_size(&self) -> Option<usize> {
                Some(N)
            }
            fn team(&self, t: f64, x: &Self::State, u: &Self::Input) -> Option<TeamSample> {
                Some(self.sample_at(t, &x.0, &u.0))
            }
            fn saturated(&self, x: &Self::State, u: &Self::Input) -> Option<bool> {
                self.any_saturated(&x.0, &u.0)
            }
        }
    };
}

recorded_team!(ObservedTeam, |p| p.plant.m_l);
recorded_team!(ObservedForceTeam, |p| p.plant.team.m_l);

impl<const N: usize> RecordedCommand for TeamCommand<N> {
    /// U_l, and per vehicle the force a fully actuated one would apply and its rope's designed
    /// tension.
    fn channels() -> Vec<Channel> {
        let mut c = v3("U_l", "m/s²").to_vec();
        for i in 1..=N {
            c.extend(v3(&format!("U_{i}"), "N"));
            c.push(Channel::new(format!("T_{i}_cmd"), "N"));
        }
        c
    }
    fn record(&self, out: &mut Vec<f64>) {
        out.extend_from_slice(self.force_l.as_slice());
        for i in 0..N {
            out.extend_from_slice(self.vehicle_force[i].as_slice());
            out.push(self.tension[i]);
        }
    }
    /// The largest of the vehicles' forces.
    fn force_n(&self, _m: f64) -> Vector3<f64> {
        self.vehicle_force
            .iter()
            .copied()
            .max_by(|a, b| a.norm().total_cmp(&b.norm()))
            .unwrap_or_else(Vector3::zeros)
    }
    fn guard(&self, g: f64, jet: &Jet) -> (f64, f64) {
        let upv = self.force_l - Vector3::z() * g - jet[2];
        (upv.norm(), self.force_l.norm())
    }
}

impl InterfaceKind {
    /// load_team's interface.
    pub fn team(self) -> Interface {
        match self {
            InterfaceKind::Rates => Interface::Rates,
            InterfaceKind::Torque => Interface::Torque,
            InterfaceKind::Force => Interface::Force,
        }
    }
}

impl Plan {
    /// The team controller's setup: `[controller]`'s gains, law and observers on `[team]`'s
    /// model.
    pub fn team_setup(&self) -> TeamSetup {
        let (p, c, t) = (&self.cfg.physical, &self.cfg.controller, &self.cfg.team);
        let (w_r, w_w) = c.rope_weights(SystemKind::LoadTeam);
        let mut s = TeamSetup::acceptance(p.g);
        let g = &mut s.gains;
        g.m = t.m;
        g.m_l = t.m_l;
        g.rope_length = t.rope_length;
        g.inertia = t.inertia;
        g.k_r = c.k_r;
        g.w_r = w_r;
        g.k_w = c.k_w;
        g.w_w = w_w;
        g.k_b = c.k_b;
        g.w_b = c.w_b;
        g.k_yaw = c.k_yaw;
        g.yaw = c.yaw;
        g.k_omega = c.k_omega;
        g.w_omega = c.w_omega;
        g.law = self.law;
        s.observer = self.observer();
        s.rope_angle_deg = t.rope_angle_deg;
        s
    }

    /// The team plant of N: `[team]`'s vehicles, the masses × `[disturbance]
    /// plant_mass_scale`, the wind of `[disturbance]` on the load and on every vehicle.
    pub fn team_plant<const N: usize>(&self) -> Result<Team<N>, ExperimentError> {
        let t = &self.cfg.team;
        let r = &self.cfg.rotors;
        let [scale_l, scale] = self.cfg.disturbance.plant_mass_scale;
        let rotors = Rotors {
            arm: t.arm,
            max_force: t.max_force,
            yaw_moment: r.yaw_moment,
            lag: r.lag,
            rate_time_constant: r.rate_time_constant,
        };
        let inertia = Matrix3::from_diagonal(&Vector3::from(t.inertia));
        let vehicle = VehicleParams::new(t.m * scale, t.rope_length, inertia, rotors);
        let wind = TeamWind::uniform(&self.wind());
        setup::team(self.cfg.physical.g, t.m_l * scale_l, vehicle, wind).map_err(team_param)
    }
}

/// load_team's row of the dispatch table: the controller of `plan`'s N, the team plant (the
/// fully actuated one for plant `nominal`), the team settled onto the controller's hover at
/// the run's initial position and `[initial] velocity`, the observers at zero.
pub(super) fn dispatch<V: Visit>(
    plan: &Plan,
    spec: &RunSpec,
    v: V,
) -> Result<V::Output, ExperimentError> {
    let Some(team) = plan.team else {
        return Err(ExperimentError::invalid(
            "system",
            "load_team's plan has no team",
        ));
    };
    match team.vehicles {
        2 => fly::<n2::Controller, 2, V>(plan, spec, team.interface, v),
        3 => fly::<n3::Controller, 3, V>(plan, spec, team.interface, v),
        4 => fly::<n4::Controller, 4, V>(plan, spec, team.interface, v),
        n => Err(ExperimentError::invalid(
            "vehicles",
            format!("`vehicles` = {n}: load_team has 2, 3 or 4 vehicles"),
        )),
    }
}

fn fly<C: Build<N>, const N: usize, V: Visit>(
    plan: &Plan,
    spec: &RunSpec,
    interface: InterfaceKind,
    v: V,
) -> Result<V::Output, ExperimentError> {
    let controller = C::build(&plan.team_setup()).map_err(team_param)?;
    let law = TeamLaw::new(controller, interface.team());
    let team = plan.team_plant::<N>()?;
    let jet = plan.trajectory().jet(0.0);
    let velocity = Vector3::from(plan.cfg.initial.velocity);
    let x0 = law
        .settled(&team, spec.position, velocity, &jet)
        .map_err(|e| ExperimentError::Controller(format!("the team's initial hover: {e}")))?;
    let x0 = (x0, TeamEstimates::ZERO);
    Ok(match plan.plant {
        PlantKind::Nominal => v.visit(&Observed::new(ForceTeam::new(team)), &law, x0),
        _ => v.visit(&Observed::new(team), &law, x0),
    })
}
