//! Expressions: literals, names, arithmetic on shapes, components, blocks and `let`.

use super::scope::{Bound, Kind, Scope};
use super::{Ctx, Elab, LetTarget, MAX_EXPR_DEPTH, R};
use crate::graph::{Graph, Id};
use crate::lang::{Shape, Value};

impl Elab<'_> {
    pub(crate) fn expr(&mut self, e: &syn::Expr, sc: &mut Scope, cx: &Ctx) -> R<Value> {
        if self.depth >= MAX_EXPR_DEPTH {
            let loc = self.loc(cx, e);
            return Err(self.err_help(
                loc,
                format!("the expression nests more than {MAX_EXPR_DEPTH} operations deep"),
                "too deep",
                "split it with `let` bindings",
            ));
        }
        self.depth += 1;
        let v = self.expr_inner(e, sc, cx);
        self.depth -= 1;
        v
    }

    fn expr_inner(&mut self, e: &syn::Expr, sc: &mut Scope, cx: &Ctx) -> R<Value> {
        let loc = (cx, e);
        let v = match e {
            syn::Expr::Lit(l) => Value::scalar(self.literal(&l.lit, cx)?),
            syn::Expr::Paren(p) => self.expr(&p.expr, sc, cx)?,
            syn::Expr::Group(p) => self.expr(&p.expr, sc, cx)?,
            syn::Expr::Path(p) => self.name(&p.path, sc, cx)?,
            syn::Expr::Unary(u) => match u.op {
                syn::UnOp::Neg(_) => {
                    let v = self.expr(&u.expr, sc, cx)?;
                    self.map(&v, |g, x| g.neg(x))
                }
                _ => {
                    return Err(self.err(
                        loc,
                        "only `-` applies to numbers (`!` belongs in conditions)",
                        "unsupported operator",
                    ))
                }
            },
            syn::Expr::Binary(b) => self.binary(b, sc, cx)?,
            syn::Expr::Call(c) => self.call(c, sc, cx)?,
            syn::Expr::MethodCall(m) => self.method(m, sc, cx)?,
            syn::Expr::Field(f) => self.field(f, sc, cx)?,
            syn::Expr::Index(i) => self.index(i, sc, cx)?,
            syn::Expr::If(i) => self.if_chain(i, sc, cx)?,
            syn::Expr::Block(b) => self.block(&b.block, sc, cx)?,
            _ => {
                return Err(self.err(
                    loc,
                    "unsupported expression",
                    "not part of the derivation language",
                ))
            }
        };
        self.check_size(loc)?;
        Ok(v)
    }

    fn literal(&mut self, lit: &syn::Lit, cx: &Ctx) -> R<Id> {
        let loc = self.loc(cx, lit);
        let v = match lit {
            syn::Lit::Float(f) => f.base10_parse::<f64>().ok(),
            syn::Lit::Int(i) => i.base10_parse::<i64>().ok().map(|v| v as f64),
            _ => None,
        };
        match v {
            Some(v) if v.is_finite() => Ok(self.g.constant(v)),
            _ => Err(self.err(loc, "expected a finite number", "not a number")),
        }
    }

    fn name(&mut self, path: &syn::Path, sc: &Scope, cx: &Ctx) -> R<Value> {
        let loc = self.loc(cx, path);
        let (module, name) = self.path_parts(path, cx)?;
        if module.is_none() {
            if let Some(b) = sc.get(&name) {
                return Ok(b.value.clone());
            }
            if let Some(n) = self.family_constant(&name, loc)? {
                return Ok(n);
            }
        }
        for m in Self::candidate_modules(&module, cx) {
            if let Some(decl) = self.prog.params.get(&(m.clone(), name.clone())) {
                self.used_files.insert(decl.loc.file);
                let decl_loc = decl.loc;
                return self.param_input(&m, &name, decl_loc);
            }
        }
        Err(self.err(loc, format!("unknown name `{name}`"), "not defined here"))
    }

    fn map(&mut self, v: &Value, f: impl Fn(&mut Graph, Id) -> Id) -> Value {
        Value::new(v.shape, v.c.iter().map(|&x| f(&mut self.g, x)).collect())
    }

    pub(super) fn zip(
        &mut self,
        a: &Value,
        b: &Value,
        f: impl Fn(&mut Graph, Id, Id) -> Id,
    ) -> Value {
        Value::new(
            a.shape,
            a.c.iter()
                .zip(&b.c)
                .map(|(&x, &y)| f(&mut self.g, x, y))
                .collect(),
        )
    }

    fn binary(&mut self, b: &syn::ExprBinary, sc: &mut Scope, cx: &Ctx) -> R<Value> {
        let loc = (cx, b);
        use syn::BinOp as B;
        if matches!(
            b.op,
            B::Lt(_) | B::Le(_) | B::Gt(_) | B::Ge(_) | B::Eq(_) | B::Ne(_) | B::And(_) | B::Or(_)
        ) {
            return Err(self.err(
                loc,
                "a comparison is a condition: it belongs in `if …`",
                "not a number",
            ));
        }
        let x = self.expr(&b.left, sc, cx)?;
        let y = self.expr(&b.right, sc, cx)?;
        let mismatch = |s: &Self, what: &str| {
            s.err(
                loc,
                format!(
                    "shape mismatch: {} {what} {}",
                    x.shape.name(),
                    y.shape.name()
                ),
                "shapes do not fit",
            )
        };
        match b.op {
            B::Add(_) | B::Sub(_) => {
                if x.shape != y.shape {
                    return Err(mismatch(
                        self,
                        if matches!(b.op, B::Add(_)) { "+" } else { "-" },
                    ));
                }
                Ok(if matches!(b.op, B::Add(_)) {
                    self.zip(&x, &y, |g, p, q| g.add(p, q))
                } else {
                    self.zip(&x, &y, |g, p, q| g.sub(p, q))
                })
            }
            B::Mul(_) => match (x.shape, y.shape) {
                (Shape::Scalar, _) => Ok(self.map(&y, |g, q| g.mul(x.c[0], q))),
                (_, Shape::Scalar) => Ok(self.map(&x, |g, p| g.mul(p, y.c[0]))),
                (Shape::Mat3, Shape::Vec3) => Ok(self.mat_vec(&x, &y)),
                (Shape::Mat3, Shape::Mat3) => Ok(self.mat_mat(&x, &y)),
                _ => Err(self.err_help(
                    loc,
                    format!("shape mismatch: {} * {}", x.shape.name(), y.shape.name()),
                    "no product of these shapes",
                    "for vectors use dot(a, b) or cross(a, b)",
                )),
            },
            B::Div(_) => {
                if y.shape != Shape::Scalar {
                    return Err(mismatch(self, "/"));
                }
                let r = self.g.recip(y.c[0]);
                Ok(self.map(&x, |g, p| g.mul(p, r)))
            }
            _ => Err(self.err(loc, "unsupported operator", "use + - * /")),
        }
    }

    fn mat_vec(&mut self, m: &Value, v: &Value) -> Value {
        let c = (0..3)
            .map(|i| self.dot_ids(&m.c[3 * i..3 * i + 3], &v.c))
            .collect();
        Value::new(Shape::Vec3, c)
    }

    fn mat_mat(&mut self, a: &Value, b: &Value) -> Value {
        let mut c = Vec::with_capacity(9);
        for i in 0..3 {
            for j in 0..3 {
                let col = [b.c[j], b.c[3 + j], b.c[6 + j]];
                c.push(self.dot_ids(&a.c[3 * i..3 * i + 3], &col));
            }
        }
        Value::new(Shape::Mat3, c)
    }

    pub(super) fn dot_ids(&mut self, a: &[Id], b: &[Id]) -> Id {
        let mut acc = self.g.constant(0.0);
        for (&x, &y) in a.iter().zip(b) {
            let p = self.g.mul(x, y);
            acc = self.g.add(acc, p);
        }
        acc
    }

    fn field(&mut self, f: &syn::ExprField, sc: &mut Scope, cx: &Ctx) -> R<Value> {
        let loc = (cx, f);
        let v = self.expr(&f.base, sc, cx)?;
        let i = match &f.member {
            syn::Member::Named(id) => match id.to_string().as_str() {
                "x" => 0,
                "y" => 1,
                "z" => 2,
                _ => usize::MAX,
            },
            syn::Member::Unnamed(_) => usize::MAX,
        };
        if !v.shape.is_vector() || i >= v.shape.len() {
            return Err(self.err(
                loc,
                format!("no such component of a {}", v.shape.name()),
                "use .x, .y (and .z for Vec3)",
            ));
        }
        Ok(Value::scalar(v.c[i]))
    }

    fn index(&mut self, ix: &syn::ExprIndex, sc: &mut Scope, cx: &Ctx) -> R<Value> {
        let v = self.expr(&ix.expr, sc, cx)?;
        let k = self.const_index(&ix.index, sc, cx)?;
        self.index_into(&v, k, (cx, &*ix.index))
    }

    pub(super) fn block(&mut self, b: &syn::Block, sc: &mut Scope, cx: &Ctx) -> R<Value> {
        sc.push();
        let r = self.block_inner(b, sc, cx);
        sc.pop();
        r
    }

    fn block_inner(&mut self, b: &syn::Block, sc: &mut Scope, cx: &Ctx) -> R<Value> {
        let n = b.stmts.len();
        for (i, stmt) in b.stmts.iter().enumerate() {
            let last = i + 1 == n;
            match stmt {
                syn::Stmt::Local(local) => self.local(local, sc, cx)?,
                syn::Stmt::Expr(e, None) if last => return self.expr(e, sc, cx),
                _ => {
                    let loc = self.loc(cx, stmt);
                    return Err(self.err(
                        loc,
                        "a function body is `let` bindings followed by one expression",
                        "statement not allowed here",
                    ));
                }
            }
        }
        let loc = self.loc(cx, b);
        Err(self.err(
            loc,
            "this block has no value: end it with an expression",
            "missing final expression",
        ))
    }

    /// `let name [: Type] = expr;`
    pub(crate) fn local(&mut self, local: &syn::Local, sc: &mut Scope, cx: &Ctx) -> R<()> {
        let (name, ty, _) = self.let_target(local, cx)?;
        let Some(init) = &local.init else {
            let loc = self.loc(cx, local);
            return Err(self.err(loc, "a `let` needs a value", "missing `= …`"));
        };
        let v = self.expr(&init.expr, sc, cx)?;
        if let Some((shape, tloc)) = ty {
            if shape != v.shape {
                return Err(self.err(
                    tloc,
                    format!(
                        "shape mismatch: declared {} but the value is a {}",
                        shape.name(),
                        v.shape.name()
                    ),
                    "declared here",
                ));
            }
        }
        self.name_value(&name, &v);
        sc.bind(
            name,
            Bound {
                value: v,
                kind: Kind::Local,
            },
        );
        Ok(())
    }

    /// Gives the nodes of a `let` its name, so that the emitted code keeps it: `name` in a
    /// system body, `function_name` inside a function (inlined, its names are qualified).
    pub(crate) fn name_value(&mut self, name: &str, v: &Value) {
        let text = match self.call_stack.last() {
            Some((_, f)) => format!("{f}_{name}"),
            None => name.to_string(),
        };
        let vector = v.c.len() > 1;
        for (i, &id) in v.c.iter().enumerate() {
            self.g.set_name(id, &text, vector.then_some(i));
        }
    }

    pub(crate) fn let_target(&self, local: &syn::Local, cx: &Ctx) -> R<LetTarget> {
        let bad = || {
            self.err(
                self.loc(cx, &local.pat),
                "a `let` binds one plain name",
                "pattern not supported",
            )
        };
        match &local.pat {
            syn::Pat::Ident(pi) => Ok((pi.ident.to_string(), None, self.loc(cx, &pi.ident))),
            syn::Pat::Type(pt) => {
                let syn::Pat::Ident(pi) = &*pt.pat else {
                    return Err(bad());
                };
                let shape = self.shape_of(&pt.ty, cx)?;
                Ok((
                    pi.ident.to_string(),
                    Some((shape, self.loc(cx, &pt.ty))),
                    self.loc(cx, &pi.ident),
                ))
            }
            _ => Err(bad()),
        }
    }
}
