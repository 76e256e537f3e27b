//! Parameters, states and references: one slot type for the three, the declarations that
//! create their input nodes, and the finished instance's view of them.

use super::scope::{Bound, Kind, Scope};
use super::{Elab, InputKind, R};
use crate::error::Loc;
use crate::graph::{Graph, Id, Node};
use crate::lang::system::InstanceStats;
use crate::lang::{Shape, Value};
use rustc_hash::FxHashMap as HashMap;
use std::collections::{BTreeMap, BTreeSet};

/// A parameter, a state variable or a reference: its name, shape and input nodes.
/// `jets[k][i]` is component i of the k-th derivative; `order` is the highest derivative (0 for
/// a parameter or a state, which have one entry).
#[derive(Clone, Debug)]
pub struct Slot {
    pub name: String,
    pub shape: Shape,
    pub order: usize,
    pub jets: Vec<Vec<Id>>,
}

impl Slot {
    /// The components of the value itself (derivative 0).
    pub fn c(&self) -> &[Id] {
        &self.jets[0]
    }
}

/// What a state declared so far is: for `dynamics(x, …)`.
pub(crate) struct StateDecl<'a> {
    pub slot: &'a Slot,
    /// Where its dynamics are declared, if they are.
    pub dynamics: Option<Loc>,
}

/// Everything an instance needs from its elaboration.
pub(crate) struct Elaborated {
    pub graph: Graph,
    pub inputs: Vec<InputKind>,
    pub params: Vec<Slot>,
    pub states: Vec<Slot>,
    /// With `order` the highest derivative the outputs use.
    pub refs: Vec<Slot>,
    pub files: Vec<usize>,
    pub used_aliases: BTreeSet<String>,
    pub aliases: BTreeMap<String, String>,
    pub stats: InstanceStats,
}

