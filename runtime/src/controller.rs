//! What every controller holds: its validated parameters and the tolerances of its input
//! checks. Each system's module (`load`, `quad3d`, `quad2d`) adds `evaluate` and `control`.

use crate::error::ParamError;
use crate::validate::Tolerances;

/// The desired position and its first `N − 1` time derivatives, in `D` dimensions: what a
/// chain reads of the trajectory (each system fixes `N` to the derivatives it needs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference<const D: usize, const N: usize> {
    pub jet: [nalgebra::SVector<f64, D>; N],
}

impl<const D: usize, const N: usize> Reference<D, N> {
    /// Hold a fixed position.
    pub fn setpoint(p: nalgebra::SVector<f64, D>) -> Self {
        let mut jet = [nalgebra::SVector::zeros(); N];
        jet[0] = p;
        Reference { jet }
    }
}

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

/// `evaluate` and `switches` of a system's controller, through the generated registry's
/// dispatch on the instance; expanded in each system's module, where `gen` is the generated
/// system and `generated_inputs`, `any_params` convert the typed inputs.
macro_rules! generated_chain {
    // The load chains, whose generated state holds the observers' ξ: `generated_inputs` takes
    // the observer and its states z as well.
    (observed) => {
        /// The generated chain at the observers' states z, unchecked: every output but the
        /// V̇ identities.
        pub fn evaluate(
            &self,
            s: &State,
            z: &crate::Estimates,
            reference: &Reference,
        ) -> gen::Outputs<f64> {
            let (state, jet) = generated_inputs(&self.params.observer, s, z, reference);
            gen::eval(self.instance, &any_params(&self.params), &state, &jet)
        }

        /// Every output of the generated chain at the observers' states z, the V̇ identities
        /// among them (the generated verification part), unchecked.
        #[cfg(feature = "verification")]
        pub fn evaluate_verification(
            &self,
            s: &State,
            z: &crate::Estimates,
            reference: &Reference,
        ) -> gen::verification::Outputs<f64> {
            let (state, jet) = generated_inputs(&self.params.observer, s, z, reference);
            gen::verification::eval(self.instance, &any_params(&self.params), &state, &jet)
        }

        /// The chain's outputs at the observers' states z, and with the `verification`
        /// feature every output (computed once, by the verification part).
        fn outputs(
            &self,
            s: &State,
            z: &crate::Estimates,
            reference: &Reference,
        ) -> (gen::Outputs<f64>, Verified) {
            #[cfg(feature = "verification")]
            {
                let full = self.evaluate_verification(s, z, reference);
                (gen::Outputs::from(&full), full)
            }
            #[cfg(not(feature = "verification"))]
            {
                (self.evaluate(s, z, reference), ())
            }
        }

        /// The switching functions of the generated chain at this state
        /// ([`crate::Switches`]): those of σ, ρ, Ω at e_p, e_v, which the estimates do not
        /// move.
        pub fn switches(&self, s: &State, reference: &Reference) -> crate::Switches {
            let z = crate::Estimates::ZERO;
            let (state, jet) = generated_inputs(&self.params.observer, s, &z, reference);
            let mut out = [0.0; gen::MAX_SWITCHES];
            let p = any_params(&self.params);
            let n = gen::eval_switches(self.instance, &p, &state, &jet, &mut out);
            crate::Switches::from_generated(&out, n)
        }
    };
    () => {
        /// The generated chain, unchecked: every output but the V̇ identities.
        pub fn evaluate(&self, s: &State, reference: &Reference) -> gen::Outputs<f64> {
            let (state, jet) = generated_inputs(s, reference);
            gen::eval(self.instance, &any_params(&self.params), &state, &jet)
        }

        /// Every output of the generated chain, the V̇ identities among them (the generated
        /// verification part), unchecked.
        #[cfg(feature = "verification")]
        pub fn evaluate_verification(
            &self,
            s: &State,
            reference: &Reference,
        ) -> gen::verification::Outputs<f64> {
            let (state, jet) = generated_inputs(s, reference);
            gen::verification::eval(self.instance, &any_params(&self.params), &state, &jet)
        }

        /// The chain's outputs, and with the `verification` feature every output (computed
        /// once, by the verification part).
        fn outputs(&self, s: &State, reference: &Reference) -> (gen::Outputs<f64>, Verified) {
            #[cfg(feature = "verification")]
            {
                let full = self.evaluate_verification(s, reference);
                (gen::Outputs::from(&full), full)
            }
            #[cfg(not(feature = "verification"))]
            {
                (self.evaluate(s, reference), ())
            }
        }

        /// The switching functions of the generated chain at this state
        /// ([`crate::Switches`]).
        pub fn switches(&self, s: &State, reference: &Reference) -> crate::Switches {
            let (state, jet) = generated_inputs(s, reference);
            let mut out = [0.0; gen::MAX_SWITCHES];
            let p = any_params(&self.params);
            let n = gen::eval_switches(self.instance, &p, &state, &jet, &mut out);
            crate::Switches::from_generated(&out, n)
        }
    };
}
pub(crate) use generated_chain;

/// `Verified`, what [`generated_chain`]'s `outputs` returns beside the chain's outputs: every
/// output with the `verification` feature (the V̇ identities among them), else nothing.
macro_rules! verified {
    () => {
        #[cfg(feature = "verification")]
        type Verified = gen::verification::Outputs<f64>;
        #[cfg(not(feature = "verification"))]
        type Verified = ();
    };
}
pub(crate) use verified;
