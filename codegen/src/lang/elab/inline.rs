//! Calls of user functions: a body is built once over placeholders, then substituted per call.

use super::scope::{Bound, Kind, Scope};
use super::{At, Ctx, Elab, MAX_INLINE_DEPTH, R};
use crate::diff;
use crate::graph::{Graph, Id, Node};
use crate::lang::Value;
use rustc_hash::FxHashMap as HashMap;

impl Elab<'_> {
    /// The number of the function being built (the innermost call), for the provenance of
    /// its `if`s.
    pub(super) fn current_function(&mut self) -> Option<u32> {
        let key = self.call_stack.last()?;
        let n = match self.funcs.iter().position(|k| k == key) {
            Some(n) => n,
            None => {
                self.funcs.push(key.clone());
                self.funcs.len() - 1
            }
        };
        Some(n as u32)
    }

    pub(super) fn args(
        &mut self,
        args: &syn::punctuated::Punctuated<syn::Expr, syn::Token![,]>,
        sc: &mut Scope,
        cx: &Ctx,
    ) -> R<Vec<Value>> {
        args.iter().map(|a| self.expr(a, sc, cx)).collect()
    }

    pub(super) fn call(&mut self, c: &syn::ExprCall, sc: &mut Scope, cx: &Ctx) -> R<Value> {
        let loc = (cx, c);
        let syn::Expr::Path(p) = &*c.func else {
            return Err(self.err(
                loc,
                "only named functions can be called",
                "not a function name",
            ));
        };
        let (module, name) = self.path_parts(&p.path, cx)?;
        if module.is_none() {
            match name.as_str() {
                "dt" => return self.dt_call(c, sc, cx),
                "dt_in" => return self.dt_in_call(c, sc, cx),
                "grad" => return self.grad_call(c, sc, cx),
                "jacobian" => return self.jacobian_call(c, sc, cx),
                "directional" => return self.directional_call(c, sc, cx),
                "each" | "sum" => return self.family_call(&name, c, sc, cx),
                "param" | "state" | "input" | "reference" | "dynamics" | "dynamics_in"
                | "output" => {
                    return Err(self.err_help(
                        loc,
                        format!("`{name}()` declares part of a system"),
                        "not allowed here",
                        "write it as a statement of a #[system] body, e.g. `let p: Vec3 = state();` or `dynamics(p, v);`",
                    ))
                }
                _ => {}
            }
            if let Some(v) = self.builtin_call(&name, c, sc, cx)? {
                return Ok(v);
            }
        }
        let key = Self::candidate_modules(&module, cx)
            .into_iter()
            .map(|m| (m, name.clone()))
            .find(|k| self.prog.fns.contains_key(k));
        let Some(key) = key else {
            return Err(self.err(loc, format!("unknown function `{name}`"), "not defined"));
        };
        let args = self.args(&c.args, sc, cx)?;
        self.inline(&key, args, loc)
    }

    /// Calls a user function: its body is built once with placeholders, then the arguments are
    /// substituted for them.
    fn inline(
        &mut self,
        key: &(String, String),
        args: Vec<Value>,
        loc: impl At + Copy,
    ) -> R<Value> {
        self.check_args(key, &args, loc)?;
        let (syms, body) = self.body_of(key, loc)?;
        let map: HashMap<Id, Id> = syms
            .iter()
            .copied()
            .zip(args.iter().flat_map(|a| a.c.iter().copied()))
            .collect();
        let mut memo = HashMap::default();
        let mut c = Vec::with_capacity(body.c.len());
        for &r in &body.c {
            let mut leaf =
                |g: &mut Graph, n: Node| -> R<Option<Id>> { Ok(map.get(&g.intern(n)).copied()) };
            c.push(diff::substitute(&mut self.g, r, &mut memo, &mut leaf)?);
        }
        self.check_size(loc)?;
        Ok(Value::new(body.shape, c))
    }

    /// The arguments of a call: as many as the function takes, each of its shape.
    fn check_args(&self, key: &(String, String), args: &[Value], loc: impl At + Copy) -> R<()> {
        let def = &self.prog.fns[key];
        if args.len() != def.params.len() {
            return Err(self.err(
                loc,
                format!(
                    "`{}` takes {} argument(s), {} given",
                    def.name,
                    def.params.len(),
                    args.len()
                ),
                "wrong number of arguments",
            ));
        }
        for (a, (pname, shape, _)) in args.iter().zip(&def.params) {
            if a.shape != *shape {
                return Err(self.err(
                    loc,
                    format!(
                        "shape mismatch: argument `{pname}` of `{}` is a {}, given a {}",
                        def.name,
                        shape.name(),
                        a.shape.name()
                    ),
                    "argument of the wrong shape",
                ));
            }
        }
        Ok(())
    }

    /// The body of a function over its placeholders, built on its first call; a function that
    /// is being built when it is called again calls itself.
    fn body_of(&mut self, key: &(String, String), loc: impl At + Copy) -> R<(Vec<Id>, Value)> {
        if let Some(b) = self.fn_cache.get(key) {
            return Ok(b.clone());
        }
        let name = &self.prog.fns[key].name;
        if self.call_stack.contains(key) {
            return Err(self.err(
                loc,
                format!(
                    "`{name}` calls itself: functions are inlined, so recursion is not allowed"
                ),
                "recursive call",
            ));
        }
        if self.call_stack.len() >= MAX_INLINE_DEPTH {
            return Err(self.err(
                loc,
                format!("functions nest more than {MAX_INLINE_DEPTH} calls deep"),
                "too deep",
            ));
        }
        self.call_stack.push(key.clone());
        let built = self.build_fn(key);
        self.call_stack.pop();
        let built = built?;
        self.fn_cache.insert(key.clone(), built.clone());
        Ok(built)
    }

    fn build_fn(&mut self, key: &(String, String)) -> R<(Vec<Id>, Value)> {
        let prog = self.prog;
        let def = &prog.fns[key];
        self.used_files.insert(def.loc.file);
        let cx = Ctx {
            module: def.module.clone(),
            file: def.loc.file,
            in_system: false,
        };
        let mut sc = Scope::default();
        sc.push();
        let mut syms = Vec::new();
        for (pname, shape, _) in &def.params {
            let c: Vec<Id> = (0..shape.len())
                .map(|_| {
                    let s = self.g.sym(self.next_sym);
                    self.next_sym += 1;
                    s
                })
                .collect();
            syms.extend(&c);
            sc.bind(
                pname.clone(),
                Bound {
                    value: Value::new(*shape, c),
                    kind: Kind::FnParam,
                },
            );
        }
        let v = self.block(&def.body, &mut sc, &cx)?;
        if v.shape != def.ret {
            let loc = self.loc(&cx, &def.body);
            return Err(self.err(
                loc,
                format!(
                    "`{}` is declared to return {} but returns a {}",
                    def.name,
                    def.ret.name(),
                    v.shape.name()
                ),
                "body of the wrong shape",
            ));
        }
        // The result is known by the function's name unless the caller binds it.
        let vector = v.c.len() > 1;
        for (i, &id) in v.c.iter().enumerate() {
            self.g.suggest_name(id, &def.name, vector.then_some(i));
        }
        Ok((syms, v))
    }
}
