//! The body of one generated function: straight-line `let` bindings in topological order.

use super::counts::{Op, OpCounts};
use super::names::Namer;
use super::syntax::{self, BinOp, Block, Expr, Let, Lit, Pat, Path, UnOp};
use crate::error::GenError;
use crate::graph::{Graph, Id, Node};
use crate::lang::{InputKind, Instance, Shape};
use proc_macro2::{Ident, Span, TokenStream};
use quote::quote;
use std::collections::BTreeSet;

/// The float type a body computes in: every literal and every libm call follows it.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Float {
    F64,
    F32,
}

impl Float {
    pub fn ty(self) -> TokenStream {
        match self {
            Float::F64 => quote!(f64),
            Float::F32 => quote!(f32),
        }
    }

    fn name(self) -> &'static str {
        match self {
            Float::F64 => "f64",
            Float::F32 => "f32",
        }
    }

    fn libm(self, name: &str) -> Path {
        match self {
            Float::F64 => Path("libm", name.to_string()),
            Float::F32 => Path("libm", format!("{name}f")),
        }
    }

    /// An unsuffixed literal, negated when negative; an infinity is its type's constant.
    fn literal(self, v: f64) -> Expr {
        let neg = v < 0.0;
        let a = v.abs();
        let lit = match self {
            Float::F64 if a.is_finite() => Lit::F64(a),
            Float::F32 if (a as f32).is_finite() => Lit::F32(a as f32),
            _ => {
                let inf = if neg { "NEG_INFINITY" } else { "INFINITY" };
                return Expr::Path(Path(self.name(), inf.to_string()));
            }
        };
        if neg {
            Expr::Unary(UnOp::Neg, Box::new(Expr::Lit(lit)))
        } else {
            Expr::Lit(lit)
        }
    }
}

/// How a node is written: the graph's `a + (−b)` becomes `a - b`, `a · (1/b)` becomes `a / b`.
#[derive(Clone, Copy)]
enum Form {
    Add(Id, Id),
    Sub(Id, Id),
    /// `a + c` with a negative constant c, written `a - |c|`.
    SubConst(Id, Id),
    Mul(Id, Id),
    Div(Id, Id),
    Recip(Id),
    Neg(Id),
    /// A libm function of one argument.
    Call(Libm, Id),
    Select(Id, Id, Id),
}

/// The libm functions the emitted code calls.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Libm {
    Sqrt,
    Sin,
    Cos,
}

impl Libm {
    /// The `f64` function's name (the `f32` one adds `f`).
    fn name(self) -> &'static str {
        match self {
            Libm::Sqrt => "sqrt",
            Libm::Sin => "sin",
            Libm::Cos => "cos",
        }
    }
}

impl Form {
    fn operands(self) -> Vec<Id> {
        match self {
            Form::Add(a, b)
            | Form::Sub(a, b)
            | Form::SubConst(a, b)
            | Form::Mul(a, b)
            | Form::Div(a, b) => vec![a, b],
            Form::Recip(a) | Form::Neg(a) | Form::Call(_, a) => vec![a],
            Form::Select(c, a, b) => vec![c, a, b],
        }
    }
}

/// `recip_shared[r]`: the reciprocal `r` has several uses, so it is computed once and each
/// division by its argument becomes a multiplication.
fn form(g: &Graph, id: Id, recip_shared: &[bool]) -> Option<Form> {
    let fused = |r: Id| !recip_shared[r.index()];
    Some(match g.node(id) {
        Node::Add(a, b) => match (g.node(a), g.node(b)) {
            (_, Node::Neg(y)) => Form::Sub(a, y),
            (Node::Neg(x), _) => Form::Sub(b, x),
            _ if negative(g, b) => Form::SubConst(a, b),
            _ if negative(g, a) => Form::SubConst(b, a),
            _ => Form::Add(a, b),
        },
        Node::Mul(a, b) => match (g.node(a), g.node(b)) {
            (_, Node::Recip(y)) if fused(b) => Form::Div(a, y),
            (Node::Recip(x), _) if fused(a) => Form::Div(b, x),
            _ => Form::Mul(a, b),
        },
        Node::Neg(a) => Form::Neg(a),
        Node::Recip(a) => Form::Recip(a),
        Node::Sqrt(a) => Form::Call(Libm::Sqrt, a),
        Node::Sin(a) => Form::Call(Libm::Sin, a),
        Node::Cos(a) => Form::Call(Libm::Cos, a),
        Node::Select(c, a, b) => Form::Select(c, a, b),
        _ => return None,
    })
}

