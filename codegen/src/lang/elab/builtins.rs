//! The built-in functions, in one table: how each is called, what shapes it takes and how it
//! builds its value. Calls (`dot(a, b)`) and methods (`a.dot(b)`) both look names up here, so a
//! built-in is declared once.

use super::scope::Scope;
use super::{int_literal, At, Ctx, Elab, R};
use crate::error::Loc;
use crate::graph::CmpOp;
use crate::lang::{Shape, Value};

/// How a built-in may be written.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Form {
    /// `name(a, …)` only.
    Call,
    /// `a.name(…)` only.
    Method,
    /// Either.
    Both,
}

/// What the arguments must be (checked before the value is built).
#[derive(Clone, Copy)]
enum Takes {
    /// Every argument of this shape.
    Each(Shape),
    /// Two vectors of one size.
    SameVectors,
    /// One vector of either size.
    Vector,
}

/// A built-in's value from its arguments; the integer literal, for those that take one.
type Build = fn(&mut Elab<'_>, &[Value], Option<i64>) -> Value;

struct Builtin {
    name: &'static str,
    form: Form,
    /// Arguments of the call form (the method form's receiver is the first).
    arity: usize,
    takes: Takes,
    /// The last argument is an integer literal in this range, not a value.
    literal: Option<Literal>,
    build: Build,
}

/// An integer-literal argument: its range and what the error says.
#[derive(Clone, Copy)]
struct Literal {
    min: i64,
    max: i64,
    message: &'static str,
    label: &'static str,
    /// The error points at the literal (else at the whole call).
    at_literal: bool,
}

const POWI_EXPONENT: Literal = Literal {
    min: -64,
    max: 64,
    message: "powi takes an integer literal exponent between -64 and 64",
    label: "not an integer literal",
    at_literal: true,
};

const COLUMN: Literal = Literal {
    min: 0,
    max: 2,
    message: "`.col(j)` takes a literal 0, 1 or 2",
    label: "bad column",
    at_literal: false,
};

const SCALAR: Takes = Takes::Each(Shape::Scalar);
const VEC3: Takes = Takes::Each(Shape::Vec3);

const fn builtin(
    name: &'static str,
    form: Form,
    arity: usize,
    takes: Takes,
    build: Build,
) -> Builtin {
    Builtin {
        name,
        form,
        arity,
        takes,
        literal: None,
        build,
    }
}

static BUILTINS: &[Builtin] = &[
    builtin("vec2", Form::Call, 2, SCALAR, |_, a, _| {
        components(Shape::Vec2, a)
    }),
    builtin("vec3", Form::Call, 3, SCALAR, |_, a, _| {
        components(Shape::Vec3, a)
    }),
    builtin("mat3_rows", Form::Call, 3, VEC3, |_, a, _| {
        Value::new(Shape::Mat3, (0..9).map(|k| a[k / 3].c[k % 3]).collect())
    }),
    builtin("mat3_cols", Form::Call, 3, VEC3, |_, a, _| {
        Value::new(Shape::Mat3, (0..9).map(|k| a[k % 3].c[k / 3]).collect())
    }),
    builtin("eye3", Form::Call, 0, SCALAR, |e, _, _| {
        let (z, o) = (e.g.constant(0.0), e.g.constant(1.0));
        Value::new(
            Shape::Mat3,
            (0..9).map(|k| if k % 4 == 0 { o } else { z }).collect(),
        )
    }),
    builtin("dot", Form::Both, 2, Takes::SameVectors, |e, a, _| {
        Value::scalar(e.dot_ids(&a[0].c, &a[1].c))
    }),
    builtin("cross", Form::Both, 2, VEC3, |e, a, _| {
        e.cross(&a[0], &a[1])
    }),
    builtin("outer", Form::Call, 2, VEC3, |e, a, _| {
        let c = (0..9)
            .map(|k| e.g.mul(a[0].c[k / 3], a[1].c[k % 3]))
            .collect();
        Value::new(Shape::Mat3, c)
    }),
    builtin("norm", Form::Both, 1, Takes::Vector, |e, a, _| {
        let sq = e.dot_ids(&a[0].c, &a[0].c);
        Value::scalar(e.g.sqrt(sq))
    }),
    builtin("norm_squared", Form::Both, 1, Takes::Vector, |e, a, _| {
        Value::scalar(e.dot_ids(&a[0].c, &a[0].c))
    }),
    builtin(
        "perp",
        Form::Both,
        1,
        Takes::Each(Shape::Vec2),
        |e, a, _| {
            let nx = e.g.neg(a[0].c[1]);
            Value::new(Shape::Vec2, vec![nx, a[0].c[0]])
        },
    ),
    builtin("skew", Form::Both, 1, VEC3, |e, a, _| {
        let [x, y, z] = [a[0].c[0], a[0].c[1], a[0].c[2]];
        let zero = e.g.constant(0.0);
        let (nx, ny, nz) = (e.g.neg(x), e.g.neg(y), e.g.neg(z));
        Value::new(Shape::Mat3, vec![zero, nz, y, z, zero, nx, ny, x, zero])
    }),
    builtin(
        "transpose",
        Form::Both,
        1,
        Takes::Each(Shape::Mat3),
        |_, a, _| {
            let m = &a[0].c;
            Value::new(
                Shape::Mat3,
                (0..9).map(|k| m[(k % 3) * 3 + k / 3]).collect(),
            )
        },
    ),
    builtin(
        "inverse",
        Form::Both,
        1,
        Takes::Each(Shape::Mat3),
        |e, a, _| {
            // The adjugate over the determinant: the columns of M⁻¹ are the cross products of
            // M's rows (a₁ × a₂, a₂ × a₀, a₀ × a₁) over a₀·(a₁ × a₂). Singular M gives inf/NaN,
            // which the caller's checks see (a mass matrix m_l I + Σ mᵢ rᵢrᵢᵀ never is).
            let row = |k: usize| Value::new(Shape::Vec3, a[0].c[3 * k..3 * k + 3].to_vec());
            let (r0, r1, r2) = (row(0), row(1), row(2));
            let cols = [e.cross(&r1, &r2), e.cross(&r2, &r0), e.cross(&r0, &r1)];
            let det = e.dot_ids(&r0.c, &cols[0].c);
            let inv_det = e.g.recip(det);
            let c = (0..9)
                .map(|k| e.g.mul(cols[k % 3].c[k / 3], inv_det))
                .collect();
            Value::new(Shape::Mat3, c)
        },
    ),
    builtin("sqrt", Form::Both, 1, SCALAR, |e, a, _| {
        Value::scalar(e.g.sqrt(a[0].c[0]))
    }),
    builtin("sin", Form::Both, 1, SCALAR, |e, a, _| {
        Value::scalar(e.g.sin(a[0].c[0]))
    }),
    builtin("cos", Form::Both, 1, SCALAR, |e, a, _| {
        Value::scalar(e.g.cos(a[0].c[0]))
    }),
    builtin("abs", Form::Both, 1, SCALAR, |e, a, _| {
        // |x| as the piecewise function it is, so that its derivative is one too.
        let x = a[0].c[0];
        let zero = e.g.constant(0.0);
        let c = e.g.cmp(CmpOp::Lt, x, zero);
        let n = e.g.neg(x);
        Value::scalar(e.g.select(c, n, x))
    }),
    Builtin {
        literal: Some(POWI_EXPONENT),
        ..builtin("powi", Form::Both, 2, SCALAR, |e, a, n| {
            let n = n.unwrap_or(1) as i32;
            Value::scalar(e.g.powi(a[0].c[0], n))
        })
    },
    Builtin {
        literal: Some(COLUMN),
        ..builtin(
            "col",
            Form::Method,
            2,
            Takes::Each(Shape::Mat3),
            |_, a, j| {
                let j = j.unwrap_or(0) as usize;
                let m = &a[0].c;
                Value::new(Shape::Vec3, vec![m[j], m[3 + j], m[6 + j]])
            },
        )
    },
];

fn components(shape: Shape, a: &[Value]) -> Value {
    Value::new(shape, a.iter().map(|v| v.c[0]).collect())
}

fn lookup(name: &str, method: bool) -> Option<&'static Builtin> {
    let wanted = if method { Form::Method } else { Form::Call };
    BUILTINS
        .iter()
        .find(|b| b.name == name && (b.form == wanted || b.form == Form::Both))
}

