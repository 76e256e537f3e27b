//! The expression graph: a hash-consed DAG of scalar operations.
//!
//! Every node is created through [`Graph`]'s constructors, which fold constants, apply the safe
//! identities and look the node up before adding it, so two structurally equal subexpressions are
//! always one [`Id`]: common-subexpression elimination is a property of the graph, not a pass.
//! Children are always created before their parents, so ids are a topological order.
//!
//! The graph also carries what each node *is* to the derivation, beside what it computes: the
//! [`Piece`] a piecewise select comes from and the [`Name`] a `let` gave a value. Both are
//! attached when a node is interned from another one ([`Graph::rebuild`], [`Graph::inherit`],
//! [`Graph::select_tangent`]), so a transform that builds its nodes through these constructors
//! cannot lose them (this is egg's `Analysis`, computed from the node a new node is made from
//! rather than from its children: a derivative order is not a function of the children).

use rustc_hash::FxHashMap as HashMap;
/// A node of the graph; ids are dense, in creation (= topological) order.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct Id(pub u32);

impl Id {
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Comparison of two scalars in a piecewise condition.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum CmpOp {
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
}

impl CmpOp {
    pub fn eval(self, a: f64, b: f64) -> bool {
        match self {
            CmpOp::Lt => a < b,
            CmpOp::Le => a <= b,
            CmpOp::Gt => a > b,
            CmpOp::Ge => a >= b,
            CmpOp::Eq => a == b,
            CmpOp::Ne => a != b,
        }
    }

    pub fn symbol(self) -> &'static str {
        match self {
            CmpOp::Lt => "<",
            CmpOp::Le => "<=",
            CmpOp::Gt => ">",
            CmpOp::Ge => ">=",
            CmpOp::Eq => "==",
            CmpOp::Ne => "!=",
        }
    }
}

/// One operation. Scalars are `f64` values; `Cmp`, `And`, `Or`, `Not` and `Bool` are conditions,
/// used only as the first operand of `Select`.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Node {
    /// A constant, stored as its bit pattern so that it can be hashed (−0 is folded to +0).
    Const(u64),
    /// A leaf supplied by the caller (a parameter, a state component, a reference derivative).
    Input(u32),
    /// A placeholder for a function argument while a function body is built once and shared.
    Sym(u32),
    /// An unresolved `dt(…)`, replaced once every state's dynamics is known.
    Deferred(u32),
    Add(Id, Id),
    Mul(Id, Id),
    Neg(Id),
    Recip(Id),
    Sqrt(Id),
    Sin(Id),
    Cos(Id),
    Select(Id, Id, Id),
    Bool(bool),
    Cmp(CmpOp, Id, Id),
    And(Id, Id),
    Or(Id, Id),
    Not(Id),
}

impl Node {
    /// The operands, in order.
    pub fn children(&self) -> impl Iterator<Item = Id> {
        let (a, b, c) = match *self {
            Node::Const(_) | Node::Input(_) | Node::Sym(_) | Node::Deferred(_) | Node::Bool(_) => {
                (None, None, None)
            }
            Node::Neg(x) | Node::Recip(x) | Node::Sqrt(x) | Node::Sin(x) | Node::Cos(x) => {
                (Some(x), None, None)
            }
            Node::Not(x) => (Some(x), None, None),
            Node::Add(x, y) | Node::Mul(x, y) | Node::And(x, y) | Node::Or(x, y) => {
                (Some(x), Some(y), None)
            }
            Node::Cmp(_, x, y) => (Some(x), Some(y), None),
            Node::Select(c, x, y) => (Some(c), Some(x), Some(y)),
        };
        a.into_iter().chain(b).chain(c)
    }

    /// The same operation on other operands (same arity and order as [`Node::children`]).
    pub fn with_children(&self, ch: &[Id]) -> Node {
        match *self {
            Node::Neg(_) => Node::Neg(ch[0]),
            Node::Recip(_) => Node::Recip(ch[0]),
            Node::Sqrt(_) => Node::Sqrt(ch[0]),
            Node::Sin(_) => Node::Sin(ch[0]),
            Node::Cos(_) => Node::Cos(ch[0]),
            Node::Not(_) => Node::Not(ch[0]),
            Node::Add(..) => Node::Add(ch[0], ch[1]),
            Node::Mul(..) => Node::Mul(ch[0], ch[1]),
            Node::And(..) => Node::And(ch[0], ch[1]),
            Node::Or(..) => Node::Or(ch[0], ch[1]),
            Node::Cmp(op, ..) => Node::Cmp(op, ch[0], ch[1]),
            Node::Select(..) => Node::Select(ch[0], ch[1], ch[2]),
            leaf => leaf,
        }
    }

