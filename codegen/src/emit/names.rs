//! The names of a body's `let`s. A value a derivation binds with `let` keeps its name (with
//! the component for a vector or matrix: `force_l_0`); every other value is numbered within
//! the named value it first feeds (`force_l_t3`), so that a local change to a derivation
//! renumbers locally, not the whole function. Conditions bound because several `if`s test them
//! are numbered the same way (`sigma_c0`).

use crate::graph::{Graph, Id};
use rustc_hash::{FxHashMap as HashMap, FxHashSet as HashSet};
use std::collections::BTreeMap;

/// Words that cannot name a `let`.
const KEYWORDS: &[&str] = &[
    "abstract", "as", "async", "await", "become", "box", "break", "const", "continue", "crate",
    "do", "dyn", "else", "enum", "extern", "false", "final", "fn", "for", "gen", "if", "impl",
    "in", "let", "loop", "macro", "match", "mod", "move", "mut", "override", "priv", "pub", "ref",
    "return", "self", "static", "struct", "super", "trait", "true", "try", "type", "typeof",
    "union", "unsafe", "unsized", "use", "virtual", "where", "while", "yield",
];

/// Names the emitted code uses for other things: the arguments and the crates.
const RESERVED: &[&str] = &["params", "_params", "state", "libm", "core", "f32", "f64"];

/// Temporaries that feed no named value (none do in a well-formed body; a safe default).
const UNOWNED: &str = "t";

/// A valid snake_case Rust identifier for `text` (ASCII letters, digits and `_`, no keyword).
pub fn sanitize(text: &str) -> String {
    let mut s: String = text
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() || s.chars().all(|c| c == '_') {
        s = "v".into();
    }
    if s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert_str(0, "v_");
    }
    if KEYWORDS.contains(&s.as_str()) {
        s.push('_');
    }
    s
}

pub struct Namer<'g> {
    g: &'g Graph,
    /// The named value each emitted node feeds first (by its sanitized name).
    owner: HashMap<Id, String>,
    /// Temporaries and conditions numbered so far, per owner.
    counters: BTreeMap<(String, char), usize>,
    used: HashSet<String>,
}

impl<'g> Namer<'g> {
    /// `emitted`: the nodes the body binds, each with what its statement reads; `reserved`:
    /// names taken by the function's arguments.
    pub fn new<'r>(
        g: &'g Graph,
        emitted: &[(Id, Vec<Id>)],
        reserved: impl IntoIterator<Item = &'r str>,
    ) -> Self {
        let mut first_user: HashMap<Id, Id> = HashMap::default();
        for (user, reads) in emitted {
            for &x in reads {
                record_use(g, x, *user, &mut first_user);
            }
        }
        let mut ids: Vec<Id> = emitted.iter().map(|(id, _)| *id).collect();
        ids.sort_unstable_by(|a, b| b.cmp(a));
        let mut owner: HashMap<Id, String> =
            HashMap::with_capacity_and_hasher(ids.len(), Default::default());
        // Users have higher ids than what they use: in decreasing order a user's owner is
        // known before the nodes it reads.
        for id in ids {
            let o = match g.name(id) {
                Some(n) => sanitize(g.name_text(n)),
                None => match first_user.get(&id).and_then(|u| owner.get(u)) {
                    Some(o) => o.clone(),
                    None => UNOWNED.to_string(),
                },
            };
            owner.insert(id, o);
        }
        let used = RESERVED
            .iter()
            .copied()
            .chain(reserved)
            .map(str::to_string)
            .collect();
        Namer {
            g,
            owner,
            counters: BTreeMap::new(),
            used,
        }
    }

    /// The name of the value `id`, bound now.
    pub fn value(&mut self, id: Id) -> String {
        let wanted = match self.g.name(id) {
            Some(n) => {
                let base = sanitize(self.g.name_text(n));
                match n.comp {
                    Some(c) => format!("{base}_{c}"),
                    None => base,
                }
            }
            None => self.numbered(id, 't'),
        };
        self.fresh(wanted)
    }

    /// The name of the shared condition `id`, bound now.
    pub fn condition(&mut self, id: Id) -> String {
        let wanted = self.numbered(id, 'c');
        self.fresh(wanted)
    }

    fn numbered(&mut self, id: Id, kind: char) -> String {
        let owner = self
            .owner
            .get(&id)
            .cloned()
            .unwrap_or_else(|| UNOWNED.to_string());
        let k = self.counters.entry((owner.clone(), kind)).or_default();
        let name = if owner == UNOWNED {
            format!("{kind}{k}")
        } else {
            format!("{owner}_{kind}{k}")
        };
        *k += 1;
        name
    }

    /// `wanted`, or `wanted_2`, `wanted_3`, … if it is taken.
    fn fresh(&mut self, wanted: String) -> String {
        let mut name = wanted.clone();
        let mut n = 2;
        while self.used.contains(&name) {
            name = format!("{wanted}_{n}");
            n += 1;
        }
        self.used.insert(name.clone());
        name
    }
}

/// `user` reads `x`; a condition written inline is read through to its operands.
fn record_use(g: &Graph, x: Id, user: Id, first_user: &mut HashMap<Id, Id>) {
    let u = first_user.entry(x).or_insert(user);
    if user < *u {
        *u = user;
    }
    let node = g.node(x);
    if node.is_condition() {
        for c in node.children() {
            record_use(g, c, user, first_user);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_valid_identifiers() {
        assert_eq!(sanitize("force_l"), "force_l");
        assert_eq!(sanitize("Sigma_K"), "sigma_k");
        assert_eq!(sanitize("type"), "type_");
        assert_eq!(sanitize("r#type"), "r_type");
        assert_eq!(sanitize("ω"), "v");
        assert_eq!(sanitize("2x"), "v_2x");
    }

    /// A named node keeps its name, the nodes below it are numbered within it, a second node
    /// of one name gets a suffix, and arguments' names are never taken.
    #[test]
    fn temporaries_are_numbered_within_the_value_they_feed() {
        let mut g = Graph::new();
        let (x, y) = (g.input(0), g.input(1));
        let a = g.mul(x, y);
        let b = g.add(a, x);
        let c = g.sin(b);
        g.set_name(c, "force", Some(1));
        let d = g.cos(b);
        g.set_name(d, "state", None);
        let emitted = vec![(a, vec![x, y]), (b, vec![a, x]), (c, vec![b]), (d, vec![b])];
        let mut n = Namer::new(&g, &emitted, ["p_star"]);
        let names: Vec<String> = [a, b, c, d]
            .iter()
            .map(|&i| n.value(i).to_string())
            .collect();
        assert_eq!(names, ["force_t0", "force_t1", "force_1", "state_2"]);
    }
}
