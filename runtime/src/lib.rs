//! slung-runtime: typed controllers over nalgebra that call the generated chains of
//! `slung-generated`, validate their inputs and parameters, and never return a NaN command.
//! The simulator is `slung-sim`; the independent references are `slung-reference`.
//!
//! ```
//! use nalgebra::Vector3;
//! use slung_runtime::{load, Observer, PositionLaw, Shaping};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let ctrl = load::Controller::new(load::Params {
//!     g: 9.81, m: 1.0, m_l: 0.3, rope_length: 1.2,
//!     k_r: 2.0, w_r: 1.5, k_w: 3.0, w_w: 0.8,
//!     law: PositionLaw::Bounded { k: 1.0, shaping: Shaping::C3 },
//!     observer: Observer::OFF,
//! })?;
//! let state = load::State {
//!     p_l: Vector3::new(0.1, -0.2, 0.3), v_l: Vector3::zeros(),
//!     r_l: Vector3::z(), omega_l: Vector3::zeros(),
//! };
//! let cmd = ctrl.control(&state, &load::Reference::setpoint(Vector3::zeros()))?;
//! assert!(cmd.tension > 0.0 && !cmd.slack);
//! assert!(cmd.tau.iter().all(|x| x.is_finite()));
//! # Ok(())
//! # }
//! ```
//!
//! Without the default `std` feature the crate is `#![no_std]` and allocates nothing: every
//! controller is there, the errors implement `core::error::Error`, and the few `f64` functions
//! that core lacks are nalgebra's `ComplexField` on libm (docs/flight.md).

#![cfg_attr(not(feature = "std"), no_std)]

pub mod adaptive;
pub mod controller;
pub mod error;
pub mod estimator;
pub mod law;
pub mod load;
pub mod load_quadrotor;
#[cfg(feature = "team")]
pub mod load_team;
pub mod observer;
pub mod quad2d;
pub mod quad3d;
pub mod sizing;
pub mod switches;
pub mod validate;

pub use adaptive::AdaptiveController;
pub use controller::Validate;
pub use error::{ControlError, EstimatorError, ParamError};
pub use law::{Law, PositionLaw, Shaping};
pub use observer::{Estimate, Estimates, Observer};
pub use switches::Switches;
pub use validate::Tolerances;