    pub fn is_condition(&self) -> bool {
        matches!(
            self,
            Node::Bool(_) | Node::Cmp(..) | Node::And(..) | Node::Or(..) | Node::Not(_)
        )
    }
}

/// Where a piecewise select comes from: the `if` that made `origin` in the body of function
/// number `func` (numbered by the language), differentiated `order` times since.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Piece {
    pub func: u32,
    pub origin: Id,
    pub order: u32,
}

/// The name a `let` gave a value (`text` indexes [`Graph::name_text`]), and which component
/// of it the node is (`None` for a scalar). A name the node got itself is `own`; one inherited
/// through a substitution (the same value, inlined) or suggested for a function's result
/// yields to the name of a `let` that binds the node later.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Name {
    pub text: u32,
    pub comp: Option<u16>,
    pub own: bool,
}

/// The hash-consed DAG.
#[derive(Default, Clone)]
pub struct Graph {
    nodes: Vec<Node>,
    index: HashMap<Node, Id>,
    pieces: HashMap<Id, Piece>,
    names: HashMap<Id, Name>,
    texts: Vec<String>,
    text_index: HashMap<String, u32>,
}

impl Graph {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    pub fn node(&self, id: Id) -> Node {
        self.nodes[id.index()]
    }

    /// Adds `node` unless an equal node exists; never simplifies (see the typed constructors).
    pub fn intern(&mut self, node: Node) -> Id {
        if let Some(&id) = self.index.get(&node) {
            return id;
        }
        let id = Id(u32::try_from(self.nodes.len()).expect("graph exceeds 2^32 nodes"));
        self.nodes.push(node);
        self.index.insert(node, id);
        id
    }

    pub fn constant(&mut self, value: f64) -> Id {
        let value = if value == 0.0 { 0.0 } else { value };
        self.intern(Node::Const(value.to_bits()))
    }

    pub fn input(&mut self, slot: u32) -> Id {
        self.intern(Node::Input(slot))
    }

    pub fn sym(&mut self, slot: u32) -> Id {
        self.intern(Node::Sym(slot))
    }

    pub fn deferred(&mut self, slot: u32) -> Id {
        self.intern(Node::Deferred(slot))
    }

    /// The value of a constant node.
    pub fn as_const(&self, id: Id) -> Option<f64> {
        match self.node(id) {
            Node::Const(bits) => Some(f64::from_bits(bits)),
            _ => None,
        }
    }

    fn is_const(&self, id: Id, value: f64) -> bool {
        self.as_const(id) == Some(value)
    }

    /// Splits `c * x` (or a lone constant) into its constant factor and the rest.
    fn split_coefficient(&self, id: Id) -> (f64, Option<Id>) {
        match self.node(id) {
            Node::Const(bits) => (f64::from_bits(bits), None),
            Node::Mul(a, b) => match (self.as_const(a), self.as_const(b)) {
                (Some(c), _) => (c, Some(b)),
                (_, Some(c)) => (c, Some(a)),
                _ => (1.0, Some(id)),
            },
            Node::Neg(x) => {
                let (c, rest) = self.split_coefficient(x);
                (-c, rest)
            }
            _ => (1.0, Some(id)),
        }
    }

    pub fn add(&mut self, a: Id, b: Id) -> Id {
        if let (Some(x), Some(y)) = (self.as_const(a), self.as_const(b)) {
            return self.constant(x + y);
        }
        if self.is_const(a, 0.0) {
            return b;
        }
        if self.is_const(b, 0.0) {
            return a;
        }
        // x + (c + y) and (c + y) + x with constant c: gather the constants.
        for (k, other) in [(a, b), (b, a)] {
            if let Some(c) = self.as_const(k) {
                if let Node::Add(p, q) = self.node(other) {
                    if let Some(d) = self.as_const(p) {
                        let s = self.constant(c + d);
                        return self.add(s, q);
                    }
                    if let Some(d) = self.as_const(q) {
                        let s = self.constant(c + d);
                        return self.add(s, p);
                    }
                }
            }
        }
        // Like terms: c1·x + c2·x = (c1 + c2)·x, which covers x − x = 0 and x + x = 2x.
        let (ca, ra) = self.split_coefficient(a);
        let (cb, rb) = self.split_coefficient(b);
        if let (Some(x), Some(y)) = (ra, rb) {
            if x == y {
                let c = self.constant(ca + cb);
                return self.mul(c, x);
            }
        }
        if let Some(r) = self.cancel_summand(a, b) {
            return r;
        }
        // Common factors: (−x) + (−y) = −(x + y) and c·x + c·y = c·(x + y), so negations turn
        // into subtractions and constant factors cancel (the ½ of d√s against the 2 of d(x²)).
        if let Some(x) = ra.filter(|_| ca == cb && ca != 1.0) {
            if let Some(y) = rb {
                let s = self.add(x, y);
                let c = self.constant(ca);
                return self.mul(c, s);
            }
        }
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.intern(Node::Add(a, b))
    }

