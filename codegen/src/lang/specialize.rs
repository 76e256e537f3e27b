//! `#[specialize(name, slot = value, …)]` on a system: every command group gets a twin that
//! takes the named parameters and states as those constants (`eval_command_name`, returning
//! the group's own struct). The generator substitutes the constants into the outputs' graphs,
//! and the graph's folding (x·0, x+0, 0/x, …) removes what they cancel: a law whose observers
//! are off (ξ = 0, K = 0) costs what the chain without observers costs, and a caller swaps one
//! function for the other without converting anything.

use super::items::spanned_loc;
use super::{Instance, Value};
use crate::diff::substitute;
use crate::error::{GenError, Loc, SourceFile};
use crate::graph::{Graph, Id, Node};
use rustc_hash::FxHashMap as HashMap;
use std::convert::Infallible;

/// One `#[specialize(…)]` of a system.
#[derive(Clone, Debug)]
pub struct Specialization {
    /// The suffix of its functions (`unobserved`: `eval_command_unobserved`).
    pub name: String,
    /// Each slot (a parameter or a state) and the constant it is taken as.
    pub values: Vec<(String, f64, Loc)>,
    pub loc: Loc,
    /// `#[specialize(name(rates, …), …)]`: only these command groups get the twin (empty:
    /// every group).
    pub groups: Vec<String>,
}

impl Specialization {
    /// Whether the command group named `group` (`None`: the default group) gets this twin.
    pub fn applies_to(&self, group: Option<&str>) -> bool {
        self.groups.is_empty() || group.is_some_and(|g| self.groups.iter().any(|x| x == g))
    }
}

impl Specialization {
    /// `k_d = 0, xi_d = 0`: for doc comments.
    pub fn describe(&self) -> String {
        self.values
            .iter()
            .map(|(n, v, _)| format!("{n} = {v}"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// The `#[specialize(…)]` attributes among `attrs`, in order.
pub(crate) fn parse_all(
    files: &[SourceFile],
    file: usize,
    attrs: &[syn::Attribute],
) -> Result<Vec<Specialization>, (Loc, String)> {
    let mut out: Vec<Specialization> = Vec::new();
    for attr in attrs.iter().filter(|a| a.path().is_ident("specialize")) {
        let loc = spanned_loc(files, file, attr);
        let mut name: Option<String> = None;
        let mut groups: Vec<String> = Vec::new();
        let mut values = Vec::new();
        let parsed = attr.parse_nested_meta(|meta| {
            let id = meta
                .path
                .get_ident()
                .ok_or_else(|| meta.error("expected a name"))?
                .to_string();
            if name.is_none() {
                if meta.input.peek(syn::Token![=]) {
                    return Err(meta.error("the first item names the specialization"));
                }
                name = Some(id);
                if meta.input.peek(syn::token::Paren) {
                    meta.parse_nested_meta(|g| {
                        let id = g
                            .path
                            .get_ident()
                            .ok_or_else(|| g.error("expected a group name"))?;
                        groups.push(id.to_string());
                        Ok(())
                    })?;
                }
                return Ok(());
            }
            let expr: syn::Expr = meta.value()?.parse()?;
            let value = constant(&expr).ok_or_else(|| {
                syn::Error::new_spanned(&expr, "expected a number, such as `0` or `-1.5`")
            })?;
            values.push((id, value, spanned_loc(files, file, &meta.path)));
            Ok(())
        });
        if let Err(e) = parsed {
            let at = super::items::loc_of(files, file, e.span());
            return Err((at, format!("malformed #[specialize(…)]: {e}")));
        }
        let Some(name) = name else {
            return Err((
                loc,
                "empty #[specialize()]: expected `#[specialize(name, slot = value, …)]`".into(),
            ));
        };
        if values.is_empty() {
            return Err((
                loc,
                format!("#[specialize({name})] takes no slot: name one, as `k = 0`"),
            ));
        }
        if out.iter().any(|s| s.name == name) {
            return Err((loc, format!("`{name}` is specialized twice")));
        }
        out.push(Specialization {
            name,
            values,
            loc,
            groups,
        });
    }
    Ok(out)
}

/// A literal number, possibly negated.
fn constant(e: &syn::Expr) -> Option<f64> {
    match e {
        syn::Expr::Lit(syn::ExprLit { lit, .. }) => match lit {
            syn::Lit::Int(i) => i.base10_parse::<f64>().ok(),
            syn::Lit::Float(f) => f.base10_parse::<f64>().ok(),
            _ => None,
        },
        syn::Expr::Unary(syn::ExprUnary {
            op: syn::UnOp::Neg(_),
            expr,
            ..
        }) => constant(expr).map(|v| -v),
        _ => None,
    }
}

/// The outputs of the instance's command groups under each specialization, into
/// `Output::specialized` (one value per specialization, in order; outputs outside every
/// command group get none). Returns, per specialization, which of its slots the instance has.
pub(crate) fn apply(
    inst: &mut Instance,
    specs: &[Specialization],
) -> Result<Vec<Vec<bool>>, (Loc, String)> {
    let mut found = Vec::new();
    for spec in specs {
        let mut leaves: HashMap<Node, Id> = HashMap::default();
        let mut seen = Vec::new();
        for (slot, value, loc) in &spec.values {
            let hit = inst
                .params
                .iter()
                .chain(&inst.states)
                .find(|s| s.name == *slot);
            seen.push(hit.is_some());
            let Some(hit) = hit else { continue };
            if hit.c().len() > 1 && *value != 0.0 {
                return Err((
                    *loc,
                    format!(
                        "`{slot}` is a {}: it can only be specialized to 0",
                        hit.shape.name()
                    ),
                ));
            }
            let c = inst.graph.constant(*value);
            for &id in hit.c() {
                leaves.insert(inst.graph.node(id), c);
            }
        }
        found.push(seen);
        let mut memo = HashMap::default();
        let graph: &mut Graph = &mut inst.graph;
        for o in inst.outputs.iter_mut().filter(|o| !o.commands.is_empty()) {
            // A constant replaces a leaf, and nothing else can fail.
            let mut leaf = |_: &mut Graph, n: Node| -> Result<Option<Id>, Infallible> {
                Ok(leaves.get(&n).copied())
            };
            let Ok(c) = o
                .value
                .c
                .iter()
                .map(|&id| substitute(graph, id, &mut memo, &mut leaf))
                .collect::<Result<Vec<Id>, Infallible>>();
            o.specialized.push(Value::new(o.value.shape, c));
        }
    }
    Ok(found)
}

/// An error of [`parse_all`] or [`apply`] as the generator reports it.
pub(crate) fn error(files: &[SourceFile], (loc, message): (Loc, String)) -> GenError {
    crate::error::Reporter { files }.error(loc, message, "in this #[specialize(…)]", None)
}
