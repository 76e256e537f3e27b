//! The few Rust forms a function body is made of, printed as prettyplease prints them: each form
//! feeds [`Printer`] the boxes and breaks of prettyplease's function for it (`expr_binary`,
//! `expr_if`, `small_block`, `stmt`, …), so the text is what formatting the parsed body would
//! give, without building token streams, parsing them and printing the syntax tree.

use super::pp::{room, Printer, INDENT};

pub enum Expr {
    /// A name, a literal or a path: one word.
    Word(String),
    /// `base.field`, indexed when `index` is given (`params.k`, `state.x[1]`).
    Field {
        base: &'static str,
        field: String,
        index: Option<usize>,
    },
    /// `-x`, `!x`.
    Unary(&'static str, Box<Expr>),
    Binary(Box<Expr>, &'static str, Box<Expr>),
    Paren(Box<Expr>),
    /// A function of one argument (`libm::sqrt(x)`).
    Call(String, Box<Expr>),
    If(Box<Expr>, Box<Block>, Box<Block>),
    Tuple(Vec<Expr>),
    Array(Vec<Expr>),
    /// `Name { field, field: value, .. }`; a field without a value is written in shorthand.
    Struct(String, Vec<(String, Option<Expr>)>),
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

impl Expr {
    pub fn binary(a: Expr, op: &'static str, b: Expr) -> Expr {
        Expr::Binary(Box::new(a), op, Box::new(b))
    }

    /// The text on one line, or `None` if it cannot be (a block with statements).
    fn flat(&self, out: &mut String) -> Option<()> {
        match self {
            Expr::Word(w) => out.push_str(w),
            Expr::Field { base, field, index } => {
                out.push_str(base);
                out.push('.');
                out.push_str(field);
                if let Some(i) = index {
                    push_index(out, *i);
                }
            }
            Expr::Unary(op, e) => {
                out.push_str(op);
                e.flat(out)?;
            }
            Expr::Binary(a, op, b) => {
                a.flat(out)?;
                out.push(' ');
                out.push_str(op);
                out.push(' ');
                b.flat(out)?;
            }
            Expr::Paren(e) => {
                out.push('(');
                e.flat(out)?;
                out.push(')');
            }
            Expr::Call(f, e) => {
                out.push_str(f);
                out.push('(');
                e.flat(out)?;
                out.push(')');
            }
            Expr::If(c, then, els) => {
                out.push_str("if ");
                c.flat(out)?;
                out.push(' ');
                then.flat(out)?;
                out.push_str(" else ");
                els.flat(out)?;
            }
            Expr::Tuple(items) => list_flat(out, "(", items, ")")?,
            Expr::Array(items) => list_flat(out, "[", items, "]")?,
            Expr::Struct(..) => return None,
        }
        Some(())
    }

    fn print(&self, p: &mut Printer) {
        match self {
            Expr::Word(w) => p.word(w.as_str()),
            Expr::Field { base, field, index } => {
                // expr_field: the base in a box of its own, a break before the dot.
                p.cbox(INDENT);
                p.cbox(-INDENT);
                p.word(*base);
                p.end();
                p.zerobreak();
                p.word(format!(".{field}"));
                p.end();
                if let Some(i) = index {
                    let mut s = String::new();
                    push_index(&mut s, *i);
                    p.word(s);
                }
            }
            Expr::Unary(op, e) => {
                p.word(*op);
                e.print(p);
            }
            Expr::Binary(a, op, b) => {
                p.ibox(INDENT);
                p.ibox(-INDENT);
                a.print(p);
                p.end();
                p.space();
                p.word(format!("{op} "));
                b.print(p);
                p.end();
            }
            Expr::Paren(e) => {
                p.word("(");
                e.print(p);
                p.word(")");
            }
            Expr::Call(f, e) => {
                p.word(format!("{f}("));
                p.cbox(INDENT);
                p.zerobreak();
                e.print(p);
                p.trailing_comma(true, 0);
                p.offset(-INDENT);
                p.end();
                p.word(")");
            }
            // Blocks inside an expression hold no statements, so their indent is not used.
            Expr::If(c, then, els) => if_print(p, c, then, els, 0),
            Expr::Tuple(items) => {
                p.word("(");
                list_print(p, items);
                p.word(")");
            }
            Expr::Array(items) if items.is_empty() => p.word("[]"),
            Expr::Array(items) => {
                p.word("[");
                list_print(p, items);
                p.word("]");
            }
            Expr::Struct(name, fields) => {
                p.cbox(INDENT);
                p.ibox(-INDENT);
                p.word(name.as_str());
                p.end();
                p.word(" {");
                p.space_if_nonempty();
                for (i, (member, value)) in fields.iter().enumerate() {
                    p.word(member.as_str());
                    if let Some(v) = value {
                        p.word(": ");
                        p.ibox(0);
                        v.print(p);
                        p.end();
                    }
                    p.trailing_comma(i + 1 == fields.len(), 1);
                }
                p.offset(-INDENT);
                // prettyplease breaks every struct literal wider than this.
                p.end_with_max_width(34);
                p.word("}");
            }
        }
    }

    /// prettyplease's `needs_newline_if_wrap` for the forms here: whether a condition that
    /// wraps puts its `{` on a line of its own.
    fn newline_if_wrap(&self) -> bool {
        match self {
            Expr::Binary(..) | Expr::Field { .. } => true,
            Expr::Unary(_, e) | Expr::Paren(e) => e.newline_if_wrap(),
            Expr::Word(_)
            | Expr::Call(..)
            | Expr::If(..)
            | Expr::Tuple(_)
            | Expr::Array(_)
            | Expr::Struct(..) => false,
        }
    }
}

fn push_index(out: &mut String, i: usize) {
    out.push('[');
    out.push_str(&i.to_string());
    out.push(']');
}

fn list_flat(out: &mut String, open: &str, items: &[Expr], close: &str) -> Option<()> {
    out.push_str(open);
    for (i, e) in items.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        e.flat(out)?;
    }
    out.push_str(close);
    Some(())
}

/// The items of a tuple or array, one a line with a trailing comma when they break.
fn list_print(p: &mut Printer, items: &[Expr]) {
    p.cbox(INDENT);
    p.zerobreak();
    for (i, e) in items.iter().enumerate() {
        e.print(p);
        p.trailing_comma(i + 1 == items.len(), 0);
    }
    p.offset(-INDENT);
    p.end();
}

fn words_print(p: &mut Printer, words: &[&str]) {
    p.cbox(INDENT);
    p.zerobreak();
    for (i, w) in words.iter().enumerate() {
        p.word(*w);
        p.trailing_comma(i + 1 == words.len(), 0);
    }
    p.offset(-INDENT);
    p.end();
}

impl Block {
    fn flat(&self, out: &mut String) -> Option<()> {
        if !self.stmts.is_empty() {
            return None;
        }
        out.push_str("{ ");
        self.tail.flat(out)?;
        out.push_str(" }");
        Some(())
    }

    /// small_block; its statements start at `indent`.
    fn print_at(&self, p: &mut Printer, indent: usize) {
        p.word("{");
        p.space();
        if self.stmts.is_empty() {
            p.ibox(0);
            self.tail.print(p);
            p.end();
            p.space();
        } else {
            for s in &self.stmts {
                s.print_at(p, indent);
            }
            tail_print(p, &self.tail);
        }
        p.offset(-INDENT);
        p.word("}");
    }
}

/// A block's final expression as a statement of its own.
pub fn tail_print(p: &mut Printer, tail: &Expr) {
    p.ibox(0);
    tail.print(p);
    p.end();
    p.hardbreak();
}

impl Pat {
    fn flat(&self, out: &mut String) {
        match self {
            Pat::Name(n) => out.push_str(n),
            Pat::Typed(n, ty) => {
                out.push_str(n);
                out.push_str(": ");
                out.push_str(ty);
            }
            Pat::Tuple(names, ty) => {
                out.push('(');
                out.push_str(&names.join(", "));
                out.push_str("): (");
                for i in 0..names.len() {
                    if i > 0 {
                        out.push_str(", ");
                    }
                    out.push_str(ty);
                }
                out.push(')');
            }
        }
    }

    fn print(&self, p: &mut Printer) {
        match self {
            Pat::Tuple(names, ty) => {
                p.word("(");
                let names: Vec<&str> = names.iter().map(String::as_str).collect();
                words_print(p, &names);
                p.word("): (");
                words_print(p, &vec![*ty; names.len()]);
                p.word(")");
            }
            _ => {
                let mut s = String::new();
                self.flat(&mut s);
                p.word(s);
            }
        }
    }
}

impl Let {
    fn flat(&self) -> Option<String> {
        let mut out = String::with_capacity(64);
        out.push_str("let ");
        self.pat.flat(&mut out);
        out.push_str(" = ");
        self.init.flat(&mut out)?;
        out.push(';');
        Some(out)
    }

    /// The statement, starting a line indented by `indent`. One that fits on its line is
    /// handed over as one word: every box in it would fit, so no break in it is taken.
    pub fn print_at(&self, p: &mut Printer, indent: usize) {
        if let Some(line) = self
            .flat()
            .filter(|l| l.len() as isize <= room(indent as isize))
        {
            p.word(line);
            p.hardbreak();
            return;
        }
        p.ibox(0);
        p.word("let ");
        self.pat.print(p);
        p.word(" = ");
        p.neverbreak();
        match &self.init {
            Expr::If(c, then, els) => if_print(p, c, then, els, indent + INDENT as usize),
            e => e.print(p),
        }
        p.end();
        p.word(";");
        p.hardbreak();
    }
}

/// expr_if; the statements of the branches start at `inner`.
fn if_print(p: &mut Printer, c: &Expr, then: &Block, els: &Block, inner: usize) {
    p.cbox(INDENT);
    p.word("if ");
    p.cbox(-INDENT);
    // expr_condition
    p.cbox(0);
    c.print(p);
    if c.newline_if_wrap() {
        p.space();
    } else {
        p.word(" ");
    }
    p.end();
    p.end();
    then.print_at(p, inner);
    p.word(" else ");
    els.print_at(p, inner);
    p.end();
}

#[cfg(test)]
mod tests {
    use super::*;

    fn w(s: &str) -> Expr {
        Expr::Word(s.to_string())
    }

    fn bin(a: Expr, op: &'static str, b: Expr) -> Expr {
        Expr::binary(a, op, b)
    }

    fn name(s: &str) -> Pat {
        Pat::Name(s.to_string())
    }

    fn state(field: &str, index: Option<usize>) -> Expr {
        Expr::Field {
            base: "state",
            field: field.to_string(),
            index,
        }
    }

    fn ours(lets: &[Let], tail: &Expr) -> String {
        let mut p = Printer::at(8);
        for s in lets {
            s.print_at(&mut p, 8);
        }
        tail_print(&mut p, tail);
        p.eof()
    }

    /// What prettyplease makes of `body` as a function body in a module.
    fn theirs(body: &str) -> String {
        let src = format!("pub mod m {{ pub fn f() -> X {{ {body} }} }}");
        let text = prettyplease::unparse(&syn::parse_file(&src).unwrap());
        let lines: Vec<&str> = text.lines().collect();
        let start = lines.iter().position(|l| l.contains("pub fn f")).unwrap() + 1;
        let end = lines.iter().rposition(|l| *l == "    }").unwrap();
        lines[start..end].iter().map(|l| format!("{l}\n")).collect()
    }

    #[test]
    fn statements_are_printed_as_prettyplease_prints_them() {
        let long = "omega_1_excess_t21_of_a_rather_long_name";
        let cond = bin(
            Expr::Paren(Box::new(bin(
                state("e_v", Some(0)),
                "<",
                Expr::Unary("-", Box::new(w("2.0"))),
            ))),
            "&&",
            Expr::Paren(Box::new(bin(w(long), ">=", w("0.5")))),
        );
        let inner = Let {
            pat: Pat::Tuple(vec![format!("{long}_a"), format!("{long}_b")], "f64"),
            init: Expr::If(
                Box::new(cond),
                Box::new(Block {
                    stmts: vec![Let {
                        pat: name("u_d_omega_t9"),
                        init: bin(w("0.16666666666666666"), "*", w(long)),
                    }],
                    tail: Expr::Tuple(vec![w("u_d_omega_t9"), w("1.0")]),
                }),
                Box::new(Block {
                    stmts: Vec::new(),
                    tail: Expr::Tuple(vec![w("0.0"), w("0.0")]),
                }),
            ),
        };
        let lets = vec![
            Let {
                pat: name("a"),
                init: bin(state("p", None), "*", Expr::Unary("-", Box::new(w("0.5")))),
            },
            Let {
                pat: name("force_l_dot_t13_with_a_long_name"),
                init: bin(w("0.041666666666666664"), "*", w(long)),
            },
            Let {
                pat: Pat::Typed("sigma_c0".into(), "bool"),
                init: bin(w(long), "<=", w("1.0")),
            },
            Let {
                pat: name("s"),
                init: Expr::Call("libm::sqrt".into(), Box::new(w("a"))),
            },
            Let {
                pat: Pat::Typed("b".into(), "f64"),
                init: Expr::If(
                    Box::new(w("sigma_c0")),
                    Box::new(Block {
                        stmts: vec![inner],
                        tail: w(&format!("{long}_a")),
                    }),
                    Box::new(Block {
                        stmts: Vec::new(),
                        tail: w("f64::INFINITY"),
                    }),
                ),
            },
            Let {
                pat: name("c"),
                init: Expr::If(
                    Box::new(Expr::Unary(
                        "!",
                        Box::new(Expr::Paren(Box::new(w("sigma_c0")))),
                    )),
                    Box::new(Block {
                        stmts: Vec::new(),
                        tail: w("a"),
                    }),
                    Box::new(Block {
                        stmts: Vec::new(),
                        tail: w("s"),
                    }),
                ),
            },
        ];
        let tail = Expr::Struct(
            "Outputs".into(),
            vec![
                ("a".into(), None),
                ("u".into(), Some(w("b"))),
                (
                    "force".into(),
                    Some(Expr::Array(vec![w("c"), w("-1.0"), w(long)])),
                ),
            ],
        );
        let source = format!(
            "let a = state.p * -0.5; \
             let force_l_dot_t13_with_a_long_name = 0.041666666666666664 * {long}; \
             let sigma_c0: bool = {long} <= 1.0; \
             let s = libm::sqrt(a); \
             let b: f64 = if sigma_c0 {{ \
                 let ({long}_a, {long}_b): (f64, f64) = \
                     if (state.e_v[0] < -2.0) && ({long} >= 0.5) {{ \
                         let u_d_omega_t9 = 0.16666666666666666 * {long}; (u_d_omega_t9, 1.0) \
                     }} else {{ (0.0, 0.0) }}; \
                 {long}_a \
             }} else {{ f64::INFINITY }}; \
             let c = if !(sigma_c0) {{ a }} else {{ s }}; \
             Outputs {{ a, u: b, force: [c, -1.0, {long}] }}"
        );
        assert_eq!(ours(&lets, &tail), theirs(&source));
        let short = Expr::Struct("Outputs".into(), vec![("a".into(), None)]);
        assert_eq!(ours(&[], &short), theirs("Outputs { a }"));
        assert_eq!(ours(&[], &Expr::Array(Vec::new())), theirs("[]"));
    }
}
