//! Operation counts of a generated function, and of the same expressions without sharing.

use crate::graph::{Graph, Id, Node};
use std::fmt;

/// Operations in the emitted code, by kind (subtraction counts as an addition).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OpCounts {
    pub add: usize,
    pub mul: usize,
    pub div: usize,
    pub neg: usize,
    pub sqrt: usize,
    pub trig: usize,
    pub branch: usize,
}

/// The kinds of operation the table counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Op {
    Add,
    Mul,
    Div,
    Neg,
    Sqrt,
    Trig,
    Branch,
}

impl OpCounts {
    pub fn record(&mut self, op: Op) {
        let n = match op {
            Op::Add => &mut self.add,
            Op::Mul => &mut self.mul,
            Op::Div => &mut self.div,
            Op::Neg => &mut self.neg,
            Op::Sqrt => &mut self.sqrt,
            Op::Trig => &mut self.trig,
            Op::Branch => &mut self.branch,
        };
        *n += 1;
    }

    pub fn total(&self) -> usize {
        self.add + self.mul + self.div + self.neg + self.sqrt + self.trig + self.branch
    }
}

impl fmt::Display for OpCounts {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} add, {} mul, {} div, {} neg, {} sqrt, {} trig, {} branches",
            self.add, self.mul, self.div, self.neg, self.sqrt, self.trig, self.branch
        )
    }
}

/// Operations the outputs would take written as trees, every shared subexpression repeated.
pub fn unshared_ops(g: &Graph, roots: &[Id]) -> f64 {
    let live = g.live(roots);
    let mut size = vec![0.0f64; g.len()];
    for id in live {
        let node = g.node(id);
        let own = match node {
            Node::Const(_) | Node::Input(_) | Node::Sym(_) | Node::Deferred(_) | Node::Bool(_) => {
                0.0
            }
            _ => 1.0,
        };
        size[id.index()] = own + node.children().map(|c| size[c.index()]).sum::<f64>();
    }
    roots.iter().map(|r| size[r.index()]).sum()
}

/// A large count in a readable form (`1234`, `3.2e15`).
pub fn format_count(n: f64) -> String {
    if n < 1e12 {
        format!("{n:.0}")
    } else {
        format!("{n:.2e}")
    }
}
