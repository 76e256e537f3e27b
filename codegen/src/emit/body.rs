//! The body of one generated function: straight-line `let` bindings in topological order.

use super::counts::{Op, OpCounts};
use super::names::Namer;
use crate::graph::{CmpOp, Graph, Id, Node};
use crate::lang::{CommandGroup, InputKind, Instance, Shape};
use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::quote;
use std::collections::{BTreeSet, HashMap};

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

    fn libm(self, name: &str) -> TokenStream {
        let n = match self {
            Float::F64 => name.to_string(),
            Float::F32 => format!("{name}f"),
        };
        let id = Ident::new(&n, Span::call_site());
        quote!(libm::#id)
    }

    fn literal(self, v: f64) -> TokenStream {
        let neg = v < 0.0;
        let a = v.abs();
        let lit = match self {
            Float::F64 if a.is_finite() => Literal::f64_unsuffixed(a),
            Float::F32 if (a as f32).is_finite() => Literal::f32_unsuffixed(a as f32),
            _ => {
                let ty = self.ty();
                return if neg {
                    quote!(#ty::NEG_INFINITY)
                } else {
                    quote!(#ty::INFINITY)
                };
            }
        };
        if neg {
            quote!(-#lit)
        } else {
            quote!(#lit)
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
fn input_tokens(inst: &Instance, slot: u32) -> TokenStream {
    match inst.inputs[slot as usize] {
        InputKind::Param(i) => {
            let f = ident(&inst.params[i].name);
            quote!(params.#f)
        }
        InputKind::State(s, c) => {
            let st = &inst.states[s];
            let f = ident(&st.name);
            if st.shape == Shape::Scalar {
                quote!(state.#f)
            } else {
                let c = Literal::usize_unsuffixed(c);
                quote!(state.#f[#c])
            }
        }
        InputKind::Reference { index, order, comp } => {
            let r = &inst.refs[index];
            let f = ident(&r.name);
            let o = Literal::usize_unsuffixed(order);
            if r.shape == Shape::Scalar {
                quote!(#f[#o])
            } else {
                let c = Literal::usize_unsuffixed(comp);
                quote!(#f[#o][#c])
            }
        }
    }
}

pub fn ident(name: &str) -> Ident {
    Ident::new(name, Span::call_site())
}

/// The emitted body (the `let`s and the output struct) and what it costs.
pub struct Body {
    pub tokens: TokenStream,
    pub counts: OpCounts,
    /// Whether the body reads `params` (an unused argument is named `_params`).
    pub reads_params: bool,
}

struct Writer<'a> {
    inst: &'a Instance,
    float: Float,
    names: HashMap<Id, TokenStream>,
    namer: Namer<'a>,
}

impl Writer<'_> {
    fn value(&self, id: Id) -> TokenStream {
        let g = &self.inst.graph;
        if let Some(t) = self.names.get(&id) {
            return t.clone();
        }
        match g.node(id) {
            Node::Const(bits) => self.float.literal(f64::from_bits(bits)),
            Node::Input(slot) => input_tokens(self.inst, slot),
            _ => unreachable!("node {id:?} used before it is bound"),
        }
    }

    fn condition(&self, id: Id) -> TokenStream {
        if let Some(t) = self.names.get(&id) {
            return t.clone();
        }
        match self.inst.graph.node(id) {
            Node::Bool(b) => quote!(#b),
            Node::Cmp(op, a, b) => {
                let (a, b) = (self.value(a), self.value(b));
                match op {
                    CmpOp::Lt => quote!(#a < #b),
                    CmpOp::Le => quote!(#a <= #b),
                    CmpOp::Gt => quote!(#a > #b),
                    CmpOp::Ge => quote!(#a >= #b),
                    CmpOp::Eq => quote!(#a == #b),
                    CmpOp::Ne => quote!(#a != #b),
                }
            }
            Node::And(a, b) => {
                let (a, b) = (self.condition(a), self.condition(b));
                quote!((#a) && (#b))
            }
            Node::Or(a, b) => {
                let (a, b) = (self.condition(a), self.condition(b));
                quote!((#a) || (#b))
            }
            Node::Not(a) => {
                let a = self.condition(a);
                quote!(!(#a))
            }
            _ => unreachable!("not a condition"),
        }
    }

    fn expr(&self, f: Form) -> TokenStream {
        match f {
            Form::Add(a, b) => {
                let (a, b) = (self.value(a), self.value(b));
                quote!(#a + #b)
            }
            Form::Sub(a, b) => {
                let (a, b) = (self.value(a), self.value(b));
                quote!(#a - #b)
            }
            Form::SubConst(a, c) => {
                let c = -self.inst.graph.as_const(c).unwrap_or(0.0);
                let (a, c) = (self.value(a), self.float.literal(c));
                quote!(#a - #c)
            }
            Form::Mul(a, b) => {
                let (a, b) = (self.value(a), self.value(b));
                quote!(#a * #b)
            }
            Form::Div(a, b) => {
                let (a, b) = (self.value(a), self.value(b));
                quote!(#a / #b)
            }
            Form::Recip(a) => {
                let (one, a) = (self.float.literal(1.0), self.value(a));
                quote!(#one / #a)
            }
            Form::Neg(a) => {
                let a = self.value(a);
                quote!(-#a)
            }
            Form::Call(f, a) => {
                let (fun, a) = (self.float.libm(f.name()), self.value(a));
                quote!(#fun(#a))
            }
            Form::Select(c, a, b) => {
                let (c, a, b) = (self.condition(c), self.value(a), self.value(b));
                quote!(if #c { #a } else { #b })
            }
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
    /// Every output, in `Outputs`.
    All,
    /// The outputs of one command group, in its struct (`Command`, `TorqueCommand`).
    Command(&'a CommandGroup),
}

pub fn emit(inst: &Instance, float: Float) -> Body {
    emit_returning(inst, float, Returns::All)
}

pub fn emit_returning(inst: &Instance, float: Float, returns: Returns) -> Body {
    let outputs: Vec<&crate::lang::Output> = inst
        .outputs
        .iter()
        .filter(|o| match returns {
            Returns::All => true,
            Returns::Command(g) => o.in_group(g),
        })
        .collect();
    let roots: Vec<Id> = outputs
        .iter()
        .flat_map(|o| o.value.c.iter().copied())
        .collect();
    let ret = match returns {
        Returns::All => quote!(Outputs),
        Returns::Command(g) => {
            let s = ident(&g.struct_name());
            quote!(#s)
        }
    };
    emit_roots(inst, float, &roots, |value| {
        let fields = outputs.iter().map(|o| {
            let f = ident(&o.name);
            let vals: Vec<TokenStream> = o.value.c.iter().map(|&c| value(c)).collect();
            if o.value.shape == Shape::Scalar {
                let v = &vals[0];
                // A value that keeps the output's name is written in shorthand.
                if f == v.to_string() {
                    quote!(#f)
                } else {
                    quote!(#f: #v)
                }
            } else {
                quote!(#f: [#(#vals),*])
            }
        });
        quote!(#ret { #(#fields),* })
    })
}

/// A body that returns the values of `roots` as one array (the switching functions).
pub fn emit_array(inst: &Instance, float: Float, roots: &[Id]) -> Body {
    emit_roots(inst, float, roots, |value| {
        let vals = roots.iter().map(|&r| value(r));
        quote!([#(#vals),*])
    })
}

/// The `let`s that compute `roots`, followed by the expression `ret` makes of their values.
fn emit_roots(
    inst: &Instance,
    float: Float,
    roots: &[Id],
    ret: impl FnOnce(&dyn Fn(Id) -> TokenStream) -> TokenStream,
) -> Body {
    let g = &inst.graph;
    let roots = roots.to_vec();
    let order = schedule(g, &roots);
    let mut needed = vec![false; g.len()];
    let mut forms: HashMap<Id, Form> = HashMap::with_capacity(order.len());
    for &(id, f) in &order {
        needed[id.index()] = true;
        forms.insert(id, f);
    }
    let operands = |id: Id| forms[&id].operands();
    let mut apart = BTreeSet::new();
    let (scopes, by_scope, emitted, shared_conds) = loop {
        let scopes = super::scope::assign(g, &roots, &needed, &operands, &apart);
        // A condition is bound to a name when several `if`s test it.
        let mut if_uses: HashMap<Id, usize> = HashMap::new();
        for rep in scopes.members.keys() {
            if let Some(Form::Select(c, _, _)) = forms.get(rep) {
                *if_uses.entry(*c).or_default() += 1;
            }
        }
        let shared =
            |id: Id| g.node(id).is_condition() && if_uses.get(&id).copied().unwrap_or(0) > 1;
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
    let arguments = inst.refs.iter().map(|r| r.name.as_str());
    let mut w = Writer {
        inst,
        float,
        names: HashMap::new(),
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
    let reads_params = roots_read_params(inst, &roots);
    let tokens = quote! {
        #(#lets)*
        #result
    };
    Body {
        tokens,
        counts,
        reads_params,
    }
}

/// What the statement of `id` reads, with the scope it reads it in: a select its condition's
/// values where it stands and its arms at the ends of its branches; a condition written inline
/// is read through.
fn statement_uses(
    g: &Graph,
    forms: &HashMap<Id, Form>,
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
    match forms.get(&id) {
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
    forms: &'a HashMap<Id, Form>,
    scopes: &'a super::scope::Scopes,
    by_scope: &'a [Vec<Id>],
    counts: OpCounts,
}

impl Emitter<'_, '_> {
    fn scope(&mut self, s: usize) -> Vec<TokenStream> {
        let ids = self.by_scope.get(s).cloned().unwrap_or_default();
        let mut lets = Vec::with_capacity(ids.len());
        for id in ids {
            let Some(&f) = self.forms.get(&id) else {
                // A condition shared by several selects.
                let name = self.w.namer.condition(id);
                let cond = self.w.condition(id);
                lets.push(quote!(let #name: bool = #cond;));
                self.w.names.insert(id, quote!(#name));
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
            let e = self.w.expr(f);
            let stmt = quote!(let #name = #e;);
            lets.push(stmt);
            self.w.names.insert(id, quote!(#name));
        }
        lets
    }

    /// The selects of one group as one `if`: each branch's statements, then the members' arms,
    /// a tuple when there are several.
    fn group(&mut self, c: Id, then_s: usize, else_s: usize, members: &[Id]) -> TokenStream {
        let arms: Vec<(Id, Id)> = members
            .iter()
            .map(|m| match self.forms[m] {
                Form::Select(_, a, b) => (a, b),
                _ => unreachable!("a group holds selects"),
            })
            .collect();
        let cond = self.w.condition(c);
        let then_lets = self.scope(then_s);
        let a: Vec<TokenStream> = arms.iter().map(|&(a, _)| self.w.value(a)).collect();
        let else_lets = self.scope(else_s);
        let b: Vec<TokenStream> = arms.iter().map(|&(_, b)| self.w.value(b)).collect();
        let names: Vec<Ident> = members.iter().map(|&m| self.w.namer.value(m)).collect();
        for (m, name) in members.iter().zip(&names) {
            self.w.names.insert(*m, quote!(#name));
        }
        let ty = self.w.float.ty();
        if let ([name], [a], [b]) = (&names[..], &a[..], &b[..]) {
            return quote!(let #name: #ty = if #cond { #(#then_lets)* #a } else { #(#else_lets)* #b };);
        }
        let tys = names.iter().map(|_| ty.clone());
        quote! {
            let (#(#names),*): (#(#tys),*) = if #cond {
                #(#then_lets)* (#(#a),*)
            } else {
                #(#else_lets)* (#(#b),*)
            };
        }
    }
}

fn roots_read_params(inst: &Instance, roots: &[Id]) -> bool {
    inst.graph.live(roots).into_iter().any(|id| {
        matches!(inst.graph.node(id), Node::Input(s) if matches!(inst.inputs[s as usize], InputKind::Param(_)))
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
