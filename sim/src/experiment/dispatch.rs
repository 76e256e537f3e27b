//! The one table of which controller flies on which plant: from a [`Plan`] and a run, the
//! controller, the plant and the initial state, handed to a [`Visit`] (the main run records
//! them, the consistency check integrates them). A new system or plant is a row here and its
//! [`RecordedPlant`]/[`RecordedCommand`] implementations, nothing else.

use super::channels::{RecordedCommand, RecordedPlant};
use super::config::{EstimatorKind, PlantKind, SystemKind};
use super::plan::{Plan, RunSpec};
use super::ExperimentError;
use crate::driver::Law;
use crate::{NominalLoad, Quad2dPlant, Quad3dPlant, Quadrotor, QuadrotorState, RateQuad};
use crate::{RateQuadState, RopePlant, RopeState};
use nalgebra::Vector3;
use slung_runtime::load_quadrotor::Interface;
use slung_runtime::{load, quad2d, quad3d};

/// What is done with a plant, a law on it and the initial state.
pub trait Visit: Sized {
    type Output;
    fn visit<P, L>(self, plant: &P, law: &L, x0: P::State) -> Self::Output
    where
        P: RecordedPlant,
        L: Law<P>,
        L::Command: RecordedCommand;

    /// load_team's row: the team's controllers and plants of every N. A visitor that never
    /// meets a team (the consistency check: the team controllers compute no V) refuses it
    /// here, so the team's six plant × N pairs are not compiled into it.
    #[cfg(feature = "team")]
    fn team(self, plan: &Plan, spec: &RunSpec) -> Result<Self::Output, ExperimentError> {
        super::team::dispatch(plan, spec, self)
    }
}

/// A controller's or plant's refusal, under the description's key for the parameter where it
/// has one (the runtime names its parameters as the thesis does: `rope_length` is `physical.L`).
pub(crate) fn param(e: slung_runtime::ParamError) -> ExperimentError {
    let key = match e.name() {
        "g" | "m" | "m_l" => Some(format!("physical.{}", e.name())),
        "L" | "rope_length" => Some("physical.L".to_string()),
        "shaping" | "law" | "k" | "k1" | "k2" | "k_r" | "w_r" | "k_w" | "w_w" | "w"
        | "yaw_rate" | "k_b" | "w_b" | "k_yaw" | "yaw" | "k_omega" | "w_omega" | "k_d"
        | "d_max" | "k_a" | "a_max" => Some(format!("controller.{}", e.name())),
        "inertia" | "k_att" | "k_rate" | "max_thrust" => Some(format!("attitude.{}", e.name())),
        "arm" | "yaw_moment" | "max_force" | "lag" | "rate_time_constant" => {
            Some(format!("rotors.{}", e.name()))
        }
        "wind" | "drag" => Some("disturbance".to_string()),
        _ => None,
    };
    match key {
        Some(key) => ExperimentError::invalid(key, e.to_string()),
        None => ExperimentError::Controller(e.to_string()),
    }
}

/// Builds the parts of a run and nothing more, so that what a controller or a plant refuses
/// comes out of [`Plan::resolve`], before anything runs.
pub struct Probe;

impl Visit for Probe {
    type Output = ();
    fn visit<P, L>(self, _: &P, _: &L, _: P::State)
    where
        P: RecordedPlant,
        L: Law<P>,
        L::Command: RecordedCommand,
    {
    }
}

/// Builds the controller, plant and initial state of `spec` and visits them.
pub fn dispatch<V: Visit>(plan: &Plan, spec: &RunSpec, v: V) -> Result<V::Output, ExperimentError> {
    let cfg = &plan.cfg;
    let g = cfg.physical.g;
    Ok(match (cfg.system, plan.plant) {
        (SystemKind::Load, plant) => {
            let ctrl = load::Controller::new(plan.load_params())
                .map_err(param)?
                .with_tolerances(plan.tolerances());
            let model = plan.plant_model();
            let s0 = plan.load_state(spec.position);
            match plant {
                PlantKind::Nominal => v.visit(&NominalLoad { g }, &ctrl, s0),
                PlantKind::Rope => {
                    let p = RopePlant::new(model)
                        .and_then(|p| p.with_wind(plan.wind()))
                        .and_then(|p| p.with_drag(plan.drag()))
                        .map_err(param)?;
                    v.visit(&p, &ctrl, RopeState::from_load(&model, &s0))
                }
                PlantKind::Quadrotor => {
                    let p = Quadrotor::new(model, plan.attitude())
                        .and_then(|p| p.with_wind(plan.wind()))
                        .and_then(|p| p.with_drag(plan.drag()))
                        .map_err(param)?;
                    let x0 = QuadrotorState::from_load(&model, &s0, cfg.initial.yaw);
                    v.visit(&p, &ctrl, x0)
                }
                PlantKind::Rotors => {
                    let p = plan.rotor_quad(plan.rotors(), true)?;
                    v.visit(&p, &ctrl, plan.rotor_state(spec.position))
                }
            }
        }
        (SystemKind::LoadQuadrotor, _) => {
            let law = plan.quadrotor_law(plan.interface.unwrap_or(Interface::Rates))?;
            let p = plan.rotor_quad(plan.rotors(), true)?;
            let x0 = plan.rotor_state(spec.position);
            match cfg.estimator.kind {
                EstimatorKind::Truth => v.visit(&p, &law, x0),
                EstimatorKind::Ekf => {
                    let estimated = plan.estimated_law(law, &p, &x0, spec)?;
                    v.visit(&p, &estimated, x0)
                }
            }
        }
        (SystemKind::Quad3d, plant) => {
            let c = &cfg.controller;
            let ctrl = quad3d::Controller::new(quad3d::Params {
                g,
                k_r: c.k_r,
                w: c.w,
                yaw_rate: c.yaw_rate,
                law: plan.law,
            })
            .map_err(param)?
            .with_tolerances(plan.tolerances());
            let x0 = plan.quad3d_state(spec.position);
            if plant == PlantKind::Quadrotor {
                let p = RateQuad::new(g, plan.attitude()).map_err(param)?;
                let x0 = RateQuadState {
                    p: x0.p,
                    v: x0.v,
                    rot: x0.rot,
                    omega: Vector3::zeros(),
                };
                v.visit(&p, &ctrl, x0)
            } else {
                v.visit(&Quad3dPlant { g }, &ctrl, x0)
            }
        }
        #[cfg(feature = "team")]
        (SystemKind::LoadTeam, _) => return v.team(plan, spec),
        #[cfg(not(feature = "team"))]
        (SystemKind::LoadTeam, _) => {
            return Err(ExperimentError::invalid(
                "system",
                "system `load_team` needs slung-sim built with its `team` feature",
            ))
        }
        (SystemKind::Quad2d, _) => {
            let c = &cfg.controller;
            let ctrl = quad2d::Controller::new(quad2d::Params {
                g,
                k_r: c.k_r,
                w: c.w,
                law: plan.law,
            })
            .map_err(param)?
            .with_tolerances(plan.tolerances());
            v.visit(&Quad2dPlant { g }, &ctrl, plan.quad2d_state(spec.position))
        }
    })
}
