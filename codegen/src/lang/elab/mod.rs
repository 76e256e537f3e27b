//! Elaboration: syn expressions → graph nodes, with shapes checked and functions inlined.
//!
//! One [`Elab`] elaborates one system instance (one binding of its aliases). Its state is
//! private to this module; the system layer declares slots and reads the result through the
//! methods of `slots.rs`. The sections:
//!
//! - `scope.rs`: what names stand for; `expr.rs`: expressions, shapes, blocks and `let`;
//! - `cond.rs`: `if` chains and conditions; `builtins.rs`: the table of built-in functions;
//! - `inline.rs`: calls of user functions; `deriv.rs`: `dt`, `grad` and the resolution of `dt`;
//! - `slots.rs`: parameters, states and references, and the finished instance.

mod builtins;
mod cond;
mod deriv;
mod expr;
mod family;
mod inline;
mod scope;
mod slots;

pub(crate) use deriv::flow_name;
pub(crate) use scope::{Bound, Kind, Scope};
pub(crate) use slots::Elaborated;
pub use slots::Slot;

use super::items::{spanned_loc, Program};
use super::Value;
use crate::error::{GenError, Loc};
use crate::graph::{Graph, Id};
use rustc_hash::FxHashMap as HashMap;
use std::collections::{BTreeMap, BTreeSet};
use syn::spanned::Spanned;

pub(crate) type R<T> = Result<T, GenError>;

/// Limits that keep hostile derivations from exhausting time or memory.
pub const MAX_NODES: usize = 4_000_000;
pub const MAX_INLINE_DEPTH: usize = 64;
/// Deepest expression tree elaborated (a long chain `a + b + … ` nests to the left).
pub const MAX_EXPR_DEPTH: usize = 50_000;

/// The name of a `let`, its declared shape (with where it is written) and where the name is.
pub(crate) type LetTarget = (String, Option<(super::Shape, Loc)>, Loc);

/// A place for an error message: a location, or a syntax node whose location is only
/// computed when an error is reported (spans of large expressions cost time to join).
pub(crate) trait At {
    fn resolve(self, e: &Elab<'_>) -> Loc;
}

impl At for Loc {
    fn resolve(self, _: &Elab<'_>) -> Loc {
        self
    }
}

impl<T: Spanned> At for (&Ctx, &T) {
    fn resolve(self, e: &Elab<'_>) -> Loc {
        e.loc(self.0, self.1)
    }
}

/// Where an expression is being elaborated.
#[derive(Clone)]
pub(crate) struct Ctx {
    pub module: String,
    pub file: usize,
    pub in_system: bool,
}

/// What an input leaf of the graph is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputKind {
    /// Parameter slot and component (0 but in an array parameter `[f64; N]`).
    Param(usize, usize),
    State(usize, usize),
    Reference {
        index: usize,
        order: usize,
        comp: usize,
    },
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum DtStatus {
    Pending,
    InProgress,
    Done(Id),
}

/// A `dt(arg)` waiting for the dynamics; `level` is its nesting depth (dt of dt is 2);
/// `flow` names the flow of a `dt_in(flow, arg)` (`None`: the system's own dynamics).
struct DeferredInfo {
    arg: Id,
    loc: Loc,
    status: DtStatus,
    level: usize,
    flow: Option<String>,
}

/// A named flow of `dynamics_in(name, x, ẋ)`: the rates it gives some states; the others move
/// as the system's own dynamics say. Its time derivatives have a memo of their own.
struct Flow {
    name: String,
    dynamics: BTreeMap<usize, (Vec<Id>, Loc)>,
    memo: HashMap<Id, Id>,
}

/// A user function as the graph knows it: its key (module, name) and its built body.
type FnKey = (String, String);

/// The elaborator of one system instance (one binding of its aliases).
pub(crate) struct Elab<'p> {
    prog: &'p Program,
    g: Graph,
    aliases: BTreeMap<String, String>,
    used_aliases: BTreeSet<String>,
    used_files: BTreeSet<usize>,
    inputs: Vec<InputKind>,
    params: Vec<Slot>,
    /// Where each parameter is declared (for the error on two of one name).
    param_locs: Vec<Loc>,
    param_index: BTreeMap<FnKey, usize>,
    states: Vec<Slot>,
    dynamics: Vec<Option<(Vec<Id>, Loc)>>,
    /// The named flows of `dynamics_in`, in order of first declaration.
    flows: Vec<Flow>,
    /// `order` of a reference here: the highest derivative the trajectory supplies.
    refs: Vec<Slot>,
    deferred: Vec<DeferredInfo>,
    /// Each function's body, built once over placeholders (the placeholders and the value).
    fn_cache: HashMap<FnKey, (Vec<Id>, Value)>,
    /// Functions by the number that [`crate::graph::Piece::func`] gives them.
    funcs: Vec<FnKey>,
    call_stack: Vec<FnKey>,
    next_sym: u32,
    depth: usize,
    /// One memo for every time derivative of the instance along its own dynamics.
    dt_memo: HashMap<Id, Id>,
    /// One memo for every substitution of resolved `dt`s.
    subst_memo: HashMap<Id, Id>,
    /// The family size N of a `#[system(n(…))]` member: `[T; N]` slots, `each`, `sum`.
    family: Option<usize>,
}

