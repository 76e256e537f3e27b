//! System blocks: declarations, dynamics and outputs, instantiated once per binding of the
//! system's aliases (position law × shaping set) into a self-contained graph.

use super::elab::{int_literal, Ctx, Elab, Elaborated, InputKind, Scope, Slot, R};
use super::elab::{Bound, Kind};
use super::items::{Program, SystemDef};
use super::smooth::{continuity, Continuity};
use super::{check_snake_case, Shape, Value};
use crate::error::Loc;
use crate::graph::{Graph, Id};
use std::collections::BTreeMap;

/// A parameter of an instance, in first-use order.
pub type ParamSlot = Slot;
/// A state variable with one input node per component.
pub type StateSlot = Slot;
/// A reference input and the derivatives of it that the outputs need (`jets[k]` for k ≤ order).
pub type RefSlot = Slot;

#[derive(Clone, Debug)]
pub struct Output {
    pub name: String,
    pub value: Value,
    /// `#[continuous]` (`Some(empty)`: every instance) or `#[continuous(m, …)]` (instances that
    /// bind one of the modules m).
    pub continuous: Option<Vec<String>>,
    pub loc: Loc,
    /// The command groups the output belongs to: `#[command]` puts it in the default group,
    /// `#[command(rates, torque)]` in named ones (one `eval_…_command` per group).
    pub commands: Vec<CommandGroup>,
    /// Filled in after resolution.
    pub continuity: Continuity,
    /// The output under each of the instance's specializations, in order (outputs of a
    /// command group only; `#[specialize]`).
    pub specialized: Vec<Value>,
    /// `#[verification]`: an output only tests read (a V̇ identity), emitted into the system's
    /// verification part (behind the generated crate's `verification` feature), not its `eval`.
    pub verification: bool,
}

/// A set of outputs emitted alone, in a function of its own that computes nothing else: what a
/// vehicle interface needs — the default group of `#[command]` (`Command`, `eval_command`) or
/// a named one of `#[command(torque)]` (`TorqueCommand`, `eval_torque_command`) — or one model
/// of an estimator, `#[model(process)]` (`ProcessModel`, `eval_process_model`).
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct CommandGroup {
    pub kind: GroupKind,
    /// `None`: the default group of `#[command]`.
    pub name: Option<String>,
}

/// What a group is, which its attribute says and its names carry.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum GroupKind {
    /// `#[command(…)]`: what a vehicle interface flies.
    Command,
    /// `#[model(…)]`: a model of an estimator (a process or measurement model and its
    /// Jacobians).
    Model,
}

impl GroupKind {
    /// The attribute, and the word of the group's names.
    pub fn word(self) -> &'static str {
        match self {
            GroupKind::Command => "command",
            GroupKind::Model => "model",
        }
    }
}

impl CommandGroup {
    /// The struct the group's function returns.
    pub fn struct_name(&self) -> String {
        let word = camel(self.kind.word());
        match &self.name {
            None => word,
            Some(g) => format!("{}{word}", camel(g)),
        }
    }

    /// The `f64` function; the `f32` one appends `_f32`.
    pub fn fn_name(&self) -> String {
        let word = self.kind.word();
        match &self.name {
            None => format!("eval_{word}"),
            Some(g) => format!("eval_{g}_{word}"),
        }
    }

    /// The constant holding the operations per call.
    pub fn ops_const(&self) -> String {
        let word = self.kind.word().to_uppercase();
        match &self.name {
            None => format!("{word}_OPERATIONS"),
            Some(g) => format!("{}_{word}_OPERATIONS", g.to_uppercase()),
        }
    }

    /// How the derivations write it.
    pub fn attribute(&self) -> String {
        let word = self.kind.word();
        match &self.name {
            None => format!("#[{word}]"),
            Some(g) => format!("#[{word}({g})]"),
        }
    }
}

fn camel(snake: &str) -> String {
    snake
        .split('_')
        .map(|w| {
            let mut c = w.chars();
            c.next()
                .map(|f| f.to_uppercase().chain(c).collect::<String>())
                .unwrap_or_default()
        })
        .collect()
}

impl Output {
    /// Whether the output is part of the command group `g`.
    pub fn in_group(&self, g: &CommandGroup) -> bool {
        self.commands.contains(g)
    }

