//! Smoothness: for every output, which piecewise functions it uses to which derivative order,
//! and whether each used derivative is continuous at each breakpoint.
//!
//! Every `if` of a function body is marked when it is built (over the function's placeholders);
//! the graph carries the mark ([`crate::graph::Piece`]): substitution keeps it and each
//! derivative raises its order. An output that contains a
//! select of order k of function F jumps wherever the k-th derivatives of F's two branches differ
//! at the breakpoint, which is checked on F's own body.

use super::elab::Elab;
use crate::graph::{Id, Node, Piece};
use rustc_hash::FxHashMap as HashMap;
use std::collections::{BTreeMap, BTreeSet};

/// Values at which the other arguments of a multi-argument piecewise function are sampled.
const SAMPLES: [f64; 5] = [0.37, -1.21, 2.9, -0.05, 7.3];
/// Relative size of a jump below which the derivative counts as continuous.
pub const JUMP_TOLERANCE: f64 = 1e-12;

/// A jump of the `order`-th derivative of `func` at `var` = `at`.
#[derive(Clone, Debug, PartialEq)]
pub struct Jump {
    pub func: String,
    pub var: String,
    pub at: f64,
    pub order: u32,
    pub size: f64,
}

/// The continuity of one output.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Continuity {
    pub jumps: Vec<Jump>,
    /// Piecewise functions whose conditions are not `argument <op> constant` (not checked).
    pub unchecked: Vec<String>,
    /// The highest derivative order of each piecewise function that the output uses.
    pub orders: BTreeMap<String, u32>,
    /// Where each piecewise function it uses switches: (argument, value) of every
    /// `argument <op> constant` in the function's conditions.
    pub breakpoints: BTreeMap<String, Vec<(String, f64)>>,
}

impl Continuity {
    pub fn is_continuous(&self) -> bool {
        self.jumps.is_empty()
    }

    /// The piecewise functions used and to which derivative: `thesis::sigma to d³, omega_1 to d¹`.
    pub fn describe_orders(&self) -> String {
        let parts: Vec<String> = self
            .orders
            .iter()
            .map(|(f, &o)| {
                format!(
                    "{f} to {}",
                    if o == 0 {
                        "d⁰".to_string()
                    } else {
                        derivative(o).trim_end().to_string()
                    }
                )
            })
            .collect();
        if parts.is_empty() {
            "no piecewise functions".into()
        } else {
            format!("uses {}", parts.join(", "))
        }
    }

    /// `continuous` or `discontinuous at s = …, … in d³ thesis::sigma; …`.
    pub fn describe(&self) -> String {
        if self.jumps.is_empty() {
            let mut s = "continuous".to_string();
            if !self.unchecked.is_empty() {
                s += &format!(" (not checked: {})", self.unchecked.join(", "));
            }
            return s;
        }
        let mut groups: BTreeMap<(String, u32, String), Vec<f64>> = BTreeMap::new();
        for j in &self.jumps {
            groups
                .entry((j.func.clone(), j.order, j.var.clone()))
                .or_default()
                .push(j.at);
        }
        let parts: Vec<String> = groups
            .into_iter()
            .map(|((func, order, var), mut at)| {
                at.sort_by(f64::total_cmp);
                at.dedup();
                let at: Vec<String> = at.iter().map(|a| format!("{a}")).collect();
                format!(
                    "at {var} = {} in {}{func}",
                    at.join(", "),
                    derivative(order)
                )
            })
            .collect();
        format!("discontinuous {}", parts.join("; "))
    }
}

fn derivative(order: u32) -> String {
    const SUP: [&str; 10] = ["⁰", "¹", "²", "³", "⁴", "⁵", "⁶", "⁷", "⁸", "⁹"];
    match order {
        0 => String::new(),
        n => {
            let digits: String = n
                .to_string()
                .chars()
                .map(|c| SUP[c.to_digit(10).unwrap_or(0) as usize])
                .collect();
            format!("d{digits} ")
        }
    }
}

/// The breakpoints of a condition: (placeholder, constant) for each `x <op> c`; `None` if some
/// comparison is not of that form.
fn breakpoints(e: &Elab<'_>, cond: Id, syms: &[Id], out: &mut Vec<(Id, f64)>) -> Option<()> {
    let g = e.graph();
    match g.node(cond) {
        Node::And(a, b) | Node::Or(a, b) => {
            breakpoints(e, a, syms, out)?;
            breakpoints(e, b, syms, out)
        }
        Node::Not(a) => breakpoints(e, a, syms, out),
        Node::Bool(_) => Some(()),
        Node::Cmp(_, x, y) => {
            let pair = match (g.as_const(x), g.as_const(y)) {
                (None, Some(c)) if syms.contains(&x) => (x, c),
                (Some(c), None) if syms.contains(&y) => (y, c),
                _ => return None,
            };
            out.push(pair);
            Some(())
        }
        _ => None,
    }
}

/// Every partial derivative of total order `order` of `root` with respect to `syms`.
fn partials_of_order(e: &mut Elab<'_>, root: Id, syms: &[Id], order: u32) -> Vec<Id> {
    let mut level: BTreeSet<Id> = BTreeSet::from([root]);
    for _ in 0..order {
        let mut next = BTreeSet::new();
        for &d in &level {
            for &s in syms {
                next.insert(crate::diff::partial(e.graph_mut(), d, s));
            }
        }
        level = next;
    }
    level.into_iter().collect()
}

