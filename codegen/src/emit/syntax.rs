//! The few Rust forms a function body is made of, and the syn syntax tree each one stands for,
//! built directly (no token text is parsed) and printed by prettyplease.

use crate::error::GenError;
use crate::graph::CmpOp;
use proc_macro2::{Ident, Literal, Span};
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

fn ident(name: &str) -> Ident {
    Ident::new(name, Span::call_site())
}

fn path(segments: &[&str]) -> syn::Path {
    syn::Path {
        leading_colon: None,
        segments: segments
            .iter()
            .map(|s| syn::PathSegment::from(ident(s)))
            .collect(),
    }
}

fn path_expr(segments: &[&str]) -> syn::Expr {
    syn::Expr::Path(syn::ExprPath {
        attrs: Vec::new(),
        qself: None,
        path: path(segments),
    })
}

fn boxed(e: &Expr) -> Box<syn::Expr> {
    Box::new(e.syn())
}

fn list(items: &[Expr]) -> Punctuated<syn::Expr, syn::Token![,]> {
    items.iter().map(Expr::syn).collect()
}

impl Expr {
    pub fn binary(a: Expr, op: BinOp, b: Expr) -> Expr {
        Expr::Binary(Box::new(a), op, Box::new(b))
    }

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

impl Lit {
    fn syn(self) -> syn::Expr {
        let float = |lit: Literal| syn::Lit::Float(lit.into());
        let lit = match self {
            Lit::F64(v) if v.is_finite() => float(Literal::f64_unsuffixed(v)),
            Lit::F32(v) if v.is_finite() => float(Literal::f32_unsuffixed(v)),
            // Not made by emission, which writes infinities as paths; kept from panicking.
            Lit::F64(v) => return path_expr(&["f64", non_finite(v.is_nan(), v < 0.0)]),
            Lit::F32(v) => return path_expr(&["f32", non_finite(v.is_nan(), v < 0.0)]),
            Lit::Bool(b) => syn::Lit::Bool(syn::LitBool::new(b, Span::call_site())),
        };
        syn::Expr::Lit(syn::ExprLit {
            attrs: Vec::new(),
            lit,
        })
    }
}

fn non_finite(nan: bool, negative: bool) -> &'static str {
    match (nan, negative) {
        (true, _) => "NAN",
        (false, true) => "NEG_INFINITY",
        (false, false) => "INFINITY",
    }
}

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

impl Block {
    fn syn(&self) -> syn::Block {
        body_block(&self.stmts, &self.tail)
    }
}

fn body_block(stmts: &[Let], tail: &Expr) -> syn::Block {
    let mut out: Vec<syn::Stmt> = stmts.iter().map(Let::syn).collect();
    out.push(syn::Stmt::Expr(tail.syn(), None));
    syn::Block {
        brace_token: Default::default(),
        stmts: out,
    }
}

fn type_path(ty: &str) -> syn::Type {
    syn::Type::Path(syn::TypePath {
        qself: None,
        path: path(&[ty]),
    })
}

fn pat_ident(name: &str) -> syn::Pat {
    syn::Pat::Ident(syn::PatIdent {
        attrs: Vec::new(),
        by_ref: None,
        mutability: None,
        ident: ident(name),
        subpat: None,
    })
}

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

/// What prettyplease prints around a body in [`print`]'s wrapper.
const WRAP_OPEN: &str = "mod m {\n    fn f() {\n";
const WRAP_CLOSE: &str = "    }\n}\n";

/// The statements `stmts` and the final expression `tail` of a function body as prettyplease
/// prints them in a function in a module: each line indented by
/// [`super::body::BODY_INDENT`].
pub fn print(stmts: &[Let], tail: &Expr) -> Result<String, GenError> {
    let text = prettyplease::unparse(&wrapper(stmts, tail));
    text.strip_prefix(WRAP_OPEN)
        .and_then(|t| t.strip_suffix(WRAP_CLOSE))
        .map(str::to_string)
        .ok_or_else(|| GenError::Internal("a body was not printed inside its function".into()))
}

/// `mod m { fn f() { stmts tail } }`
fn wrapper(stmts: &[Let], tail: &Expr) -> syn::File {
    let f = syn::ItemFn {
        attrs: Vec::new(),
        vis: syn::Visibility::Inherited,
        sig: syn::Signature {
            constness: None,
            asyncness: None,
            unsafety: None,
            abi: None,
            fn_token: Default::default(),
            ident: ident("f"),
            generics: Default::default(),
            paren_token: Default::default(),
            inputs: Punctuated::new(),
            variadic: None,
            output: syn::ReturnType::Default,
        },
        block: Box::new(body_block(stmts, tail)),
    };
    syn::File {
        shebang: None,
        attrs: Vec::new(),
        items: vec![syn::Item::Mod(syn::ItemMod {
            attrs: Vec::new(),
            vis: syn::Visibility::Inherited,
            unsafety: None,
            mod_token: Default::default(),
            ident: ident("m"),
            content: Some((Default::default(), vec![syn::Item::Fn(f)])),
            semi: None,
        })],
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

    /// The trees built are the ones syn parses from their printed text (`-1.0` a negated
    /// literal, `state.x[0]` an index of a field, parentheses only where written), so the
    /// files read as they did when their bodies were parsed and printed. (Short enough that
    /// nothing breaks: a broken list gains a trailing comma, which syn keeps.)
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
        let parsed = syn::parse_file(&format!("{WRAP_OPEN}{text}{WRAP_CLOSE}")).unwrap();
        let built = wrapper(&stmts, &tail);
        assert!(parsed == built, "{text}");
    }
}