impl<'p> Elab<'p> {
    /// An elaborator for the system in file `file` with its aliases bound to `aliases`.
    pub fn new(prog: &'p Program, aliases: BTreeMap<String, String>, file: usize) -> Self {
        Elab {
            prog,
            g: Graph::new(),
            aliases,
            used_aliases: BTreeSet::new(),
            used_files: BTreeSet::from([file]),
            inputs: Vec::new(),
            params: Vec::new(),
            param_locs: Vec::new(),
            param_index: BTreeMap::new(),
            states: Vec::new(),
            dynamics: Vec::new(),
            flows: Vec::new(),
            refs: Vec::new(),
            deferred: Vec::new(),
            fn_cache: HashMap::default(),
            funcs: Vec::new(),
            call_stack: Vec::new(),
            next_sym: 0,
            depth: 0,
            dt_memo: HashMap::default(),
            subst_memo: HashMap::default(),
            family: None,
        }
    }

    /// Elaborates a member of a family (`#[system(n(…))]`) of size `n`.
    pub fn with_family(mut self, n: Option<usize>) -> Self {
        self.family = n;
        self
    }

    pub fn prog(&self) -> &'p Program {
        self.prog
    }

    pub fn graph(&self) -> &Graph {
        &self.g
    }

    pub fn graph_mut(&mut self) -> &mut Graph {
        &mut self.g
    }

    /// The function number `func` of a [`crate::graph::Piece`]: its key and the placeholders
    /// its body was built over.
    pub fn function(&self, func: u32) -> Option<(&FnKey, &[Id])> {
        let key = self.funcs.get(func as usize)?;
        let (syms, _) = self.fn_cache.get(key)?;
        Some((key, syms))
    }

    pub fn loc(&self, cx: &Ctx, t: &impl Spanned) -> Loc {
        spanned_loc(&self.prog.files, cx.file, t)
    }

    pub fn err(&self, at: impl At, msg: impl Into<String>, label: impl Into<String>) -> GenError {
        let loc = at.resolve(self);
        self.prog.reporter().error(loc, msg, label, None)
    }

    pub fn err_help(
        &self,
        at: impl At,
        msg: impl Into<String>,
        label: impl Into<String>,
        help: impl Into<String>,
    ) -> GenError {
        let loc = at.resolve(self);
        self.prog
            .reporter()
            .error(loc, msg, label, Some(help.into()))
    }

    fn check_size(&self, loc: impl At) -> R<()> {
        if self.g.len() > MAX_NODES {
            return Err(self.err_help(
                loc,
                format!("the expression graph exceeds {MAX_NODES} nodes"),
                "while elaborating this",
                "the derivation is too large to generate; split it or reduce nesting",
            ));
        }
        Ok(())
    }

    fn new_input(&mut self, kind: InputKind) -> Id {
        let slot = self.inputs.len() as u32;
        self.inputs.push(kind);
        self.g.input(slot)
    }

    /// Maps a module name or alias (`law`, `shaping`) to a module.
    fn resolve_module(&mut self, name: &str, cx: &Ctx, loc: Loc) -> R<String> {
        if name == "super" || name == "crate" {
            return Ok(String::new());
        }
        if name == "self" {
            return Ok(cx.module.clone());
        }
        if let Some(m) = self.aliases.get(name) {
            self.used_aliases.insert(name.to_string());
            return Ok(m.clone());
        }
        if self.prog.modules.contains_key(name) {
            return Ok(name.to_string());
        }
        Err(self.err_help(
            loc,
            format!("unknown module or alias `{name}`"),
            "not a module",
            "an alias (such as `law` or `shaping`) is bound by the system's #[system(alias(…))] attribute",
        ))
    }

    /// `name` or `module::name`, the module resolved.
    fn path_parts(&mut self, path: &syn::Path, cx: &Ctx) -> R<(Option<String>, String)> {
        let loc = self.loc(cx, path);
        let segs: Vec<String> = path.segments.iter().map(|s| s.ident.to_string()).collect();
        if path.segments.iter().any(|s| !s.arguments.is_none()) {
            return Err(self.err(
                loc,
                "generic arguments are not part of the language",
                "remove `::<…>`",
            ));
        }
        match segs.as_slice() {
            [name] => Ok((None, name.clone())),
            [m, name] => Ok((Some(self.resolve_module(m, cx, loc)?), name.clone())),
            _ => Err(self.err(
                loc,
                "paths have at most two segments (`module::name`)",
                "path too long",
            )),
        }
    }

    /// The modules an unqualified name is looked up in: the current one, then the top level.
    fn candidate_modules(module: &Option<String>, cx: &Ctx) -> Vec<String> {
        match module {
            Some(m) => vec![m.clone()],
            None if cx.module.is_empty() => vec![String::new()],
            None => vec![cx.module.clone(), String::new()],
        }
    }
}

/// An integer literal, possibly negated.
pub(crate) fn int_literal(e: &syn::Expr) -> Option<i64> {
    match e {
        syn::Expr::Lit(syn::ExprLit {
            lit: syn::Lit::Int(i),
            ..
        }) => i.base10_parse().ok(),
        syn::Expr::Unary(syn::ExprUnary {
            op: syn::UnOp::Neg(_),
            expr,
            ..
        }) => int_literal(expr).map(|v| -v),
        syn::Expr::Paren(p) => int_literal(&p.expr),
        _ => None,
    }
}