    /// A summand that cancels: (p + q) + (−p) = q and (p + q) − (p + u) = q − u (also with the
    /// sides and summands swapped). The time derivative of a × a, for one, is ȧ × a + a × ȧ,
    /// whose components are such differences; cancelled here they are exactly 0, not two
    /// products rounded apart.
    fn cancel_summand(&mut self, a: Id, b: Id) -> Option<Id> {
        for (s, t) in [(a, b), (b, a)] {
            let Node::Add(p, q) = self.node(s) else {
                continue;
            };
            let (ct, rt) = self.split_coefficient(t);
            for (x, y) in [(p, q), (q, p)] {
                let (cx, rx) = self.split_coefficient(x);
                if rx.is_some() && rx == rt && cx + ct == 0.0 {
                    return Some(y);
                }
            }
            // t = −(r + u): look for p or q among r, u.
            if ct != -1.0 {
                continue;
            }
            let Some(Node::Add(r, u)) = rt.map(|t| self.node(t)) else {
                continue;
            };
            for (x, y) in [(p, q), (q, p)] {
                for (z, w) in [(r, u), (u, r)] {
                    if x == z {
                        return Some(self.sub(y, w));
                    }
                }
            }
        }
        None
    }

    pub fn neg(&mut self, a: Id) -> Id {
        match self.node(a) {
            Node::Const(bits) => self.constant(-f64::from_bits(bits)),
            Node::Neg(x) => x,
            Node::Mul(x, y) if self.as_const(x).is_some() => {
                let c = self.constant(-self.as_const(x).unwrap_or(1.0));
                self.mul(c, y)
            }
            _ => self.intern(Node::Neg(a)),
        }
    }

    pub fn sub(&mut self, a: Id, b: Id) -> Id {
        let nb = self.neg(b);
        self.add(a, nb)
    }

    pub fn mul(&mut self, a: Id, b: Id) -> Id {
        if let (Some(x), Some(y)) = (self.as_const(a), self.as_const(b)) {
            return self.constant(x * y);
        }
        // Constants go first so that `c * x` is recognised by the folds below.
        let (a, b) = if self.as_const(b).is_some() {
            (b, a)
        } else {
            (a, b)
        };
        if let Some(c) = self.as_const(a) {
            if c == 0.0 {
                return self.constant(0.0);
            }
            if c == 1.0 {
                return b;
            }
            if c == -1.0 {
                return self.neg(b);
            }
            match self.node(b) {
                Node::Mul(p, q) if self.as_const(p).is_some() => {
                    let k = self.constant(c * self.as_const(p).unwrap_or(1.0));
                    return self.mul(k, q);
                }
                Node::Neg(x) => {
                    let k = self.constant(-c);
                    return self.mul(k, x);
                }
                _ => {}
            }
            return self.intern(Node::Mul(a, b));
        }
        // Pull negations out so that −x·y and x·(−y) share x·y.
        match (self.node(a), self.node(b)) {
            (Node::Neg(x), Node::Neg(y)) => return self.mul(x, y),
            (Node::Neg(x), _) => {
                let m = self.mul(x, b);
                return self.neg(m);
            }
            (_, Node::Neg(y)) => {
                let m = self.mul(a, y);
                return self.neg(m);
            }
            _ => {}
        }
        // Pull constant factors out: (c·x)·y = c·(x·y).
        for (k, other) in [(a, b), (b, a)] {
            if let Node::Mul(p, q) = self.node(k) {
                if let Some(c) = self.as_const(p) {
                    let m = self.mul(q, other);
                    let cc = self.constant(c);
                    return self.mul(cc, m);
                }
            }
        }
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.intern(Node::Mul(a, b))
    }

