//! The line-breaking printer of prettyplease 0.2 (Oppen's algorithm, via rustc's `pp.rs`),
//! adapted from prettyplease's `algorithm.rs`, `ring.rs` and `convenience.rs` (MIT or Apache-2.0).
//! Function bodies are printed with it directly instead of going through syn and prettyplease:
//! fed the same boxes and breaks prettyplease makes for the same syntax, it breaks the same
//! lines, so the generated files keep their bytes. Only what bodies use is kept.

use std::collections::VecDeque;

/// prettyplease's line width, indentation step and least room given to deeply indented lines.
const MARGIN: isize = 89;
pub const INDENT: isize = 4;
const MIN_SPACE: isize = 60;
const SIZE_INFINITY: isize = 0xffff;

#[derive(Clone, Copy, PartialEq)]
enum Breaks {
    Consistent,
    Inconsistent,
}

#[derive(Clone, Copy, Default)]
struct BreakToken {
    offset: isize,
    blank_space: usize,
    pre_break: Option<char>,
    if_nonempty: bool,
    never_break: bool,
}

enum Token {
    String(String),
    Break(BreakToken),
    Begin { offset: isize, breaks: Breaks },
    End,
}

#[derive(Clone, Copy)]
enum PrintFrame {
    Fits,
    Broken(usize, Breaks),
}

struct BufEntry {
    token: Token,
    size: isize,
}

/// The token queue, indexed by position in the whole (unbounded) stream.
struct Ring {
    data: VecDeque<BufEntry>,
    offset: usize,
}

impl Ring {
    fn push(&mut self, e: BufEntry) -> usize {
        self.data.push_back(e);
        self.offset + self.data.len() - 1
    }
    fn at(&mut self, index: usize) -> &mut BufEntry {
        &mut self.data[index - self.offset]
    }
    fn first_index(&self) -> usize {
        self.offset
    }
    fn pop_first(&mut self) -> Option<BufEntry> {
        let e = self.data.pop_front()?;
        self.offset += 1;
        Some(e)
    }
}

pub struct Printer {
    out: String,
    /// Columns left on the line.
    space: isize,
    buf: Ring,
    /// Size of what has been printed, and of everything queued so far.
    left_total: isize,
    right_total: isize,
    /// Queue positions of the open `Begin`s and the latest `Break` after each.
    scan_stack: VecDeque<usize>,
    print_stack: Vec<PrintFrame>,
    indent: usize,
    /// Indentation not written yet, so that no line ends in blanks.
    pending_indentation: usize,
}

impl Printer {
    /// A printer whose lines start at `indent`, as the statements of a block there do.
    pub fn at(indent: usize) -> Self {
        Printer {
            out: String::new(),
            space: room(indent as isize),
            buf: Ring {
                data: VecDeque::new(),
                offset: 0,
            },
            left_total: 0,
            right_total: 0,
            scan_stack: VecDeque::new(),
            print_stack: Vec::new(),
            indent,
            pending_indentation: indent,
        }
    }

    pub fn eof(mut self) -> String {
        if !self.scan_stack.is_empty() {
            self.check_stack(0);
            self.advance_left();
        }
        self.out
    }

    fn scan_begin(&mut self, offset: isize, breaks: Breaks) {
        if self.scan_stack.is_empty() {
            self.left_total = 1;
            self.right_total = 1;
            self.buf.data.clear();
        }
        let right = self.buf.push(BufEntry {
            token: Token::Begin { offset, breaks },
            size: -self.right_total,
        });
        self.scan_stack.push_back(right);
    }

    fn scan_end(&mut self) {
        if self.scan_stack.is_empty() {
            self.print_end();
            return;
        }
        let n = self.buf.data.len();
        if let Some(BufEntry {
            token: Token::Break(brk),
            ..
        }) = self.buf.data.back()
        {
            let brk = *brk;
            if n >= 2 && matches!(self.buf.data[n - 2].token, Token::Begin { .. }) {
                self.buf.data.pop_back();
                self.buf.data.pop_back();
                self.scan_stack.pop_back();
                self.scan_stack.pop_back();
                self.right_total -= brk.blank_space as isize;
                return;
            }
            if brk.if_nonempty {
                self.buf.data.pop_back();
                self.scan_stack.pop_back();
                self.right_total -= brk.blank_space as isize;
            }
        }
        let right = self.buf.push(BufEntry {
            token: Token::End,
            size: -1,
        });
        self.scan_stack.push_back(right);
    }

    fn scan_break(&mut self, token: BreakToken) {
        if self.scan_stack.is_empty() {
            self.left_total = 1;
            self.right_total = 1;
            self.buf.data.clear();
        } else {
            self.check_stack(0);
        }
        let right = self.buf.push(BufEntry {
            token: Token::Break(token),
            size: -self.right_total,
        });
        self.scan_stack.push_back(right);
        self.right_total += token.blank_space as isize;
    }

    fn scan_string(&mut self, string: String) {
        if self.scan_stack.is_empty() {
            self.print_string(&string);
        } else {
            let len = string.len() as isize;
            self.buf.push(BufEntry {
                token: Token::String(string),
                size: len,
            });
            self.right_total += len;
            self.check_stream();
        }
    }

    /// Moves the last break's indentation by `offset` (the break before a closing bracket).
    pub fn offset(&mut self, offset: isize) {
        if let Some(BufEntry {
            token: Token::Break(token),
            ..
        }) = self.buf.data.back_mut()
        {
            token.offset += offset;
        }
    }

