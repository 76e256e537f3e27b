//! The few Rust forms a function body is made of, printed directly as text: a body is
//! thousands of short `let`s, and building a syn tree for prettyplease to print and drop cost
//! most of the generator's time (the tests check that syn parses the text back into the tree
//! the forms stand for, so the printing adds and drops nothing).

use crate::error::GenError;
use crate::graph::CmpOp;
use proc_macro2::Literal;
#[cfg(test)]
use proc_macro2::{Ident, Span};
#[cfg(test)]
use syn::punctuated::Punctuated;

pub enum Expr {
    /// A name: a `let` binding or an argument.
    Name(String),
    /// A path of two segments (`f64::INFINITY`).
    Path(Path),
    Lit(Lit),
    /// `base.field` (`params.k`, `state.x`).
    Field {
        base: &'static str,
        field: String,
    },
    /// `e[i]`.
    Index(Box<Expr>, usize),
    Unary(UnOp, Box<Expr>),
    Binary(Box<Expr>, BinOp, Box<Expr>),
    Paren(Box<Expr>),
    /// A function of one argument (`libm::sqrt(x)`).
    Call(Path, Box<Expr>),
    If(Box<Expr>, Box<Block>, Box<Block>),
    Tuple(Vec<Expr>),
    Array(Vec<Expr>),
    /// `Name { field, field: value, .. }`; a field without a value is written in shorthand.
    Struct(String, Vec<(String, Option<Expr>)>),
}

/// `module::item`
pub struct Path(pub &'static str, pub String);

/// A literal, written as proc_macro2's unsuffixed literals are.
#[derive(Clone, Copy)]
pub enum Lit {
    F64(f64),
    F32(f32),
    Bool(bool),
}

#[derive(Clone, Copy)]
pub enum UnOp {
    Neg,
    Not,
}

#[derive(Clone, Copy)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Cmp(CmpOp),
    And,
    Or,
}

/// `{ stmts tail }`
pub struct Block {
    pub stmts: Vec<Let>,
    pub tail: Expr,
}

