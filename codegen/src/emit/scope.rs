//! Branch-local scheduling: a node that only one branch of a piecewise select needs is computed
//! inside that branch's block, so a call evaluates only the pieces its state selects; and
//! selects of one scope on the same condition share one `if`, so a condition is branched on
//! once (the derivatives of a piecewise function select on the conditions of the function).
//!
//! Scopes form a tree: the function body, and a `then` and an `else` scope per group of selects.
//! A node lives in the lowest common ancestor of the scopes of its uses. Operands have smaller
//! ids than their users, so one pass in decreasing id order sees every use of a node before the
//! node. [`order`] then sorts each scope so that every node, and every group with everything
//! inside its branches, comes after what it uses.

use crate::graph::{Graph, Id, Node};
use rustc_hash::{FxHashMap as HashMap, FxHashSet as HashSet};
use std::cmp::Reverse;
use std::collections::BTreeSet;
use std::collections::BinaryHeap;

pub const ROOT: usize = 0;

/// How many nodes the dependency check of a merge may visit before it gives up (and keeps the
/// select in a group of its own).
const MERGE_CHECK_BUDGET: usize = 4096;
/// Members at most per group: a piecewise function and its derivatives on a few axes need far
/// fewer, and the check of each new member walks from all of them.
const MAX_MEMBERS: usize = 64;

/// The scope tree, each node's scope and the groups of selects.
pub struct Scopes {
    parent: Vec<usize>,
    depth: Vec<usize>,
    /// The group (its representative select) whose branch a scope is, for every scope but the
    /// root.
    owner: Vec<Option<Id>>,
    /// Scope of each node (`None`: not emitted, or a leaf).
    pub of: Vec<Option<usize>>,
    /// (then, else) scopes of each select.
    pub branches: Vec<Option<(usize, usize)>>,
    /// The representative of each select's group: the member with the highest id.
    pub group_of: Vec<Option<Id>>,
    /// The members of each group, by representative, in increasing id order.
    pub members: HashMap<Id, Vec<Id>>,
}

