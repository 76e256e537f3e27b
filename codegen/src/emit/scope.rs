//! Branch-local scheduling: a node that only one branch of a piecewise select needs is computed
//! inside that branch's block, so a call evaluates only the pieces its state selects.
//!
//! Scopes form a tree: the function body, and a `then` and an `else` scope per select. A node
//! lives in the lowest common ancestor of the scopes of its uses. Operands have smaller ids than
//! their users, so one pass in decreasing id order sees every use of a node before the node.

use crate::graph::{Graph, Id, Node};

pub const ROOT: usize = 0;

/// The scope tree and each node's scope.
pub struct Scopes {
    parent: Vec<usize>,
    depth: Vec<usize>,
    /// Scope of each node (`None`: not emitted, or a leaf).
    pub of: Vec<Option<usize>>,
    /// (then, else) scopes of each select.
    pub branches: Vec<Option<(usize, usize)>>,
}

impl Scopes {
    fn new_scope(&mut self, parent: usize) -> usize {
        self.parent.push(parent);
        self.depth.push(self.depth[parent] + 1);
        self.parent.len() - 1
    }

    fn lca(&self, mut a: usize, mut b: usize) -> usize {
        while self.depth[a] > self.depth[b] {
            a = self.parent[a];
        }
        while self.depth[b] > self.depth[a] {
            b = self.parent[b];
        }
        while a != b {
            a = self.parent[a];
            b = self.parent[b];
        }
        a
    }
}

/// Assigns scopes to the `needed` value nodes (with their operands given by `operands`) and to
/// the conditions they use.
pub fn assign(
    g: &Graph,
    roots: &[Id],
    needed: &[bool],
    operands: &dyn Fn(Id) -> Vec<Id>,
) -> Scopes {
    let n = g.len();
    let mut s = Scopes {
        parent: vec![ROOT],
        depth: vec![0],
        of: vec![None; n],
        branches: vec![None; n],
    };
    let mut uses: Vec<Option<usize>> = vec![None; n];
    let add = |uses: &mut Vec<Option<usize>>, s: &Scopes, id: Id, scope: usize| {
        let u = &mut uses[id.index()];
        *u = Some(u.map_or(scope, |x| s.lca(x, scope)));
    };
    for r in roots {
        add(&mut uses, &s, *r, ROOT);
    }
    for i in (0..n).rev() {
        let id = Id(i as u32);
        let Some(scope) = uses[i] else { continue };
        let node = g.node(id);
        if node.is_condition() {
            s.of[i] = Some(scope);
            for c in node.children() {
                add(&mut uses, &s, c, scope);
            }
            continue;
        }
        if !needed[i] {
            continue;
        }
        s.of[i] = Some(scope);
        if let Node::Select(..) = node {
            let ops = operands(id);
            let (then_s, else_s) = (s.new_scope(scope), s.new_scope(scope));
            s.branches[i] = Some((then_s, else_s));
            add(&mut uses, &s, ops[0], scope);
            add(&mut uses, &s, ops[1], then_s);
            add(&mut uses, &s, ops[2], else_s);
        } else {
            for c in operands(id) {
                add(&mut uses, &s, c, scope);
            }
        }
    }
    s
}