pub enum Pat {
    Name(String),
    /// `name: ty`
    Typed(String, &'static str),
    /// `(a, b): (ty, ty)`
    Tuple(Vec<String>, &'static str),
}

/// `let pat = init;`
pub struct Let {
    pub pat: Pat,
    pub init: Expr,
}

#[cfg(test)]
fn ident(name: &str) -> Ident {
    Ident::new(name, Span::call_site())
}

#[cfg(test)]
fn path(segments: &[&str]) -> syn::Path {
    syn::Path {
        leading_colon: None,
        segments: segments
            .iter()
            .map(|s| syn::PathSegment::from(ident(s)))
            .collect(),
    }
}

#[cfg(test)]
fn path_expr(segments: &[&str]) -> syn::Expr {
    syn::Expr::Path(syn::ExprPath {
        attrs: Vec::new(),
        qself: None,
        path: path(segments),
    })
}

#[cfg(test)]
fn boxed(e: &Expr) -> Box<syn::Expr> {
    Box::new(e.syn())
}

#[cfg(test)]
fn list(items: &[Expr]) -> Punctuated<syn::Expr, syn::Token![,]> {
    items.iter().map(Expr::syn).collect()
}

impl Expr {
    pub fn binary(a: Expr, op: BinOp, b: Expr) -> Expr {
        Expr::Binary(Box::new(a), op, Box::new(b))
    }

    #[cfg(test)]
    fn syn(&self) -> syn::Expr {
        match self {
            Expr::Name(n) => path_expr(&[n]),
            Expr::Path(Path(m, item)) => path_expr(&[m, item]),
            Expr::Lit(l) => l.syn(),
            Expr::Field { base, field } => syn::Expr::Field(syn::ExprField {
                attrs: Vec::new(),
                base: Box::new(path_expr(&[base])),
                dot_token: Default::default(),
                member: syn::Member::Named(ident(field)),
            }),
            Expr::Index(e, i) => syn::Expr::Index(syn::ExprIndex {
                attrs: Vec::new(),
                expr: boxed(e),
                bracket_token: Default::default(),
                index: Box::new(syn::Expr::Lit(syn::ExprLit {
                    attrs: Vec::new(),
                    lit: syn::Lit::Int(Literal::usize_unsuffixed(*i).into()),
                })),
            }),
            Expr::Unary(op, e) => syn::Expr::Unary(syn::ExprUnary {
                attrs: Vec::new(),
                op: match op {
                    UnOp::Neg => syn::UnOp::Neg(Default::default()),
                    UnOp::Not => syn::UnOp::Not(Default::default()),
                },
                expr: boxed(e),
            }),
            Expr::Binary(a, op, b) => syn::Expr::Binary(syn::ExprBinary {
                attrs: Vec::new(),
                left: boxed(a),
                op: op.syn(),
                right: boxed(b),
            }),
            Expr::Paren(e) => syn::Expr::Paren(syn::ExprParen {
                attrs: Vec::new(),
                paren_token: Default::default(),
                expr: boxed(e),
            }),
            Expr::Call(Path(m, f), e) => syn::Expr::Call(syn::ExprCall {
                attrs: Vec::new(),
                func: Box::new(path_expr(&[m, f])),
                paren_token: Default::default(),
                args: list(std::slice::from_ref(e)),
            }),
            Expr::If(c, then, els) => syn::Expr::If(syn::ExprIf {
                attrs: Vec::new(),
                if_token: Default::default(),
                cond: boxed(c),
                then_branch: then.syn(),
                else_branch: Some((
                    Default::default(),
                    Box::new(syn::Expr::Block(syn::ExprBlock {
                        attrs: Vec::new(),
                        label: None,
                        block: els.syn(),
                    })),
                )),
            }),
            Expr::Tuple(items) => syn::Expr::Tuple(syn::ExprTuple {
                attrs: Vec::new(),
                paren_token: Default::default(),
                elems: list(items),
            }),
            Expr::Array(items) => syn::Expr::Array(syn::ExprArray {
                attrs: Vec::new(),
                bracket_token: Default::default(),
                elems: list(items),
            }),
            Expr::Struct(name, fields) => syn::Expr::Struct(syn::ExprStruct {
                attrs: Vec::new(),
                qself: None,
                path: path(&[name]),
                brace_token: Default::default(),
                fields: fields
                    .iter()
                    .map(|(member, value)| syn::FieldValue {
                        attrs: Vec::new(),
                        member: syn::Member::Named(ident(member)),
                        colon_token: value.as_ref().map(|_| Default::default()),
                        expr: value
                            .as_ref()
                            .map_or_else(|| path_expr(&[member]), Expr::syn),
                    })
                    .collect(),
                dot2_token: None,
                rest: None,
            }),
        }
    }
}

#[cfg(test)]
impl Lit {
    fn syn(self) -> syn::Expr {
        let float = |lit: Literal| syn::Lit::Float(lit.into());
        let lit = match self {
            Lit::F64(v) if v.is_finite() => float(Literal::f64_unsuffixed(v)),
            Lit::F32(v) if v.is_finite() => float(Literal::f32_unsuffixed(v)),
            // Not made by emission, which writes infinities as paths; kept from panicking.
            Lit::F64(v) => return path_expr(&["f64", non_finite_name(v.is_nan(), v < 0.0)]),
            Lit::F32(v) => return path_expr(&["f32", non_finite_name(v.is_nan(), v < 0.0)]),
            Lit::Bool(b) => syn::Lit::Bool(syn::LitBool::new(b, Span::call_site())),
        };
        syn::Expr::Lit(syn::ExprLit {
            attrs: Vec::new(),
            lit,
        })
    }
}

#[cfg(test)]
impl BinOp {
    fn syn(self) -> syn::BinOp {
        match self {
            BinOp::Add => syn::BinOp::Add(Default::default()),
            BinOp::Sub => syn::BinOp::Sub(Default::default()),
            BinOp::Mul => syn::BinOp::Mul(Default::default()),
            BinOp::Div => syn::BinOp::Div(Default::default()),
            BinOp::Cmp(CmpOp::Lt) => syn::BinOp::Lt(Default::default()),
            BinOp::Cmp(CmpOp::Le) => syn::BinOp::Le(Default::default()),
            BinOp::Cmp(CmpOp::Gt) => syn::BinOp::Gt(Default::default()),
            BinOp::Cmp(CmpOp::Ge) => syn::BinOp::Ge(Default::default()),
            BinOp::Cmp(CmpOp::Eq) => syn::BinOp::Eq(Default::default()),
            BinOp::Cmp(CmpOp::Ne) => syn::BinOp::Ne(Default::default()),
            BinOp::And => syn::BinOp::And(Default::default()),
            BinOp::Or => syn::BinOp::Or(Default::default()),
        }
    }
}

#[cfg(test)]
impl Block {
    fn syn(&self) -> syn::Block {
        body_block(&self.stmts, &self.tail)
    }
}

#[cfg(test)]
fn body_block(stmts: &[Let], tail: &Expr) -> syn::Block {
    let mut out: Vec<syn::Stmt> = stmts.iter().map(Let::syn).collect();
    out.push(syn::Stmt::Expr(tail.syn(), None));
    syn::Block {
        brace_token: Default::default(),
        stmts: out,
    }
}

#[cfg(test)]
fn type_path(ty: &str) -> syn::Type {
    syn::Type::Path(syn::TypePath {
        qself: None,
        path: path(&[ty]),
    })
}

#[cfg(test)]
fn pat_ident(name: &str) -> syn::Pat {
    syn::Pat::Ident(syn::PatIdent {
        attrs: Vec::new(),
        by_ref: None,
        mutability: None,
        ident: ident(name),
        subpat: None,
    })
}

#[cfg(test)]
impl Pat {
    fn syn(&self) -> syn::Pat {
        let typed = |pat: syn::Pat, ty: syn::Type| {
            syn::Pat::Type(syn::PatType {
                attrs: Vec::new(),
                pat: Box::new(pat),
                colon_token: Default::default(),
                ty: Box::new(ty),
            })
        };
        match self {
            Pat::Name(n) => pat_ident(n),
            Pat::Typed(n, ty) => typed(pat_ident(n), type_path(ty)),
            Pat::Tuple(names, ty) => typed(
                syn::Pat::Tuple(syn::PatTuple {
                    attrs: Vec::new(),
                    paren_token: Default::default(),
                    elems: names.iter().map(|n| pat_ident(n)).collect(),
                }),
                syn::Type::Tuple(syn::TypeTuple {
                    paren_token: Default::default(),
                    elems: names.iter().map(|_| type_path(ty)).collect(),
                }),
            ),
        }
    }
}

#[cfg(test)]
impl Let {
    fn syn(&self) -> syn::Stmt {
        syn::Stmt::Local(syn::Local {
            attrs: Vec::new(),
            let_token: Default::default(),
            pat: self.pat.syn(),
            init: Some(syn::LocalInit {
                eq_token: Default::default(),
                expr: Box::new(self.init.syn()),
                diverge: None,
            }),
            semi_token: Default::default(),
        })
    }
}

/// The statements `stmts` and the final expression `tail` of a function body, each line
/// indented by [`super::body::BODY_INDENT`] (a function in a module), one statement per line,
/// the blocks of an `if` and the fields of a struct one level deeper.
pub fn print(stmts: &[Let], tail: &Expr) -> Result<String, GenError> {
    let mut p = Printer {
        out: String::with_capacity(64 * (stmts.len() + 8)),
        indent: super::body::BODY_INDENT,
    };
    p.block_lines(stmts, tail);
    Ok(p.out)
}

/// How tightly an expression binds, for the parentheses a child needs: a child binding less
/// tightly than its parent's operator (or as tightly, on the right of a left-associative
/// one) is written in parentheses, as Rust would read it.
fn precedence(e: &Expr) -> u8 {
    match e {
        Expr::Binary(_, op, _) => op.precedence(),
        Expr::Unary(..) => 20,
        Expr::If(..) => 0,
        _ => 30,
    }
}

impl BinOp {
    fn precedence(self) -> u8 {
        match self {
            BinOp::Or => 3,
            BinOp::And => 4,
            BinOp::Cmp(_) => 5,
            BinOp::Add | BinOp::Sub => 10,
            BinOp::Mul | BinOp::Div => 11,
        }
    }

    fn text(self) -> &'static str {
        match self {
            BinOp::Add => "+",
            BinOp::Sub => "-",
            BinOp::Mul => "*",
            BinOp::Div => "/",
            BinOp::Cmp(CmpOp::Lt) => "<",
            BinOp::Cmp(CmpOp::Le) => "<=",
            BinOp::Cmp(CmpOp::Gt) => ">",
            BinOp::Cmp(CmpOp::Ge) => ">=",
            BinOp::Cmp(CmpOp::Eq) => "==",
            BinOp::Cmp(CmpOp::Ne) => "!=",
            BinOp::And => "&&",
            BinOp::Or => "||",
        }
    }
}

/// The width a short struct literal is kept within on one line (prettyplease's margin).
const LINE_WIDTH: usize = 100;

struct Printer {
    out: String,
    indent: usize,
}

impl Printer {
    fn line_start(&mut self) {
        self.out.extend(std::iter::repeat_n(' ', self.indent));
    }