fn negative(g: &Graph, id: Id) -> bool {
    g.as_const(id).is_some_and(|c| c < 0.0)
}

/// Access path of an input leaf.
fn input_expr(inst: &Instance, slot: u32) -> Expr {
    let field = |base: &'static str, slot: &crate::lang::Slot| Expr::Field {
        base,
        field: slot.name.clone(),
    };
    match inst.inputs[slot as usize] {
        InputKind::Param(i, c) => {
            component(field("params", &inst.params[i]), inst.params[i].shape, c)
        }
        InputKind::State(s, c) => {
            component(field("state", &inst.states[s]), inst.states[s].shape, c)
        }
        InputKind::Reference { index, order, comp } => {
            let r = &inst.refs[index];
            let jet = Expr::Index(Box::new(Expr::Name(r.name.clone())), order);
            component(jet, r.shape, comp)
        }
    }
}

/// The components of an output as its field's value: `[a, b, c]`, nested for an array of
/// vectors or matrices (`[[a, b, c], …]`).
fn array_value(shape: Shape, vals: Vec<Expr>) -> Expr {
    match shape {
        Shape::Array(elem, _) if *elem != Shape::Scalar => {
            let w = elem.len();
            let mut members = Vec::new();
            let mut it = vals.into_iter().peekable();
            while it.peek().is_some() {
                members.push(Expr::Array(it.by_ref().take(w).collect()));
            }
            Expr::Array(members)
        }
        _ => Expr::Array(vals),
    }
}

/// Component `c` of a value of `shape` at `base`: itself for a scalar, `base[c]` for a vector
/// or matrix, `base[member][c]` for an array (emitted nested: `[[F; 3]; N]`).
fn component(base: Expr, shape: Shape, c: usize) -> Expr {
    match shape {
        Shape::Scalar => base,
        Shape::Array(elem, _) if *elem != Shape::Scalar => {
            let w = elem.len();
            Expr::Index(Box::new(Expr::Index(Box::new(base), c / w)), c % w)
        }
        _ => Expr::Index(Box::new(base), c),
    }
}

pub fn ident(name: &str) -> Ident {
    Ident::new(name, Span::call_site())
}

/// Indentation of a function body's statements in the generated files (a function in a module).
pub const BODY_INDENT: usize = 8;

/// The emitted body (the `let`s and the output struct) and what it costs.
pub struct Body {
    /// The statements as formatted text, each line indented by [`BODY_INDENT`].
    pub text: String,
    pub counts: OpCounts,
    /// Whether the body reads `params` (an unused argument is named `_params`).
    pub reads_params: bool,
}

struct Writer<'a> {
    inst: &'a Instance,
    float: Float,
    names: ById<String>,
    namer: Namer<'a>,
}