    /// Ends a box, forcing it to break when it is wider than `max`.
    pub fn end_with_max_width(&mut self, max: isize) {
        let mut depth = 1;
        for &index in self.scan_stack.iter().rev() {
            let entry = &self.buf.data[index - self.buf.offset];
            match entry.token {
                Token::Begin { .. } => {
                    depth -= 1;
                    if depth == 0 {
                        if entry.size < 0 && entry.size + self.right_total > max {
                            self.buf.push(BufEntry {
                                token: Token::String(String::new()),
                                size: SIZE_INFINITY,
                            });
                            self.right_total += SIZE_INFINITY;
                        }
                        break;
                    }
                }
                Token::End => depth += 1,
                Token::Break(_) | Token::String(_) => {}
            }
        }
        self.scan_end();
    }

    fn check_stream(&mut self) {
        while self.right_total - self.left_total > self.space {
            if self.scan_stack.front() == Some(&self.buf.first_index()) {
                self.scan_stack.pop_front();
                if let Some(first) = self.buf.data.front_mut() {
                    first.size = SIZE_INFINITY;
                }
            }
            self.advance_left();
            if self.buf.data.is_empty() {
                break;
            }
        }
    }

    fn advance_left(&mut self) {
        while self.buf.data.front().is_some_and(|e| e.size >= 0) {
            let Some(left) = self.buf.pop_first() else {
                break;
            };
            match left.token {
                Token::String(string) => {
                    self.left_total += left.size;
                    self.print_string(&string);
                }
                Token::Break(token) => {
                    self.left_total += token.blank_space as isize;
                    self.print_break(token, left.size);
                }
                Token::Begin { offset, breaks } => self.print_begin(offset, breaks, left.size),
                Token::End => self.print_end(),
            }
        }
    }

    fn check_stack(&mut self, mut depth: usize) {
        while let Some(&index) = self.scan_stack.back() {
            let right_total = self.right_total;
            let entry = self.buf.at(index);
            match entry.token {
                Token::Begin { .. } => {
                    if depth == 0 {
                        break;
                    }
                    self.scan_stack.pop_back();
                    entry.size += right_total;
                    depth -= 1;
                }
                Token::End => {
                    self.scan_stack.pop_back();
                    entry.size = 1;
                    depth += 1;
                }
                Token::Break(_) | Token::String(_) => {
                    self.scan_stack.pop_back();
                    entry.size += right_total;
                    if depth == 0 {
                        break;
                    }
                }
            }
        }
    }

    fn print_begin(&mut self, offset: isize, breaks: Breaks, size: isize) {
        if size > self.space {
            self.print_stack
                .push(PrintFrame::Broken(self.indent, breaks));
            self.indent = (self.indent as isize + offset).max(0) as usize;
        } else {
            self.print_stack.push(PrintFrame::Fits);
        }
    }

    fn print_end(&mut self) {
        if let Some(PrintFrame::Broken(indent, _)) = self.print_stack.pop() {
            self.indent = indent;
        }
    }

    fn print_break(&mut self, token: BreakToken, size: isize) {
        let top = self
            .print_stack
            .last()
            .copied()
            .unwrap_or(PrintFrame::Broken(0, Breaks::Inconsistent));
        let fits = token.never_break
            || match top {
                PrintFrame::Fits => true,
                PrintFrame::Broken(_, Breaks::Consistent) => false,
                PrintFrame::Broken(_, Breaks::Inconsistent) => size <= self.space,
            };
        if fits {
            self.pending_indentation += token.blank_space;
            self.space -= token.blank_space as isize;
        } else {
            if let Some(pre_break) = token.pre_break {
                self.print_indent();
                self.out.push(pre_break);
            }
            self.out.push('\n');
            let indent = self.indent as isize + token.offset;
            self.pending_indentation = indent.max(0) as usize;
            self.space = room(indent);
        }
    }

    fn print_string(&mut self, string: &str) {
        self.print_indent();
        self.out.push_str(string);
        self.space -= string.len() as isize;
    }

    fn print_indent(&mut self) {
        self.out
            .extend(std::iter::repeat_n(' ', self.pending_indentation));
        self.pending_indentation = 0;
    }

    // The vocabulary prettyplease's printing functions use.

    pub fn ibox(&mut self, indent: isize) {
        self.scan_begin(indent, Breaks::Inconsistent);
    }

    pub fn cbox(&mut self, indent: isize) {
        self.scan_begin(indent, Breaks::Consistent);
    }

    pub fn end(&mut self) {
        self.scan_end();
    }

    pub fn word(&mut self, text: impl Into<String>) {
        self.scan_string(text.into());
    }

    fn spaces(&mut self, n: usize) {
        self.scan_break(BreakToken {
            blank_space: n,
            ..BreakToken::default()
        });
    }

    pub fn zerobreak(&mut self) {
        self.spaces(0);
    }

    pub fn space(&mut self) {
        self.spaces(1);
    }

    pub fn hardbreak(&mut self) {
        self.spaces(SIZE_INFINITY as usize);
    }

    pub fn space_if_nonempty(&mut self) {
        self.scan_break(BreakToken {
            blank_space: 1,
            if_nonempty: true,
            ..BreakToken::default()
        });
    }

    pub fn neverbreak(&mut self) {
        self.scan_break(BreakToken {
            never_break: true,
            ..BreakToken::default()
        });
    }

    /// `,` and a break between items; after the last, a comma only where the list breaks.
    pub fn trailing_comma(&mut self, is_last: bool, blank_space: usize) {
        if is_last {
            self.scan_break(BreakToken {
                blank_space,
                pre_break: Some(','),
                ..BreakToken::default()
            });
        } else {
            self.word(",");
            self.space();
        }
    }
}

/// Columns a line indented by `indent` has for its text.
pub fn room(indent: isize) -> isize {
    (MARGIN - indent).max(MIN_SPACE)
}
