//! Piecewise functions: `if` chains over conditions (comparisons, `&&`, `||`, `!`).

use super::scope::Scope;
use super::{Ctx, Elab, R};
use crate::graph::{CmpOp, Id};
use crate::lang::{Shape, Value};

impl Elab<'_> {
    pub(super) fn if_chain(&mut self, i: &syn::ExprIf, sc: &mut Scope, cx: &Ctx) -> R<Value> {
        let loc = (cx, i);
        let cond = self.condition(&i.cond, sc, cx)?;
        let then = self.block(&i.then_branch, sc, cx)?;
        let Some((_, other)) = &i.else_branch else {
            return Err(self.err(
                loc,
                "an `if` needs an `else`: a piecewise function is defined everywhere",
                "missing `else`",
            ));
        };
        let other = self.expr(other, sc, cx)?;
        if then.shape != other.shape {
            return Err(self.err(
                loc,
                format!(
                    "the branches differ in shape: {} and {}",
                    then.shape.name(),
                    other.shape.name()
                ),
                "branches of different shapes",
            ));
        }
        let v = self.zip(&then, &other, |g, a, b| g.select(cond, a, b));
        // An `if` of a function body is a piecewise function whose continuity the report
        // checks: the graph carries where each of its selects comes from from here on.
        if let (false, Some(func)) = (cx.in_system, self.current_function()) {
            for &id in &v.c {
                self.g.mark_piece(id, func);
            }
        }
        Ok(v)
    }

    /// A condition: comparisons of scalars joined by `&&`, `||` and `!`.
    fn condition(&mut self, e: &syn::Expr, sc: &mut Scope, cx: &Ctx) -> R<Id> {
        let loc = (cx, e);
        use syn::BinOp as B;
        match e {
            syn::Expr::Paren(p) => self.condition(&p.expr, sc, cx),
            syn::Expr::Lit(syn::ExprLit {
                lit: syn::Lit::Bool(b),
                ..
            }) => Ok(self.g.boolean(b.value)),
            syn::Expr::Unary(syn::ExprUnary {
                op: syn::UnOp::Not(_),
                expr,
                ..
            }) => {
                let c = self.condition(expr, sc, cx)?;
                Ok(self.g.not(c))
            }
            syn::Expr::Binary(b) => match b.op {
                B::And(_) | B::Or(_) => {
                    let l = self.condition(&b.left, sc, cx)?;
                    let r = self.condition(&b.right, sc, cx)?;
                    Ok(if matches!(b.op, B::And(_)) {
                        self.g.and(l, r)
                    } else {
                        self.g.or(l, r)
                    })
                }
                B::Lt(_) | B::Le(_) | B::Gt(_) | B::Ge(_) | B::Eq(_) | B::Ne(_) => {
                    let op = match b.op {
                        B::Lt(_) => CmpOp::Lt,
                        B::Le(_) => CmpOp::Le,
                        B::Gt(_) => CmpOp::Gt,
                        B::Ge(_) => CmpOp::Ge,
                        B::Eq(_) => CmpOp::Eq,
                        _ => CmpOp::Ne,
                    };
                    let l = self.expr(&b.left, sc, cx)?;
                    let r = self.expr(&b.right, sc, cx)?;
                    if l.shape != Shape::Scalar || r.shape != Shape::Scalar {
                        return Err(self.err(
                            loc,
                            "comparisons are between scalars",
                            "not scalars",
                        ));
                    }
                    Ok(self.g.cmp(op, l.c[0], r.c[0]))
                }
                _ => Err(self.err(
                    loc,
                    "expected a condition (a comparison, `&&`, `||`, `!`)",
                    "not a condition",
                )),
            },
            _ => Err(self.err(
                loc,
                "expected a condition (a comparison, `&&`, `||`, `!`)",
                "not a condition",
            )),
        }
    }
}
