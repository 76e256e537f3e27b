//! What a run records: each part declares its channels (name and unit) and pushes their values
//! at a recorded sample, so the columns of a system on a plant are the concatenation
//!
//! `t` | the plant's ([`RecordedPlant`]) | the reference | the command's ([`RecordedCommand`])
//! | V, V̇, ∫V̇ | the rope's tension (plants with a rope)
//!
//! and no list of columns is written per combination.

use crate::driver::{InterfaceCommand, Sample};
use crate::RotorQuadState;
use crate::{so3, Jet, NominalLoad, Plant, Quad2dPlant, Quad3dPlant, Quadrotor, QuadrotorState};
use crate::{RateQuad, RateQuadState, RopePlant, RopeState, RotorQuad, RotorQuadInput};
use nalgebra::{Matrix3, Vector3};
use serde::Serialize;
use slung_runtime::{load, quad2d, quad3d};

/// One recorded quantity: its column name and its unit ("1" for a pure number or a flag).
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Channel {
    pub name: String,
    pub unit: &'static str,
}

impl Channel {
    pub fn new(name: impl Into<String>, unit: &'static str) -> Channel {
        Channel {
            name: name.into(),
            unit,
        }
    }
}

/// The three components `<prefix>_x`, `_y`, `_z` of a vector.
fn v3(prefix: &str, unit: &'static str) -> [Channel; 3] {
    ["x", "y", "z"].map(|a| Channel::new(format!("{prefix}_{a}"), unit))
}

fn push3(out: &mut Vec<f64>, v: &Vector3<f64>) {
    out.extend_from_slice(v.as_slice());
}

fn flag(b: bool) -> f64 {
    if b {
        1.0
    } else {
        0.0
    }
}

/// What the rotors plant did at one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotorSample {
    /// The commanded thrust f (N).
    pub thrust_n: f64,
    pub kind: RotorCommand,
    /// Ω* (rates) or M (torque) demanded of the vehicle.
    pub command: Vector3<f64>,
    /// The forces acting (N).
    pub forces: [f64; 4],
    /// A⁻¹ [f, M] before the limits (N).
    pub commanded: [f64; 4],
    pub saturated: bool,
    pub tilt_deg: f64,
}

/// What the vehicle on the rotors plant is commanded with besides the thrust.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RotorCommand {
    /// Body torque M (N m): load_quadrotor's torque interface, or the load's attitude cascade.
    Torque,
    /// Body rates Ω* (rad/s): load_quadrotor's rates interface.
    Rates,
}

impl RotorSample {
    pub fn at(plant: &RotorQuad, x: &RotorQuadState, u: &RotorQuadInput) -> RotorSample {
        let allocation = plant.allocation(x, u);
        let (thrust_n, kind, command) = match *u {
            RotorQuadInput::Rates { thrust, body_rates } => {
                (thrust, RotorCommand::Rates, body_rates)
            }
            _ => {
                let (f, m) = plant.demanded_wrench(x, u);
                (f, RotorCommand::Torque, m)
            }
        };
        RotorSample {
            thrust_n,
            kind,
            command,
            forces: plant.rotor_forces(x, u),
            commanded: allocation.commanded,
            saturated: allocation.saturated,
            tilt_deg: RotorQuad::tilt(x).to_degrees(),
        }
    }
}

/// A plant as a run records it.
pub trait RecordedPlant: Plant {
    /// The plant's channels, after `t`.
    fn channels(&self) -> Vec<Channel>;
    /// Their values at state x under input u.
    fn record(&self, x: &Self::State, u: &Self::Input, out: &mut Vec<f64>);
    /// Their values at time t, for a plant whose record depends on it (a team's tensions in
    /// the wind at t).
    fn record_at(&self, _t: f64, x: &Self::State, u: &Self::Input, out: &mut Vec<f64>) {
        self.record(x, u, out);
    }
    /// The tracked position: the load's, or the vehicle's where there is none.
    fn tracked(&self, x: &Self::State) -> Vector3<f64>;
    /// The load mass of a plant with a rope (its tension per unit mass to newtons);
    /// `model_m_l` is the controller's, for the nominal model (5.3), which is per unit mass.
    fn tension_mass(&self, _model_m_l: f64) -> Option<f64> {
        None
    }
    /// Whether the plant lives in the b₁–b₃ plane (its reference is recorded there).
    fn planar(&self) -> bool {
        false
    }
    /// What the rotors plant's rotors did; `None` for the other plants.
    fn rotors(&self, _x: &Self::State, _u: &Self::Input) -> Option<RotorSample> {
        None
    }
    /// f_max of the rotors plant.
    fn max_rotor_force(&self) -> Option<f64> {
        None
    }
    /// Whether the rotors plant's commanded rotor forces leave [0, f_max] under u.
    fn saturated(&self, _x: &Self::State, _u: &Self::Input) -> Option<bool> {
        None
    }
    /// How many vehicles a team plant has; `None` for the single-vehicle plants.
    fn team_size(&self) -> Option<usize> {
        None
    }
    /// What each vehicle and rope of a team plant did; `None` for the other plants.
    fn team(&self, _t: f64, _x: &Self::State, _u: &Self::Input) -> Option<TeamSample> {
        None
    }
}

