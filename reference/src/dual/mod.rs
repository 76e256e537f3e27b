//! The chains of Chapter 2 (Proposition 2.2) and Chapter 5 evaluated at run time with
//! automatic differentiation (`num-dual`), the way a user who does not want a generator would
//! write them; `reference/tests/dual_chains.rs` tests them equal to the generated code.
//!
//! Every formula is written once, generic over a scalar `D:` [`Scalar`] (f64 or a dual number
//! over f64), and differentiated by evaluating it at dual numbers:
//!
//! - **Derivatives in the arguments** (σ′, Ω′ inside the bounded law (4.2), ∂V_pv/∂e_v in ω*)
//!   come from [`num_dual::first_derivative`], which evaluates at `Dual<D>`: nested over the
//!   caller's `D`, so the same functions can again be differentiated in time.
//! - **Derivatives in time along the closed loop** (U̇, Ü_l, ṙ*, r̈*_l, ω̇*_l, V̇) come from
//!   evaluating along the curve x(t₀ + ε), with the state and the reference jet seeded as
//!   truncated Taylor series in ε ([`jet`]): `Dual64` to first order, `Dual2_64` to second.
//!   The state's own time derivatives come from the closed-loop dynamics, one order at a time:
//!   the rates at order k (from the outputs of the pass before) give the state's series at
//!   order k + 1 (Taylor mode, as in a Taylor-series ODE integrator).
//!
//! The piecewise shaping functions branch on the real part (`.re()`), so every dual component
//! follows the piece the value lies in.
//!
//! Entry points: [`load_outputs`] (Chapter 5) and [`quad3d_outputs`] (Proposition 2.2), which
//! return the generated `Outputs` structs so that the implementations compare field by field,
//! and [`load_command`], [`quad3d_command`]: state to command only, returning `Command`.

pub mod jet;
pub mod law;
pub mod load;
pub mod quad3d;
pub mod rope_estimator;
pub mod shaping;

use num_dual::DualNum;

pub use load::{load_command, load_outputs};
pub use quad3d::{quad3d_command, quad3d_outputs};

/// A controller's parameters with the law in this implementation's terms: like the
/// hand-written reference, it implements the thesis's shaping sets only, so a set the
/// derivations add is refused here ([`crate::hand::Unsupported`]), once, before any call.
/// The fields of `P` read through (`p.k_r`); `p.law` is the reference's own law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WithLaw<P> {
    pub params: P,
    pub law: crate::hand::PositionLaw,
}

impl<P> core::ops::Deref for WithLaw<P> {
    type Target = P;
    fn deref(&self) -> &P {
        &self.params
    }
}

impl WithLaw<slung_runtime::load::Params> {
    pub fn load(params: slung_runtime::load::Params) -> Result<Self, crate::hand::Unsupported> {
        Ok(WithLaw {
            law: params.law.try_into()?,
            params,
        })
    }
}

impl WithLaw<slung_runtime::quad3d::Params> {
    pub fn quad3d(params: slung_runtime::quad3d::Params) -> Result<Self, crate::hand::Unsupported> {
        Ok(WithLaw {
            law: params.law.try_into()?,
            params,
        })
    }
}

/// The scalars the generic functions take: f64 itself or any `num-dual` number over f64
/// (`Dual64`, `Dual2_64`, `Dual<Dual2_64>`, …), by value.
pub trait Scalar: DualNum<Primitive = f64> + Copy {}

impl<T: DualNum<Primitive = f64> + Copy> Scalar for T {}
