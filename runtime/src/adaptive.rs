//! A load controller with its observers' memory ([`crate::observer`]): called once per
//! control period, it computes the command with the current estimates, then advances the
//! observers' states by one forward-Euler step, z ← z + h ż, with ż at the state just
//! controlled (the rate the driver of `slung-sim` holds over a zero-order-hold period). The
//! projection is in the chain (d̂ = π(z_d + K_d v_l)), so the estimates stay inside their
//! bounds whatever z becomes.
//!
//! ```
//! use nalgebra::Vector3;
//! use slung_runtime::{load, AdaptiveController, Observer, PositionLaw, Shaping};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let ctrl = load::Controller::new(load::Params {
//!     g: 9.81, m: 1.0, m_l: 0.3, rope_length: 1.2,
//!     k_r: 2.0, w_r: 1.5, k_w: 3.0, w_w: 0.8,
//!     law: PositionLaw::Bounded { k: 1.0, shaping: Shaping::C3 },
//!     observer: Observer { k_d: 2.0, d_max: 3.0, k_a: 2.0, a_max: 3.0 },
//! })?;
//! let mut adaptive = AdaptiveController::new(ctrl, 0.01)?;
//! let state = load::State {
//!     p_l: Vector3::new(0.1, -0.2, 0.3), v_l: Vector3::zeros(),
//!     r_l: Vector3::z(), omega_l: Vector3::zeros(),
//! };
//! let cmd = adaptive.step(&state, &load::Reference::setpoint(Vector3::zeros()))?;
//! assert_eq!(cmd.estimate.d_hat, Vector3::zeros()); // z = 0 and v_l = 0 at the first step
//! assert_ne!(adaptive.estimates().z_d, Vector3::zeros()); // advanced by h ż_d
//! # Ok(())
//! # }
//! ```

use crate::error::{ControlError, ParamError};
use crate::load;
use crate::load_quadrotor::{self, FlightCommand, Interface};
use crate::observer::{Estimate, Estimates};

/// A controller `C` with the observers' states, advanced at the control rate 1/`period`.
#[derive(Clone, Copy, Debug)]
pub struct AdaptiveController<C> {
    controller: C,
    period: f64,
    estimates: Estimates,
}

impl<C> AdaptiveController<C> {
    /// Observers starting at z = 0, advanced by `period` (s, finite and > 0) per step.
    pub fn new(controller: C, period: f64) -> Result<Self, ParamError> {
        crate::validate::positive("period", period)?;
        Ok(AdaptiveController {
            controller,
            period,
            estimates: Estimates::ZERO,
        })
    }

    pub fn controller(&self) -> &C {
        &self.controller
    }

    pub fn period(&self) -> f64 {
        self.period
    }

    /// The observers' states z_d, z_a.
    pub fn estimates(&self) -> &Estimates {
        &self.estimates
    }

    /// Set the observers' states (e.g. from the last flight's, or from `slung eval`); checked
    /// at the next step.
    pub fn set_estimates(&mut self, z: Estimates) {
        self.estimates = z;
    }

    /// Back to z = 0.
    pub fn reset(&mut self) {
        self.estimates = Estimates::ZERO;
    }

    /// After a command: the observers one period on. An error leaves them as they were.
    fn advance(&mut self, estimate: &Estimate) {
        self.estimates = self.estimates.advanced(&estimate.rate, self.period);
    }
}

impl AdaptiveController<load::Controller> {
    /// The command at this control step ([`load::Controller::control_with`]), then the
    /// observers one period on; on an error nothing changes.
    pub fn step(
        &mut self,
        s: &load::State,
        reference: &load::Reference,
    ) -> Result<load::Command, ControlError> {
        let c = self
            .controller
            .control_with(s, &self.estimates, reference)?;
        self.advance(&c.estimate);
        Ok(c)
    }
}

impl AdaptiveController<load_quadrotor::Controller> {
    /// The flight command of an interface at this control step
    /// ([`load_quadrotor::Controller::command_with`]), then the observers one period on; on
    /// an error nothing changes.
    pub fn step(
        &mut self,
        interface: Interface,
        s: &load_quadrotor::State,
        reference: &load_quadrotor::Reference,
    ) -> Result<(FlightCommand, Estimate), ControlError> {
        let (c, estimate) =
            self.controller
                .command_with(interface, s, &self.estimates, reference)?;
        self.advance(&estimate);
        Ok((c, estimate))
    }
}