    fn block_lines(&mut self, stmts: &[Let], tail: &Expr) {
        for s in stmts {
            self.line_start();
            self.out.push_str("let ");
            self.pat(&s.pat);
            self.out.push_str(" = ");
            self.expr(&s.init);
            self.out.push_str(";\n");
        }
        self.line_start();
        self.expr(tail);
        self.out.push('\n');
    }

    fn pat(&mut self, p: &Pat) {
        match p {
            Pat::Name(n) => self.out.push_str(n),
            Pat::Typed(n, ty) => {
                self.out.push_str(n);
                self.out.push_str(": ");
                self.out.push_str(ty);
            }
            Pat::Tuple(names, ty) => {
                self.out.push('(');
                self.out.push_str(&names.join(", "));
                self.out.push_str("): (");
                let tys: Vec<&str> = names.iter().map(|_| *ty).collect();
                self.out.push_str(&tys.join(", "));
                self.out.push(')');
            }
        }
    }

    /// `e`, in parentheses if it binds less tightly than `at`.
    fn operand(&mut self, e: &Expr, at: u8) {
        if precedence(e) < at {
            self.out.push('(');
            self.expr(e);
            self.out.push(')');
        } else {
            self.expr(e);
        }
    }

    fn list(&mut self, items: &[Expr]) {
        for (k, e) in items.iter().enumerate() {
            if k > 0 {
                self.out.push_str(", ");
            }
            self.expr(e);
        }
    }

