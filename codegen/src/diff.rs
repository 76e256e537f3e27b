//! Differentiation and substitution over the graph.
//!
//! Both walk the nodes below a root in topological order and memoise per node, so a second
//! derivative (or a second substitution into a shared subgraph) costs work proportional to the
//! graph, not to the expanded expression tree.

use crate::graph::{Graph, Id, Node};
use rustc_hash::{FxHashMap as HashMap, FxHashSet as HashSet};
use std::convert::Infallible;

/// Nodes below `root` not yet in `memo`, in topological order; memoised nodes are not entered.
fn pending(g: &Graph, root: Id, memo: &HashMap<Id, Id>) -> Vec<Id> {
    let mut seen = HashSet::default();
    let mut stack = vec![root];
    let mut out = Vec::new();
    while let Some(id) = stack.pop() {
        if memo.contains_key(&id) || !seen.insert(id) {
            continue;
        }
        out.push(id);
        stack.extend(g.node(id).children());
    }
    out.sort_unstable();
    out
}

/// Forward-mode tangent of `root`: `leaf` gives the tangent of every leaf (input, placeholder,
/// deferred node); `memo` keeps each node's tangent, to be shared across calls with the same seed.
pub fn tangent<E>(
    g: &mut Graph,
    root: Id,
    memo: &mut HashMap<Id, Id>,
    leaf: &mut dyn FnMut(&mut Graph, Node) -> Result<Id, E>,
) -> Result<Id, E> {
    tangent_with(g, root, memo, leaf, false)
}

/// [`tangent`], with the tangent of a piecewise function of one node x taken as (∂s/∂x)·ẋ: the
/// partial is a select on the same conditions whose arms depend on x alone, so it shares its
/// `if` with the function itself (and is often the very node a `grad` built), where the plain
/// rule would give a select whose arms need ẋ.
pub fn tangent_factored<E>(
    g: &mut Graph,
    root: Id,
    memo: &mut HashMap<Id, Id>,
    leaf: &mut dyn FnMut(&mut Graph, Node) -> Result<Id, E>,
) -> Result<Id, E> {
    tangent_with(g, root, memo, leaf, true)
}

/// How many nodes [`sole_variable`] looks at before it gives up.
const SOLE_VARIABLE_BUDGET: usize = 512;

/// The node x when select `s` is a function of x alone: every comparison in its condition
/// compares x with a constant, and its arms reach no leaf but through x.
fn sole_variable(g: &Graph, s: Id) -> Option<Id> {
    let Node::Select(c, a, b) = g.node(s) else {
        return None;
    };
    let mut x = None;
    let mut conds = vec![c];
    while let Some(c) = conds.pop() {
        match g.node(c) {
            Node::Cmp(_, l, r) => {
                let v = match (g.node(l), g.node(r)) {
                    (_, Node::Const(_)) => l,
                    (Node::Const(_), _) => r,
                    _ => return None,
                };
                if *x.get_or_insert(v) != v {
                    return None;
                }
            }
            Node::And(p, q) | Node::Or(p, q) => conds.extend([p, q]),
            Node::Not(p) => conds.push(p),
            _ => return None,
        }
    }
    let x = x?;
    if matches!(g.node(x), Node::Const(_)) {
        return None;
    }
    let mut seen = HashSet::default();
    let mut stack = vec![a, b];
    while let Some(n) = stack.pop() {
        if n == x || !seen.insert(n) {
            continue;
        }
        if seen.len() > SOLE_VARIABLE_BUDGET {
            return None;
        }
        match g.node(n) {
            Node::Input(_) | Node::Sym(_) | Node::Deferred(_) => return None,
            node => stack.extend(node.children()),
        }
    }
    Some(x)
}