impl Scopes {
    fn new_scope(&mut self, parent: usize, owner: Id) -> usize {
        self.parent.push(parent);
        self.depth.push(self.depth[parent] + 1);
        self.owner.push(Some(owner));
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

    pub fn count(&self) -> usize {
        self.parent.len()
    }

    /// The node that stands for `id` in its scope's order: its group's representative.
    fn item(&self, id: Id) -> Id {
        self.group_of[id.index()].unwrap_or(id)
    }
}

/// Assigns scopes to the `needed` value nodes (with their operands given by `operands`) and to
/// the conditions they use, and groups the selects, except those in `apart`.
pub fn assign(
    g: &Graph,
    roots: &[Id],
    needed: &[bool],
    operands: &dyn Fn(Id) -> Vec<Id>,
    apart: &BTreeSet<Id>,
) -> Scopes {
    let n = g.len();
    let mut s = Scopes {
        parent: vec![ROOT],
        depth: vec![0],
        owner: vec![None],
        of: vec![None; n],
        branches: vec![None; n],
        group_of: vec![None; n],
        members: HashMap::default(),
    };
    let mut uses: Vec<Option<usize>> = vec![None; n];
    let add = |uses: &mut Vec<Option<usize>>, s: &Scopes, id: Id, scope: usize| {
        let u = &mut uses[id.index()];
        *u = Some(u.map_or(scope, |x| s.lca(x, scope)));
    };
    for r in roots {
        add(&mut uses, &s, *r, ROOT);
    }
    // (scope, condition) → representative of the open group.
    let mut groups: HashMap<(usize, Id), Id> = HashMap::default();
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
            let joined = groups
                .get(&(scope, ops[0]))
                .copied()
                .filter(|_| !apart.contains(&id))
                .filter(|rep| !apart.contains(rep) && s.members[rep].len() < MAX_MEMBERS)
                .filter(|rep| !group_depends_on(g, needed, &s.members[rep], id, operands));
            let (then_s, else_s) = match joined {
                Some(rep) => {
                    s.group_of[i] = Some(rep);
                    s.members.get_mut(&rep).expect("group").insert(0, id);
                    s.branches[rep.index()].expect("group branches")
                }
                None => {
                    if !apart.contains(&id) {
                        groups.insert((scope, ops[0]), id);
                    }
                    s.group_of[i] = Some(id);
                    s.members.insert(id, vec![id]);
                    (s.new_scope(scope, id), s.new_scope(scope, id))
                }
            };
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

/// Whether any of `members` uses `select`, directly or through other nodes: then the select
/// cannot join their `if`, which must come after it. Only nodes above `select` in id order can
/// use it; past a budget the answer is a cautious yes.
fn group_depends_on(
    g: &Graph,
    needed: &[bool],
    members: &[Id],
    select: Id,
    operands: &dyn Fn(Id) -> Vec<Id>,
) -> bool {
    let mut seen = HashSet::default();
    let mut stack: Vec<Id> = members.to_vec();
    while let Some(x) = stack.pop() {
        if seen.len() > MERGE_CHECK_BUDGET {
            return true;
        }
        for c in uses_of(g, needed, x, operands) {
            if c == select {
                return true;
            }
            if c.index() > select.index() && seen.insert(c) {
                stack.push(c);
            }
        }
    }
    false
}

/// What `x` uses: a condition its operands, an emitted value the operands of its form, a leaf
/// nothing.
fn uses_of(g: &Graph, needed: &[bool], x: Id, operands: &dyn Fn(Id) -> Vec<Id>) -> Vec<Id> {
    if g.node(x).is_condition() {
        g.node(x).children().collect()
    } else if needed[x.index()] {
        operands(x)
    } else {
        Vec::new()
    }
}

/// Each scope's nodes in emission order. `emitted(x)`: whether `x` is written as a statement of
/// its own (values with a form, conditions bound because several `if`s test them);
/// `uses(x)`: what the statement of `x` reads, each with the scope it is read in (a select reads
/// its arms at the end of its branches).
///
/// Two groups can need each other (a member of each uses a member of the other); then there is
/// no order, and the error lists the members of the groups that could not be placed, to be
/// emitted apart (see [`assign`]'s `apart`).
pub fn order(
    s: &Scopes,
    emitted: &[bool],
    uses: &dyn Fn(Id) -> Vec<(Id, usize)>,
) -> Result<Vec<Vec<Id>>, Vec<Id>> {
    let n = emitted.len();
    let mut items: Vec<Vec<Id>> = vec![Vec::new(); s.count()];
    // Edges between items of one scope: before → after.
    let mut after: HashMap<Id, Vec<Id>> = HashMap::default();
    let mut waiting: HashMap<Id, usize> = HashMap::default();
    for i in 0..n {
        let id = Id(i as u32);
        let (true, Some(scope)) = (emitted[i], s.of[i]) else {
            continue;
        };
        let me = s.item(id);
        if me == id {
            items[scope].push(id);
        }
        for (o, at) in uses(id) {
            let Some(home) = s.of[o.index()].filter(|_| emitted[o.index()]) else {
                continue;
            };
            let user = if at == home {
                if at != scope {
                    continue; // inside the branch that reads it
                }
                me
            } else {
                // The group, in `home`, whose branch holds the use.
                let mut c = at;
                while s.parent[c] != home {
                    assert!(c != ROOT, "a node read outside the scopes below its own");
                    c = s.parent[c];
                }
                s.owner[c].expect("a branch scope has an owner")
            };
            let before = s.item(o);
            if before != user {
                after.entry(before).or_default().push(user);
                *waiting.entry(user).or_default() += 1;
            }
        }
    }
    items
        .into_iter()
        .map(|ids| {
            // The smallest ready id first (a min-heap), as a sorted set would give it.
            let mut ready: BinaryHeap<Reverse<Id>> = ids
                .iter()
                .copied()
                .filter(|id| !waiting.contains_key(id))
                .map(Reverse)
                .collect();
            let mut sorted = Vec::with_capacity(ids.len());
            while let Some(Reverse(id)) = ready.pop() {
                sorted.push(id);
                for next in after.get(&id).into_iter().flatten() {
                    let w = waiting.get_mut(next).expect("counted");
                    *w -= 1;
                    if *w == 0 {
                        ready.push(Reverse(*next));
                    }
                }
            }
            if sorted.len() == ids.len() {
                Ok(register_order(&sorted, &after))
            } else {
                let placed: BTreeSet<Id> = sorted.into_iter().collect();
                Err(ids.into_iter().filter(|i| !placed.contains(i)).collect())
            }
        })
        .collect::<Result<Vec<_>, Vec<Id>>>()
        .map_err(|stuck| {
            stuck
                .into_iter()
                .filter(|rep| s.members.get(rep).is_some_and(|m| m.len() > 1))
                .flat_map(|rep| s.members[&rep].clone())
                .collect()
        })
}

/// `items` (in an order that respects `after`) reordered to keep few values live at once, by
/// bottom-up list scheduling: from the end of the scope, the next item placed (before those
/// already placed) is one whose users are all placed and that makes the fewest of its operands
/// newly live; among those the one of the smallest register need (Sethi–Ullman's label, so
/// that the operand needing most registers is computed first), then the one that became ready
/// last (so a value lands just before its uses). LLVM's scheduler largely keeps the source
/// order of these long blocks: on the quadrotor's commands, whose values far exceed the
/// registers, this order gives fewer spills than a depth-first one (the rates command of
/// `bounded_smooth` 41,582 → 39,092 B of x86-64 code, its torque command 98,295 → 90,715 B).
fn register_order(items: &[Id], after: &HashMap<Id, Vec<Id>>) -> Vec<Id> {
    let n = items.len();
    let index: HashMap<Id, usize> = items.iter().enumerate().map(|(i, &id)| (id, i)).collect();
    let mut preds: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut succs: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (i, id) in items.iter().enumerate() {
        let mut succ: Vec<usize> = after
            .get(id)
            .into_iter()
            .flatten()
            .map(|x| index[x])
            .collect();
        succ.sort_unstable();
        succ.dedup();
        for &j in &succ {
            preds[j].push(i);
        }
        succs[i] = succ;
    }
    let mut users: Vec<usize> = succs.iter().map(Vec::len).collect();
    // Sethi–Ullman's label of each item (operands come first in `items`).
    let mut need = vec![0usize; n];
    for i in 0..n {
        let mut ns: Vec<usize> = preds[i].iter().map(|&p| need[p]).collect();
        ns.sort_unstable_by(|a, b| b.cmp(a));
        need[i] = ns
            .iter()
            .enumerate()
            .map(|(k, x)| x + k)
            .fold(1, usize::max);
    }
    // Outputs are live to the end.
    let mut live: Vec<bool> = users.iter().map(|&u| u == 0).collect();
    // The ready items by key (operands not yet live, need, latest readied first): the
    // smallest is placed next. A ready item's key is kept current as its operands become
    // live (a scan of every ready item per placement made regeneration quadratic in a
    // scope's size).
    type Key = (usize, usize, Reverse<usize>, usize);
    let mut key: Vec<Option<Key>> = vec![None; n];
    let mut ready: BTreeSet<Key> = BTreeSet::new();
    let mut readied = 0usize;
    let mut make_ready =
        |i: usize, live: &[bool], key: &mut [Option<Key>], ready: &mut BTreeSet<Key>| {
            let k = (
                preds[i].iter().filter(|&&p| !live[p]).count(),
                need[i],
                Reverse(readied),
                i,
            );
            readied += 1;
            key[i] = Some(k);
            ready.insert(k);
        };
    for (i, _) in users.iter().enumerate().filter(|(_, &u)| u == 0) {
        make_ready(i, &live, &mut key, &mut ready);
    }
    let mut out = Vec::with_capacity(n);
    while let Some((_, _, _, i)) = ready.pop_first() {
        key[i] = None;
        out.push(items[i]);
        for &p in &preds[i] {
            if !live[p] {
                live[p] = true;
                // p's other ready users no longer make it newly live.
                for &u in &succs[p] {
                    if let Some(k) = key[u] {
                        ready.remove(&k);
                        let k = (k.0 - 1, k.1, k.2, k.3);
                        key[u] = Some(k);
                        ready.insert(k);
                    }
                }
            }
            users[p] -= 1;
            if users[p] == 0 {
                make_ready(p, &live, &mut key, &mut ready);
            }
        }
    }
    out.reverse();
    debug_assert_eq!(out.len(), n);
    out
}