    /// Whether this instance (with these alias bindings) must have the output continuous.
    pub fn requires_continuity(&self, bindings: &[(String, String)]) -> bool {
        match &self.continuous {
            None => false,
            Some(when) => when.is_empty() || bindings.iter().any(|(_, m)| when.contains(m)),
        }
    }
}

/// Sizes, for the report: nodes of the graph reachable from the dt() expansions of each depth.
#[derive(Clone, Debug, Default)]
pub struct InstanceStats {
    pub nodes_total: usize,
    pub nodes_live: usize,
    /// (dt nesting depth, nodes reachable from the outputs and expansions up to that depth).
    pub nodes_per_dt_level: Vec<(usize, usize)>,
}

/// One system × alias binding, ready to emit.
pub struct Instance {
    pub system: String,
    /// `bounded_thesis`, `linear`, … (the alias values that the instance uses, in order).
    pub variant: String,
    pub bindings: Vec<(String, String)>,
    pub doc: String,
    pub graph: Graph,
    pub inputs: Vec<InputKind>,
    pub params: Vec<ParamSlot>,
    pub states: Vec<StateSlot>,
    pub refs: Vec<RefSlot>,
    pub outputs: Vec<Output>,
    pub files: Vec<usize>,
    pub stats: InstanceStats,
    /// Which functions are emitted in `f32` too (the system's `#[f32]`).
    pub f32: super::F32,
    /// `#[f32(rates, …)]`: the command groups with `f32` twins (empty: all of them).
    pub f32_groups: Vec<String>,
    /// The system's `#[specialize(…)]`s: each command group has a twin per specialization.
    pub specializations: Vec<super::Specialization>,
    /// `#[flight(commands)]`: no flight `eval` (see [`Instance::has_flight_eval`]).
    pub commands_only: bool,
}

impl Instance {
    /// Whether the command group `g` has an `f32` twin.
    pub fn f32_group(&self, g: &CommandGroup) -> bool {
        self.f32.commands()
            && (self.f32_groups.is_empty()
                || g.name.as_ref().is_some_and(|n| self.f32_groups.contains(n)))
    }

    /// Whether some output is `#[verification]`: then the system has a verification part.
    pub fn has_verification(&self) -> bool {
        self.outputs.iter().any(|o| o.verification)
    }

    /// Whether the flight part has an `eval` of every output but the verification ones: not
    /// for `#[flight(commands)]`, whose users call the command groups (and the verification
    /// part's `eval` for every output).
    pub fn has_flight_eval(&self) -> bool {
        !self.commands_only
    }
}

/// Every instance of every system, in file and declaration order.
pub fn instantiate_all(prog: &Program) -> R<Vec<Instance>> {
    let mut out = Vec::new();
    for sys in &prog.systems {
        out.extend(instantiate(prog, sys)?);
    }
    Ok(out)
}

/// The instances of system number `index` of the program (in declaration order).
pub fn instantiate_system(prog: &Program, index: usize) -> R<Vec<Instance>> {
    instantiate(prog, &prog.systems[index])
}

fn check_alias_modules(prog: &Program, sys: &SystemDef) -> R<()> {
    for (_, modules) in &sys.aliases {
        for (m, loc) in modules {
            if !prog.modules.contains_key(m) {
                return Err(prog.reporter().error(
                    *loc,
                    format!("unknown module `{m}`"),
                    "no such module",
                    None,
                ));
            }
        }
    }
    Ok(())
}

/// All bindings of the aliases; a binding whose instance does not use an alias is kept once.
fn instantiate(prog: &Program, sys: &SystemDef) -> R<Vec<Instance>> {
    check_alias_modules(prog, sys)?;
    let mut combos: Vec<BTreeMap<String, String>> = vec![BTreeMap::new()];
    for (alias, modules) in &sys.aliases {
        let mut next = Vec::new();
        for c in &combos {
            for (m, _) in modules {
                let mut c = c.clone();
                c.insert(alias.clone(), m.clone());
                next.push(c);
            }
        }
        combos = next;
    }
    let mut out: Vec<Instance> = Vec::new();
    // Which slots of each specialization some instance has.
    let mut found: Vec<Vec<bool>> = sys
        .specializations
        .iter()
        .map(|s| vec![false; s.values.len()])
        .collect();
    for combo in combos {
        let mut inst = build(prog, sys, combo)?;
        if out.iter().any(|o| o.variant == inst.variant) {
            continue;
        }
        let seen = super::specialize::apply(&mut inst, &sys.specializations)
            .map_err(|e| super::specialize::error(&prog.files, e))?;
        for (f, s) in found.iter_mut().zip(seen) {
            for (a, b) in f.iter_mut().zip(s) {
                *a |= b;
            }
        }
        out.push(inst);
    }
    for (spec, f) in sys.specializations.iter().zip(&found) {
        if let Some(k) = f.iter().position(|hit| !hit) {
            let (slot, _, loc) = &spec.values[k];
            return Err(prog.reporter().error(
                *loc,
                format!(
                    "`{slot}` is neither a parameter nor a state that the outputs of `{}` read",
                    sys.name
                ),
                "unknown slot",
                None,
            ));
        }
    }
    Ok(out)
}

