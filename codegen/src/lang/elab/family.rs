//! Families (`#[system(n(2, 3, 4))]`): array types `[T; N]`, the family size `N`, indices,
//! and the per-member forms `each(|i| …)` and `sum(|i| …)`. Everything is unrolled here, at
//! elaboration, for the member's N: the graph sees N copies of a rope's terms, and
//! hash-consing shares what they have in common (the load's chain, computed once).

use super::scope::{Bound, Kind, Scope};
use super::{At, Ctx, Elab, R};
use crate::lang::{Shape, Value};

/// The name of the family size in a derivation.
pub const FAMILY_SIZE: &str = "N";

impl Elab<'_> {
    /// The family size, or an error at `at` saying that this system has none.
    fn family_size(&self, at: impl At, what: &str) -> R<usize> {
        self.family.ok_or_else(|| {
            self.err_help(
                at,
                format!("{what} needs a family: this system has no N"),
                "not in a family",
                "declare the sizes in the system's attribute: #[system(n(2, 3, 4), …)]",
            )
        })
    }

    /// A type annotation of a system body: a shape of the language, or `[T; N]` (`[T; k]`
    /// with a literal k is refused: an array is one entry per member).
    pub(crate) fn shape_of(&self, ty: &syn::Type, cx: &Ctx) -> R<Shape> {
        let syn::Type::Array(a) = ty else {
            return self.prog.shape(cx.file, ty);
        };
        let elem = self.prog.shape(cx.file, &a.elem)?;
        let is_n = matches!(&a.len, syn::Expr::Path(p) if p.path.is_ident(FAMILY_SIZE));
        if !is_n {
            return Err(self.err_help(
                (cx, &a.len),
                "an array has one entry per member of the family: its length is `N`",
                "not `N`",
                "write `[Vec3; N]`",
            ));
        }
        let n = self.family_size((cx, ty), "an array type")?;
        Ok(Shape::array(elem, n).expect("the element is a shape of the language"))
    }

    /// `N` as a number, if the name is it and nothing in scope shadows it.
    pub(super) fn family_constant(&mut self, name: &str, at: impl At) -> R<Option<Value>> {
        if name != FAMILY_SIZE {
            return Ok(None);
        }
        let n = self.family_size(at, "`N`")?;
        Ok(Some(Value::scalar(self.g.constant(n as f64))))
    }

    /// An index known at elaboration: an integer literal, the index of `each`/`sum`, `N`,
    /// and `+ - * / %` of them (Rust's integer semantics), in parentheses or not.
    pub(super) fn const_index(&self, e: &syn::Expr, sc: &Scope, cx: &Ctx) -> R<i64> {
        let bad = || {
            self.err_help(
                (cx, e),
                "an index is an integer known when the code is generated",
                "not a constant index",
                "use a literal, the index of `each(|i| …)`/`sum(|i| …)`, `N`, and + - * / % of them",
            )
        };
        match e {
            syn::Expr::Lit(syn::ExprLit {
                lit: syn::Lit::Int(i),
                ..
            }) => i.base10_parse().map_err(|_| bad()),
            syn::Expr::Paren(p) => self.const_index(&p.expr, sc, cx),
            syn::Expr::Path(p) => {
                let name = p.path.get_ident().map(|i| i.to_string()).ok_or_else(bad)?;
                match sc.get(&name) {
                    Some(Bound {
                        kind: Kind::Index(i),
                        ..
                    }) => Ok(*i as i64),
                    Some(_) => Err(bad()),
                    None if name == FAMILY_SIZE => Ok(self.family_size((cx, e), "`N`")? as i64),
                    None => Err(self.err(
                        (cx, e),
                        format!("unknown index `{name}`"),
                        "not defined here",
                    )),
                }
            }
            syn::Expr::Binary(b) => {
                let (x, y) = (
                    self.const_index(&b.left, sc, cx)?,
                    self.const_index(&b.right, sc, cx)?,
                );
                use syn::BinOp as B;
                let v = match b.op {
                    B::Add(_) => x.checked_add(y),
                    B::Sub(_) => x.checked_sub(y),
                    B::Mul(_) => x.checked_mul(y),
                    B::Div(_) => x.checked_div(y),
                    B::Rem(_) => x.checked_rem(y),
                    _ => None,
                };
                v.ok_or_else(bad)
            }
            _ => Err(bad()),
        }
    }

    /// `a[k]`: member k of an array, or component k of a vector.
    pub(super) fn index_into(&self, v: &Value, k: i64, at: impl At) -> R<Value> {
        let range = |len: usize| usize::try_from(k).ok().filter(|&k| k < len);
        if let Some((elem, n)) = v.shape.elements() {
            let Some(k) = range(n) else {
                return Err(self.err(
                    at,
                    format!(
                        "index {k} is out of range for a {} (0 to {})",
                        v.shape.name(),
                        n - 1
                    ),
                    "out of range",
                ));
            };
            let w = elem.len();
            return Ok(Value::new(elem, v.c[k * w..(k + 1) * w].to_vec()));
        }
        match range(v.shape.len()) {
            Some(k) if v.shape.is_vector() => Ok(Value::scalar(v.c[k])),
            _ => Err(self.err(
                at,
                format!(
                    "index {k} does not apply to a {} (vectors take 0, 1 or 2; arrays 0 to N − 1)",
                    v.shape.name()
                ),
                "bad index",
            )),
        }
    }

    /// `each(|i| e)`: the array of e for i = 0 … N − 1; `sum(|i| e)`: their sum.
    pub(super) fn family_call(
        &mut self,
        form: &str,
        c: &syn::ExprCall,
        sc: &mut Scope,
        cx: &Ctx,
    ) -> R<Value> {
        let n = self.family_size((cx, c), &format!("`{form}`"))?;
        let closure = match c.args.first() {
            Some(syn::Expr::Closure(cl)) if c.args.len() == 1 => cl,
            _ => {
                return Err(self.err_help(
                    (cx, c),
                    format!("`{form}` takes one closure over the member's index"),
                    "expected `|i| …`",
                    format!("write `{form}(|i| cross(omega[i], r[i]))`"),
                ))
            }
        };
        let index = match closure.inputs.iter().collect::<Vec<_>>().as_slice() {
            [syn::Pat::Ident(p)] => p.ident.to_string(),
            _ => {
                return Err(self.err(
                    (cx, closure),
                    "the closure takes one plain name, the member's index",
                    "expected `|i|`",
                ))
            }
        };
        let mut members: Vec<Value> = Vec::with_capacity(n);
        for i in 0..n {
            sc.push();
            let value = Value::scalar(self.g.constant(i as f64));
            let kind = Kind::Index(i);
            sc.bind(index.clone(), Bound { value, kind });
            let v = self.expr(&closure.body, sc, cx);
            sc.pop();
            let v = v?;
            if let Some(first) = members.first() {
                if first.shape != v.shape {
                    return Err(self.err(
                        (cx, &closure.body),
                        format!(
                            "the members differ in shape: {} for index 0, {} for index {i}",
                            first.shape.name(),
                            v.shape.name()
                        ),
                        "one shape for every member",
                    ));
                }
            }
            members.push(v);
        }
        let shape = members[0].shape;
        if form == "sum" {
            let mut acc = members[0].clone();
            for m in &members[1..] {
                acc = self.zip(&acc, m, |g, a, b| g.add(a, b));
            }
            return Ok(acc);
        }
        let Some(array) = Shape::array(shape, n) else {
            return Err(self.err(
                (cx, &closure.body),
                format!("`each` of a {} would be an array of arrays", shape.name()),
                "arrays do not nest",
            ));
        };
        Ok(Value::new(
            array,
            members.into_iter().flat_map(|m| m.c).collect(),
        ))
    }
}