impl Elab<'_> {
    /// The input node of a parameter, creating its slot on first use.
    pub(crate) fn param_input(&mut self, module: &str, name: &str, loc: Loc) -> R<Value> {
        self.system_param(module, name, Shape::Scalar, loc)
    }

    /// A parameter's input nodes, its slot created on first use: a `const` of a file or a
    /// `let k = param();` / `let m: [f64; N] = param();` of a system body.
    pub(crate) fn system_param(
        &mut self,
        module: &str,
        name: &str,
        shape: Shape,
        loc: Loc,
    ) -> R<Value> {
        let key = (module.to_string(), name.to_string());
        if let Some(&i) = self.param_index.get(&key) {
            let p = &self.params[i];
            return Ok(Value::new(p.shape, p.c().to_vec()));
        }
        if let Some(i) = self.params.iter().position(|p| p.name == name) {
            let other = self.param_locs[i];
            let (l, _) = self.prog.files[other.file].line_col(other.start);
            return Err(self.err_help(
                loc,
                format!("two parameters named `{name}` meet in one system"),
                "second parameter of this name",
                format!(
                    "the other is declared in {}:{l}; rename one",
                    self.prog.files[other.file].path
                ),
            ));
        }
        self.declare_param(key, shape, loc)
    }

    fn declare_param(&mut self, key: (String, String), shape: Shape, loc: Loc) -> R<Value> {
        let index = self.params.len();
        let c: Vec<Id> = (0..shape.len())
            .map(|i| self.new_input(InputKind::Param(index, i)))
            .collect();
        self.params.push(Slot {
            name: key.1.clone(),
            shape,
            order: 0,
            jets: vec![c.clone()],
        });
        self.param_locs.push(loc);
        self.param_index.insert(key, index);
        Ok(Value::new(shape, c))
    }

    /// Declares state `name` and binds it in `sc`.
    pub(crate) fn declare_state(&mut self, name: String, shape: Shape, sc: &mut Scope) {
        let index = self.states.len();
        let c: Vec<Id> = (0..shape.len())
            .map(|i| self.new_input(InputKind::State(index, i)))
            .collect();
        self.states.push(Slot {
            name: name.clone(),
            shape,
            order: 0,
            jets: vec![c.clone()],
        });
        self.dynamics.push(None);
        let value = Value::new(shape, c);
        sc.bind(
            name,
            Bound {
                value,
                kind: Kind::State(index),
            },
        );
    }

    /// Declares reference `name`, whose trajectory supplies derivatives up to `max_order`, and
    /// binds it in `sc`. Its derivatives get input nodes when a `dt` needs them.
    pub(crate) fn declare_reference(
        &mut self,
        name: String,
        shape: Shape,
        max_order: usize,
        sc: &mut Scope,
    ) {
        let index = self.refs.len();
        let c: Vec<Id> = (0..shape.len())
            .map(|comp| {
                self.new_input(InputKind::Reference {
                    index,
                    order: 0,
                    comp,
                })
            })
            .collect();
        self.refs.push(Slot {
            name: name.clone(),
            shape,
            order: max_order,
            jets: vec![c.clone()],
        });
        sc.bind(
            name,
            Bound {
                value: Value::new(shape, c),
                kind: Kind::Reference,
            },
        );
    }

    pub(crate) fn is_state(&self, name: &str) -> bool {
        self.states.iter().any(|s| s.name == name)
    }

    pub(crate) fn state(&self, index: usize) -> StateDecl<'_> {
        StateDecl {
            slot: &self.states[index],
            dynamics: self.dynamics[index].as_ref().map(|(_, l)| *l),
        }
    }

    pub(crate) fn set_dynamics(&mut self, index: usize, rate: Vec<Id>, loc: Loc) {
        self.dynamics[index] = Some((rate, loc));
    }

    /// Where `dynamics_in(flow, state index, …)` was declared, if it was.
    pub(crate) fn flow_dynamics(&self, flow: &str, index: usize) -> Option<Loc> {
        self.flows
            .iter()
            .find(|f| f.name == flow)
            .and_then(|f| f.dynamics.get(&index))
            .map(|(_, l)| *l)
    }

    /// `dynamics_in(flow, state index, rate)`; the flow is created by its first declaration.
    pub(crate) fn set_flow_dynamics(&mut self, flow: &str, index: usize, rate: Vec<Id>, loc: Loc) {
        let f = match self.flows.iter().position(|f| f.name == flow) {
            Some(i) => &mut self.flows[i],
            None => {
                self.flows.push(super::Flow {
                    name: flow.to_string(),
                    dynamics: BTreeMap::new(),
                    memo: HashMap::default(),
                });
                let last = self.flows.len() - 1;
                &mut self.flows[last]
            }
        };
        f.dynamics.insert(index, (rate, loc));
    }

    /// The instance's graph and slots, with references cut to the derivatives that the nodes
    /// below `roots` read.
    pub(crate) fn finish(self, roots: &[Id]) -> Elaborated {
        let live = self.g.live(roots);
        let mut order_used = vec![0usize; self.refs.len()];
        for &id in &live {
            if let Node::Input(slot) = self.g.node(id) {
                if let InputKind::Reference { index, order, .. } = self.inputs[slot as usize] {
                    order_used[index] = order_used[index].max(order);
                }
            }
        }
        let stats = InstanceStats {
            nodes_total: self.g.len(),
            nodes_live: live.len(),
            nodes_per_dt_level: self.nodes_per_dt_level(),
        };
        let refs = self
            .refs
            .into_iter()
            .zip(&order_used)
            .map(|(r, &order)| Slot {
                jets: r.jets[..=order.min(r.jets.len() - 1)].to_vec(),
                order,
                ..r
            })
            .collect();
        Elaborated {
            graph: self.g,
            inputs: self.inputs,
            params: self.params,
            states: self.states,
            refs,
            files: self.used_files.into_iter().collect(),
            used_aliases: self.used_aliases,
            aliases: self.aliases,
            stats,
        }
    }
}