fn build(prog: &Program, sys: &SystemDef, aliases: BTreeMap<String, String>) -> R<Instance> {
    let mut e = Elab::new(prog, aliases, sys.loc.file).with_family(sys.family);
    let cx = Ctx {
        module: String::new(),
        file: sys.loc.file,
        in_system: true,
    };
    let mut sc = Scope::default();
    sc.push();
    let mut outputs: Vec<Output> = Vec::new();
    for stmt in &sys.body.stmts {
        statement(&mut e, stmt, &mut sc, &cx, sys, &mut outputs)?;
    }
    if outputs.is_empty() {
        return Err(e.err(
            sys.loc,
            format!("system `{}` declares no outputs", sys.name),
            "nothing to emit",
        ));
    }
    for o in &mut outputs {
        o.value = e.resolve_value(&o.value)?;
    }
    let roots: Vec<Vec<Id>> = outputs.iter().map(|o| o.value.c.clone()).collect();
    for (o, c) in outputs.iter_mut().zip(continuity(&mut e, &roots)) {
        o.continuity = c;
    }
    check_named_groups(prog, sys, &outputs)?;
    let inst = finish(e, sys, outputs)?;
    for o in &inst.outputs {
        if o.requires_continuity(&inst.bindings) && !o.continuity.is_continuous() {
            return Err(prog.reporter().error(
                o.loc,
                format!(
                    "`{}` must be continuous, but in `{}::{}` it is {}",
                    o.name,
                    inst.system,
                    inst.variant,
                    o.continuity.describe()
                ),
                "required to be continuous",
                Some(
                    "use a smoother shaping set for this output, or narrow #[continuous(…)]".into(),
                ),
            ));
        }
    }
    Ok(inst)
}

/// The command groups that `#[f32(…)]` and `#[specialize(name(…))]` name are groups of the
/// system's outputs.
fn check_named_groups(prog: &Program, sys: &SystemDef, outputs: &[Output]) -> R<()> {
    let exists = |g: &str| {
        outputs
            .iter()
            .flat_map(|o| &o.commands)
            .any(|c| c.kind == GroupKind::Command && c.name.as_deref() == Some(g))
    };
    let named = sys.f32_groups.iter().map(|(g, l)| (g, *l)).chain(
        sys.specializations
            .iter()
            .flat_map(|s| s.groups.iter().map(move |g| (g, s.loc))),
    );
    for (g, loc) in named {
        if !exists(g) {
            return Err(prog.reporter().error(
                loc,
                format!("`{g}` is not a command group of `{}`", sys.name),
                "no such group",
                Some("name a group of #[command(group)] outputs".into()),
            ));
        }
    }
    if let Some(loc) = sys.commands_only {
        let commands = outputs
            .iter()
            .flat_map(|o| &o.commands)
            .any(|c| c.kind == GroupKind::Command);
        if !commands || !outputs.iter().any(|o| o.verification) {
            return Err(prog.reporter().error(
                loc,
                format!(
                    "#[flight(commands)] leaves `{}` no `eval`: it needs command groups to fly and #[verification] outputs for its verification part's `eval`",
                    sys.name
                ),
                "no command group or no verification part",
                None,
            ));
        }
    }
    Ok(())
}