fn tangent_with<E>(
    g: &mut Graph,
    root: Id,
    memo: &mut HashMap<Id, Id>,
    leaf: &mut dyn FnMut(&mut Graph, Node) -> Result<Id, E>,
    factored: bool,
) -> Result<Id, E> {
    for id in pending(g, root, memo) {
        if factored {
            if let Some(x) = sole_variable(g, id) {
                let d_dx = partial_by_node(g, id, x);
                let tx = memo[&x];
                let d = g.mul(d_dx, tx);
                memo.insert(id, d);
                continue;
            }
        }
        let node = g.node(id);
        let t = |memo: &HashMap<Id, Id>, k: Id| memo[&k];
        let d = match node {
            Node::Const(_) => g.constant(0.0),
            Node::Input(_) | Node::Sym(_) | Node::Deferred(_) => leaf(g, node)?,
            // Conditions are piecewise constant: they carry no tangent of their own.
            Node::Bool(_) | Node::Cmp(..) | Node::And(..) | Node::Or(..) | Node::Not(_) => {
                g.constant(0.0)
            }
            Node::Add(a, b) => {
                let (ta, tb) = (t(memo, a), t(memo, b));
                g.add(ta, tb)
            }
            Node::Mul(a, b) => {
                let (ta, tb) = (t(memo, a), t(memo, b));
                let l = g.mul(ta, b);
                let r = g.mul(a, tb);
                g.add(l, r)
            }
            Node::Neg(a) => {
                let ta = t(memo, a);
                g.neg(ta)
            }
            Node::Recip(a) => {
                let ta = t(memo, a);
                let sq = g.mul(id, id);
                let m = g.mul(ta, sq);
                g.neg(m)
            }
            Node::Sqrt(_) => {
                // d√a = ȧ / (2√a): shares the reciprocal of √a with other uses.
                let a = node.children().next().unwrap_or(id);
                let ta = t(memo, a);
                let half = g.constant(0.5);
                let r = g.recip(id);
                let m = g.mul(half, ta);
                g.mul(m, r)
            }
            Node::Sin(a) => {
                let ta = t(memo, a);
                let c = g.cos(a);
                g.mul(c, ta)
            }
            Node::Cos(a) => {
                let ta = t(memo, a);
                let s = g.sin(a);
                let m = g.mul(s, ta);
                g.neg(m)
            }
            Node::Select(_, a, b) => {
                // Each branch differentiated under the same condition.
                let (ta, tb) = (t(memo, a), t(memo, b));
                g.select_tangent(id, ta, tb)
            }
        };
        memo.insert(id, d);
    }
    Ok(memo[&root])
}

/// ∂root/∂x for a node x that `root` reaches leaves only through (see [`sole_variable`]).
fn partial_by_node(g: &mut Graph, root: Id, x: Id) -> Id {
    let one = g.constant(1.0);
    let mut memo = HashMap::from_iter([(x, one)]);
    let mut zero = |g: &mut Graph, _: Node| -> Result<Id, Infallible> { Ok(g.constant(0.0)) };
    infallible(tangent_with(g, root, &mut memo, &mut zero, false))
}

fn infallible(r: Result<Id, Infallible>) -> Id {
    match r {
        Ok(id) => id,
        Err(never) => match never {},
    }
}

/// The partial derivative of `root` with respect to the leaf `wrt`.
pub fn partial(g: &mut Graph, root: Id, wrt: Id) -> Id {
    partial_memo(g, root, wrt, &mut HashMap::default())
}

/// [`partial`] with the caller's memo (node → its partial), e.g. to follow nodes through it.
pub fn partial_memo(g: &mut Graph, root: Id, wrt: Id, memo: &mut HashMap<Id, Id>) -> Id {
    let mut seed = |g: &mut Graph, n: Node| -> Result<Id, Infallible> {
        let id = g.intern(n);
        Ok(g.constant(if id == wrt { 1.0 } else { 0.0 }))
    };
    infallible(tangent(g, root, memo, &mut seed))
}

