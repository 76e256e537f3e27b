//! `dt`, `grad`, `jacobian` and `directional`: deferred time derivatives, their resolution along the dynamics with the
//! algebraic-loop check, and partial derivatives.

use super::scope::{Bound, Kind, Scope};
use super::{Ctx, DeferredInfo, DtStatus, Elab, InputKind, Slot, R};
use crate::diff;
use crate::error::{GenError, Loc};
use crate::graph::{Graph, Id, Node};
use crate::lang::items::Program;
use crate::lang::{Shape, Value};
use rustc_hash::{FxHashMap as HashMap, FxHashSet as HashSet};
use std::collections::BTreeMap;

impl Elab<'_> {
    pub(super) fn dt_call(&mut self, c: &syn::ExprCall, sc: &mut Scope, cx: &Ctx) -> R<Value> {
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
        let c: Vec<Id> = v.c.iter().map(|&arg| self.defer(arg, loc, None)).collect();
        Ok(Value::new(v.shape, c))
    }

    /// `dt_in(flow, e)`: the time derivative of e along the named flow of `dynamics_in`, whose
    /// rates replace the system's own for the states it declares.
    pub(super) fn dt_in_call(&mut self, c: &syn::ExprCall, sc: &mut Scope, cx: &Ctx) -> R<Value> {
        self.expect_arity(c, "dt_in", 2, cx)?;
        let loc = self.loc(cx, c);
        if !cx.in_system {
            return Err(self.err_help(
                loc,
                "dt_in() is only allowed in a system body",
                "inside a function",
                "take dt_in() of the call in the system body",
            ));
        }
        let flow = flow_name(&c.args[0]).ok_or_else(|| {
            self.err(
                self.loc(cx, &c.args[0]),
                "the first argument of `dt_in` names a flow, as in `dt_in(ideal, e)`",
                "not a flow name",
            )
        })?;
        let v = self.expr(&c.args[1], sc, cx)?;
        let c: Vec<Id> =
            v.c.iter()
                .map(|&arg| self.defer(arg, loc, Some(flow.clone())))
                .collect();
        Ok(Value::new(v.shape, c))
    }

    /// A deferred `dt(arg)` (or `dt_in(flow, arg)`), resolved once every state's dynamics is
    /// known.
    fn defer(&mut self, arg: Id, loc: Loc, flow: Option<String>) -> Id {
        if self.g.as_const(arg).is_some() {
            return self.g.constant(0.0);
        }
        // The deepest `dt` below `arg`, by a walk of its subgraph only (`Graph::live` scans
        // every node of the instance, once per `dt` of every component).
        let mut seen: HashSet<Id> = HashSet::default();
        let mut stack = vec![arg];
        let mut deepest = 0;
        while let Some(id) = stack.pop() {
            if !seen.insert(id) {
                continue;
            }
            match self.g.node(id) {
                Node::Deferred(k) => deepest = deepest.max(self.deferred[k as usize].level),
                n => stack.extend(n.children()),
            }
        }
        let level = deepest + 1;
        let slot = self.deferred.len() as u32;
        self.deferred.push(DeferredInfo {
            arg,
            loc,
            status: DtStatus::Pending,
            level,
            flow,
        });
        self.g.deferred(slot)
    }

    pub(super) fn grad_call(&mut self, c: &syn::ExprCall, sc: &mut Scope, cx: &Ctx) -> R<Value> {
        self.expect_arity(c, "grad", 2, cx)?;
        let loc = self.loc(cx, c);
        let wrt = self.variable(&c.args[1], sc, cx, "grad")?;
        let f = self.resolved_arg(&c.args[0], sc, cx)?;
        match (f.shape, wrt.shape) {
            (Shape::Scalar, _) | (_, Shape::Scalar) => Ok(self.partials(&f, &wrt)),
            _ => Err(self.err_help(
                loc,
                format!(
                    "grad of a {} by a {} is a matrix of partials: jacobian(e, x)",
                    f.shape.name(),
                    wrt.shape.name()
                ),
                "not a gradient",
                "write `jacobian(e, x)` for the matrix ∂e/∂x (a Mat3 for a Vec3 by a Vec3)",
            )),
        }
    }

    /// `jacobian(e, x)`: the matrix of partials ∂eᵢ/∂xⱼ, row i for component i of e (a Mat3
    /// for a Vec3 by a Vec3, row-major like every Mat3); by a scalar, or of a scalar, it is
    /// `grad`. The estimator's models (`derivations/rope_estimator.rs`) are written with it.
    pub(super) fn jacobian_call(
        &mut self,
        c: &syn::ExprCall,
        sc: &mut Scope,
        cx: &Ctx,
    ) -> R<Value> {
        self.expect_arity(c, "jacobian", 2, cx)?;
        let loc = self.loc(cx, c);
        let wrt = self.variable(&c.args[1], sc, cx, "jacobian")?;
        let f = self.resolved_arg(&c.args[0], sc, cx)?;
        match (f.shape, wrt.shape) {
            (Shape::Scalar, _) | (_, Shape::Scalar) | (Shape::Vec3, Shape::Vec3) => {
                Ok(self.partials(&f, &wrt))
            }
            _ => Err(self.err_help(
                loc,
                format!(
                    "the jacobian of a {} by a {} has no type in the language (f64, Vec2, Vec3, Mat3)",
                    f.shape.name(),
                    wrt.shape.name()
                ),
                "no matrix of this shape",
                "take it by the components: `grad(e.x, x)` for a row, `grad(e, x.x)` for a column",
            )),
        }
    }

    /// ∂f/∂x of the shapes `grad` and `jacobian` accept: component i·dim(x) + j is ∂fᵢ/∂xⱼ.
    /// Forward mode, one sweep per component of x (seeded 1 there), whose memo every
    /// component of f shares; hash-consing shares what the sweeps have in common.
    fn partials(&mut self, f: &Value, wrt: &Value) -> Value {
        let shape = match (f.shape, wrt.shape) {
            (Shape::Scalar, s) | (s, Shape::Scalar) => s,
            _ => Shape::Mat3,
        };
        let mut d = vec![Id(0); f.c.len() * wrt.c.len()];
        for (j, &x) in wrt.c.iter().enumerate() {
            let mut memo = HashMap::default();
            for (i, &y) in f.c.iter().enumerate() {
                d[i * wrt.c.len() + j] = diff::partial_memo(&mut self.g, y, x, &mut memo);
            }
        }
        Value::new(shape, d)
    }

    /// `directional(expr, x, d)`: (∂expr/∂x)·d, the derivative of expr along the direction d
    /// of x, in one forward sweep. Where only one component of a gradient is needed, e.g.
    /// r_lᵀ∂V/∂v_l in the quadrotor chain's coupling, this is a third of `dot(r_l, grad(V, v_l))`.
    /// `directional(e, x, d)`, or `directional(e, x₁, d₁, x₂, d₂, …)` = Σᵢ (∂e/∂xᵢ)·dᵢ: one
    /// forward sweep with every xᵢ seeded by its dᵢ.
    pub(super) fn directional_call(
        &mut self,
        c: &syn::ExprCall,
        sc: &mut Scope,
        cx: &Ctx,
    ) -> R<Value> {
        if c.args.len() < 3 || c.args.len().is_multiple_of(2) {
            let loc = self.loc(cx, c);
            return Err(self.err(
                loc,
                format!(
                    "`directional` takes an expression and variable–direction pairs (3, 5, … arguments), {} given",
                    c.args.len()
                ),
                "wrong number of arguments",
            ));
        }
        let mut seeds: HashMap<Id, Id> = HashMap::default();
        for pair in 0..(c.args.len() - 1) / 2 {
            let (var, dir_arg) = (&c.args[1 + 2 * pair], &c.args[2 + 2 * pair]);
            let wrt = self.variable(var, sc, cx, "directional")?;
            let dir = self.resolved_arg(dir_arg, sc, cx)?;
            if dir.shape != wrt.shape {
                let loc = self.loc(cx, dir_arg);
                return Err(self.err(
                    loc,
                    format!(
                        "the direction is a {} but the variable is a {}",
                        dir.shape.name(),
                        wrt.shape.name()
                    ),
                    "direction of another shape",
                ));
            }
            for (&x, &d) in wrt.c.iter().zip(&dir.c) {
                if seeds.insert(x, d).is_some() {
                    let loc = self.loc(cx, var);
                    return Err(self.err(
                        loc,
                        "this variable is already given a direction",
                        "second direction",
                    ));
                }
            }
        }
        let f = self.resolved_arg(&c.args[0], sc, cx)?;
        let mut memo = HashMap::default();
        let d =
            f.c.iter()
                .map(|&y| diff::directional(&mut self.g, y, &seeds, &mut memo))
                .collect();
        Ok(Value::new(f.shape, d))
    }

    /// A variable argument of `grad` or `directional`: a function argument or a state.
    fn variable(&mut self, arg: &syn::Expr, sc: &mut Scope, cx: &Ctx, name: &str) -> R<Value> {
        let var_loc = self.loc(cx, arg);
        let var = match arg {
            syn::Expr::Path(p) => p.path.get_ident().map(|i| i.to_string()),
            _ => None,
        };
        match var.as_ref().and_then(|v| sc.get(v).cloned()) {
            Some(Bound {
                value,
                kind: Kind::FnParam | Kind::State(_),
            }) => Ok(value),
            _ => Err(self.err_help(
                var_loc,
                format!("{name}() differentiates with respect to a function argument or a state variable"),
                "not an argument or a state",
                format!("wrap the expression in a function of this variable and call {name} inside it"),
            )),
        }
    }

    /// An argument with every deferred `dt` below it expanded (in a system body), so that its
    /// derivatives see through them.
    fn resolved_arg(&mut self, e: &syn::Expr, sc: &mut Scope, cx: &Ctx) -> R<Value> {
        let f = self.expr(e, sc, cx)?;
        if cx.in_system {
            self.resolve_value(&f)
        } else {
            Ok(f)
        }
    }

    // ---------------------------------------------------------------- resolution of dt

    /// Replaces every deferred `dt` below `v` by its expansion.
    pub(crate) fn resolve_value(&mut self, v: &Value) -> R<Value> {
        let c =
            v.c.iter()
                .map(|&x| self.resolve_id(x))
                .collect::<R<Vec<Id>>>()?;
        Ok(Value::new(v.shape, c))
    }

    fn resolve_id(&mut self, root: Id) -> R<Id> {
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
        let flow = match &info.flow {
            None => None,
            Some(name) => Some(self.flows.iter().position(|f| &f.name == name).ok_or_else(
                || {
                    self.err_help(
                        loc,
                        format!("no `dynamics_in({name}, …)` declares the flow `{name}`"),
                        "unknown flow",
                        format!("declare the rates of the flow, e.g. `dynamics_in({name}, v, a);`"),
                    )
                },
            )?),
        };
        self.deferred[k as usize].status = DtStatus::InProgress;
        let arg = self.resolve_id(arg)?;
        let raw = self.tangent(arg, loc, flow)?;
        let done = self.resolve_id(raw)?;
        self.deferred[k as usize].status = DtStatus::Done(done);
        self.check_size(loc)
    }

    fn loop_error(&self, k: u32) -> GenError {
        let info = &self.deferred[k as usize];
        let reaches = |d: &[Id]| self.g.any_reachable(d, |n| *n == Node::Deferred(k));
        let mut through: Vec<String> = self
            .states
            .iter()
            .zip(&self.dynamics)
            .filter(|(_, d)| d.as_ref().is_some_and(|(d, _)| reaches(d)))
            .map(|(s, _)| format!("`{}`", s.name))
            .collect();
        for f in &self.flows {
            for (&s, (d, _)) in &f.dynamics {
                if reaches(d) {
                    through.push(format!("`{}` in flow `{}`", self.states[s].name, f.name));
                }
            }
        }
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

    /// The total time derivative along the declared dynamics (with those of flow `flow` in
    /// place of the system's own where it declares them), memoised per node and flow.
    fn tangent(&mut self, root: Id, loc: Loc, flow: Option<usize>) -> R<Id> {
        let mut memo = match flow {
            None => std::mem::take(&mut self.dt_memo),
            Some(f) => std::mem::take(&mut self.flows[f].memo),
        };
        let empty = BTreeMap::new();
        let mut rates = Rates {
            prog: self.prog,
            loc,
            inputs: &mut self.inputs,
            states: &self.states,
            dynamics: &self.dynamics,
            overlay: flow.map_or(&empty, |f| &self.flows[f].dynamics),
            refs: &mut self.refs,
        };
        let mut leaf = |g: &mut Graph, n: Node| rates.of(g, n);
        let result = diff::tangent_factored(&mut self.g, root, &mut memo, &mut leaf);
        match flow {
            None => self.dt_memo = memo,
            Some(f) => self.flows[f].memo = memo,
        }
        result
    }

    /// For each `dt` nesting depth, the nodes reachable from the expansions up to that depth.
    pub(super) fn nodes_per_dt_level(&self) -> Vec<(usize, usize)> {
        let max_level = self.deferred.iter().map(|d| d.level).max().unwrap_or(0);
        (1..=max_level)
            .map(|level| {
                let ids: Vec<Id> = self
                    .deferred
                    .iter()
                    .filter(|d| d.level <= level)
                    .filter_map(|d| match d.status {
                        DtStatus::Done(id) => Some(id),
                        _ => None,
                    })
                    .collect();
                (level, self.g.live(&ids).len())
            })
            .collect()
    }
}

