//! Errors: every spec error points at `file:line:col` with the span underlined (through miette).

use miette::{Diagnostic, NamedSource, SourceSpan};
use std::sync::Arc;
use thiserror::Error;

/// One derivation file, kept for spans and error reports.
#[derive(Debug, Clone)]
pub struct SourceFile {
    /// The path as shown to the user (relative to the derivations folder's parent when possible).
    pub path: String,
    pub text: Arc<String>,
    line_starts: Vec<usize>,
    /// Whether each line is ASCII (then a column is a byte offset).
    ascii_lines: Vec<bool>,
}

impl SourceFile {
    pub fn new(path: String, text: String) -> Self {
        let line_starts = std::iter::once(0)
            .chain(text.match_indices('\n').map(|(i, _)| i + 1))
            .collect();
        let ascii_lines = text.split('\n').map(str::is_ascii).collect();
        Self {
            path,
            text: Arc::new(text),
            line_starts,
            ascii_lines,
        }
    }

    /// Byte offset of a 1-based line and 0-based character column.
    pub fn offset(&self, line: usize, column: usize) -> usize {
        let Some(&start) = self.line_starts.get(line.saturating_sub(1)) else {
            return self.text.len();
        };
        if self.ascii_lines.get(line.saturating_sub(1)) == Some(&true) {
            return (start + column).min(self.text.len());
        }
        let rest = &self.text[start..];
        start
            + rest
                .char_indices()
                .nth(column)
                .map_or(rest.len(), |(i, _)| i)
    }

    /// 1-based line and column of a byte offset.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let line = self.line_starts.partition_point(|&s| s <= offset);
        let start = self.line_starts[line.saturating_sub(1)];
        let col = self.text[start..offset.min(self.text.len())]
            .chars()
            .count()
            + 1;
        (line, col)
    }
}

/// A place in a derivation file: file index and byte range.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Loc {
    pub file: usize,
    pub start: usize,
    pub end: usize,
}

/// A derivation error with its source location.
#[derive(Debug, Error, Diagnostic)]
#[error("{location}: {message}")]
#[diagnostic(code(slung::spec))]
pub struct SpecError {
    pub message: String,
    pub location: String,
    #[source_code]
    pub src: NamedSource<Arc<String>>,
    #[label("{label}")]
    pub span: SourceSpan,
    pub label: String,
    #[help]
    pub help: Option<String>,
}

/// Everything that can go wrong while generating.
#[derive(Debug, Error, Diagnostic)]
pub enum GenError {
    #[error(transparent)]
    #[diagnostic(transparent)]
    Spec(Box<SpecError>),
    #[error("{context}: {source}")]
    #[diagnostic(code(slung::io))]
    Io {
        context: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{0}")]
    #[diagnostic(code(slung::template))]
    Template(String),
    #[error("{0}")]
    #[diagnostic(code(slung::limit))]
    Limit(String),
    #[error("internal error in the generator (please report): {0}")]
    #[diagnostic(code(slung::internal))]
    Internal(String),
}

impl GenError {
    pub fn io(context: impl Into<String>, source: std::io::Error) -> Self {
        GenError::Io {
            context: context.into(),
            source,
        }
    }

    /// True for errors in the derivation files themselves (exit status 2).
    pub fn is_spec(&self) -> bool {
        matches!(self, GenError::Spec(_) | GenError::Limit(_))
    }
}

/// Builds spec errors from locations.
pub struct Reporter<'a> {
    pub files: &'a [SourceFile],
}

impl Reporter<'_> {
    pub fn error(
        &self,
        loc: Loc,
        message: impl Into<String>,
        label: impl Into<String>,
        help: Option<String>,
    ) -> GenError {
        let file = &self.files[loc.file.min(self.files.len().saturating_sub(1))];
        let (line, col) = file.line_col(loc.start);
        let len = loc.end.saturating_sub(loc.start).max(1);
        let start = loc.start.min(file.text.len());
        let len = len.min(file.text.len().saturating_sub(start));
        GenError::Spec(Box::new(SpecError {
            message: message.into(),
            location: format!("{}:{}:{}", file.path, line, col),
            src: NamedSource::new(file.path.clone(), file.text.clone()),
            span: SourceSpan::new(start.into(), len),
            label: label.into(),
            help,
        }))
    }
}