fn finish(e: Elab<'_>, sys: &SystemDef, outputs: Vec<Output>) -> R<Instance> {
    let roots: Vec<Id> = outputs
        .iter()
        .flat_map(|o| o.value.c.iter().copied())
        .collect();
    let Elaborated {
        graph,
        inputs,
        params,
        states,
        refs,
        files,
        used_aliases,
        aliases,
        stats,
    } = e.finish(&roots);
    let bindings: Vec<(String, String)> = sys
        .aliases
        .iter()
        .filter(|(a, _)| used_aliases.contains(a))
        .map(|(a, _)| (a.clone(), aliases[a].clone()))
        .collect();
    let variant = if bindings.is_empty() {
        "default".to_string()
    } else {
        bindings
            .iter()
            .map(|(_, m)| m.as_str())
            .collect::<Vec<_>>()
            .join("_")
    };
    Ok(Instance {
        system: sys.name.clone(),
        variant,
        bindings,
        doc: sys.doc.clone(),
        inputs,
        params,
        states,
        refs,
        outputs,
        files,
        stats,
        graph,
        f32: sys.f32,
        f32_groups: sys.f32_groups.iter().map(|(g, _)| g.clone()).collect(),
        specializations: sys.specializations.clone(),
        commands_only: sys.commands_only.is_some(),
    })
}

/// The declaration call of a `let` (`param()`, `state()`, `reference(n)`), if it is one.
fn declaration(init: &syn::Expr) -> Option<(&'static str, &syn::ExprCall)> {
    let syn::Expr::Call(c) = init else {
        return None;
    };
    let syn::Expr::Path(p) = &*c.func else {
        return None;
    };
    let id = p.path.get_ident()?.to_string();
    let kind = match id.as_str() {
        "param" => "param",
        "input" => "state",
        "state" => "state",
        "reference" => "reference",
        _ => return None,
    };
    Some((kind, c))
}

fn statement(
    e: &mut Elab<'_>,
    stmt: &syn::Stmt,
    sc: &mut Scope,
    cx: &Ctx,
    sys: &SystemDef,
    outputs: &mut Vec<Output>,
) -> R<()> {
    match stmt {
        syn::Stmt::Local(local) => {
            if let Some(init) = &local.init {
                if let Some((kind, call)) = declaration(&init.expr) {
                    return declare(e, local, kind, call, sc, cx, sys);
                }
            }
            e.local(local, sc, cx)
        }
        syn::Stmt::Expr(syn::Expr::Call(c), Some(_)) => {
            let name = match &*c.func {
                syn::Expr::Path(p) => p.path.get_ident().map(|i| i.to_string()),
                _ => None,
            };
            match name.as_deref() {
                Some("dynamics") => dynamics(e, c, sc, cx, None),
                Some("dynamics_in") => {
                    let flow = c.args.first().and_then(super::elab::flow_name);
                    match flow {
                        Some(flow) if c.args.len() == 3 => {
                            let rest = syn::ExprCall {
                                args: c.args.iter().skip(1).cloned().collect(),
                                ..c.clone()
                            };
                            dynamics(e, &rest, sc, cx, Some(&flow))
                        }
                        _ => {
                            let loc = e.loc(cx, c);
                            Err(e.err(
                                loc,
                                "`dynamics_in` takes a flow name, a state and its time derivative: `dynamics_in(ideal, v, a);`",
                                "malformed dynamics_in",
                            ))
                        }
                    }
                }
                Some("output") => output(e, c, sc, cx, outputs),
                _ => {
                    let loc = e.loc(cx, c);
                    Err(e.err(
                        loc,
                        "a statement of a system body is `let`, `dynamics(x, ẋ);`, `dynamics_in(flow, x, ẋ);` or `output(x);`",
                        "statement has no effect",
                    ))
                }
            }
        }
        _ => {
            let loc = e.loc(cx, stmt);
            Err(e.err(
                loc,
                "a statement of a system body is `let`, `dynamics(x, ẋ);`, `dynamics_in(flow, x, ẋ);` or `output(x);`",
                "not allowed in a system body",
            ))
        }
    }
}