/// What a team plant's vehicles and ropes did at one sample, vehicle by vehicle (rope i is
/// vehicle i's).
#[derive(Clone, Debug, PartialEq)]
pub struct TeamSample {
    pub load: Vector3<f64>,
    pub vehicles: Vec<Vector3<f64>>,
    /// The thrust each vehicle's rotors are asked for (N; a fully actuated vehicle's ‖Uᵢ‖).
    pub thrust_n: Vec<f64>,
    /// The angle of each thrust axis from e₃ (deg; of Uᵢ for a fully actuated vehicle).
    pub tilt_deg: Vec<f64>,
    /// Whether some commanded rotor force of the vehicle leaves [0, f_max].
    pub saturated: Vec<bool>,
    /// Each rope's tension (N; 0 while slack).
    pub tension_n: Vec<f64>,
    pub taut: Vec<bool>,
    /// Each rope's slack and re-tension events so far.
    pub slack_events: Vec<u32>,
    pub retensions: Vec<u32>,
}

/// A controller's command as a run records it.
pub trait RecordedCommand: Copy {
    fn channels() -> Vec<Channel>;
    fn record(&self, out: &mut Vec<f64>);
    /// The commanded vehicle force (N); `m` the model's vehicle mass, for the chains that
    /// command an acceleration.
    fn force_n(&self, m: f64) -> Vector3<f64>;
    /// (‖U_pv‖, ‖U‖) with U the chain's force (U_l for the load chains) and
    /// U_pv = U − g e_up − p̈*: what the guarantees of §3.3, §4.1 bound.
    fn guard(&self, g: f64, jet: &Jet) -> (f64, f64);
    /// The rope estimator's figures, for a law on the estimate.
    fn estimation(&self) -> Option<crate::estimation::EstimationSample> {
        None
    }
}

/// The columns of a run: `t`, the plant's, the reference's, the command's, V, and the tension.
pub fn columns<P: RecordedPlant, C: RecordedCommand>(plant: &P, model_m_l: f64) -> Vec<Channel> {
    let mut c = vec![Channel::new("t", "s")];
    c.extend(plant.channels());
    c.extend(reference_channels(plant.planar()));
    c.extend(C::channels());
    c.extend([
        Channel::new("V", "1"),
        Channel::new("V_dot", "1/s"),
        Channel::new("V_integral", "1"),
    ]);
    if plant.tension_mass(model_m_l).is_some() {
        c.extend([
            Channel::new("tension", "m/s²"),
            Channel::new("tension_n", "N"),
        ]);
    }
    c
}

/// The row of a sample, in the order of [`columns`]; `tension_mass` the plant's.
pub fn row<P: RecordedPlant, C: RecordedCommand>(
    plant: &P,
    s: &Sample<P::State, C>,
    u: &P::Input,
    tension_mass: Option<f64>,
    out: &mut Vec<f64>,
) {
    out.push(s.t);
    plant.record_at(s.t, &s.state, u, out);
    push_reference(out, &s.reference, plant.planar());
    s.command.record(out);
    out.extend_from_slice(&[s.lyapunov, s.lyapunov_dot, s.lyapunov_integral]);
    if let Some(m_l) = tension_mass {
        let tn = s.tension.unwrap_or(f64::NAN);
        out.extend_from_slice(&[tn, tn * m_l]);
    }
}