impl Writer<'_> {
    fn value(&self, id: Id) -> Expr {
        let g = &self.inst.graph;
        if let Some(t) = self.names.get(id) {
            return Expr::Name(t.clone());
        }
        match g.node(id) {
            Node::Const(bits) => self.float.literal(f64::from_bits(bits)),
            Node::Input(slot) => input_expr(self.inst, slot),
            _ => unreachable!("node {id:?} used before it is bound"),
        }
    }

    fn condition(&self, id: Id) -> Expr {
        if let Some(t) = self.names.get(id) {
            return Expr::Name(t.clone());
        }
        let paren = |id: Id| Expr::Paren(Box::new(self.condition(id)));
        match self.inst.graph.node(id) {
            Node::Bool(b) => Expr::Lit(Lit::Bool(b)),
            Node::Cmp(op, a, b) => Expr::binary(self.value(a), BinOp::Cmp(op), self.value(b)),
            Node::And(a, b) => Expr::binary(paren(a), BinOp::And, paren(b)),
            Node::Or(a, b) => Expr::binary(paren(a), BinOp::Or, paren(b)),
            Node::Not(a) => Expr::Unary(UnOp::Not, Box::new(paren(a))),
            _ => unreachable!("not a condition"),
        }
    }

    fn expr(&self, f: Form) -> Expr {
        let bin = |a: Id, op, b: Id| Expr::binary(self.value(a), op, self.value(b));
        match f {
            Form::Add(a, b) => bin(a, BinOp::Add, b),
            Form::Sub(a, b) => bin(a, BinOp::Sub, b),
            Form::SubConst(a, c) => {
                let c = -self.inst.graph.as_const(c).unwrap_or(0.0);
                Expr::binary(self.value(a), BinOp::Sub, self.float.literal(c))
            }
            Form::Mul(a, b) => bin(a, BinOp::Mul, b),
            Form::Div(a, b) => bin(a, BinOp::Div, b),
            Form::Recip(a) => Expr::binary(self.float.literal(1.0), BinOp::Div, self.value(a)),
            Form::Neg(a) => Expr::Unary(UnOp::Neg, Box::new(self.value(a))),
            Form::Call(f, a) => Expr::Call(self.float.libm(f.name()), Box::new(self.value(a))),
            Form::Select(c, a, b) => {
                let arm = |id| {
                    Box::new(Block {
                        stmts: Vec::new(),
                        tail: self.value(id),
                    })
                };
                Expr::If(Box::new(self.condition(c)), arm(a), arm(b))
            }
        }
    }
}

/// Values by node, for the nodes of one graph: a vector over their indices, since hashing the
/// ids was a good part of the cost of emission.
struct ById<T>(Vec<Option<T>>);

impl<T> ById<T> {
    fn new(nodes: usize) -> Self {
        ById((0..nodes).map(|_| None).collect())
    }

    fn get(&self, id: Id) -> Option<&T> {
        self.0.get(id.index()).and_then(Option::as_ref)
    }

    fn insert(&mut self, id: Id, value: T) {
        if let Some(slot) = self.0.get_mut(id.index()) {
            *slot = Some(value);
        }
    }
}

/// Nodes that the body must bind, in topological order, with their forms.
fn schedule(g: &Graph, roots: &[Id]) -> Vec<(Id, Form)> {
    let recip_shared = shared_reciprocals(g, roots);
    let form = |g: &Graph, id: Id| form(g, id, &recip_shared);
    let mut needed = vec![false; g.len()];
    let mut stack: Vec<Id> = roots.to_vec();
    while let Some(id) = stack.pop() {
        let node = g.node(id);
        if node.is_condition() {
            // Conditions are written inline; their operands are values.
            stack.extend(node.children());
            continue;
        }
        if std::mem::replace(&mut needed[id.index()], true) {
            continue;
        }
        if let Some(f) = form(g, id) {
            stack.extend(f.operands());
        }
    }
    (0..g.len())
        .map(|i| Id(i as u32))
        .filter(|id| needed[id.index()])
        .filter_map(|id| form(g, id).map(|f| (id, f)))
        .collect()
}

/// Reciprocals used more than once among the nodes below `roots` (an output counts as a use).
fn shared_reciprocals(g: &Graph, roots: &[Id]) -> Vec<bool> {
    let mut uses = vec![0u32; g.len()];
    for id in g.live(roots) {
        for c in g.node(id).children() {
            uses[c.index()] += 1;
        }
    }
    for r in roots {
        uses[r.index()] += 1;
    }
    (0..g.len())
        .map(|i| uses[i] > 1 && matches!(g.node(Id(i as u32)), Node::Recip(_)))
        .collect()
}

