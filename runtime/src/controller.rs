//! What every controller holds: its validated parameters and the tolerances of its input
//! checks. Each system's module (`load`, `quad3d`, `quad2d`) adds `evaluate` and `control`.

use crate::error::ParamError;
use crate::validate::Tolerances;

/// Parameters that can be checked before a controller is built.
pub trait Validate {
    /// The generated instance (law × shaping set) that the parameters select.
    type Instance: Copy + core::fmt::Debug;
    /// The instance, or the first parameter that cannot give a working controller.
    fn validate(&self) -> Result<Self::Instance, ParamError>;
}

/// A controller over parameters `P` (`load::Controller` is `Controller<load::Params>`).
#[derive(Clone, Copy, Debug)]
pub struct Controller<P: Validate> {
    pub(crate) params: P,
    pub(crate) instance: P::Instance,
    pub(crate) tolerances: Tolerances,
}

impl<P: Validate> Controller<P> {
    /// A controller, or the first parameter that cannot give one (named in the error).
    pub fn new(params: P) -> Result<Self, ParamError> {
        let instance = params.validate()?;
        Ok(Controller {
            params,
            instance,
            tolerances: Tolerances::default(),
        })
    }

    /// The generated instance that evaluates the chain.
    pub fn instance(&self) -> P::Instance {
        self.instance
    }

    pub fn with_tolerances(mut self, tolerances: Tolerances) -> Self {
        self.tolerances = tolerances;
        self
    }

    pub fn params(&self) -> &P {
        &self.params
    }

    pub fn tolerances(&self) -> &Tolerances {
        &self.tolerances
    }
}