fn declare(
    e: &mut Elab<'_>,
    local: &syn::Local,
    kind: &str,
    call: &syn::ExprCall,
    sc: &mut Scope,
    cx: &Ctx,
    sys: &SystemDef,
) -> R<()> {
    let (name, ty, nloc) = e.let_target(local, cx)?;
    let shape = ty.map_or(Shape::Scalar, |(s, _)| s);
    let cloc = e.loc(cx, call);
    let want_args = usize::from(kind == "reference");
    if call.args.len() != want_args {
        let msg = if kind == "reference" {
            "`reference(n)` takes the highest derivative the trajectory can supply".to_string()
        } else {
            format!("`{kind}()` takes no arguments")
        };
        return Err(e.err(cloc, msg, "wrong number of arguments"));
    }
    check_snake_case(&e.prog().reporter(), &name, nloc)?;
    if kind == "reference" && shape.elements().is_some() {
        let tloc = ty.map_or(nloc, |(_, l)| l);
        return Err(e.err(
            tloc,
            "a reference is the system's, not one per member",
            "an array reference",
        ));
    }
    if sc.get(&name).is_some() || e.is_state(&name) {
        return Err(e.err(
            nloc,
            format!("`{name}` is already defined"),
            "second definition",
        ));
    }
    let value = match kind {
        "param" => {
            let scalars =
                shape == Shape::Scalar || matches!(shape.elements(), Some((Shape::Scalar, _)));
            if !scalars {
                return Err(e.err(
                    nloc,
                    "parameters are scalars, or one scalar per member (`[f64; N]`)",
                    "expected f64",
                ));
            }
            let module = format!("#{}", sys.name);
            e.system_param(&module, &name, shape, nloc)?
        }
        "state" => {
            e.declare_state(name, shape, sc);
            return Ok(());
        }
        _ => {
            let order = int_literal(&call.args[0]).and_then(|n| usize::try_from(n).ok());
            let Some(max_order) = order.filter(|&n| n <= 16) else {
                let aloc = e.loc(cx, &call.args[0]);
                return Err(e.err(
                    aloc,
                    "`reference(n)` takes an integer literal from 0 to 16",
                    "not a derivative order",
                ));
            };
            e.declare_reference(name, shape, max_order, sc);
            return Ok(());
        }
    };
    sc.bind(
        name,
        Bound {
            value,
            kind: Kind::Local,
        },
    );
    Ok(())
}

/// `dynamics(x, ẋ)`, or with `flow` the rest of `dynamics_in(flow, x, ẋ)`.
fn dynamics(
    e: &mut Elab<'_>,
    c: &syn::ExprCall,
    sc: &mut Scope,
    cx: &Ctx,
    flow: Option<&str>,
) -> R<()> {
    let loc = e.loc(cx, c);
    if c.args.len() != 2 {
        return Err(e.err(
            loc,
            format!(
                "`dynamics` takes 2 arguments (the state and its time derivative), {} given",
                c.args.len()
            ),
            "wrong number of arguments",
        ));
    }
    let target_loc = e.loc(cx, &c.args[0]);
    let name = match &c.args[0] {
        syn::Expr::Path(p) => p.path.get_ident().map(|i| i.to_string()),
        _ => None,
    };
    let index = match name.as_deref().and_then(|n| sc.get(n)) {
        Some(Bound {
            kind: Kind::State(i),
            ..
        }) => *i,
        _ => {
            return Err(e.err(
                target_loc,
                "the first argument of `dynamics` is a state variable",
                "not a state",
            ))
        }
    };
    let previous = match flow {
        None => e.state(index).dynamics,
        Some(f) => e.flow_dynamics(f, index),
    };
    if let Some(prev) = previous {
        let (l, _) = e.prog().files[prev.file].line_col(prev.start);
        return Err(e.err_help(
            target_loc,
            format!(
                "the dynamics of `{}` are declared twice",
                e.state(index).slot.name
            ),
            "second declaration",
            format!("first declared on line {l}"),
        ));
    }
    let v = e.expr(&c.args[1], sc, cx)?;
    if v.shape != e.state(index).slot.shape {
        let s = e.state(index).slot;
        return Err(e.err(
            loc,
            format!(
                "shape mismatch: `{}` is a {} but its derivative is a {}",
                s.name,
                s.shape.name(),
                v.shape.name()
            ),
            "derivative of the wrong shape",
        ));
    }
    match flow {
        None => e.set_dynamics(index, v.c, loc),
        Some(f) => e.set_flow_dynamics(f, index, v.c, loc),
    }
    Ok(())
}

/// The attributes an `output(…)` statement takes.
const OUTPUT_ATTRIBUTES: [&str; 4] = ["command", "model", "continuous", "verification"];