    pub fn recip(&mut self, a: Id) -> Id {
        match self.node(a) {
            Node::Const(bits) if f64::from_bits(bits) != 0.0 => {
                self.constant(1.0 / f64::from_bits(bits))
            }
            Node::Recip(x) => x,
            Node::Neg(x) => {
                let r = self.recip(x);
                self.neg(r)
            }
            _ => self.intern(Node::Recip(a)),
        }
    }

    pub fn div(&mut self, a: Id, b: Id) -> Id {
        let r = self.recip(b);
        self.mul(a, r)
    }

    pub fn sqrt(&mut self, a: Id) -> Id {
        match self.as_const(a) {
            Some(c) if c >= 0.0 => self.constant(c.sqrt()),
            _ => self.intern(Node::Sqrt(a)),
        }
    }

    pub fn sin(&mut self, a: Id) -> Id {
        match self.as_const(a) {
            Some(c) => self.constant(c.sin()),
            None => self.intern(Node::Sin(a)),
        }
    }

    pub fn cos(&mut self, a: Id) -> Id {
        match self.as_const(a) {
            Some(c) => self.constant(c.cos()),
            None => self.intern(Node::Cos(a)),
        }
    }

    /// x^n by repeated squaring, so that x², x⁴, … are shared nodes.
    pub fn powi(&mut self, x: Id, n: i32) -> Id {
        if n < 0 {
            let p = self.powi(x, n.checked_neg().unwrap_or(i32::MAX));
            return self.recip(p);
        }
        let mut result = self.constant(1.0);
        let mut base = x;
        let mut e = n as u32;
        while e > 0 {
            if e & 1 == 1 {
                result = self.mul(result, base);
            }
            e >>= 1;
            if e > 0 {
                base = self.mul(base, base);
            }
        }
        result
    }

    pub fn boolean(&mut self, b: bool) -> Id {
        self.intern(Node::Bool(b))
    }

    pub fn as_bool(&self, id: Id) -> Option<bool> {
        match self.node(id) {
            Node::Bool(b) => Some(b),
            _ => None,
        }
    }

    pub fn cmp(&mut self, op: CmpOp, a: Id, b: Id) -> Id {
        if let (Some(x), Some(y)) = (self.as_const(a), self.as_const(b)) {
            return self.boolean(op.eval(x, y));
        }
        self.intern(Node::Cmp(op, a, b))
    }

    pub fn and(&mut self, a: Id, b: Id) -> Id {
        match (self.as_bool(a), self.as_bool(b)) {
            (Some(false), _) | (_, Some(false)) => self.boolean(false),
            (Some(true), _) => b,
            (_, Some(true)) => a,
            _ if a == b => a,
            _ => self.intern(Node::And(a, b)),
        }
    }

    pub fn or(&mut self, a: Id, b: Id) -> Id {
        match (self.as_bool(a), self.as_bool(b)) {
            (Some(true), _) | (_, Some(true)) => self.boolean(true),
            (Some(false), _) => b,
            (_, Some(false)) => a,
            _ if a == b => a,
            _ => self.intern(Node::Or(a, b)),
        }
    }

    pub fn not(&mut self, a: Id) -> Id {
        match self.node(a) {
            Node::Bool(b) => self.boolean(!b),
            Node::Not(x) => x,
            _ => self.intern(Node::Not(a)),
        }
    }

    /// `if cond { then } else { otherwise }` on scalars.
    pub fn select(&mut self, cond: Id, then: Id, otherwise: Id) -> Id {
        if then == otherwise {
            return then;
        }
        match self.as_bool(cond) {
            Some(true) => then,
            Some(false) => otherwise,
            None => self.intern(Node::Select(cond, then, otherwise)),
        }
    }

    /// The piecewise provenance of a select, if it comes from an `if` of a function body.
    pub fn piece(&self, id: Id) -> Option<Piece> {
        self.pieces.get(&id).copied()
    }

    /// Marks the select `id` as made by an `if` of function `func`; a select that already has
    /// a provenance keeps it, and a node that is not a select (a folded `if`) has none.
    pub fn mark_piece(&mut self, id: Id, func: u32) {
        if matches!(self.node(id), Node::Select(..)) {
            self.pieces.entry(id).or_insert(Piece {
                func,
                origin: id,
                order: 0,
            });
        }
    }

    /// The name of a value, if a `let` bound it (or it was inherited).
    pub fn name(&self, id: Id) -> Option<Name> {
        self.names.get(&id).copied()
    }

    /// The text of a name.
    pub fn name_text(&self, name: Name) -> &str {
        &self.texts[name.text as usize]
    }

