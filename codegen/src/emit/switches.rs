//! Switching functions: where the emitted code branches, the function it computes is only
//! piecewise smooth. A simulator that steps onto the points where one of these changes sign
//! keeps its integrator's order (a Runge–Kutta step across a kink loses it).

use crate::graph::{Graph, Id, Node};
use std::collections::BTreeSet;

/// x − y for every comparison x ⋚ y that a select reachable from `roots` tests (a constant
/// side last, so that `c < x` and `x > c` give one surface), each surface once, in graph order.
pub fn surfaces(g: &mut Graph, roots: &[Id]) -> Vec<Id> {
    let mut comparisons = BTreeSet::new();
    for id in g.live(roots) {
        if let Node::Select(cond, _, _) = g.node(id) {
            collect(g, cond, &mut comparisons);
        }
    }
    let mut seen = BTreeSet::new();
    let mut out = Vec::new();
    for cmp in comparisons {
        let Node::Cmp(_, x, y) = g.node(cmp) else {
            continue;
        };
        let (x, y) = if g.as_const(x).is_some() {
            (y, x)
        } else {
            (x, y)
        };
        let d = g.sub(x, y);
        if g.as_const(d).is_none() && seen.insert(d) {
            // Unless a `let` named it, the emitted code calls it (and what only it needs)
            // after the surface.
            g.suggest_name(d, "switch", Some(out.len()));
            out.push(d);
        }
    }
    out
}

fn collect(g: &Graph, cond: Id, out: &mut BTreeSet<Id>) {
    match g.node(cond) {
        Node::Cmp(..) => {
            out.insert(cond);
        }
        Node::And(a, b) | Node::Or(a, b) => {
            collect(g, a, out);
            collect(g, b, out);
        }
        Node::Not(a) => collect(g, a, out),
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::CmpOp;

    #[test]
    fn one_surface_per_comparison_whatever_its_side() {
        let mut g = Graph::new();
        let x = g.input(0);
        let c = g.constant(1.5);
        let lt = g.cmp(CmpOp::Lt, x, c);
        let gt = g.cmp(CmpOp::Gt, c, x);
        let one = g.constant(1.0);
        let two = g.constant(2.0);
        let a = g.select(lt, one, x);
        let b = g.select(gt, two, x);
        let root = g.add(a, b);
        let s = surfaces(&mut g, &[root]);
        assert_eq!(s.len(), 1);
        let v = g.eval(&s, &|n| match n {
            Node::Input(0) => 4.0,
            _ => f64::NAN,
        });
        assert_eq!(v, vec![2.5]);
    }

    #[test]
    fn no_select_no_surface() {
        let mut g = Graph::new();
        let x = g.input(0);
        let y = g.mul(x, x);
        assert!(surfaces(&mut g, &[y]).is_empty());
    }
}
