//! slung-sim: plants, integrators, reference trajectories and a closed-loop driver for the
//! controllers of `slung-runtime`.
//!
//! - [`ode`]: fixed-step RK4 and adaptive Dormand–Prince 5(4) over an [`ode::OdeState`]
//!   (vector spaces, and SO(3) through Munthe-Kaas stages, so R never leaves SO(3)).
//! - [`trajectory`]: references with analytic derivatives up to p*⁽⁶⁾ (setpoint, circle,
//!   figure eight, smooth transitions of selectable continuity (C⁵ by default, C⁶ for the
//!   whole jet), sums, offsets, time shifts, sequences).
//! - [`waypoints`]: the reference through timed waypoints that minimizes ∫‖p*⁽⁷⁾‖² (degree-13
//!   segments, C¹² at the waypoints, at rest and C⁶ at both ends), timed from a speed limit or
//!   read from a CSV file.
//! - Plants ([`plant::Plant`]): [`nominal`] (the load model (5.3), the quadcopters of §2.1 and
//!   §2.3), [`rope`] (two point masses on a rope that can go slack, (5.1), (5.2), (5.9)),
//!   [`quadrotor`] (an underactuated quadrotor with rigid-body attitude and an inner loop,
//!   with the load on the rope, and without it), [`rotorcraft`] (the load below a quadrotor
//!   with four force-limited rotors, allocation, rotor lag and a rate loop), [`team`] (one load
//!   on N ropes below N such quadrotors, or point-mass vehicles: [`Team`], [`ForceTeam`], each
//!   rope slack or taut, joint re-tension impulses).
//! - [`driver`]: [`simulate`] a controller ([`Law`]) on a plant, zero-order hold or
//!   continuous, with ∫V̇ for the Lyapunov-consistency check of §6.1, constraint drift, rope
//!   events and a recorded time series; it steps onto the switching functions of the
//!   generated chains ([`slung_runtime::switches`]).
//!
//! Which controller runs on which plant ([`Law`] implementations):
//!
//! | controller | plant | state | input |
//! |---|---|---|---|
//! | `load::Controller` | [`NominalLoad`] | `load::State` | [`LoadInput`] (T_l, τ) |
//! | `load::Controller` | [`RopePlant`] | [`RopeState`] | vehicle force U |
//! | `load::Controller` | [`Quadrotor`] | [`QuadrotorState`] | U → attitude loop, T = Uᵀ R e₃ |
//! | `load::Controller` | [`RotorQuad`] | [`RotorQuadState`] | U → attitude loop → rotors |
//! | [`QuadrotorLaw`] (`load_quadrotor`, rates) | [`RotorQuad`] | [`RotorQuadState`] ([`load_quadrotor_state`]) | (f, Ω*) → rate loop → rotors |
//! | [`QuadrotorLaw`] (`load_quadrotor`, torque) | [`RotorQuad`] | [`RotorQuadState`] | (f, M) → rotors |
//! | `quad3d::Controller` | [`Quad3dPlant`] | `quad3d::State` | [`Quad3dInput`] (T, ω) |
//! | `quad3d::Controller` | [`RateQuad`] | [`RateQuadState`] | (T, ω) → rate loop |
//! | `quad2d::Controller` | [`Quad2dPlant`] | `quad2d::State` | [`Quad2dInput`] (T, θ̇) |
//! | `team::TeamLaw` (`load_team::nK`, rates, torque; the `team` feature) | [`Team`] | [`TeamState`] | per vehicle (f, Ω*) → rate loop → rotors, or (f, M) |
//! | `team::TeamLaw` (`load_team::nK`, force) | [`Team`] | [`TeamState`] | U_i → each vehicle's attitude loop → rotors |
//! | `team::TeamLaw` (`load_team::nK`, force) | [`ForceTeam`] | its state | a force U_i per vehicle |
//!
//! The [`experiment`] flies each row (`system`, `plant`, `controller.interface`; the team's
//! with `system = "load_team"`, `vehicles = N`, plant `rotors` for [`Team`] and `nominal` for
//! [`ForceTeam`]), and `slung sim` with the same flags.
//!
//! [`Perturbed`] wraps any of them with a disturbance on the plant input; [`disturbance`]: wind
//! on the load and on the vehicle (constant and gusts, functions of time) of the plants with a
//! vehicle body (`with_wind`).
//!
//! Conventions: SI units; b₃ up; R maps body to inertial coordinates and ω is the body rate
//! (Ṙ = R S(ω)); tensions are per unit load mass (m/s², the T_l of (5.3)) like the load
//! controller's `Command::tension`; the planar model lives in the b₁–b₃ plane of the 3-D
//! trajectories ([`trajectory::planar`]). The rope plant's state converts to the controller's
//! with [`RopeModel::load_state`] (r_l = (p − p_l)/‖p − p_l‖, ω_l = r_l × (ṗ − ṗ_l)/L) and back
//! with [`RopeState::from_load`].
//!
//! ```
//! use nalgebra::Vector3;
//! use slung_sim::{simulate, Circle, NominalLoad, SimOptions};
//! use slung_runtime::{load, Observer, PositionLaw, Shaping};
//!
//! let params = load::Params {
//!     g: 9.81, m: 1.0, m_l: 0.3, rope_length: 1.0,
//!     k_r: 2.0, w_r: 1.5, k_w: 3.0, w_w: 0.8,
//!     law: PositionLaw::Bounded { k: 1.0, shaping: Shaping::C3 },
//!     observer: Observer::OFF,
//! };
//! let controller = load::Controller::new(params).unwrap();
//! let circle = Circle::new(Vector3::new(0.0, 0.0, 2.0), 1.0, 0.5);
//! let x0 = load::State {
//!     p_l: Vector3::new(0.5, -0.5, 1.5),
//!     v_l: Vector3::zeros(),
//!     r_l: Vector3::z(),
//!     omega_l: Vector3::zeros(),
//! };
//! let opts = SimOptions { t_end: 1.0, dt: 1e-3, record_every: 10, ..SimOptions::default() };
//! let run = simulate(&NominalLoad { g: 9.81 }, &controller, &circle, x0, &opts).unwrap();
//! assert_eq!(run.samples.len(), 101);
//! assert!(run.samples[100].lyapunov < run.samples[0].lyapunov);
//! ```