/// Which outputs a function returns, and the struct it returns them in.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Returns<'a> {
    /// Every output, in the verification part's `Outputs`.
    All,
    /// Every output but the `#[verification]` ones, in `Outputs`: what `eval` computes.
    Flight,
    /// The outputs of one command function, in its group's struct (`Command`,
    /// `TorqueCommand`).
    Command(&'a super::CommandFn),
}

/// The floats an output function is emitted in: `f64`, and `f32` where the system asks for it.
const FLOATS: [Float; 2] = [Float::F64, Float::F32];

/// A function's body in `f64`, and in `f32` when asked for.
pub struct Bodies {
    pub f64: Body,
    pub f32: Option<Body>,
}

/// The bodies of a function returning `returns`, in `f64` (and `f32` with `f32`).
pub fn emit_returning(inst: &Instance, returns: Returns, f32: bool) -> Result<Bodies, GenError> {
    let outputs: Vec<&crate::lang::Output> = inst
        .outputs
        .iter()
        .filter(|o| match returns {
            Returns::All => true,
            Returns::Flight => !o.verification,
            Returns::Command(f) => o.in_group(&f.group),
        })
        .collect();
    let value_of = |o: &crate::lang::Output| match returns {
        Returns::All | Returns::Flight => o.value.clone(),
        Returns::Command(f) => f.value(o).clone(),
    };
    let values: Vec<crate::lang::Value> = outputs.iter().map(|o| value_of(o)).collect();
    let roots: Vec<Id> = values.iter().flat_map(|v| v.c.iter().copied()).collect();
    let ret = match returns {
        Returns::All | Returns::Flight => "Outputs".to_string(),
        Returns::Command(f) => f.group.struct_name(),
    };
    let value_struct = |value: &dyn Fn(Id) -> Expr| {
        let fields = outputs.iter().zip(&values).map(|(o, ov)| {
            let mut vals: Vec<Expr> = ov.c.iter().map(|&c| value(c)).collect();
            let v = if ov.shape == Shape::Scalar && vals.len() == 1 {
                vals.pop().filter(
                    // A value that keeps the output's name is written in shorthand.
                    |v| !matches!(v, Expr::Name(w) if *w == o.name),
                )
            } else {
                Some(array_value(ov.shape, vals))
            };
            (o.name.clone(), v)
        });
        Expr::Struct(ret.clone(), fields.collect())
    };
    Ok(if f32 {
        let [f64, f32] = emit_roots(inst, FLOATS, &roots, value_struct)?;
        Bodies {
            f64,
            f32: Some(f32),
        }
    } else {
        let [f64] = emit_roots(inst, [Float::F64], &roots, value_struct)?;
        Bodies { f64, f32: None }
    })
}

/// A body that returns the values of `roots` as one array (the switching functions).
pub fn emit_array(inst: &Instance, float: Float, roots: &[Id]) -> Result<Body, GenError> {
    let [body] = emit_roots(inst, [float], roots, |value| {
        Expr::Array(roots.iter().map(|&r| value(r)).collect())
    })?;
    Ok(body)
}