fn output(
    e: &mut Elab<'_>,
    c: &syn::ExprCall,
    sc: &mut Scope,
    cx: &Ctx,
    outputs: &mut Vec<Output>,
) -> R<()> {
    let loc = e.loc(cx, c);
    if c.args.len() != 1 {
        return Err(e.err(
            loc,
            format!(
                "`output` takes 1 argument (a name bound by `let`), {} given",
                c.args.len()
            ),
            "wrong number of arguments",
        ));
    }
    let aloc = e.loc(cx, &c.args[0]);
    let name = match &c.args[0] {
        syn::Expr::Path(p) => p.path.get_ident().map(|i| i.to_string()),
        _ => None,
    };
    let Some(name) = name else {
        return Err(e.err(aloc, "`output` takes a name bound by `let`", "not a name"));
    };
    let Some(b) = sc.get(&name) else {
        return Err(e.err(aloc, format!("unknown name `{name}`"), "not defined here"));
    };
    check_snake_case(&e.prog().reporter(), &name, aloc)?;
    if outputs.iter().any(|o| o.name == name) {
        return Err(e.err(aloc, format!("`{name}` is output twice"), "second output"));
    }
    let value = b.value.clone();
    if let Some(a) = c
        .attrs
        .iter()
        .find(|a| !OUTPUT_ATTRIBUTES.iter().any(|w| a.path().is_ident(w)))
    {
        return Err(e.err_help(
            e.loc(cx, a),
            "unknown attribute of an output",
            "not an output attribute",
            format!("an output takes #[{}]", OUTPUT_ATTRIBUTES.join("], #[")),
        ));
    }
    let continuous = continuity_requirement(e, c, cx)?;
    let commands = command_groups(e, c, cx)?;
    let verification = c.attrs.iter().any(|a| a.path().is_ident("verification"));
    if verification && !commands.is_empty() {
        return Err(e.err(
            aloc,
            format!("`{name}` is both in a group and #[verification]"),
            "a command flies; a verification output does not",
        ));
    }
    outputs.push(Output {
        name,
        value,
        continuous,
        loc: aloc,
        commands,
        continuity: Continuity::default(),
        specialized: Vec::new(),
        verification,
    });
    Ok(())
}

/// `#[command]`, `#[command(group, …)]` or `#[model(group, …)]` on an `output(…)` statement.
fn command_groups(e: &Elab<'_>, c: &syn::ExprCall, cx: &Ctx) -> R<Vec<CommandGroup>> {
    let mut groups = Vec::new();
    for kind in [GroupKind::Command, GroupKind::Model] {
        let word = kind.word();
        for attr in c.attrs.iter().filter(|a| a.path().is_ident(word)) {
            let loc = e.loc(cx, attr);
            if matches!(attr.meta, syn::Meta::Path(_)) {
                if kind == GroupKind::Model {
                    return Err(e.err(
                        loc,
                        "a model is named, as in #[model(process)]",
                        "which model?",
                    ));
                }
                groups.push(CommandGroup { kind, name: None });
                continue;
            }
            let mut names = Vec::new();
            let parsed = attr.parse_nested_meta(|m| {
                match m.path.get_ident() {
                    Some(id) => names.push(id.to_string()),
                    None => return Err(m.error("expected a group name")),
                }
                Ok(())
            });
            if let Err(err) = parsed {
                return Err(e.err(
                    loc,
                    format!("malformed #[{word}(…)]: {err}"),
                    "expected group names",
                ));
            }
            for n in names {
                check_snake_case(&e.prog().reporter(), &n, loc)?;
                groups.push(CommandGroup {
                    kind,
                    name: Some(n),
                });
            }
        }
    }
    groups.sort();
    groups.dedup();
    Ok(groups)
}

/// `#[continuous]` or `#[continuous(module, …)]` on an `output(…)` statement.
fn continuity_requirement(e: &Elab<'_>, c: &syn::ExprCall, cx: &Ctx) -> R<Option<Vec<String>>> {
    let Some(attr) = c.attrs.iter().find(|a| a.path().is_ident("continuous")) else {
        return Ok(None);
    };
    if matches!(attr.meta, syn::Meta::Path(_)) {
        return Ok(Some(Vec::new()));
    }
    let mut modules = Vec::new();
    let parsed = attr.parse_nested_meta(|m| {
        if let Some(id) = m.path.get_ident() {
            modules.push(id.to_string());
        }
        Ok(())
    });
    match parsed {
        Ok(()) => Ok(Some(modules)),
        Err(err) => {
            let loc = e.loc(cx, attr);
            Err(e.err(
                loc,
                format!("malformed #[continuous(…)]: {err}"),
                "expected module names",
            ))
        }
    }
}
