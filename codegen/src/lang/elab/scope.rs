//! Lexical scopes: what each name bound by `let`, a function argument or a declaration stands for.

use crate::lang::Value;

/// What a name in scope stands for.
#[derive(Clone)]
pub(crate) enum Kind {
    Local,
    FnParam,
    State(usize),
    Reference,
    /// The index of `each(|i| …)` or `sum(|i| …)`, bound to this member.
    Index(usize),
}

#[derive(Clone)]
pub(crate) struct Bound {
    pub value: Value,
    pub kind: Kind,
}

/// Lexical scopes of `let` bindings.
#[derive(Default)]
pub(crate) struct Scope {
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
