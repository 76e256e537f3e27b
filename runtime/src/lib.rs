//! slung-runtime: typed controllers over nalgebra that call the generated chains of
//! `slung-generated`, validate their inputs and parameters, and never return a NaN command.
//! `hand` holds an independent hand-written implementation of the thesis's formulas.

pub mod bench;
pub mod controller;
pub mod dual;
pub mod error;
pub mod hand;
pub mod load;
pub mod quad2d;
pub mod quad3d;
pub mod sim;
pub mod validate;

pub use controller::Validate;
pub use error::{ControlError, ParamError};
pub use hand::{PositionLaw, Shaping};
pub use validate::Tolerances;