    fn expr(&mut self, e: &Expr) {
        match e {
            Expr::Name(n) => self.out.push_str(n),
            Expr::Path(Path(m, item)) => {
                self.out.push_str(m);
                self.out.push_str("::");
                self.out.push_str(item);
            }
            Expr::Lit(l) => l.print(&mut self.out),
            Expr::Field { base, field } => {
                self.out.push_str(base);
                self.out.push('.');
                self.out.push_str(field);
            }
            Expr::Index(e, i) => {
                self.operand(e, 30);
                self.out.push('[');
                self.out.push_str(&i.to_string());
                self.out.push(']');
            }
            Expr::Unary(op, e) => {
                self.out.push(match op {
                    UnOp::Neg => '-',
                    UnOp::Not => '!',
                });
                self.operand(e, 20);
            }
            Expr::Binary(a, op, b) => {
                let at = op.precedence();
                // Comparisons do not chain: a comparison on their left is parenthesized too.
                let left_at = if matches!(op, BinOp::Cmp(_)) {
                    at + 1
                } else {
                    at
                };
                self.operand(a, left_at);
                self.out.push(' ');
                self.out.push_str(op.text());
                self.out.push(' ');
                self.operand(b, at + 1);
            }
            Expr::Paren(e) => {
                self.out.push('(');
                self.expr(e);
                self.out.push(')');
            }
            Expr::Call(Path(m, f), e) => {
                self.out.push_str(m);
                self.out.push_str("::");
                self.out.push_str(f);
                self.out.push('(');
                self.expr(e);
                self.out.push(')');
            }
            Expr::If(c, then, els) => {
                self.out.push_str("if ");
                self.expr(c);
                self.out.push_str(" {\n");
                self.nested(then);
                self.line_start();
                self.out.push_str("} else {\n");
                self.nested(els);
                self.line_start();
                self.out.push('}');
            }
            Expr::Tuple(items) => {
                self.out.push('(');
                self.list(items);
                self.out.push(')');
            }
            Expr::Array(items) => {
                self.out.push('[');
                self.list(items);
                self.out.push(']');
            }
            Expr::Struct(name, fields) => {
                if self.struct_inline(name, fields) {
                    return;
                }
                self.out.push_str(name);
                self.out.push_str(" {\n");
                self.indent += 4;
                for (member, value) in fields {
                    self.line_start();
                    self.out.push_str(member);
                    if let Some(v) = value {
                        self.out.push_str(": ");
                        self.expr(v);
                    }
                    self.out.push_str(",\n");
                }
                self.indent -= 4;
                self.line_start();
                self.out.push('}');
            }
        }
    }