pub mod disturbance;
pub mod driver;
pub mod estimation;
pub mod experiment;
pub mod nominal;
pub mod ode;
pub mod plant;
pub mod quadrotor;
pub mod rope;
pub mod rotorcraft;
pub mod so3;
pub mod sweep;
pub mod team;
pub mod trajectory;
pub mod waypoints;

// `disturbance::Gust` stays in its module: `sweep::Gust` is the sweep's gust profile.
pub use disturbance::{BodyWind, Drag, ExternalForces, Wind};
pub use driver::{
    load_quadrotor_state, simulate, simulate_observed, simulate_partial, simulate_partial_observed,
    ControlMode, InterfaceCommand, Law, LoadPlant, Method, Perturbed, PerturbedCommand,
    QuadrotorLaw, Run, Sample, SimError, SimOptions, SlackInterval, Summary,
};
pub use nominal::{LoadInput, NominalLoad, Quad2dInput, Quad2dPlant, Quad3dInput, Quad3dPlant};
pub use ode::{Adaptive, OdeState, Tangent};
pub use plant::{Drift, Event, EventKind, Plant};
pub use quadrotor::{AttitudeLoop, Quadrotor, QuadrotorState, RateQuad, RateQuadState};
pub use rope::{Bodies, RopeModel, RopePlant, RopeState};
pub use rotorcraft::{Allocation, RotorQuad, RotorQuadInput, RotorQuadState, Rotors};
pub use team::{ForceTeam, Team, TeamState, TeamView, TeamWind, VehicleParams};
pub use trajectory::{
    Blend, Circle, FigureEight, Jet, Offset, Sequence, Setpoint, Smoothstep, Sum, TimeShift,
    Trajectory,
};
pub use waypoints::{TimeAllocation, WaypointError, WaypointOptions, Waypoints};