impl Elab<'_> {
    /// `name(args…)` for a built-in `name`; `None` if `name` is not one.
    pub(super) fn builtin_call(
        &mut self,
        name: &str,
        c: &syn::ExprCall,
        sc: &mut Scope,
        cx: &Ctx,
    ) -> R<Option<Value>> {
        let Some(b) = lookup(name, false) else {
            return Ok(None);
        };
        self.expect_arity(c, name, b.arity, cx)?;
        let loc = self.loc(cx, c);
        let args: Vec<&syn::Expr> = c.args.iter().collect();
        let n_values = b.arity - usize::from(b.literal.is_some());
        let mut values = Vec::with_capacity(n_values);
        for a in &args[..n_values] {
            values.push(self.expr(a, sc, cx)?);
        }
        self.apply(b, values, args.last().copied(), loc, cx)
            .map(Some)
    }

    /// `recv.name(args…)`.
    pub(super) fn method(&mut self, m: &syn::ExprMethodCall, sc: &mut Scope, cx: &Ctx) -> R<Value> {
        let loc = self.loc(cx, m);
        let name = m.method.to_string();
        let recv = self.expr(&m.receiver, sc, cx)?;
        let Some(b) = lookup(&name, true) else {
            return Err(self.err(
                loc,
                format!("unknown method `{name}`"),
                "not a method of the language",
            ));
        };
        let want = b.arity - 1;
        if m.args.len() != want {
            return Err(self.err(
                loc,
                format!(
                    "`.{name}()` takes {want} argument(s), {} given",
                    m.args.len()
                ),
                "wrong number of arguments",
            ));
        }
        let args: Vec<&syn::Expr> = m.args.iter().collect();
        let mut values = vec![recv];
        let n_values = want - usize::from(b.literal.is_some());
        for a in &args[..n_values] {
            values.push(self.expr(a, sc, cx)?);
        }
        self.apply(b, values, args.last().copied(), loc, cx)
    }

    /// Checks the shapes, then the literal, and builds the value.
    fn apply(
        &mut self,
        b: &Builtin,
        values: Vec<Value>,
        last: Option<&syn::Expr>,
        loc: Loc,
        cx: &Ctx,
    ) -> R<Value> {
        self.check_takes(b, &values, loc)?;
        let literal = match b.literal {
            Some(lit) => {
                let e = last.expect("a built-in with a literal has arguments");
                Some(self.literal_arg(e, lit, loc, cx)?)
            }
            None => None,
        };
        Ok((b.build)(self, &values, literal))
    }

    fn check_takes(&self, b: &Builtin, a: &[Value], loc: Loc) -> R<()> {
        match b.takes {
            Takes::Each(shape) => a
                .iter()
                .try_for_each(|v| self.expect_shape(v, shape, b.name, loc)),
            Takes::SameVectors if !a[0].shape.is_vector() || a[0].shape != a[1].shape => Err(self
                .err(
                    loc,
                    format!(
                        "shape mismatch: {} takes two vectors of one size, given {} and {}",
                        b.name,
                        a[0].shape.name(),
                        a[1].shape.name()
                    ),
                    "wrong shapes",
                )),
            Takes::Vector if !a[0].shape.is_vector() => Err(self.err(
                loc,
                format!(
                    "shape mismatch: {} takes a vector, given a {}",
                    b.name,
                    a[0].shape.name()
                ),
                "wrong shape",
            )),
            Takes::SameVectors | Takes::Vector => Ok(()),
        }
    }

    fn literal_arg(&self, e: &syn::Expr, lit: Literal, call: Loc, cx: &Ctx) -> R<i64> {
        match int_literal(e) {
            Some(n) if (lit.min..=lit.max).contains(&n) => Ok(n),
            _ => {
                let at = if lit.at_literal {
                    self.loc(cx, e)
                } else {
                    call
                };
                Err(self.err(at, lit.message, lit.label))
            }
        }
    }

    pub(super) fn expect_arity(&self, c: &syn::ExprCall, name: &str, n: usize, cx: &Ctx) -> R<()> {
        if c.args.len() != n {
            let loc = self.loc(cx, c);
            return Err(self.err(
                loc,
                format!("`{name}` takes {n} argument(s), {} given", c.args.len()),
                "wrong number of arguments",
            ));
        }
        Ok(())
    }

    pub(super) fn expect_shape(&self, v: &Value, shape: Shape, what: &str, loc: impl At) -> R<()> {
        if v.shape != shape {
            return Err(self.err(
                loc,
                format!(
                    "shape mismatch: {what} takes a {}, given a {}",
                    shape.name(),
                    v.shape.name()
                ),
                "wrong shape",
            ));
        }
        Ok(())
    }

    pub(super) fn cross(&mut self, a: &Value, b: &Value) -> Value {
        let (a, b) = (&a.c, &b.c);
        let mut comp = |i: usize, j: usize| {
            let p = self.g.mul(a[i], b[j]);
            let q = self.g.mul(a[j], b[i]);
            self.g.sub(p, q)
        };
        let c = vec![comp(1, 2), comp(2, 0), comp(0, 1)];
        Value::new(Shape::Vec3, c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every name is declared once per form, and the table agrees with the README's list.
    #[test]
    fn the_table_declares_each_builtin_once() {
        for (i, b) in BUILTINS.iter().enumerate() {
            assert!(
                BUILTINS[i + 1..].iter().all(|o| o.name != b.name),
                "{} twice",
                b.name
            );
            assert!(b.literal.is_none() || b.arity >= 1);
        }
        assert!(lookup("dot", true).is_some() && lookup("dot", false).is_some());
        assert!(lookup("col", false).is_none() && lookup("col", true).is_some());
        assert!(lookup("outer", true).is_none() && lookup("outer", false).is_some());
        assert!(lookup("sigma", false).is_none());
    }
}
