//! The derivation language: Rust syntax (parsed by syn) for scalar, vector and matrix
//! expressions, inlined functions, piecewise `if` chains, `grad` and `dt`, and `#[system]`
//! blocks that declare parameters, states with their dynamics, a reference jet and outputs.
//! See `derivations/README.md` for the user's view.

mod elab;
mod items;
pub mod smooth;
mod specialize;
mod system;

pub use elab::{InputKind, Slot};
pub use items::{FnDef, ParamDecl, Program, SystemDef, F32};
pub use specialize::Specialization;
pub use system::{
    instantiate_all, instantiate_system, CommandGroup, GroupKind, Instance, InstanceStats, Output,
    ParamSlot, RefSlot, StateSlot,
};

use crate::error::{GenError, Loc, Reporter};
use crate::graph::Id;

/// The shape of a value: scalar, 2- or 3-vector, or 3×3 matrix (row-major), or an array of
/// one of them over a system's family (`[Vec3; N]`, one per vehicle: `#[system(n(…))]`).
#[derive(Clone, Copy, PartialEq, Eq, Debug, Hash, PartialOrd, Ord)]
pub enum Shape {
    Scalar,
    Vec2,
    Vec3,
    Mat3,
    /// `[elem; n]`, the elements' components one after another; never nested.
    Array(&'static Shape, usize),
}

impl Shape {
    pub fn from_name(name: &str) -> Option<Shape> {
        Some(match name {
            "f64" => Shape::Scalar,
            "Vec2" => Shape::Vec2,
            "Vec3" => Shape::Vec3,
            "Mat3" => Shape::Mat3,
            _ => return None,
        })
    }

    /// `[elem; n]`; `None` for an array of arrays, which the language does not have.
    pub fn array(elem: Shape, n: usize) -> Option<Shape> {
        let e: &'static Shape = match elem {
            Shape::Scalar => &Shape::Scalar,
            Shape::Vec2 => &Shape::Vec2,
            Shape::Vec3 => &Shape::Vec3,
            Shape::Mat3 => &Shape::Mat3,
            Shape::Array(..) => return None,
        };
        Some(Shape::Array(e, n))
    }

    /// The element shape and count of an array.
    pub fn elements(self) -> Option<(Shape, usize)> {
        match self {
            Shape::Array(e, n) => Some((*e, n)),
            _ => None,
        }
    }

    #[allow(clippy::len_without_is_empty)] // a shape is never empty (an array has n ≥ 1)
    pub fn len(self) -> usize {
        match self {
            Shape::Scalar => 1,
            Shape::Vec2 => 2,
            Shape::Vec3 => 3,
            Shape::Mat3 => 9,
            Shape::Array(e, n) => e.len() * n,
        }
    }

    pub fn name(self) -> String {
        match self {
            Shape::Scalar => "f64".into(),
            Shape::Vec2 => "Vec2".into(),
            Shape::Vec3 => "Vec3".into(),
            Shape::Mat3 => "Mat3".into(),
            Shape::Array(e, n) => format!("[{}; {n}]", e.name()),
        }
    }

    pub fn is_vector(self) -> bool {
        matches!(self, Shape::Vec2 | Shape::Vec3)
    }
}

/// A value of the language: graph nodes for each component.
#[derive(Clone, Debug, PartialEq)]
pub struct Value {
    pub shape: Shape,
    pub c: Vec<Id>,
}

impl Value {
    pub fn scalar(id: Id) -> Value {
        Value {
            shape: Shape::Scalar,
            c: vec![id],
        }
    }

    pub fn new(shape: Shape, c: Vec<Id>) -> Value {
        debug_assert_eq!(shape.len(), c.len());
        Value { shape, c }
    }
}

/// Names that become Rust fields (parameters, states, outputs, systems) must be snake_case.
pub(crate) fn check_snake_case(rep: &Reporter<'_>, name: &str, loc: Loc) -> Result<(), GenError> {
    let ok = name
        .chars()
        .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
        && !name.starts_with(|c: char| c.is_ascii_digit());
    if ok {
        return Ok(());
    }
    Err(rep.error(
        loc,
        format!("`{name}` becomes a Rust name in the generated code and must be snake_case"),
        "not snake_case",
        Some(format!("write `{}`", name.to_lowercase())),
    ))
}
