//! Elaboration: syn expressions → graph nodes, with shapes checked and functions inlined.

use super::items::{spanned_loc, Program};
use super::{Shape, Value};
use crate::diff;
use crate::error::{GenError, Loc};
use crate::graph::{CmpOp, Graph, Id, Node};
use std::collections::{BTreeMap, BTreeSet, HashMap};
use syn::spanned::Spanned;

pub(super) type R<T> = Result<T, GenError>;

/// Limits that keep hostile derivations from exhausting time or memory.
pub const MAX_NODES: usize = 4_000_000;
pub const MAX_INLINE_DEPTH: usize = 64;
/// Deepest expression tree elaborated (a long chain `a + b + … ` nests to the left).
pub const MAX_EXPR_DEPTH: usize = 50_000;

/// The name of a `let`, its declared shape (with where it is written) and where the name is.
pub(super) type LetTarget = (String, Option<(Shape, Loc)>, Loc);

/// A place for an error message: a location, or a syntax node whose location is only
/// computed when an error is reported (spans of large expressions cost time to join).
pub(super) trait At {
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

/// What a name in scope stands for.
#[derive(Clone)]
pub(super) enum Kind {
    Local,
    FnParam,
    State(usize),
    Reference,
}

#[derive(Clone)]
pub(super) struct Bound {
    pub value: Value,
    pub kind: Kind,
}

/// Lexical scopes of `let` bindings.
#[derive(Default)]
pub(super) struct Scope {
    frames: Vec<Vec<(String, Bound)>>,
}

impl Scope {
    pub fn push(&mut self) {
        self.frames.push(Vec::new());
    }
    pub fn pop(&mut self) {
        self.frames.pop();
    }
    pub fn bind(&mut self, name: String, b: Bound) {
        if self.frames.is_empty() {
            self.push();
        }
        if let Some(f) = self.frames.last_mut() {
            f.push((name, b));
        }
    }
    pub fn get(&self, name: &str) -> Option<&Bound> {
        self.frames
            .iter()
            .rev()
            .flat_map(|f| f.iter().rev())
            .find(|(n, _)| n == name)
            .map(|(_, b)| b)
    }
}

/// Where an expression is being elaborated.
#[derive(Clone)]
pub(super) struct Ctx {
    pub module: String,
    pub file: usize,
    pub in_system: bool,
}

/// What an input leaf of the graph is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputKind {
    Param(usize),
    State(usize, usize),
    Reference {
        index: usize,
        order: usize,
        comp: usize,
    },
}

pub(super) struct ParamInfo {
    pub name: String,
    pub loc: Loc,
    pub id: Id,
}

pub(super) struct StateInfo {
    pub name: String,
    pub shape: Shape,
    pub c: Vec<Id>,
    pub dynamics: Option<(Vec<Id>, Loc)>,
}

pub(super) struct RefInfo {
    pub name: String,
    pub shape: Shape,
    pub max_order: usize,
    /// `jets[k][i]`: component i of the k-th derivative.
    pub jets: Vec<Vec<Id>>,
}

#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum DtStatus {
    Pending,
    InProgress,
    Done(Id),
}

pub(super) struct DeferredInfo {
    pub arg: Id,
    pub loc: Loc,
    pub status: DtStatus,
    pub level: usize,
}

/// Where a piecewise node comes from: the `if` of function `func` that made `origin` (a select
/// in the function's own body, over its placeholders), differentiated `order` times since.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SelectTag {
    pub func: (String, String),
    pub origin: Id,
    pub order: u32,
}

/// The elaborator of one system instance (one binding of its aliases).
pub(super) struct Elab<'p> {
    pub prog: &'p Program,
    pub g: Graph,
    pub aliases: BTreeMap<String, String>,
    pub used_aliases: BTreeSet<String>,
    pub used_files: BTreeSet<usize>,
    pub inputs: Vec<InputKind>,
    pub params: Vec<ParamInfo>,
    pub param_index: BTreeMap<(String, String), usize>,
    pub states: Vec<StateInfo>,
    pub refs: Vec<RefInfo>,
    pub deferred: Vec<DeferredInfo>,
    pub fn_cache: HashMap<(String, String), (Vec<Id>, Value)>,
    pub select_tags: HashMap<Id, SelectTag>,
    call_stack: Vec<(String, String)>,
    next_sym: u32,
    depth: usize,
    pub dt_memo: HashMap<Id, Id>,
    pub subst_memo: HashMap<Id, Id>,
}