/// (∂root/∂x)·d in one forward sweep: `seeds` maps each leaf x_i to d_i; other leaves are
/// constant. `memo` is shared across calls with the same seeds.
pub fn directional(
    g: &mut Graph,
    root: Id,
    seeds: &HashMap<Id, Id>,
    memo: &mut HashMap<Id, Id>,
) -> Id {
    let mut seed = |g: &mut Graph, n: Node| -> Result<Id, Infallible> {
        let id = g.intern(n);
        Ok(match seeds.get(&id) {
            Some(&d) => d,
            None => g.constant(0.0),
        })
    };
    infallible(tangent(g, root, memo, &mut seed))
}

/// A leaf map for [`substitute`]: `Some(replacement)` or `None` to keep the leaf.
pub type LeafMap<'a, E> = dyn FnMut(&mut Graph, Node) -> Result<Option<Id>, E> + 'a;

/// Replaces leaves of `root` by `leaf(node)` where it returns `Some`, rebuilding (and
/// re-simplifying) everything above them; `memo` is shared across calls with the same map.
pub fn substitute<E>(
    g: &mut Graph,
    root: Id,
    memo: &mut HashMap<Id, Id>,
    leaf: &mut LeafMap<'_, E>,
) -> Result<Id, E> {
    for id in pending(g, root, memo) {
        let node = g.node(id);
        let new = match node {
            Node::Input(_) | Node::Sym(_) | Node::Deferred(_) => match leaf(g, node)? {
                Some(new) => {
                    g.inherit(id, new, 0);
                    new
                }
                None => id,
            },
            Node::Const(_) | Node::Bool(_) => id,
            _ => {
                let ch: Vec<Id> = node.children().map(|c| memo[&c]).collect();
                let same = node.children().zip(&ch).all(|(a, b)| a == *b);
                if same {
                    id
                } else {
                    g.rebuild(id, &ch)
                }
            }
        };
        memo.insert(id, new);
    }
    Ok(memo[&root])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eval1(g: &Graph, root: Id, x: f64) -> f64 {
        g.eval(&[root], &|_| x)[0]
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let mut g = Graph::new();
        let x = g.input(0);
        // f = sin(x)·√x / (1 + x²) − cos(x)^3, with a branch.
        let s = g.sin(x);
        let r = g.sqrt(x);
        let num = g.mul(s, r);
        let one = g.constant(1.0);
        let x2 = g.powi(x, 2);
        let den = g.add(one, x2);
        let q = g.div(num, den);
        let c = g.cos(x);
        let c3 = g.powi(c, 3);
        let smooth = g.sub(q, c3);
        let half = g.constant(0.5);
        let cond = g.cmp(crate::graph::CmpOp::Lt, x, half);
        let f = g.select(cond, smooth, x2);
        let df = partial(&mut g, f, x);
        let d2f = partial(&mut g, df, x);
        for &x0 in &[0.2, 0.4, 0.7, 1.3] {
            let h = 1e-5;
            let fd = (eval1(&g, f, x0 + h) - eval1(&g, f, x0 - h)) / (2.0 * h);
            assert!((eval1(&g, df, x0) - fd).abs() < 1e-8, "df at {x0}");
            let fd2 = (eval1(&g, df, x0 + h) - eval1(&g, df, x0 - h)) / (2.0 * h);
            assert!((eval1(&g, d2f, x0) - fd2).abs() < 1e-6, "d2f at {x0}");
        }
    }

    /// A piecewise function of u = x·y (arms in u alone) along x = t, y = 2: the factored tangent
    /// f′(u)·u̇ equals the plain one; a select whose arm also reads y directly is left alone.
    #[test]
    fn piecewise_tangent_is_partial_times_rate() {
        let mut g = Graph::new();
        let (x, y) = (g.input(0), g.input(1));
        let u = g.mul(x, y);
        let one = g.constant(1.0);
        let cube = g.powi(u, 3);
        let cond = g.cmp(crate::graph::CmpOp::Lt, u, one);
        let f = g.select(cond, cube, u);
        let uy = g.mul(u, y);
        let mixed = g.select(cond, cube, uy);
        let rates = |g: &mut Graph, n: Node| -> Result<Id, ()> {
            Ok(g.constant(if n == Node::Input(0) { 1.0 } else { 0.0 }))
        };
        g.mark_piece(f, 7);
        for root in [f, mixed] {
            let plain = tangent(&mut g, root, &mut HashMap::default(), &mut { rates }).unwrap();
            let factored =
                tangent_factored(&mut g, root, &mut HashMap::default(), &mut { rates }).unwrap();
            for x0 in [-0.3, 0.2, 0.45, 0.7, 1.9] {
                let at = |id: Id| g.eval(&[id], &|n| if n == Node::Input(0) { x0 } else { 2.0 })[0];
                assert!((at(plain) - at(factored)).abs() < 1e-12, "at x = {x0}");
            }
        }
        // f: its tangent is a product, not a select whose arms need the rate; the select of
        // the product (f′(u)) is one derivative from f's `if`.
        let t = tangent_factored(&mut g, f, &mut HashMap::default(), &mut { rates }).unwrap();
        let Node::Mul(p, q) = g.node(t) else {
            panic!("the factored tangent of f is a product");
        };
        let d = if matches!(g.node(p), Node::Select(..)) {
            p
        } else {
            q
        };
        let piece = g.piece(d).expect("f′ carries f's provenance");
        assert_eq!((piece.func, piece.origin, piece.order), (7, f, 1));
    }

    /// Provenance survives substitution (same order) and derivatives (one order up) without
    /// the caller doing anything; a name follows a substituted value but not its derivative.
    #[test]
    fn provenance_is_carried_by_the_constructors() {
        let mut g = Graph::new();
        let (s, y) = (g.sym(0), g.input(1));
        let one = g.constant(1.0);
        let cond = g.cmp(crate::graph::CmpOp::Lt, s, one);
        let sq = g.mul(s, s);
        let f = g.select(cond, sq, s);
        g.mark_piece(f, 3);
        g.set_name(f, "sigma", None);
        let mut memo = HashMap::default();
        let mut map = |_: &mut Graph, n: Node| -> Result<Option<Id>, ()> {
            Ok(matches!(n, Node::Sym(0)).then_some(y))
        };
        let fy = substitute(&mut g, f, &mut memo, &mut map).unwrap();
        assert_ne!(fy, f);
        assert_eq!(
            g.piece(fy).map(|p| (p.func, p.origin, p.order)),
            Some((3, f, 0))
        );
        let name = g.name(fy).expect("inherited name");
        assert_eq!((g.name_text(name), name.own), ("sigma", false));
        let d = partial(&mut g, fy, y);
        assert_eq!(g.piece(d).map(|p| (p.origin, p.order)), Some((f, 1)));
        assert!(g.name(d).is_none());
        let d2 = partial(&mut g, d, y);
        assert_eq!(g.piece(d2).map(|p| p.order), Some(2));
        // A `let` at the call site renames the inherited name; a second `let` does not.
        g.set_name(fy, "u", None);
        g.set_name(fy, "w", None);
        assert_eq!(g.name_text(g.name(fy).unwrap()), "u");
    }

    #[test]
    fn substitution_rebuilds_and_folds() {
        let mut g = Graph::new();
        let x = g.sym(0);
        let y = g.input(1);
        let e = g.mul(x, y);
        let mut memo = HashMap::default();
        let one = g.constant(1.0);
        let mut map = |_: &mut Graph, n: Node| -> Result<Option<Id>, ()> {
            Ok(matches!(n, Node::Sym(0)).then_some(one))
        };
        let s = substitute(&mut g, e, &mut memo, &mut map).unwrap();
        assert_eq!(s, y);
    }
}
