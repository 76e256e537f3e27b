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