    /// Names `id` component `comp` of `text`: a node keeps the first name a `let` gives it,
    /// and a `let` replaces an inherited name (the caller's name for a result is better than
    /// the callee's).
    pub fn set_name(&mut self, id: Id, text: &str, comp: Option<usize>) {
        if !matches!(self.name(id), Some(Name { own: true, .. })) {
            let name = self.new_name(text, comp, true);
            self.names.insert(id, name);
        }
    }

    /// Names `id` as [`Graph::set_name`] does, but only if it has no name, and so that any
    /// `let` renames it (a function's result: the caller usually binds it).
    pub fn suggest_name(&mut self, id: Id, text: &str, comp: Option<usize>) {
        if self.name(id).is_none() {
            let name = self.new_name(text, comp, false);
            self.names.insert(id, name);
        }
    }

    fn new_name(&mut self, text: &str, comp: Option<usize>, own: bool) -> Name {
        let text = match self.text_index.get(text) {
            Some(&t) => t,
            None => {
                let t = self.texts.len() as u32;
                self.texts.push(text.to_string());
                self.text_index.insert(text.to_string(), t);
                t
            }
        };
        Name {
            text,
            comp: comp.map(|c| c as u16),
            own,
        }
    }

    /// `to` was made from `from` by `step` derivatives (0: the same value, substituted): it
    /// inherits `from`'s provenance with the order raised by `step`, where it keeps a lower
    /// one, and (for the same value) `from`'s name where it has none.
    pub fn inherit(&mut self, from: Id, to: Id, step: u32) {
        if from == to {
            return;
        }
        if let Some(p) = self.piece(from) {
            if matches!(self.node(to), Node::Select(..)) {
                let p = Piece {
                    order: p.order + step,
                    ..p
                };
                match self.pieces.get(&to) {
                    Some(q) if q.order >= p.order => {}
                    _ => {
                        self.pieces.insert(to, p);
                    }
                }
            }
        }
        if step == 0 {
            if let Some(n) = self.name(from) {
                self.names.entry(to).or_insert(Name { own: false, ..n });
            }
        }
    }

    /// The derivative of the select `of` whose arms' derivatives are `then` and `otherwise`:
    /// a select on the same condition, one derivative further from the `if` that made `of`.
    pub fn select_tangent(&mut self, of: Id, then: Id, otherwise: Id) -> Id {
        let Node::Select(c, ..) = self.node(of) else {
            panic!("select_tangent of a node that is not a select");
        };
        let d = self.select(c, then, otherwise);
        self.inherit(of, d, 1);
        d
    }

    /// Rebuilds node `from` on new operands through the simplifying constructors; the new node
    /// inherits what `from` is (see [`Graph::inherit`]).
    pub fn rebuild(&mut self, from: Id, ch: &[Id]) -> Id {
        let r = self.rebuild_node(self.node(from), ch);
        self.inherit(from, r, 0);
        r
    }

    fn rebuild_node(&mut self, node: Node, ch: &[Id]) -> Id {
        match node {
            Node::Add(..) => self.add(ch[0], ch[1]),
            Node::Mul(..) => self.mul(ch[0], ch[1]),
            Node::Neg(_) => self.neg(ch[0]),
            Node::Recip(_) => self.recip(ch[0]),
            Node::Sqrt(_) => self.sqrt(ch[0]),
            Node::Sin(_) => self.sin(ch[0]),
            Node::Cos(_) => self.cos(ch[0]),
            Node::Select(..) => self.select(ch[0], ch[1], ch[2]),
            Node::Cmp(op, ..) => self.cmp(op, ch[0], ch[1]),
            Node::And(..) => self.and(ch[0], ch[1]),
            Node::Or(..) => self.or(ch[0], ch[1]),
            Node::Not(_) => self.not(ch[0]),
            leaf => self.intern(leaf),
        }
    }

    /// All nodes reachable from `roots`, in increasing id (topological) order.
    pub fn live(&self, roots: &[Id]) -> Vec<Id> {
        let mut seen = vec![false; self.nodes.len()];
        let mut stack: Vec<Id> = roots.to_vec();
        while let Some(id) = stack.pop() {
            if std::mem::replace(&mut seen[id.index()], true) {
                continue;
            }
            stack.extend(self.node(id).children());
        }
        (0..self.nodes.len())
            .filter(|&i| seen[i])
            .map(|i| Id(i as u32))
            .collect()
    }

    /// Whether any node reachable from `root` satisfies `pred` (memoised over the DAG).
    pub fn any_reachable(&self, roots: &[Id], pred: impl Fn(&Node) -> bool) -> bool {
        self.live(roots).into_iter().any(|id| pred(&self.node(id)))
    }