/// A function's name as the report writes it: `module::name`, or `name` at the top level.
fn function_name((module, name): &(String, String)) -> String {
    if module.is_empty() {
        name.clone()
    } else {
        format!("{module}::{name}")
    }
}

/// The name of each placeholder of a function (`s`, or `v[1]` for a component).
fn argument_names(e: &Elab<'_>, key: &(String, String), syms: &[Id]) -> HashMap<Id, String> {
    let def = &e.prog().fns[key];
    let mut names: HashMap<Id, String> = HashMap::default();
    let mut k = 0;
    for (pname, shape, _) in &def.params {
        for c in 0..shape.len() {
            let n = if shape.len() == 1 {
                pname.clone()
            } else {
                format!("{pname}[{c}]")
            };
            names.insert(syms[k], n);
            k += 1;
        }
    }
    names
}

/// The breakpoints of one piecewise node, by argument name (none if a condition is not of the
/// form `argument <op> constant`).
fn piece_breakpoints(e: &Elab<'_>, piece: &Piece) -> Vec<(String, f64)> {
    let Some((key, syms)) = e.function(piece.func) else {
        return Vec::new();
    };
    let Node::Select(cond, _, _) = e.graph().node(piece.origin) else {
        return Vec::new();
    };
    let mut points = Vec::new();
    if breakpoints(e, cond, syms, &mut points).is_none() {
        return Vec::new();
    }
    let names = argument_names(e, key, syms);
    points
        .into_iter()
        .map(|(x, at)| (names.get(&x).cloned().unwrap_or_else(|| "x".into()), at))
        .collect()
}

/// Checks one piecewise node: the jumps of its `order`-th derivatives.
fn check_piece(e: &mut Elab<'_>, piece: &Piece) -> (Vec<Jump>, bool) {
    let Some((key, syms)) = e.function(piece.func) else {
        return (Vec::new(), false);
    };
    let (key, syms) = (key.clone(), syms.to_vec());
    let Node::Select(cond, a, b) = e.graph().node(piece.origin) else {
        return (Vec::new(), false);
    };
    let mut points = Vec::new();
    if breakpoints(e, cond, &syms, &mut points).is_none() {
        return (Vec::new(), false);
    }
    let names = argument_names(e, &key, &syms);
    let func = function_name(&key);
    let da = partials_of_order(e, a, &syms, piece.order);
    let db = partials_of_order(e, b, &syms, piece.order);
    let g = e.graph();
    let mut jumps = Vec::new();
    for (x, at) in points {
        let x_node = g.node(x);
        let mut worst = 0.0f64;
        for (si, &sample) in SAMPLES.iter().enumerate() {
            let leaf = |n: Node| -> f64 {
                match n {
                    Node::Sym(_) if n == x_node => at,
                    Node::Sym(s) => SAMPLES[(s as usize + si) % SAMPLES.len()] * sample.signum(),
                    Node::Input(slot) => 0.7 + 0.13 * f64::from(slot % 17),
                    _ => 0.0,
                }
            };
            let va = g.eval(&da, &leaf);
            let vb = g.eval(&db, &leaf);
            for (p, q) in va.iter().zip(&vb) {
                let scale = p.abs().max(q.abs()).max(1.0);
                let jump = (p - q).abs();
                if jump > JUMP_TOLERANCE * scale || jump.is_nan() {
                    worst = worst.max(jump);
                }
            }
        }
        if worst > 0.0 {
            jumps.push(Jump {
                func: func.clone(),
                var: names.get(&x).cloned().unwrap_or_else(|| "x".into()),
                at,
                order: piece.order,
                size: worst,
            });
        }
    }
    (jumps, true)
}

/// The continuity of each of `roots` (one entry per output).
pub(super) fn continuity(e: &mut Elab<'_>, outputs: &[Vec<Id>]) -> Vec<Continuity> {
    let mut memo: HashMap<(Id, u32), (Vec<Jump>, bool)> = HashMap::default();
    let mut result = Vec::with_capacity(outputs.len());
    for roots in outputs {
        let g = e.graph();
        let mut pieces: Vec<((String, String), Piece)> = g
            .live(roots)
            .into_iter()
            .filter_map(|id| g.piece(id))
            .filter_map(|p| e.function(p.func).map(|(key, _)| (key.clone(), p)))
            .collect();
        pieces.sort_by(|(k, p), (l, q)| (k, p.origin, p.order).cmp(&(l, q.origin, q.order)));
        pieces.dedup();
        let mut c = Continuity::default();
        for (key, piece) in pieces {
            let name = function_name(&key);
            let o = c.orders.entry(name.clone()).or_insert(0);
            *o = (*o).max(piece.order);
            let points = c.breakpoints.entry(name.clone()).or_default();
            for p in piece_breakpoints(e, &piece) {
                if !points.contains(&p) {
                    points.push(p);
                }
            }
            let (jumps, checked) = memo
                .entry((piece.origin, piece.order))
                .or_insert_with(|| check_piece(e, &piece));
            if !*checked && !c.unchecked.contains(&name) {
                c.unchecked.push(name);
            }
            for j in jumps {
                if !c.jumps.contains(j) {
                    c.jumps.push(j.clone());
                }
            }
        }
        result.push(c);
    }
    result
}