/// The `let`s that compute `roots`, followed by the expression `ret` makes of their values, in
/// each of `floats`. Where each value is bound and what it is named do not depend on the float
/// type, so they are worked out once for all of them.
fn emit_roots<const N: usize>(
    inst: &Instance,
    floats: [Float; N],
    roots: &[Id],
    ret: impl Fn(&dyn Fn(Id) -> Expr) -> Expr,
) -> Result<[Body; N], GenError> {
    let g = &inst.graph;
    let roots = roots.to_vec();
    let order = schedule(g, &roots);
    let mut needed = vec![false; g.len()];
    let mut forms: ById<Form> = ById::new(g.len());
    for &(id, f) in &order {
        needed[id.index()] = true;
        forms.insert(id, f);
    }
    let operands = |id: Id| forms.get(id).map_or_else(Vec::new, |f| f.operands());
    let mut apart = BTreeSet::new();
    let (scopes, by_scope, emitted, shared_conds) = loop {
        let scopes = super::scope::assign(g, &roots, &needed, &operands, &apart);
        // A condition is bound to a name when several `if`s test it.
        let mut if_uses = vec![0usize; g.len()];
        for rep in scopes.members.keys() {
            if let Some(Form::Select(c, _, _)) = forms.get(*rep) {
                if_uses[c.index()] += 1;
            }
        }
        let shared = |id: Id| g.node(id).is_condition() && if_uses[id.index()] > 1;
        let emitted: Vec<bool> = (0..g.len())
            .map(|i| needed[i] || shared(Id(i as u32)))
            .collect();
        match super::scope::order(&scopes, &emitted, &|id| {
            statement_uses(g, &forms, &scopes, &shared, id)
        }) {
            Ok(by_scope) => {
                let shared: BTreeSet<Id> = (0..g.len())
                    .map(|i| Id(i as u32))
                    .filter(|&id| shared(id))
                    .collect();
                break (scopes, by_scope, emitted, shared);
            }
            Err(stuck) => {
                let before = apart.len();
                apart.extend(stuck);
                assert!(
                    apart.len() > before,
                    "no emission order without grouped selects"
                );
            }
        }
    };
    let shared = |id: Id| shared_conds.contains(&id);
    let reads: Vec<(Id, Vec<Id>)> = (0..g.len())
        .filter(|&i| emitted[i] && scopes.of[i].is_some())
        .map(|i| {
            let id = Id(i as u32);
            let uses = statement_uses(g, &forms, &scopes, &shared, id);
            (id, uses.into_iter().map(|(x, _)| x).collect())
        })
        .collect();
    let reads_params = roots_read_params(inst, &roots);
    let bodies = floats.map(|float| {
        let arguments = inst.refs.iter().map(|r| r.name.as_str());
        let mut w = Writer {
            inst,
            float,
            names: ById::new(g.len()),
            namer: Namer::new(g, &reads, arguments),
        };
        let mut e = Emitter {
            w: &mut w,
            forms: &forms,
            scopes: &scopes,
            by_scope: &by_scope,
            counts: OpCounts::default(),
        };
        let lets = e.scope(super::scope::ROOT);
        let counts = e.counts;
        let result = ret(&|id| w.value(id));
        Ok(Body {
            text: syntax::print(&lets, &result)?,
            counts,
            reads_params,
        })
    });
    let bodies: Vec<Body> = bodies.into_iter().collect::<Result<_, _>>()?;
    bodies
        .try_into()
        .map_err(|_| GenError::Internal("not a body for each float type".into()))
}

/// What the statement of `id` reads, with the scope it reads it in: a select its condition's
/// values where it stands and its arms at the ends of its branches; a condition written inline
/// is read through.
fn statement_uses(
    g: &Graph,
    forms: &ById<Form>,
    scopes: &super::scope::Scopes,
    shared: &dyn Fn(Id) -> bool,
    id: Id,
) -> Vec<(Id, usize)> {
    fn inline(g: &Graph, shared: &dyn Fn(Id) -> bool, c: Id, out: &mut Vec<Id>) {
        if !g.node(c).is_condition() || shared(c) {
            out.push(c);
            return;
        }
        for x in g.node(c).children() {
            inline(g, shared, x, out);
        }
    }
    let here = scopes.of[id.index()].expect("an emitted node has a scope");
    let mut read = Vec::new();
    let at = |ids: Vec<Id>, scope: usize, read: &mut Vec<(Id, usize)>| {
        read.extend(ids.into_iter().map(|x| (x, scope)));
    };
    match forms.get(id) {
        None => {
            let mut v = Vec::new();
            for x in g.node(id).children() {
                inline(g, shared, x, &mut v);
            }
            at(v, here, &mut read);
        }
        Some(&Form::Select(c, a, b)) => {
            let mut v = Vec::new();
            inline(g, shared, c, &mut v);
            at(v, here, &mut read);
            let (then_s, else_s) = scopes.branches[id.index()].expect("a select has branches");
            at(vec![a], then_s, &mut read);
            at(vec![b], else_s, &mut read);
        }
        Some(f) => at(f.operands(), here, &mut read),
    }
    read
}