/// The rate of each input leaf along the dynamics, while a tangent is taken: a parameter's is
/// 0, a state's its declared dynamics, a reference's the next derivative of its jet.
struct Rates<'a> {
    prog: &'a Program,
    /// The `dt` being resolved, for errors.
    loc: Loc,
    inputs: &'a mut Vec<InputKind>,
    states: &'a [Slot],
    dynamics: &'a [Option<(Vec<Id>, Loc)>],
    /// The rates of a named flow, which take precedence.
    overlay: &'a BTreeMap<usize, (Vec<Id>, Loc)>,
    refs: &'a mut [Slot],
}

impl Rates<'_> {
    fn of(&mut self, g: &mut Graph, n: Node) -> R<Id> {
        // Placeholders and deferred nodes are gone by the time a `dt` is resolved.
        let Node::Input(slot) = n else {
            return Ok(g.constant(0.0));
        };
        match self.inputs[slot as usize] {
            InputKind::Param(..) => Ok(g.constant(0.0)),
            InputKind::State(s, i) => self.state(s, i),
            InputKind::Reference { index, order, comp } => self.reference(g, index, order, comp),
        }
    }

    fn state(&self, s: usize, i: usize) -> R<Id> {
        if let Some((d, _)) = self.overlay.get(&s) {
            return Ok(d[i]);
        }
        match &self.dynamics[s] {
            Some((d, _)) => Ok(d[i]),
            None => {
                let name = &self.states[s].name;
                Err(self.prog.reporter().error(
                    self.loc,
                    format!("dt() needs the dynamics of state `{name}`, which has none"),
                    "differentiated here",
                    Some(format!("declare `dynamics({name}, …);` in the system body")),
                ))
            }
        }
    }

    /// Derivative `order + 1` of component `comp` of reference `index`; its input nodes are
    /// created when a `dt` first needs them, so an instance asks only for what it uses.
    fn reference(&mut self, g: &mut Graph, index: usize, order: usize, comp: usize) -> R<Id> {
        let r = &mut self.refs[index];
        if order + 1 > r.order {
            return Err(self.prog.reporter().error(
                self.loc,
                format!(
                    "dt() needs derivative {} of the reference `{}`, but it supplies derivatives up to {}",
                    order + 1,
                    r.name,
                    r.order
                ),
                "differentiated here",
                Some(format!(
                    "raise the order in `reference({})` if the trajectory can supply it",
                    order + 1
                )),
            ));
        }
        while r.jets.len() <= order + 1 {
            let o = r.jets.len();
            let jet: Vec<Id> = (0..r.shape.len())
                .map(|c| {
                    let slot = self.inputs.len() as u32;
                    self.inputs.push(InputKind::Reference {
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

/// The flow named by the first argument of `dt_in` / `dynamics_in`: a plain identifier.
pub(crate) fn flow_name(e: &syn::Expr) -> Option<String> {
    match e {
        syn::Expr::Path(p) => p.path.get_ident().map(|i| i.to_string()),
        _ => None,
    }
}