    /// Evaluates scalar `roots` numerically (leaves through `leaf`); conditions give 1 or 0.
    pub fn eval(&self, roots: &[Id], leaf: &dyn Fn(Node) -> f64) -> Vec<f64> {
        let live = self.live(roots);
        let mut val: HashMap<Id, f64> =
            HashMap::with_capacity_and_hasher(live.len(), Default::default());
        for id in live {
            let n = self.node(id);
            let c = |k: Id| val[&k];
            let v = match n {
                Node::Const(b) => f64::from_bits(b),
                Node::Input(_) | Node::Sym(_) | Node::Deferred(_) => leaf(n),
                Node::Add(a, b) => c(a) + c(b),
                Node::Mul(a, b) => c(a) * c(b),
                Node::Neg(a) => -c(a),
                Node::Recip(a) => 1.0 / c(a),
                Node::Sqrt(a) => c(a).sqrt(),
                Node::Sin(a) => c(a).sin(),
                Node::Cos(a) => c(a).cos(),
                Node::Select(k, a, b) => {
                    if c(k) != 0.0 {
                        c(a)
                    } else {
                        c(b)
                    }
                }
                Node::Bool(b) => f64::from(u8::from(b)),
                Node::Cmp(op, a, b) => f64::from(u8::from(op.eval(c(a), c(b)))),
                Node::And(a, b) => f64::from(u8::from(c(a) != 0.0 && c(b) != 0.0)),
                Node::Or(a, b) => f64::from(u8::from(c(a) != 0.0 || c(b) != 0.0)),
                Node::Not(a) => f64::from(u8::from(c(a) == 0.0)),
            };
            val.insert(id, v);
        }
        roots.iter().map(|r| val[r]).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shared_summands_cancel() {
        let mut g = Graph::new();
        let (p, q, u) = (g.input(0), g.input(1), g.input(2));
        let pq = g.add(p, q);
        let pu = g.add(p, u);
        let d = g.sub(pq, pu);
        let want = g.sub(q, u);
        assert_eq!(d, want);
        let up = g.add(u, p);
        assert_eq!(g.sub(pq, up), want, "summands in the other order");
        let np = g.neg(p);
        assert_eq!(g.add(pq, np), q);
        assert_eq!(g.add(np, pq), q);
        // No shared summand: an ordinary difference.
        let qu = g.add(q, u);
        let e = g.sub(pq, qu);
        assert_eq!(e, g.sub(p, u));
        let uu = g.add(u, u);
        let f = g.sub(pq, uu);
        assert!(matches!(g.node(f), Node::Add(..)));
    }

    #[test]
    fn equal_subexpressions_are_one_node() {
        let mut g = Graph::new();
        let x = g.input(0);
        let y = g.input(1);
        let a = g.mul(x, y);
        let b = g.mul(y, x);
        assert_eq!(a, b);
        let s1 = g.sin(a);
        let s2 = g.sin(b);
        assert_eq!(s1, s2);
    }

    #[test]
    fn safe_identities_fold() {
        let mut g = Graph::new();
        let x = g.input(0);
        let zero = g.constant(0.0);
        let one = g.constant(1.0);
        assert_eq!(g.add(x, zero), x);
        assert_eq!(g.mul(x, one), x);
        assert_eq!(g.mul(x, zero), zero);
        assert_eq!(g.sub(x, x), zero);
        let n = g.neg(x);
        assert_eq!(g.neg(n), x);
        let two = g.constant(2.0);
        let three = g.constant(3.0);
        assert_eq!(g.add(two, three), g.constant(5.0));
        let xx = g.add(x, x);
        assert_eq!(g.node(xx), Node::Mul(two, x));
    }

    #[test]
    fn powi_shares_squares_and_evaluates() {
        let mut g = Graph::new();
        let x = g.input(0);
        let p5 = g.powi(x, 5);
        let p4 = g.powi(x, 4);
        let pm2 = g.powi(x, -2);
        let v = g.eval(&[p5, p4, pm2], &|_| 1.5);
        assert!((v[0] - 1.5f64.powi(5)).abs() < 1e-12);
        assert!((v[1] - 1.5f64.powi(4)).abs() < 1e-12);
        assert!((v[2] - 1.5f64.powi(-2)).abs() < 1e-12);
        // x^4 is reused inside x^5.
        assert!(g.live(&[p5]).contains(&p4));
    }
}