/// Writes the nodes of each scope in order, a select's branches as blocks of their own.
struct Emitter<'a, 'w> {
    w: &'a mut Writer<'w>,
    forms: &'a ById<Form>,
    scopes: &'a super::scope::Scopes,
    by_scope: &'a [Vec<Id>],
    counts: OpCounts,
}

impl Emitter<'_, '_> {
    fn scope(&mut self, s: usize) -> Vec<Let> {
        let ids = self.by_scope.get(s).cloned().unwrap_or_default();
        let mut lets = Vec::with_capacity(ids.len());
        for id in ids {
            let Some(&f) = self.forms.get(id) else {
                // A condition shared by several selects.
                let name = self.w.namer.condition(id);
                let init = self.w.condition(id);
                lets.push(Let {
                    pat: Pat::Typed(name.clone(), "bool"),
                    init,
                });
                self.w.names.insert(id, name);
                continue;
            };
            self.counts.record(f_kind(f));
            if let (Form::Select(c, _, _), Some((then_s, else_s))) =
                (f, self.scopes.branches[id.index()])
            {
                lets.push(self.group(c, then_s, else_s, &self.scopes.members[&id]));
                continue;
            }
            let name = self.w.namer.value(id);
            let init = self.w.expr(f);
            lets.push(Let {
                pat: Pat::Name(name.clone()),
                init,
            });
            self.w.names.insert(id, name);
        }
        lets
    }

    /// The selects of one group as one `if`: each branch's statements, then the members' arms,
    /// a tuple when there are several.
    fn group(&mut self, c: Id, then_s: usize, else_s: usize, members: &[Id]) -> Let {
        let arms: Vec<(Id, Id)> = members
            .iter()
            .map(|&m| match self.forms.get(m) {
                Some(&Form::Select(_, a, b)) => (a, b),
                _ => unreachable!("a group holds selects"),
            })
            .collect();
        let cond = self.w.condition(c);
        let then_lets = self.scope(then_s);
        let mut a: Vec<Expr> = arms.iter().map(|&(a, _)| self.w.value(a)).collect();
        let else_lets = self.scope(else_s);
        let mut b: Vec<Expr> = arms.iter().map(|&(_, b)| self.w.value(b)).collect();
        let mut names: Vec<String> = members.iter().map(|&m| self.w.namer.value(m)).collect();
        for (m, name) in members.iter().zip(&names) {
            self.w.names.insert(*m, name.clone());
        }
        let ty = self.w.float.name();
        let (pat, then_tail, else_tail) = match (names.len(), a.pop(), b.pop()) {
            (1, Some(a), Some(b)) => (Pat::Typed(names.remove(0), ty), a, b),
            (_, Some(a_last), Some(b_last)) => {
                a.push(a_last);
                b.push(b_last);
                (Pat::Tuple(names, ty), Expr::Tuple(a), Expr::Tuple(b))
            }
            _ => unreachable!("a group holds selects"),
        };
        let block = |stmts, tail| Box::new(Block { stmts, tail });
        Let {
            pat,
            init: Expr::If(
                Box::new(cond),
                block(then_lets, then_tail),
                block(else_lets, else_tail),
            ),
        }
    }
}

fn roots_read_params(inst: &Instance, roots: &[Id]) -> bool {
    inst.graph.live(roots).into_iter().any(|id| {
        matches!(inst.graph.node(id), Node::Input(s) if matches!(inst.inputs[s as usize], InputKind::Param(..)))
    })
}

fn f_kind(f: Form) -> Op {
    match f {
        Form::Add(..) | Form::Sub(..) | Form::SubConst(..) => Op::Add,
        Form::Mul(..) => Op::Mul,
        Form::Div(..) | Form::Recip(_) => Op::Div,
        Form::Neg(_) => Op::Neg,
        Form::Call(Libm::Sqrt, _) => Op::Sqrt,
        Form::Call(Libm::Sin | Libm::Cos, _) => Op::Trig,
        Form::Select(..) => Op::Branch,
    }
}