fn reference_channels(planar: bool) -> Vec<Channel> {
    if planar {
        vec![
            Channel::new("ref_x", "m"),
            Channel::new("ref_z", "m"),
            Channel::new("ref_vx", "m/s"),
            Channel::new("ref_vz", "m/s"),
            Channel::new("ref_ax", "m/s²"),
            Channel::new("ref_az", "m/s²"),
        ]
    } else {
        [v3("ref", "m"), v3("ref_v", "m/s"), v3("ref_a", "m/s²")].concat()
    }
}

fn push_reference(out: &mut Vec<f64>, jet: &Jet, planar: bool) {
    for d in &jet[..3] {
        if planar {
            out.extend_from_slice(&[d.x, d.z]);
        } else {
            push3(out, d);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Parts of the plants
// ---------------------------------------------------------------------------------------------

/// The vehicle as a point mass: p, v.
fn point_mass() -> Vec<Channel> {
    [v3("p", "m"), v3("v", "m/s")].concat()
}

/// The rigid body: tilt, yaw, Ω, and the thrust.
fn rigid_body() -> Vec<Channel> {
    let mut c = vec![
        Channel::new("tilt_deg", "deg"),
        Channel::new("yaw_rad", "rad"),
    ];
    c.extend(v3("omega_b", "rad/s"));
    c.push(Channel::new("thrust_n", "N"));
    c
}

fn push_rigid_body(out: &mut Vec<f64>, rot: &Matrix3<f64>, omega: &Vector3<f64>, thrust: f64) {
    out.push(rot[(2, 2)].clamp(-1.0, 1.0).acos().to_degrees());
    out.push(so3::yaw(rot));
    push3(out, omega);
    out.push(thrust);
}

/// The load's state p_l, v_l, r_l, ω_l.
fn load() -> Vec<Channel> {
    [
        v3("p_l", "m"),
        v3("v_l", "m/s"),
        v3("r_l", "1"),
        v3("omega_l", "rad/s"),
    ]
    .concat()
}

fn push_load(out: &mut Vec<f64>, s: &load::State) {
    push3(out, &s.p_l);
    push3(out, &s.v_l);
    push3(out, &s.r_l);
    push3(out, &s.omega_l);
}

/// The rotation matrix R11 … R33, row by row.
fn rotation() -> Vec<Channel> {
    (1..=3)
        .flat_map(|i| (1..=3).map(move |j| Channel::new(format!("R{i}{j}"), "1")))
        .collect()
}

fn push_rot(out: &mut Vec<f64>, r: &Matrix3<f64>) {
    for i in 0..3 {
        for j in 0..3 {
            out.push(r[(i, j)]);
        }
    }
}

impl RecordedPlant for NominalLoad {
    fn channels(&self) -> Vec<Channel> {
        load()
    }
    /// The state as integrated (not projected onto ‖r_l‖ = 1 as the controller sees it).
    fn record(&self, x: &load::State, _u: &Self::Input, out: &mut Vec<f64>) {
        push_load(out, x);
    }
    fn tracked(&self, x: &load::State) -> Vector3<f64> {
        x.p_l
    }
    /// The commanded T_l: the model's rope is always taut.
    fn tension_mass(&self, model_m_l: f64) -> Option<f64> {
        Some(model_m_l)
    }
}

impl RecordedPlant for RopePlant {
    fn channels(&self) -> Vec<Channel> {
        [point_mass(), load(), vec![Channel::new("taut", "1")]].concat()
    }
    fn record(&self, x: &RopeState, _u: &Vector3<f64>, out: &mut Vec<f64>) {
        push3(out, &x.bodies.p);
        push3(out, &x.bodies.v);
        push_load(out, &self.model.load_state(&x.bodies));
        out.push(flag(x.taut));
    }
    fn tracked(&self, x: &RopeState) -> Vector3<f64> {
        x.bodies.p_l
    }
    fn tension_mass(&self, _: f64) -> Option<f64> {
        Some(self.model.m_l)
    }
}

impl RecordedPlant for Quadrotor {
    fn channels(&self) -> Vec<Channel> {
        [
            point_mass(),
            rigid_body(),
            load(),
            vec![Channel::new("taut", "1")],
        ]
        .concat()
    }
    /// The thrust is T = Uᵀ R e₃ of the commanded force U.
    fn record(&self, x: &QuadrotorState, u: &Vector3<f64>, out: &mut Vec<f64>) {
        push3(out, &x.p);
        push3(out, &x.v);
        push_rigid_body(out, &x.rot, &x.omega, self.attitude.thrust(&x.rot, u));
        push_load(out, &self.load_state(x));
        out.push(flag(x.taut));
    }
    fn tracked(&self, x: &QuadrotorState) -> Vector3<f64> {
        x.p_l
    }
    fn tension_mass(&self, _: f64) -> Option<f64> {
        Some(self.rope.m_l)
    }
}

impl RecordedPlant for RotorQuad {
    fn channels(&self) -> Vec<Channel> {
        let mut c = [point_mass(), rigid_body()].concat();
        c.extend((1..=4).map(|i| Channel::new(format!("f_{i}"), "N")));
        c.extend((1..=4).map(|i| Channel::new(format!("f_{i}_cmd"), "N")));
        c.push(Channel::new("saturated", "1"));
        [c, load(), vec![Channel::new("taut", "1")]].concat()
    }
    fn record(&self, x: &RotorQuadState, u: &RotorQuadInput, out: &mut Vec<f64>) {
        let r = RotorSample::at(self, x, u);
        let b = &x.body;
        push3(out, &b.p);
        push3(out, &b.v);
        push_rigid_body(out, &b.rot, &b.omega, r.thrust_n);
        out.extend_from_slice(&r.forces);
        out.extend_from_slice(&r.commanded);
        out.push(flag(r.saturated));
        push_load(out, &self.load_state(x));
        out.push(flag(b.taut));
    }
    fn tracked(&self, x: &RotorQuadState) -> Vector3<f64> {
        x.body.p_l
    }
    fn tension_mass(&self, _: f64) -> Option<f64> {
        Some(self.rope.m_l)
    }
    fn rotors(&self, x: &RotorQuadState, u: &RotorQuadInput) -> Option<RotorSample> {
        Some(RotorSample::at(self, x, u))
    }
    fn max_rotor_force(&self) -> Option<f64> {
        Some(self.rotors.max_force)
    }
    fn saturated(&self, x: &RotorQuadState, u: &RotorQuadInput) -> Option<bool> {
        Some(RotorQuad::saturated(self, x, u))
    }
}

impl RecordedPlant for Quad3dPlant {
    fn channels(&self) -> Vec<Channel> {
        [point_mass(), rotation()].concat()
    }
    fn record(&self, x: &quad3d::State, _u: &Self::Input, out: &mut Vec<f64>) {
        push3(out, &x.p);
        push3(out, &x.v);
        push_rot(out, &x.rot);
    }
    fn tracked(&self, x: &quad3d::State) -> Vector3<f64> {
        x.p
    }
}

impl RecordedPlant for RateQuad {
    fn channels(&self) -> Vec<Channel> {
        [point_mass(), rotation(), v3("omega_b", "rad/s").to_vec()].concat()
    }
    fn record(&self, x: &RateQuadState, _u: &Self::Input, out: &mut Vec<f64>) {
        push3(out, &x.p);
        push3(out, &x.v);
        push_rot(out, &x.rot);
        push3(out, &x.omega);
    }
    fn tracked(&self, x: &RateQuadState) -> Vector3<f64> {
        x.p
    }
}

impl RecordedPlant for Quad2dPlant {
    fn channels(&self) -> Vec<Channel> {
        vec![
            Channel::new("p_x", "m"),
            Channel::new("p_z", "m"),
            Channel::new("v_x", "m/s"),
            Channel::new("v_z", "m/s"),
            Channel::new("theta", "rad"),
        ]
    }
    fn record(&self, x: &quad2d::State, _u: &Self::Input, out: &mut Vec<f64>) {
        out.extend_from_slice(&[x.p.x, x.p.y, x.v.x, x.v.y, x.theta]);
    }
    /// The plane's b₂ (up) is the 3-D b₃.
    fn tracked(&self, x: &quad2d::State) -> Vector3<f64> {
        Vector3::new(x.p.x, 0.0, x.p.y)
    }
    fn planar(&self) -> bool {
        true
    }
}

// ---------------------------------------------------------------------------------------------
// The commands
// ---------------------------------------------------------------------------------------------

/// (‖U − g e₃ − p̈*‖, ‖U‖) of a 3-D chain force U.
fn guard3(u: &Vector3<f64>, g: f64, jet: &Jet) -> (f64, f64) {
    let upv = u - Vector3::z() * g - jet[2];
    (upv.norm(), u.norm())
}

impl RecordedCommand for load::Command {
    /// U, τ (5.6), T_l.
    fn channels() -> Vec<Channel> {
        let mut c = [v3("U", "N"), v3("tau", "1/s²")].concat();
        c.push(Channel::new("T_l_cmd", "m/s²"));
        c
    }
    fn record(&self, out: &mut Vec<f64>) {
        push3(out, &self.vehicle_force);
        push3(out, &self.tau);
        out.push(self.tension);
    }
    fn force_n(&self, _m: f64) -> Vector3<f64> {
        self.vehicle_force
    }
    fn guard(&self, g: f64, jet: &Jet) -> (f64, f64) {
        guard3(&self.force_l, g, jet)
    }
}

impl RecordedCommand for InterfaceCommand {
    /// U*, U_l, Ω*, M, T_l* (both interfaces' outputs, whichever flies).
    fn channels() -> Vec<Channel> {
        let mut c = [
            v3("U_star", "N"),
            v3("U_l", "m/s²"),
            v3("Omega_cmd", "rad/s"),
            v3("M_cmd", "N m"),
        ]
        .concat();
        c.push(Channel::new("T_l_cmd", "m/s²"));
        c
    }
    fn record(&self, out: &mut Vec<f64>) {
        let c = &self.command;
        push3(out, &c.force_star);
        push3(out, &c.force_l);
        push3(out, &c.body_rates);
        push3(out, &c.torque);
        out.push(c.tension);
    }
    fn force_n(&self, _m: f64) -> Vector3<f64> {
        self.command.force_star
    }
    fn guard(&self, g: f64, jet: &Jet) -> (f64, f64) {
        guard3(&self.command.force_l, g, jet)
    }
}

impl RecordedCommand for crate::estimation::EstimatedCommand {
    /// The controller's, and the estimate's errors against the truth: the rope's angle, the
    /// load's position, the NEES, and whether the filter finds the rope slack.
    fn channels() -> Vec<Channel> {
        let mut c = InterfaceCommand::channels();
        c.extend([
            Channel::new("rope_angle_error_deg", "deg"),
            Channel::new("load_position_error_m", "m"),
            Channel::new("nees", "1"),
            Channel::new("estimated_slack", "1"),
        ]);
        c
    }
    fn record(&self, out: &mut Vec<f64>) {
        self.command.record(out);
        let e = &self.estimation;
        out.extend([
            e.rope_angle_error_deg,
            e.load_position_error_m,
            e.nees,
            f64::from(u8::from(e.slack)),
        ]);
    }
    fn force_n(&self, m: f64) -> Vector3<f64> {
        self.command.force_n(m)
    }
    fn guard(&self, g: f64, jet: &Jet) -> (f64, f64) {
        self.command.guard(g, jet)
    }
    fn estimation(&self) -> Option<crate::estimation::EstimationSample> {
        Some(self.estimation)
    }
}

impl RecordedCommand for quad3d::Command {
    /// The thrust, ω, U of Proposition 2.2 (per unit mass).
    fn channels() -> Vec<Channel> {
        let mut c = vec![Channel::new("thrust", "m/s²")];
        c.extend([v3("omega_cmd", "rad/s"), v3("U", "m/s²")].concat());
        c
    }
    fn record(&self, out: &mut Vec<f64>) {
        out.push(self.thrust);
        push3(out, &self.omega);
        push3(out, &self.force);
    }
    fn force_n(&self, m: f64) -> Vector3<f64> {
        self.force * m
    }
    fn guard(&self, g: f64, jet: &Jet) -> (f64, f64) {
        guard3(&self.force, g, jet)
    }
}

impl RecordedCommand for quad2d::Command {
    /// The thrust, θ̇, U of Proposition 2.1 (per unit mass, in the b₁–b₃ plane).
    fn channels() -> Vec<Channel> {
        vec![
            Channel::new("thrust", "m/s²"),
            Channel::new("omega_cmd", "rad/s"),
            Channel::new("U_x", "m/s²"),
            Channel::new("U_z", "m/s²"),
        ]
    }
    fn record(&self, out: &mut Vec<f64>) {
        out.extend_from_slice(&[self.thrust, self.omega, self.force.x, self.force.y]);
    }
    fn force_n(&self, m: f64) -> Vector3<f64> {
        Vector3::new(self.force.x, 0.0, self.force.y) * m
    }
    fn guard(&self, g: f64, jet: &Jet) -> (f64, f64) {
        let a = jet[2];
        let upv = self.force - nalgebra::Vector2::new(a.x, g + a.z);
        (upv.norm(), self.force.norm())
    }
}