impl<'p> Elab<'p> {
    pub fn new(prog: &'p Program, aliases: BTreeMap<String, String>) -> Self {
        Elab {
            prog,
            g: Graph::new(),
            aliases,
            used_aliases: BTreeSet::new(),
            used_files: BTreeSet::new(),
            inputs: Vec::new(),
            params: Vec::new(),
            param_index: BTreeMap::new(),
            states: Vec::new(),
            refs: Vec::new(),
            deferred: Vec::new(),
            fn_cache: HashMap::new(),
            select_tags: HashMap::new(),
            call_stack: Vec::new(),
            next_sym: 0,
            depth: 0,
            dt_memo: HashMap::new(),
            subst_memo: HashMap::new(),
        }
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

    pub fn check_size(&self, loc: impl At) -> R<()> {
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

    pub fn new_input(&mut self, kind: InputKind) -> Id {
        let slot = self.inputs.len() as u32;
        self.inputs.push(kind);
        self.g.input(slot)
    }

    /// The input node of a parameter, creating its slot on first use.
    pub fn param_input(&mut self, module: &str, name: &str, loc: Loc) -> R<Value> {
        let key = (module.to_string(), name.to_string());
        if let Some(&i) = self.param_index.get(&key) {
            return Ok(Value::scalar(self.params[i].id));
        }
        if let Some(other) = self.params.iter().find(|p| p.name == name) {
            let (l, _) = self.prog.files[other.loc.file].line_col(other.loc.start);
            return Err(self.err_help(
                loc,
                format!("two parameters named `{name}` meet in one system"),
                "second parameter of this name",
                format!(
                    "the other is declared in {}:{l}; rename one",
                    self.prog.files[other.loc.file].path
                ),
            ));
        }
        let index = self.params.len();
        let id = self.new_input(InputKind::Param(index));
        self.params.push(ParamInfo {
            name: name.to_string(),
            loc,
            id,
        });
        self.param_index.insert(key, index);
        Ok(Value::scalar(id))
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

    // ---------------------------------------------------------------- expressions

    pub fn expr(&mut self, e: &syn::Expr, sc: &mut Scope, cx: &Ctx) -> R<Value> {
        if self.depth >= MAX_EXPR_DEPTH {
            let loc = self.loc(cx, e);
            return Err(self.err_help(
                loc,
                format!("the expression nests more than {MAX_EXPR_DEPTH} operations deep"),
                "too deep",
                "split it with `let` bindings",
            ));
        }
        self.depth += 1;
        let v = self.expr_inner(e, sc, cx);
        self.depth -= 1;
        v
    }

    fn expr_inner(&mut self, e: &syn::Expr, sc: &mut Scope, cx: &Ctx) -> R<Value> {
        let loc = (cx, e);
        let v = match e {
            syn::Expr::Lit(l) => Value::scalar(self.literal(&l.lit, cx)?),
            syn::Expr::Paren(p) => self.expr(&p.expr, sc, cx)?,
            syn::Expr::Group(p) => self.expr(&p.expr, sc, cx)?,
            syn::Expr::Path(p) => self.name(&p.path, sc, cx)?,
            syn::Expr::Unary(u) => match u.op {
                syn::UnOp::Neg(_) => {
                    let v = self.expr(&u.expr, sc, cx)?;
                    self.map(&v, |g, x| g.neg(x))
                }
                _ => {
                    return Err(self.err(
                        loc,
                        "only `-` applies to numbers (`!` belongs in conditions)",
                        "unsupported operator",
                    ))
                }
            },
            syn::Expr::Binary(b) => self.binary(b, sc, cx)?,
            syn::Expr::Call(c) => self.call(c, sc, cx)?,
            syn::Expr::MethodCall(m) => self.method(m, sc, cx)?,
            syn::Expr::Field(f) => self.field(f, sc, cx)?,
            syn::Expr::Index(i) => self.index(i, sc, cx)?,
            syn::Expr::If(i) => self.if_chain(i, sc, cx)?,
            syn::Expr::Block(b) => self.block(&b.block, sc, cx)?,
            _ => {
                return Err(self.err(
                    loc,
                    "unsupported expression",
                    "not part of the derivation language",
                ))
            }
        };
        self.check_size(loc)?;
        Ok(v)
    }

    fn literal(&mut self, lit: &syn::Lit, cx: &Ctx) -> R<Id> {
        let loc = self.loc(cx, lit);
        let v = match lit {
            syn::Lit::Float(f) => f.base10_parse::<f64>().ok(),
            syn::Lit::Int(i) => i.base10_parse::<i64>().ok().map(|v| v as f64),
            _ => None,
        };
        match v {
            Some(v) if v.is_finite() => Ok(self.g.constant(v)),
            _ => Err(self.err(loc, "expected a finite number", "not a number")),
        }
    }

    fn name(&mut self, path: &syn::Path, sc: &Scope, cx: &Ctx) -> R<Value> {
        let loc = self.loc(cx, path);
        let (module, name) = self.path_parts(path, cx)?;
        if module.is_none() {
            if let Some(b) = sc.get(&name) {
                return Ok(b.value.clone());
            }
        }
        let candidates: Vec<String> = match &module {
            Some(m) => vec![m.clone()],
            None if cx.module.is_empty() => vec![String::new()],
            None => vec![cx.module.clone(), String::new()],
        };
        for m in candidates {
            if let Some(decl) = self.prog.params.get(&(m.clone(), name.clone())) {
                self.used_files.insert(decl.loc.file);
                let decl_loc = decl.loc;
                return self.param_input(&m, &name, decl_loc);
            }
        }
        Err(self.err(loc, format!("unknown name `{name}`"), "not defined here"))
    }

    pub fn map(&mut self, v: &Value, f: impl Fn(&mut Graph, Id) -> Id) -> Value {
        Value::new(v.shape, v.c.iter().map(|&x| f(&mut self.g, x)).collect())
    }

    fn zip(&mut self, a: &Value, b: &Value, f: impl Fn(&mut Graph, Id, Id) -> Id) -> Value {
        Value::new(
            a.shape,
            a.c.iter()
                .zip(&b.c)
                .map(|(&x, &y)| f(&mut self.g, x, y))
                .collect(),
        )
    }

    fn binary(&mut self, b: &syn::ExprBinary, sc: &mut Scope, cx: &Ctx) -> R<Value> {
        let loc = (cx, b);
        use syn::BinOp as B;
        if matches!(
            b.op,
            B::Lt(_) | B::Le(_) | B::Gt(_) | B::Ge(_) | B::Eq(_) | B::Ne(_) | B::And(_) | B::Or(_)
        ) {
            return Err(self.err(
                loc,
                "a comparison is a condition: it belongs in `if …`",
                "not a number",
            ));
        }
        let x = self.expr(&b.left, sc, cx)?;
        let y = self.expr(&b.right, sc, cx)?;
        let mismatch = |s: &Self, what: &str| {
            s.err(
                loc,
                format!(
                    "shape mismatch: {} {what} {}",
                    x.shape.name(),
                    y.shape.name()
                ),
                "shapes do not fit",
            )
        };
        match b.op {
            B::Add(_) | B::Sub(_) => {
                if x.shape != y.shape {
                    return Err(mismatch(
                        self,
                        if matches!(b.op, B::Add(_)) { "+" } else { "-" },
                    ));
                }
                Ok(if matches!(b.op, B::Add(_)) {
                    self.zip(&x, &y, |g, p, q| g.add(p, q))
                } else {
                    self.zip(&x, &y, |g, p, q| g.sub(p, q))
                })
            }
            B::Mul(_) => match (x.shape, y.shape) {
                (Shape::Scalar, _) => Ok(self.map(&y, |g, q| g.mul(x.c[0], q))),
                (_, Shape::Scalar) => Ok(self.map(&x, |g, p| g.mul(p, y.c[0]))),
                (Shape::Mat3, Shape::Vec3) => Ok(self.mat_vec(&x, &y)),
                (Shape::Mat3, Shape::Mat3) => Ok(self.mat_mat(&x, &y)),
                _ => Err(self.err_help(
                    loc,
                    format!("shape mismatch: {} * {}", x.shape.name(), y.shape.name()),
                    "no product of these shapes",
                    "for vectors use dot(a, b) or cross(a, b)",
                )),
            },
            B::Div(_) => {
                if y.shape != Shape::Scalar {
                    return Err(mismatch(self, "/"));
                }
                let r = self.g.recip(y.c[0]);
                Ok(self.map(&x, |g, p| g.mul(p, r)))
            }
            _ => Err(self.err(loc, "unsupported operator", "use + - * /")),
        }
    }

    pub fn mat_vec(&mut self, m: &Value, v: &Value) -> Value {
        let c = (0..3)
            .map(|i| self.dot_ids(&m.c[3 * i..3 * i + 3], &v.c))
            .collect();
        Value::new(Shape::Vec3, c)
    }

    fn mat_mat(&mut self, a: &Value, b: &Value) -> Value {
        let mut c = Vec::with_capacity(9);
        for i in 0..3 {
            for j in 0..3 {
                let col = [b.c[j], b.c[3 + j], b.c[6 + j]];
                c.push(self.dot_ids(&a.c[3 * i..3 * i + 3], &col));
            }
        }
        Value::new(Shape::Mat3, c)
    }

    pub fn dot_ids(&mut self, a: &[Id], b: &[Id]) -> Id {
        let mut acc = self.g.constant(0.0);
        for (&x, &y) in a.iter().zip(b) {
            let p = self.g.mul(x, y);
            acc = self.g.add(acc, p);
        }
        acc
    }

    fn field(&mut self, f: &syn::ExprField, sc: &mut Scope, cx: &Ctx) -> R<Value> {
        let loc = (cx, f);
        let v = self.expr(&f.base, sc, cx)?;
        let i = match &f.member {
            syn::Member::Named(id) => match id.to_string().as_str() {
                "x" => 0,
                "y" => 1,
                "z" => 2,
                _ => usize::MAX,
            },
            syn::Member::Unnamed(_) => usize::MAX,
        };
        if !v.shape.is_vector() || i >= v.shape.len() {
            return Err(self.err(
                loc,
                format!("no such component of a {}", v.shape.name()),
                "use .x, .y (and .z for Vec3)",
            ));
        }
        Ok(Value::scalar(v.c[i]))
    }

    fn index(&mut self, ix: &syn::ExprIndex, sc: &mut Scope, cx: &Ctx) -> R<Value> {
        let loc = (cx, ix);
        let v = self.expr(&ix.expr, sc, cx)?;
        let i = int_literal(&ix.index).and_then(|i| usize::try_from(i).ok());
        match i {
            Some(i) if v.shape.is_vector() && i < v.shape.len() => Ok(Value::scalar(v.c[i])),
            _ => Err(self.err(
                loc,
                "index out of range (vectors take a literal index 0, 1 or 2)",
                "bad index",
            )),
        }
    }

    pub fn block(&mut self, b: &syn::Block, sc: &mut Scope, cx: &Ctx) -> R<Value> {
        sc.push();
        let r = self.block_inner(b, sc, cx);
        sc.pop();
        r
    }

    fn block_inner(&mut self, b: &syn::Block, sc: &mut Scope, cx: &Ctx) -> R<Value> {
        let n = b.stmts.len();
        for (i, stmt) in b.stmts.iter().enumerate() {
            let last = i + 1 == n;
            match stmt {
                syn::Stmt::Local(local) => self.local(local, sc, cx)?,
                syn::Stmt::Expr(e, None) if last => return self.expr(e, sc, cx),
                _ => {
                    let loc = self.loc(cx, stmt);
                    return Err(self.err(
                        loc,
                        "a function body is `let` bindings followed by one expression",
                        "statement not allowed here",
                    ));
                }
            }
        }
        let loc = self.loc(cx, b);
        Err(self.err(
            loc,
            "this block has no value: end it with an expression",
            "missing final expression",
        ))
    }

    /// `let name [: Type] = expr;`
    pub fn local(&mut self, local: &syn::Local, sc: &mut Scope, cx: &Ctx) -> R<()> {
        let (name, ty, _) = self.let_target(local, cx)?;
        let Some(init) = &local.init else {
            let loc = self.loc(cx, local);
            return Err(self.err(loc, "a `let` needs a value", "missing `= …`"));
        };
        let v = self.expr(&init.expr, sc, cx)?;
        if let Some((shape, tloc)) = ty {
            if shape != v.shape {
                return Err(self.err(
                    tloc,
                    format!(
                        "shape mismatch: declared {} but the value is a {}",
                        shape.name(),
                        v.shape.name()
                    ),
                    "declared here",
                ));
            }
        }
        sc.bind(
            name,
            Bound {
                value: v,
                kind: Kind::Local,
            },
        );
        Ok(())
    }

    pub fn let_target(&self, local: &syn::Local, cx: &Ctx) -> R<LetTarget> {
        let bad = || {
            self.err(
                self.loc(cx, &local.pat),
                "a `let` binds one plain name",
                "pattern not supported",
            )
        };
        match &local.pat {
            syn::Pat::Ident(pi) => Ok((pi.ident.to_string(), None, self.loc(cx, &pi.ident))),
            syn::Pat::Type(pt) => {
                let syn::Pat::Ident(pi) = &*pt.pat else {
                    return Err(bad());
                };
                let shape = self.prog.shape(cx.file, &pt.ty)?;
                Ok((
                    pi.ident.to_string(),
                    Some((shape, self.loc(cx, &pt.ty))),
                    self.loc(cx, &pi.ident),
                ))
            }
            _ => Err(bad()),
        }
    }

    // ---------------------------------------------------------------- conditions

    fn if_chain(&mut self, i: &syn::ExprIf, sc: &mut Scope, cx: &Ctx) -> R<Value> {
        let loc = (cx, i);
        let cond = self.condition(&i.cond, sc, cx)?;
        let then = self.block(&i.then_branch, sc, cx)?;
        let Some((_, other)) = &i.else_branch else {
            return Err(self.err(
                loc,
                "an `if` needs an `else`: a piecewise function is defined everywhere",
                "missing `else`",
            ));
        };
        let other = self.expr(other, sc, cx)?;
        if then.shape != other.shape {
            return Err(self.err(
                loc,
                format!(
                    "the branches differ in shape: {} and {}",
                    then.shape.name(),
                    other.shape.name()
                ),
                "branches of different shapes",
            ));
        }
        let v = self.zip(&then, &other, |g, a, b| g.select(cond, a, b));
        if let (false, Some(func)) = (cx.in_system, self.call_stack.last().cloned()) {
            for &id in &v.c {
                if matches!(self.g.node(id), Node::Select(..)) {
                    let tag = SelectTag {
                        func: func.clone(),
                        origin: id,
                        order: 0,
                    };
                    self.select_tags.entry(id).or_insert(tag);
                }
            }
        }
        Ok(v)
    }

    /// Carries piecewise tags through a substitution (`step` 0) or a derivative (`step` 1).
    pub fn follow_tags(&mut self, memo: &HashMap<Id, Id>, step: u32) {
        let moved: Vec<(Id, SelectTag)> = if memo.len() < self.select_tags.len() {
            memo.iter()
                .filter_map(|(o, n)| self.select_tags.get(o).map(|t| (*n, t.clone())))
                .collect()
        } else {
            self.select_tags
                .iter()
                .filter_map(|(o, t)| memo.get(o).map(|n| (*n, t.clone())))
                .collect()
        };
        for (new, tag) in moved {
            if !matches!(self.g.node(new), Node::Select(..)) {
                continue;
            }
            let tag = SelectTag {
                order: tag.order + step,
                ..tag
            };
            match self.select_tags.get(&new) {
                Some(t) if t.order >= tag.order => {}
                _ => {
                    self.select_tags.insert(new, tag);
                }
            }
        }
    }

    fn condition(&mut self, e: &syn::Expr, sc: &mut Scope, cx: &Ctx) -> R<Id> {
        let loc = (cx, e);
        use syn::BinOp as B;
        match e {
            syn::Expr::Paren(p) => self.condition(&p.expr, sc, cx),
            syn::Expr::Lit(syn::ExprLit {
                lit: syn::Lit::Bool(b),
                ..
            }) => Ok(self.g.boolean(b.value)),
            syn::Expr::Unary(syn::ExprUnary {
                op: syn::UnOp::Not(_),
                expr,
                ..
            }) => {
                let c = self.condition(expr, sc, cx)?;
                Ok(self.g.not(c))
            }
            syn::Expr::Binary(b) => match b.op {
                B::And(_) | B::Or(_) => {
                    let l = self.condition(&b.left, sc, cx)?;
                    let r = self.condition(&b.right, sc, cx)?;
                    Ok(if matches!(b.op, B::And(_)) {
                        self.g.and(l, r)
                    } else {
                        self.g.or(l, r)
                    })
                }
                B::Lt(_) | B::Le(_) | B::Gt(_) | B::Ge(_) | B::Eq(_) | B::Ne(_) => {
                    let op = match b.op {
                        B::Lt(_) => CmpOp::Lt,
                        B::Le(_) => CmpOp::Le,
                        B::Gt(_) => CmpOp::Gt,
                        B::Ge(_) => CmpOp::Ge,
                        B::Eq(_) => CmpOp::Eq,
                        _ => CmpOp::Ne,
                    };
                    let l = self.expr(&b.left, sc, cx)?;
                    let r = self.expr(&b.right, sc, cx)?;
                    if l.shape != Shape::Scalar || r.shape != Shape::Scalar {
                        return Err(self.err(
                            loc,
                            "comparisons are between scalars",
                            "not scalars",
                        ));
                    }
                    Ok(self.g.cmp(op, l.c[0], r.c[0]))
                }
                _ => Err(self.err(
                    loc,
                    "expected a condition (a comparison, `&&`, `||`, `!`)",
                    "not a condition",
                )),
            },
            _ => Err(self.err(
                loc,
                "expected a condition (a comparison, `&&`, `||`, `!`)",
                "not a condition",
            )),
        }
    }

    // ---------------------------------------------------------------- calls

    fn args(
        &mut self,
        args: &syn::punctuated::Punctuated<syn::Expr, syn::Token![,]>,
        sc: &mut Scope,
        cx: &Ctx,
    ) -> R<Vec<Value>> {
        args.iter().map(|a| self.expr(a, sc, cx)).collect()
    }

    fn call(&mut self, c: &syn::ExprCall, sc: &mut Scope, cx: &Ctx) -> R<Value> {
        let loc = (cx, c);
        let syn::Expr::Path(p) = &*c.func else {
            return Err(self.err(
                loc,
                "only named functions can be called",
                "not a function name",
            ));
        };
        let (module, name) = self.path_parts(&p.path, cx)?;
        if module.is_none() {
            match name.as_str() {
                "dt" => return self.dt_call(c, sc, cx),
                "grad" => return self.grad_call(c, sc, cx),
                "param" | "state" | "input" | "reference" | "dynamics" | "output" => {
                    return Err(self.err_help(
                        loc,
                        format!("`{name}()` declares part of a system"),
                        "not allowed here",
                        "write it as a statement of a #[system] body, e.g. `let p: Vec3 = state();` or `dynamics(p, v);`",
                    ))
                }
                _ => {}
            }
            if let Some(v) = self.builtin(&name, c, sc, cx)? {
                return Ok(v);
            }
        }
        let candidates: Vec<String> = match &module {
            Some(m) => vec![m.clone()],
            None if cx.module.is_empty() => vec![String::new()],
            None => vec![cx.module.clone(), String::new()],
        };
        let key = candidates
            .into_iter()
            .map(|m| (m, name.clone()))
            .find(|k| self.prog.fns.contains_key(k));
        let Some(key) = key else {
            return Err(self.err(loc, format!("unknown function `{name}`"), "not defined"));
        };
        let args = self.args(&c.args, sc, cx)?;
        self.inline(&key, args, loc)
    }

    /// Calls a user function: its body is built once with placeholders, then the arguments are
    /// substituted for them.
    fn inline(
        &mut self,
        key: &(String, String),
        args: Vec<Value>,
        loc: impl At + Copy,
    ) -> R<Value> {
        let prog = self.prog;
        let def = &prog.fns[key];
        if args.len() != def.params.len() {
            return Err(self.err(
                loc,
                format!(
                    "`{}` takes {} argument(s), {} given",
                    def.name,
                    def.params.len(),
                    args.len()
                ),
                "wrong number of arguments",
            ));
        }
        for (a, (pname, shape, _)) in args.iter().zip(&def.params) {
            if a.shape != *shape {
                return Err(self.err(
                    loc,
                    format!(
                        "shape mismatch: argument `{pname}` of `{}` is a {}, given a {}",
                        def.name,
                        shape.name(),
                        a.shape.name()
                    ),
                    "argument of the wrong shape",
                ));
            }
        }
        let (syms, body) = match self.fn_cache.get(key) {
            Some(b) => b.clone(),
            None => {
                if self.call_stack.contains(key) {
                    return Err(self.err(
                        loc,
                        format!(
                            "`{}` calls itself: functions are inlined, so recursion is not allowed",
                            def.name
                        ),
                        "recursive call",
                    ));
                }
                if self.call_stack.len() >= MAX_INLINE_DEPTH {
                    return Err(self.err(
                        loc,
                        format!("functions nest more than {MAX_INLINE_DEPTH} calls deep"),
                        "too deep",
                    ));
                }
                self.call_stack.push(key.clone());
                let built = self.build_fn(key);
                self.call_stack.pop();
                let built = built?;
                self.fn_cache.insert(key.clone(), built.clone());
                built
            }
        };
        let mut map: HashMap<Id, Id> = HashMap::new();
        for (s, a) in syms.iter().zip(args.iter().flat_map(|a| a.c.iter())) {
            map.insert(*s, *a);
        }
        let mut memo = HashMap::new();
        let mut c = Vec::with_capacity(body.c.len());
        for &r in &body.c {
            let mut leaf =
                |g: &mut Graph, n: Node| -> R<Option<Id>> { Ok(map.get(&g.intern(n)).copied()) };
            c.push(diff::substitute(&mut self.g, r, &mut memo, &mut leaf)?);
        }
        self.follow_tags(&memo, 0);
        self.check_size(loc)?;
        Ok(Value::new(body.shape, c))
    }

    fn build_fn(&mut self, key: &(String, String)) -> R<(Vec<Id>, Value)> {
        let prog = self.prog;
        let def = &prog.fns[key];
        self.used_files.insert(def.loc.file);
        let cx = Ctx {
            module: def.module.clone(),
            file: def.loc.file,
            in_system: false,
        };
        let mut sc = Scope::default();
        sc.push();
        let mut syms = Vec::new();
        for (pname, shape, _) in &def.params {
            let c: Vec<Id> = (0..shape.len())
                .map(|_| {
                    let s = self.g.sym(self.next_sym);
                    self.next_sym += 1;
                    s
                })
                .collect();
            syms.extend(&c);
            sc.bind(
                pname.clone(),
                Bound {
                    value: Value::new(*shape, c),
                    kind: Kind::FnParam,
                },
            );
        }
        let v = self.block(&def.body, &mut sc, &cx)?;
        if v.shape != def.ret {
            let loc = self.loc(&cx, &def.body);
            return Err(self.err(
                loc,
                format!(
                    "`{}` is declared to return {} but returns a {}",
                    def.name,
                    def.ret.name(),
                    v.shape.name()
                ),
                "body of the wrong shape",
            ));
        }
        Ok((syms, v))
    }

    fn expect_arity(&self, c: &syn::ExprCall, name: &str, n: usize, cx: &Ctx) -> R<()> {
        if c.args.len() != n {
            let loc = self.loc(cx, c);
            return Err(self.err(
                loc,
                format!("`{name}` takes {n} argument(s), {} given", c.args.len()),
                "wrong number of arguments",
            ));
        }
        Ok(())
    }

    fn expect_shape(&self, v: &Value, shape: Shape, what: &str, loc: impl At) -> R<()> {
        if v.shape != shape {
            return Err(self.err(
                loc,
                format!(
                    "shape mismatch: {what} takes a {}, given a {}",
                    shape.name(),
                    v.shape.name()
                ),
                "wrong shape",
            ));
        }
        Ok(())
    }

    /// The built-in functions; `None` if `name` is not one.
    fn builtin(
        &mut self,
        name: &str,
        c: &syn::ExprCall,
        sc: &mut Scope,
        cx: &Ctx,
    ) -> R<Option<Value>> {
        let loc = (cx, c);
        let arity = match name {
            "vec2" | "dot" | "cross" | "outer" => 2,
            "vec3" | "mat3_rows" | "mat3_cols" => 3,
            "norm" | "perp" | "skew" | "transpose" | "sqrt" | "sin" | "cos" | "abs"
            | "norm_squared" => 1,
            "eye3" => 0,
            "powi" => 2,
            _ => return Ok(None),
        };
        self.expect_arity(c, name, arity, cx)?;
        if name == "powi" {
            let x = self.expr(&c.args[0], sc, cx)?;
            let n = self.powi_exponent(&c.args[1], cx)?;
            return Ok(Some(self.map(&x, |g, v| g.powi(v, n))));
        }
        let a = self.args(&c.args, sc, cx)?;
        let v = self.apply_builtin(name, &a, loc)?;
        Ok(Some(v))
    }

    fn powi_exponent(&self, e: &syn::Expr, cx: &Ctx) -> R<i32> {
        let loc = (cx, e);
        match int_literal(e).and_then(|n| i32::try_from(n).ok()) {
            Some(n) if n.unsigned_abs() <= 64 => Ok(n),
            _ => Err(self.err(
                loc,
                "powi takes an integer literal exponent between -64 and 64",
                "not an integer literal",
            )),
        }
    }

    fn apply_builtin(&mut self, name: &str, a: &[Value], loc: impl At + Copy) -> R<Value> {
        let scalar = |s: &Self, v: &Value| s.expect_shape(v, Shape::Scalar, name, loc);
        Ok(match name {
            "vec2" | "vec3" => {
                for v in a {
                    scalar(self, v)?;
                }
                let shape = if name == "vec2" {
                    Shape::Vec2
                } else {
                    Shape::Vec3
                };
                Value::new(shape, a.iter().map(|v| v.c[0]).collect())
            }
            "mat3_rows" | "mat3_cols" => {
                for v in a {
                    self.expect_shape(v, Shape::Vec3, name, loc)?;
                }
                let mut c = Vec::with_capacity(9);
                for i in 0..3 {
                    for j in 0..3 {
                        c.push(if name == "mat3_rows" {
                            a[i].c[j]
                        } else {
                            a[j].c[i]
                        });
                    }
                }
                Value::new(Shape::Mat3, c)
            }
            "eye3" => {
                let (z, o) = (self.g.constant(0.0), self.g.constant(1.0));
                Value::new(
                    Shape::Mat3,
                    (0..9).map(|k| if k % 4 == 0 { o } else { z }).collect(),
                )
            }
            "dot" => {
                if !a[0].shape.is_vector() || a[0].shape != a[1].shape {
                    return Err(self.err(
                        loc,
                        format!(
                            "shape mismatch: dot takes two vectors of one size, given {} and {}",
                            a[0].shape.name(),
                            a[1].shape.name()
                        ),
                        "wrong shapes",
                    ));
                }
                Value::scalar(self.dot_ids(&a[0].c, &a[1].c))
            }
            "cross" => {
                self.expect_shape(&a[0], Shape::Vec3, name, loc)?;
                self.expect_shape(&a[1], Shape::Vec3, name, loc)?;
                self.cross(&a[0], &a[1])
            }
            "outer" => {
                self.expect_shape(&a[0], Shape::Vec3, name, loc)?;
                self.expect_shape(&a[1], Shape::Vec3, name, loc)?;
                let mut c = Vec::with_capacity(9);
                for i in 0..3 {
                    for j in 0..3 {
                        c.push(self.g.mul(a[0].c[i], a[1].c[j]));
                    }
                }
                Value::new(Shape::Mat3, c)
            }
            "norm" | "norm_squared" => {
                if !a[0].shape.is_vector() {
                    return Err(self.err(
                        loc,
                        format!(
                            "shape mismatch: {name} takes a vector, given a {}",
                            a[0].shape.name()
                        ),
                        "wrong shape",
                    ));
                }
                let sq = self.dot_ids(&a[0].c, &a[0].c);
                Value::scalar(if name == "norm" { self.g.sqrt(sq) } else { sq })
            }
            "perp" => {
                self.expect_shape(&a[0], Shape::Vec2, name, loc)?;
                let nx = self.g.neg(a[0].c[1]);
                Value::new(Shape::Vec2, vec![nx, a[0].c[0]])
            }
            "skew" => {
                self.expect_shape(&a[0], Shape::Vec3, name, loc)?;
                let [x, y, z] = [a[0].c[0], a[0].c[1], a[0].c[2]];
                let zero = self.g.constant(0.0);
                let (nx, ny, nz) = (self.g.neg(x), self.g.neg(y), self.g.neg(z));
                Value::new(Shape::Mat3, vec![zero, nz, y, z, zero, nx, ny, x, zero])
            }
            "transpose" => {
                self.expect_shape(&a[0], Shape::Mat3, name, loc)?;
                let m = &a[0].c;
                Value::new(
                    Shape::Mat3,
                    (0..9).map(|k| m[(k % 3) * 3 + k / 3]).collect(),
                )
            }
            "sqrt" | "sin" | "cos" | "abs" => {
                scalar(self, &a[0])?;
                Value::scalar(self.unary(name, a[0].c[0]))
            }
            _ => return Err(self.err(loc, format!("unknown function `{name}`"), "not defined")),
        })
    }

    fn unary(&mut self, name: &str, x: Id) -> Id {
        match name {
            "sqrt" => self.g.sqrt(x),
            "sin" => self.g.sin(x),
            "cos" => self.g.cos(x),
            _ => {
                let zero = self.g.constant(0.0);
                let c = self.g.cmp(CmpOp::Lt, x, zero);
                let n = self.g.neg(x);
                self.g.select(c, n, x)
            }
        }
    }

    pub fn cross(&mut self, a: &Value, b: &Value) -> Value {
        let (a, b) = (&a.c, &b.c);
        let mut comp = |i: usize, j: usize| {
            let p = self.g.mul(a[i], b[j]);
            let q = self.g.mul(a[j], b[i]);
            self.g.sub(p, q)
        };
        let c = vec![comp(1, 2), comp(2, 0), comp(0, 1)];
        Value::new(Shape::Vec3, c)
    }

    fn method(&mut self, m: &syn::ExprMethodCall, sc: &mut Scope, cx: &Ctx) -> R<Value> {
        let loc = (cx, m);
        let name = m.method.to_string();
        let recv = self.expr(&m.receiver, sc, cx)?;
        let want = match name.as_str() {
            "sqrt" | "sin" | "cos" | "abs" | "norm" | "norm_squared" | "transpose" | "perp"
            | "skew" => 0,
            "powi" | "dot" | "cross" | "col" => 1,
            _ => {
                return Err(self.err(
                    loc,
                    format!("unknown method `{name}`"),
                    "not a method of the language",
                ))
            }
        };
        if m.args.len() != want {
            return Err(self.err(
                loc,
                format!(
                    "`.{name}()` takes {want} argument(s), {} given",
                    m.args.len()
                ),
                "wrong number of arguments",
            ));
        }
        match name.as_str() {
            "powi" => {
                self.expect_shape(&recv, Shape::Scalar, "powi", loc)?;
                let n = self.powi_exponent(&m.args[0], cx)?;
                Ok(Value::scalar(self.g.powi(recv.c[0], n)))
            }
            "col" => {
                self.expect_shape(&recv, Shape::Mat3, "col", loc)?;
                match int_literal(&m.args[0]) {
                    Some(j @ 0..=2) => {
                        let j = j as usize;
                        Ok(Value::new(
                            Shape::Vec3,
                            vec![recv.c[j], recv.c[3 + j], recv.c[6 + j]],
                        ))
                    }
                    _ => Err(self.err(loc, "`.col(j)` takes a literal 0, 1 or 2", "bad column")),
                }
            }
            _ => {
                let mut a = vec![recv];
                a.extend(self.args(&m.args, sc, cx)?);
                self.apply_builtin(&name, &a, loc)
            }
        }
    }

    // ---------------------------------------------------------------- dt and grad

    fn dt_call(&mut self, c: &syn::ExprCall, sc: &mut Scope, cx: &Ctx) -> R<Value> {
        self.expect_arity(c, "dt", 1, cx)?;
        let loc = self.loc(cx, c);
        if !cx.in_system {
            return Err(self.err_help(
                loc,
                "dt() is only allowed in a system body",
                "inside a function",
                "functions are pure functions of their arguments; take dt() of the call in the system body",
            ));
        }
        let v = self.expr(&c.args[0], sc, cx)?;
        let c: Vec<Id> = v.c.iter().map(|&arg| self.defer(arg, loc)).collect();
        Ok(Value::new(v.shape, c))
    }

    /// A deferred `dt(arg)`, resolved once every state's dynamics is known.
    fn defer(&mut self, arg: Id, loc: Loc) -> Id {
        if self.g.as_const(arg).is_some() {
            return self.g.constant(0.0);
        }
        let live = self.g.live(&[arg]);
        let level = live
            .iter()
            .filter_map(|&id| match self.g.node(id) {
                Node::Deferred(k) => Some(self.deferred[k as usize].level),
                _ => None,
            })
            .max()
            .unwrap_or(0)
            + 1;
        let slot = self.deferred.len() as u32;
        self.deferred.push(DeferredInfo {
            arg,
            loc,
            status: DtStatus::Pending,
            level,
        });
        self.g.deferred(slot)
    }

    fn grad_call(&mut self, c: &syn::ExprCall, sc: &mut Scope, cx: &Ctx) -> R<Value> {
        self.expect_arity(c, "grad", 2, cx)?;
        let loc = self.loc(cx, c);
        let var_loc = self.loc(cx, &c.args[1]);
        let var = match &c.args[1] {
            syn::Expr::Path(p) => p.path.get_ident().map(|i| i.to_string()),
            _ => None,
        };
        let bound = var.as_ref().and_then(|v| sc.get(v).cloned());
        let wrt =
            match bound {
                Some(Bound {
                    value,
                    kind: Kind::FnParam | Kind::State(_),
                }) => value,
                _ => return Err(self.err_help(
                    var_loc,
                    "grad() differentiates with respect to a function argument or a state variable",
                    "not an argument or a state",
                    "wrap the expression in a function of this variable and call grad inside it",
                )),
            };
        let f = self.expr(&c.args[0], sc, cx)?;
        let f = if cx.in_system {
            self.resolve_value(&f)?
        } else {
            f
        };
        match (f.shape, wrt.shape) {
            (Shape::Scalar, _) => {
                let d = wrt.c.iter().map(|&x| self.partial(f.c[0], x)).collect();
                Ok(Value::new(wrt.shape, d))
            }
            (_, Shape::Scalar) => {
                let d = f.c.iter().map(|&y| self.partial(y, wrt.c[0])).collect();
                Ok(Value::new(f.shape, d))
            }
            _ => Err(self.err(loc, format!("grad of a {} by a {} would be a matrix of partials; only scalar-by-any and any-by-scalar are supported", f.shape.name(), wrt.shape.name()), "unsupported gradient")),
        }
    }

    /// ∂root/∂wrt, carrying piecewise tags.
    pub fn partial(&mut self, root: Id, wrt: Id) -> Id {
        let mut memo = HashMap::new();
        let d = diff::partial_memo(&mut self.g, root, wrt, &mut memo);
        self.follow_tags(&memo, 1);
        d
    }

    // ---------------------------------------------------------------- resolution of dt

    /// Replaces every deferred `dt` below `v` by its expansion.
    pub fn resolve_value(&mut self, v: &Value) -> R<Value> {
        let c =
            v.c.iter()
                .map(|&x| self.resolve_id(x))
                .collect::<R<Vec<Id>>>()?;
        Ok(Value::new(v.shape, c))
    }

    pub fn resolve_id(&mut self, root: Id) -> R<Id> {
        let pending: Vec<u32> = self
            .g
            .live(&[root])
            .into_iter()
            .filter_map(|id| match self.g.node(id) {
                Node::Deferred(k) => Some(k),
                _ => None,
            })
            .collect();
        if pending.is_empty() {
            return Ok(root);
        }
        for k in &pending {
            self.resolve_deferred(*k)?;
        }
        let resolved: HashMap<u32, Id> = pending
            .iter()
            .map(|&k| match self.deferred[k as usize].status {
                DtStatus::Done(id) => (k, id),
                _ => (k, root),
            })
            .collect();
        let mut leaf = |_: &mut Graph, n: Node| -> R<Option<Id>> {
            Ok(match n {
                Node::Deferred(k) => resolved.get(&k).copied(),
                _ => None,
            })
        };
        let mut memo = std::mem::take(&mut self.subst_memo);
        let r = diff::substitute(&mut self.g, root, &mut memo, &mut leaf);
        self.follow_tags(&memo, 0);
        self.subst_memo = memo;
        r
    }

    fn resolve_deferred(&mut self, k: u32) -> R<()> {
        let info = &self.deferred[k as usize];
        match info.status {
            DtStatus::Done(_) => return Ok(()),
            DtStatus::InProgress => return Err(self.loop_error(k)),
            DtStatus::Pending => {}
        }
        let (arg, loc) = (info.arg, info.loc);
        self.deferred[k as usize].status = DtStatus::InProgress;
        let arg = self.resolve_id(arg)?;
        let raw = self.tangent(arg, loc)?;
        let done = self.resolve_id(raw)?;
        self.deferred[k as usize].status = DtStatus::Done(done);
        self.check_size(loc)
    }

    fn loop_error(&self, k: u32) -> GenError {
        let info = &self.deferred[k as usize];
        let through: Vec<String> = self
            .states
            .iter()
            .filter(|s| match &s.dynamics {
                Some((d, _)) => self.g.any_reachable(d, |n| *n == Node::Deferred(k)),
                None => false,
            })
            .map(|s| format!("`{}`", s.name))
            .collect();
        let via = if through.is_empty() {
            String::new()
        } else {
            format!(" through the dynamics of {}", through.join(", "))
        };
        self.err_help(
            info.loc,
            format!("algebraic loop: this dt() needs its own value{via}"),
            "this dt() depends on itself",
            "an output cannot be differentiated along dynamics that use it (e.g. ω̇* may not depend on τ)",
        )
    }

    /// The total time derivative along the declared dynamics, memoised per node.
    fn tangent(&mut self, root: Id, loc: Loc) -> R<Id> {
        let inputs = self.inputs.clone();
        let mut memo = std::mem::take(&mut self.dt_memo);
        let states = &self.states;
        let refs = &mut self.refs;
        let new_inputs: &mut Vec<InputKind> = &mut Vec::new();
        let base = inputs.len();
        let prog = self.prog;
        let mut err: Option<GenError> = None;
        let mut leaf = |g: &mut Graph, n: Node| -> Result<Id, ()> {
            let Node::Input(slot) = n else {
                return Ok(g.constant(0.0));
            };
            let kind = if (slot as usize) < base {
                inputs[slot as usize]
            } else {
                new_inputs[slot as usize - base]
            };
            match kind {
                InputKind::Param(_) => Ok(g.constant(0.0)),
                InputKind::State(s, i) => match &states[s].dynamics {
                    Some((d, _)) => Ok(d[i]),
                    None => {
                        err = Some(prog.reporter().error(
                            loc,
                            format!(
                                "dt() needs the dynamics of state `{}`, which has none",
                                states[s].name
                            ),
                            "differentiated here",
                            Some(format!(
                                "declare `dynamics({}, …);` in the system body",
                                states[s].name
                            )),
                        ));
                        Err(())
                    }
                },
                InputKind::Reference { index, order, comp } => {
                    let r = &mut refs[index];
                    if order + 1 > r.max_order {
                        err = Some(prog.reporter().error(
                            loc,
                            format!(
                                "dt() needs derivative {} of the reference `{}`, but it supplies derivatives up to {}",
                                order + 1,
                                r.name,
                                r.max_order
                            ),
                            "differentiated here",
                            Some(format!("raise the order in `reference({})` if the trajectory can supply it", order + 1)),
                        ));
                        return Err(());
                    }
                    while r.jets.len() <= order + 1 {
                        let o = r.jets.len();
                        let jet: Vec<Id> = (0..r.shape.len())
                            .map(|c| {
                                let slot = (base + new_inputs.len()) as u32;
                                new_inputs.push(InputKind::Reference {
                                    index,
                                    order: o,
                                    comp: c,
                                });
                                g.input(slot)
                            })
                            .collect();
                        r.jets.push(jet);
                    }
                    Ok(r.jets[order + 1][comp])
                }
            }
        };
        let mut derived = Vec::new();
        let result = diff::tangent_factored(&mut self.g, root, &mut memo, &mut leaf, &mut derived);
        self.follow_tags(&memo, 1);
        self.follow_tags(&derived.into_iter().collect(), 1);
        self.dt_memo = memo;
        self.inputs.extend(new_inputs.iter().copied());
        match result {
            Ok(id) => Ok(id),
            Err(()) => Err(err.unwrap_or_else(|| self.err(loc, "dt() failed", "here"))),
        }
    }
}

/// An integer literal, possibly negated.
pub(super) fn int_literal(e: &syn::Expr) -> Option<i64> {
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