    /// `Name { a, b: c }` on the current line if it fits in [`LINE_WIDTH`] (as prettyplease
    /// writes a short struct); false, and nothing written, if not.
    fn struct_inline(&mut self, name: &str, fields: &[(String, Option<Expr>)]) -> bool {
        let line_start = self.out.rfind('\n').map_or(0, |i| i + 1);
        let mark = self.out.len();
        self.out.push_str(name);
        self.out.push_str(" { ");
        for (k, (member, value)) in fields.iter().enumerate() {
            if k > 0 {
                self.out.push_str(", ");
            }
            self.out.push_str(member);
            if let Some(v) = value {
                self.out.push_str(": ");
                self.expr(v);
            }
        }
        self.out.push_str(" }");
        let fits = !self.out[mark..].contains('\n') && self.out.len() - line_start <= LINE_WIDTH;
        if !fits {
            self.out.truncate(mark);
        }
        fits
    }

    fn nested(&mut self, b: &Block) {
        self.indent += 4;
        self.block_lines(&b.stmts, &b.tail);
        self.indent -= 4;
    }
}

impl Lit {
    fn print(self, out: &mut String) {
        use std::fmt::Write;
        let _ = match self {
            Lit::F64(v) if v.is_finite() => write!(out, "{}", Literal::f64_unsuffixed(v)),
            Lit::F32(v) if v.is_finite() => write!(out, "{}", Literal::f32_unsuffixed(v)),
            // Not made by emission, which writes infinities as paths; kept from panicking.
            Lit::F64(v) => write!(out, "f64::{}", non_finite_name(v.is_nan(), v < 0.0)),
            Lit::F32(v) => write!(out, "f32::{}", non_finite_name(v.is_nan(), v < 0.0)),
            Lit::Bool(b) => write!(out, "{b}"),
        };
    }
}

fn non_finite_name(nan: bool, negative: bool) -> &'static str {
    match (nan, negative) {
        (true, _) => "NAN",
        (false, true) => "NEG_INFINITY",
        (false, false) => "INFINITY",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn name(s: &str) -> Expr {
        Expr::Name(s.to_string())
    }

    fn neg(v: f64) -> Expr {
        Expr::Unary(UnOp::Neg, Box::new(Expr::Lit(Lit::F64(v))))
    }

    fn state(field: &str) -> Expr {
        Expr::Field {
            base: "state",
            field: field.to_string(),
        }
    }

    /// The printed text is what syn parses into the tree the forms stand for (`-1.0` a negated
    /// literal, `state.x[0]` an index of a field, parentheses only where written), each line
    /// indented as a function's body.
    #[test]
    fn built_trees_are_what_syn_parses_from_the_printed_text() {
        let paren = |e| Expr::Paren(Box::new(e));
        let cond = Expr::binary(
            paren(Expr::binary(
                Expr::Index(Box::new(state("e_v")), 0),
                BinOp::Cmp(CmpOp::Lt),
                neg(2.0),
            )),
            BinOp::And,
            paren(Expr::binary(
                name("y"),
                BinOp::Cmp(CmpOp::Ge),
                Expr::Lit(Lit::F32(0.5)),
            )),
        );
        let stmts = vec![
            Let {
                pat: Pat::Name("a".into()),
                init: Expr::binary(state("p"), BinOp::Mul, neg(0.5)),
            },
            Let {
                pat: Pat::Typed("c0".into(), "bool"),
                init: Expr::Unary(UnOp::Not, Box::new(paren(Expr::Lit(Lit::Bool(true))))),
            },
            Let {
                pat: Pat::Tuple(vec!["p".into(), "q".into()], "f64"),
                init: Expr::If(
                    Box::new(cond),
                    Box::new(Block {
                        stmts: vec![Let {
                            pat: Pat::Name("s".into()),
                            init: Expr::Call(
                                Path("libm", "sqrt".into()),
                                Box::new(Expr::Index(
                                    Box::new(Expr::Index(Box::new(name("r")), 1)),
                                    2,
                                )),
                            ),
                        }],
                        tail: Expr::Tuple(vec![name("s"), Expr::Lit(Lit::F64(1.0))]),
                    }),
                    Box::new(Block {
                        stmts: Vec::new(),
                        tail: Expr::Tuple(vec![
                            Expr::Path(Path("f64", "INFINITY".into())),
                            Expr::Lit(Lit::F64(f64::NEG_INFINITY)),
                        ]),
                    }),
                ),
            },
        ];
        let tail = Expr::Struct(
            "X".into(),
            vec![
                ("a".into(), None),
                ("u".into(), Some(name("p"))),
                ("f".into(), Some(Expr::Array(vec![name("a"), neg(1.0)]))),
            ],
        );
        let text = print(&stmts, &tail).unwrap();
        assert!(text.contains("state.e_v[0] < -2.0"), "{text}");
        let parsed: syn::Block = syn::parse_str(&format!("{{\n{text}}}")).unwrap();
        assert!(parsed == body_block(&stmts, &tail), "{text}");
        assert!(text.lines().all(|l| l.starts_with("        ")), "{text}");
    }
}

#[cfg(test)]
mod precedence_tests {
    use super::*;

    fn name(s: &str) -> Expr {
        Expr::Name(s.to_string())
    }

    /// A tree without the parentheses its meaning needs is printed with them: the text means
    /// what the tree does (a − (b − c), (a + b)·c, −(a·b)), and syn reads it back.
    #[test]
    fn children_that_bind_less_tightly_are_parenthesized() {
        let sub = Expr::binary(name("b"), BinOp::Sub, name("c"));
        let cases = [
            (Expr::binary(name("a"), BinOp::Sub, sub), "a - (b - c)"),
            (
                Expr::binary(
                    Expr::binary(name("a"), BinOp::Add, name("b")),
                    BinOp::Mul,
                    name("c"),
                ),
                "(a + b) * c",
            ),
            (
                Expr::binary(
                    Expr::binary(name("a"), BinOp::Sub, name("b")),
                    BinOp::Sub,
                    name("c"),
                ),
                "a - b - c",
            ),
            (
                Expr::Unary(
                    UnOp::Neg,
                    Box::new(Expr::binary(name("a"), BinOp::Mul, name("b"))),
                ),
                "-(a * b)",
            ),
            (
                Expr::Index(Box::new(Expr::binary(name("a"), BinOp::Div, name("b"))), 2),
                "(a / b)[2]",
            ),
        ];
        for (tree, want) in cases {
            let text = print(&[], &tree).unwrap();
            assert_eq!(text.trim(), want);
            let parsed: syn::Expr = syn::parse_str(want).unwrap();
            let _ = parsed;
        }
    }
}
