//! Reading derivation files: syn parses them, this module collects the items of the language
//! (functions, parameters, modules, systems) into one [`Program`].

use super::Shape;
use crate::error::{GenError, Loc, Reporter, SourceFile};
use proc_macro2::Span;
use std::collections::BTreeMap;

/// Largest derivation file accepted.
pub const MAX_FILE_BYTES: usize = 1 << 20;
/// Deepest bracket nesting accepted (parsing and elaboration recurse on it).
pub const MAX_NESTING: usize = 128;

/// A function that the generator inlines wherever it is called.
#[derive(Clone)]
pub struct FnDef {
    pub name: String,
    /// The module it lives in (`""` at the top level).
    pub module: String,
    pub params: Vec<(String, Shape, Loc)>,
    pub ret: Shape,
    pub body: syn::Block,
    pub loc: Loc,
}

/// A runtime parameter declared as `const name: f64 = param();`.
#[derive(Clone)]
pub struct ParamDecl {
    pub name: String,
    pub module: String,
    pub loc: Loc,
}

/// `#[system(alias(module, …), …)] fn name() { … }`.
#[derive(Clone)]
pub struct SystemDef {
    pub name: String,
    /// Each alias (`law`, `shaping`, …) with the modules it ranges over, in order.
    pub aliases: Vec<(String, Vec<(String, Loc)>)>,
    pub body: syn::Block,
    pub loc: Loc,
    pub doc: String,
    /// The generated crate's feature the system is behind: `test-systems` for a
    /// `#[test_system]` (what only tests use), `name` for `#[feature(name)]` (a system flight
    /// code and most builds leave out); `None`: always compiled.
    pub feature: Option<String>,
    /// Which functions have an `f32` twin (`#[f32]`, `#[f32(commands)]`).
    pub f32: F32,
    /// `#[f32(rates, …)]`: only these command groups have `f32` twins (empty: every group).
    pub f32_groups: Vec<(String, Loc)>,
    /// `#[f32(…, n(3))]`: only these members of a family have the `f32` twins (empty: every
    /// member), each with where it is named.
    pub f32_members: Vec<(usize, Loc)>,
    /// The family size N of `#[system(n(2, 3, 4), …)]`: each N is a system of its own,
    /// named `<name>_n<N>` (its states and outputs have N-element arrays, so its types are
    /// its own), whose body reads N and declares `[T; N]` slots.
    pub family: Option<usize>,
    /// `#[specialize(name, slot = value, …)]`: twins of the command groups.
    pub specializations: Vec<super::specialize::Specialization>,
    /// `#[flight(commands)]`: the flight part is the command groups alone, with no `eval` of
    /// every output (the verification part's `eval` has them), and where it is written.
    pub commands_only: Option<Loc>,
}

/// The functions of a system's instances that are also emitted in `f32` (behind the
/// generated crate's `f32` feature): none without the attribute, the command groups with
/// `#[f32(commands)]`, `eval` and the command groups with `#[f32]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum F32 {
    #[default]
    None,
    Commands,
    All,
}

impl F32 {
    pub fn eval(self) -> bool {
        self == F32::All
    }

    pub fn commands(self) -> bool {
        self != F32::None
    }
}

/// All derivation files, merged into one namespace.
pub struct Program {
    pub files: Vec<SourceFile>,
    pub fns: BTreeMap<(String, String), FnDef>,
    pub params: BTreeMap<(String, String), ParamDecl>,
    pub modules: BTreeMap<String, Loc>,
    /// The doc comment of each module (`""` where it has none).
    pub module_docs: BTreeMap<String, String>,
    pub systems: Vec<SystemDef>,
}

/// Span → location within file `file`.
/// The key of `#[system(n(2, 3, 4))]`, the family sizes.
const FAMILY_KEY: &str = "n";
/// The largest family size (each member is elaborated and emitted on its own).
pub const MAX_FAMILY: usize = 16;

pub fn loc_of(files: &[SourceFile], file: usize, span: Span) -> Loc {
    let f = &files[file];
    let (s, e) = (span.start(), span.end());
    let start = f.offset(s.line, s.column);
    let end = f.offset(e.line, e.column).max(start);
    Loc { file, start, end }
}

pub(crate) fn spanned_loc(
    files: &[SourceFile],
    file: usize,
    t: &impl syn::spanned::Spanned,
) -> Loc {
    loc_of(files, file, t.span())
}

impl Program {
    pub fn reporter(&self) -> Reporter<'_> {
        Reporter { files: &self.files }
    }

    /// Parses every file and collects its items; the first error wins.
    pub fn parse(files: Vec<SourceFile>) -> Result<Program, GenError> {
        let mut prog = Program {
            files,
            fns: BTreeMap::new(),
            params: BTreeMap::new(),
            modules: BTreeMap::new(),
            module_docs: BTreeMap::new(),
            systems: Vec::new(),
        };
        for index in 0..prog.files.len() {
            let text = prog.files[index].text.clone();
            prog.check_limits(index)?;
            let ast = syn::parse_file(&text).map_err(|e| {
                let loc = loc_of(&prog.files, index, e.span());
                prog.reporter()
                    .error(loc, format!("syntax error: {e}"), e.to_string(), None)
            })?;
            for item in &ast.items {
                prog.item(index, "", item)?;
            }
        }
        Ok(prog)
    }

    /// Refuses files too large or too deeply nested to parse in bounded time and stack.
    fn check_limits(&self, file: usize) -> Result<(), GenError> {
        let text = &self.files[file].text;
        if text.len() > MAX_FILE_BYTES {
            return Err(GenError::Limit(format!(
                "{}: the file has {} bytes; derivation files are limited to {MAX_FILE_BYTES}",
                self.files[file].path,
                text.len()
            )));
        }
        let mut depth = 0usize;
        for (i, c) in text.char_indices() {
            match c {
                '(' | '[' | '{' => depth += 1,
                ')' | ']' | '}' => depth = depth.saturating_sub(1),
                _ => continue,
            }
            if depth > MAX_NESTING {
                let loc = Loc {
                    file,
                    start: i,
                    end: i + 1,
                };
                return Err(self.reporter().error(
                    loc,
                    format!("brackets nest more than {MAX_NESTING} deep"),
                    "too deep",
                    Some("split the expression with `let` bindings".into()),
                ));
            }
        }
        Ok(())
    }

    fn err(&self, loc: Loc, msg: impl Into<String>, label: &str) -> GenError {
        self.reporter().error(loc, msg, label, None)
    }

    fn item(&mut self, file: usize, module: &str, item: &syn::Item) -> Result<(), GenError> {
        let loc = spanned_loc(&self.files, file, item);
        match item {
            syn::Item::Fn(f) => {
                if let Some(attr) = f.attrs.iter().find(|a| a.path().is_ident("system")) {
                    if !module.is_empty() {
                        return Err(self.err(loc, "systems are declared at the top level of a file", "inside a module"));
                    }
                    return self.system(file, f, attr);
                }
                self.function(file, module, f)
            }
            syn::Item::Const(c) => self.param(file, module, c),
            syn::Item::Mod(m) => {
                if !module.is_empty() {
                    return Err(self.err(loc, "modules nest one level deep", "nested module"));
                }
                let name = m.ident.to_string();
                let mloc = spanned_loc(&self.files, file, &m.ident);
                if let Some(prev) = self.modules.get(&name) {
                    let (l, _) = self.files[prev.file].line_col(prev.start);
                    return Err(self.reporter().error(
                        mloc,
                        format!("module `{name}` is defined twice"),
                        "second definition",
                        Some(format!("first defined in {}:{l}", self.files[prev.file].path)),
                    ));
                }
                self.modules.insert(name.clone(), mloc);
                self.module_docs.insert(name.clone(), doc_of(&m.attrs));
                let Some((_, items)) = &m.content else {
                    return Err(self.err(loc, "write the module's items inline: `mod name { … }`", "no body"));
                };
                for it in items {
                    self.item(file, &name, it)?;
                }
                Ok(())
            }
            syn::Item::Use(_) => Ok(()),
            _ => Err(self.err(
                loc,
                "unsupported item: derivation files hold `fn`, `const NAME: f64 = param();`, `mod` and `#[system] fn`",
                "not part of the derivation language",
            )),
        }
    }

    fn check_duplicate<T>(
        &self,
        map: &BTreeMap<(String, String), T>,
        key: &(String, String),
        loc: Loc,
        what: &str,
        prev_loc: impl Fn(&T) -> Loc,
    ) -> Result<(), GenError> {
        if let Some(prev) = map.get(key) {
            let p = prev_loc(prev);
            let (l, _) = self.files[p.file].line_col(p.start);
            return Err(self.reporter().error(
                loc,
                format!("{what} `{}` is defined twice", key.1),
                "second definition",
                Some(format!("first defined in {}:{l}", self.files[p.file].path)),
            ));
        }
        Ok(())
    }

    fn function(&mut self, file: usize, module: &str, f: &syn::ItemFn) -> Result<(), GenError> {
        let name = f.sig.ident.to_string();
        let loc = spanned_loc(&self.files, file, &f.sig.ident);
        let key = (module.to_string(), name.clone());
        self.check_duplicate(&self.fns, &key, loc, "function", |d| d.loc)?;
        let mut params = Vec::new();
        for input in &f.sig.inputs {
            let syn::FnArg::Typed(pt) = input else {
                return Err(self.err(
                    spanned_loc(&self.files, file, input),
                    "functions take plain arguments",
                    "`self` is not allowed",
                ));
            };
            let syn::Pat::Ident(pi) = &*pt.pat else {
                return Err(self.err(
                    spanned_loc(&self.files, file, &pt.pat),
                    "an argument is a plain name",
                    "pattern",
                ));
            };
            let shape = self.shape(file, &pt.ty)?;
            params.push((
                pi.ident.to_string(),
                shape,
                spanned_loc(&self.files, file, &pi.ident),
            ));
        }
        let ret = match &f.sig.output {
            syn::ReturnType::Default => {
                return Err(self.err(
                    loc,
                    format!("function `{name}` needs a return type (`-> f64`, `-> Vec3`, …)"),
                    "no return type",
                ))
            }
            syn::ReturnType::Type(_, ty) => self.shape(file, ty)?,
        };
        self.fns.insert(
            key,
            FnDef {
                name,
                module: module.to_string(),
                params,
                ret,
                body: (*f.block).clone(),
                loc,
            },
        );
        Ok(())
    }

    /// Resolves a type annotation.
    pub fn shape(&self, file: usize, ty: &syn::Type) -> Result<Shape, GenError> {
        let loc = spanned_loc(&self.files, file, ty);
        if let syn::Type::Path(tp) = ty {
            if let Some(id) = tp.path.get_ident() {
                if let Some(s) = Shape::from_name(&id.to_string()) {
                    return Ok(s);
                }
            }
        }
        Err(self.reporter().error(
            loc,
            "unknown type",
            "not a type of the language",
            Some("the types are f64, Vec2, Vec3 and Mat3".into()),
        ))
    }

    fn param(&mut self, file: usize, module: &str, c: &syn::ItemConst) -> Result<(), GenError> {
        let name = c.ident.to_string();
        let loc = spanned_loc(&self.files, file, &c.ident);
        let is_param_call = matches!(&*c.expr, syn::Expr::Call(call)
            if matches!(&*call.func, syn::Expr::Path(p) if p.path.is_ident("param")) && call.args.is_empty());
        if !is_param_call {
            return Err(self.err(
                spanned_loc(&self.files, file, &c.expr),
                "a `const` declares a runtime parameter: write `const name: f64 = param();`",
                "expected `param()`",
            ));
        }
        if self.shape(file, &c.ty)? != Shape::Scalar {
            return Err(self.err(
                spanned_loc(&self.files, file, &c.ty),
                "parameters are scalars",
                "expected f64",
            ));
        }
        super::check_snake_case(&self.reporter(), &name, loc)?;
        let key = (module.to_string(), name.clone());
        self.check_duplicate(&self.params, &key, loc, "parameter", |d| d.loc)?;
        self.params.insert(
            key,
            ParamDecl {
                name,
                module: module.to_string(),
                loc,
            },
        );
        Ok(())
    }

    fn system(
        &mut self,
        file: usize,
        f: &syn::ItemFn,
        attr: &syn::Attribute,
    ) -> Result<(), GenError> {
        let name = f.sig.ident.to_string();
        let loc = spanned_loc(&self.files, file, &f.sig.ident);
        super::check_snake_case(&self.reporter(), &name, loc)?;
        if let Some(prev) = self.systems.iter().find(|s| s.name == name) {
            let (l, _) = self.files[prev.loc.file].line_col(prev.loc.start);
            return Err(self.reporter().error(
                loc,
                format!("system `{name}` is defined twice"),
                "second definition",
                Some(format!(
                    "first defined in {}:{l}",
                    self.files[prev.loc.file].path
                )),
            ));
        }
        if !f.sig.inputs.is_empty() {
            return Err(self.err(loc, "a system takes no arguments: declare `param()`, `state()` and `reference(n)` in its body", "arguments"));
        }
        let mut aliases: Vec<(String, Vec<(String, Loc)>)> = Vec::new();
        let mut sizes: Vec<(usize, Loc)> = Vec::new();
        if !matches!(attr.meta, syn::Meta::Path(_)) {
            let files = &self.files;
            let mut bad: Option<Loc> = None;
            let parsed = attr.parse_nested_meta(|meta| {
                let alias = meta.path.get_ident().map(|i| i.to_string());
                let Some(alias) = alias else {
                    bad = Some(spanned_loc(files, file, &meta.path));
                    return Ok(());
                };
                if alias == FAMILY_KEY {
                    let content;
                    syn::parenthesized!(content in meta.input);
                    let list = syn::punctuated::Punctuated::<syn::LitInt, syn::Token![,]>::parse_terminated(&content)?;
                    for lit in list {
                        let n: usize = lit.base10_parse()?;
                        sizes.push((n, loc_of(files, file, lit.span())));
                    }
                    return Ok(());
                }
                let mut modules = Vec::new();
                meta.parse_nested_meta(|inner| {
                    match inner.path.get_ident() {
                        Some(m) => modules.push((m.to_string(), spanned_loc(files, file, m))),
                        None => bad = Some(spanned_loc(files, file, &inner.path)),
                    }
                    Ok(())
                })?;
                aliases.push((alias, modules));
                Ok(())
            });
            if let Err(e) = parsed {
                return Err(self.err(
                    loc_of(&self.files, file, e.span()),
                    format!("malformed #[system(…)]: {e}"),
                    "expected `#[system(alias(module, …), …)]`",
                ));
            }
            if let Some(b) = bad {
                return Err(self.err(b, "malformed #[system(…)]", "expected a plain name"));
            }
        }
        let doc = doc_of(&f.attrs);
        let feature = self.feature_attr(file, &f.attrs)?;
        let (f32, f32_groups, f32_members) = self.f32_attr(file, &f.attrs)?;
        let specializations = super::specialize::parse_all(&self.files, file, &f.attrs)
            .map_err(|e| super::specialize::error(&self.files, e))?;
        let commands_only = self.flight_attr(file, &f.attrs)?;
        let def = SystemDef {
            name,
            aliases,
            body: (*f.block).clone(),
            loc,
            doc,
            feature,
            f32,
            f32_groups,
            f32_members,
            family: None,
            specializations,
            commands_only,
        };
        if sizes.is_empty() {
            if let Some(&(_, mloc)) = def.f32_members.first() {
                return Err(self.err(
                    mloc,
                    "`n(…)` of #[f32] names members of a family",
                    "this system is not one: #[system(n(2, 3, …), …)]",
                ));
            }
            self.systems.push(def);
            return Ok(());
        }
        if let Some(&(m, mloc)) = def
            .f32_members
            .iter()
            .find(|(m, _)| !sizes.iter().any(|(n, _)| n == m))
        {
            return Err(self.err(
                mloc,
                format!("the family has no member N = {m}"),
                "not in the system's n(…)",
            ));
        }
        for (k, &(n, nloc)) in sizes.iter().enumerate() {
            if !(1..=MAX_FAMILY).contains(&n) {
                return Err(self.err(
                    nloc,
                    format!("a family has 1 to {MAX_FAMILY} members"),
                    "family size out of range",
                ));
            }
            if sizes[..k].iter().any(|&(m, _)| m == n) {
                return Err(self.err(nloc, format!("N = {n} is named twice"), "second time"));
            }
            let name = format!("{}_n{n}", def.name);
            if self.systems.iter().any(|s| s.name == name) {
                return Err(self.err(
                    nloc,
                    format!("system `{name}` is defined twice"),
                    "this instance's name is taken",
                ));
            }
            let mut member = SystemDef {
                name,
                doc: format!("{} (N = {n})", def.doc),
                family: Some(n),
                ..def.clone()
            };
            if !def.f32_members.is_empty() && !def.f32_members.iter().any(|&(m, _)| m == n) {
                // Single precision only where a flight computer flies it: the twins of
                // every member would be a fifth of the family's code.
                member.f32 = F32::None;
                member.f32_groups.clear();
            }
            self.systems.push(member);
        }
        Ok(())
    }

    /// `#[f32]`, `#[f32(commands)]` or `#[f32(group, …)]` of a system ([`F32`], and the
    /// groups named, with where: empty for every group), each optionally with `n(3, …)`, the
    /// members of a family that have them (empty: every member).
    fn f32_attr(&self, file: usize, attrs: &[syn::Attribute]) -> Result<F32Attr, GenError> {
        let Some(attr) = attrs.iter().find(|a| a.path().is_ident("f32")) else {
            return Ok((F32::None, Vec::new(), Vec::new()));
        };
        if matches!(attr.meta, syn::Meta::Path(_)) {
            return Ok((F32::All, Vec::new(), Vec::new()));
        }
        let mut scope: Option<F32> = None;
        let mut groups: Vec<(String, Loc)> = Vec::new();
        let mut members: Vec<(usize, Loc)> = Vec::new();
        let files = &self.files;
        let parsed = attr.parse_nested_meta(|meta| {
            let word = meta.path.get_ident().map(|i| i.to_string());
            match word.as_deref() {
                Some(FAMILY_KEY) if members.is_empty() => {
                    let content;
                    syn::parenthesized!(content in meta.input);
                    let list = syn::punctuated::Punctuated::<syn::LitInt, syn::Token![,]>::parse_terminated(&content)?;
                    for lit in list {
                        members.push((lit.base10_parse()?, loc_of(files, file, lit.span())));
                    }
                    Ok(())
                }
                Some("commands") if scope.is_none() && groups.is_empty() => {
                    scope = Some(F32::Commands);
                    Ok(())
                }
                Some(g) if scope.is_none() || !groups.is_empty() => {
                    groups.push((g.to_string(), spanned_loc(files, file, &meta.path)));
                    Ok(())
                }
                _ => Err(meta.error("expected `commands` or the names of command groups")),
            }
        });
        const EXPECTED: &str = "expected `#[f32]` (every function), `#[f32(commands)]` (the command groups) or `#[f32(rates, …)]` (those groups), each with `n(3, …)` for some members of a family";
        match (parsed, scope, groups.is_empty()) {
            (Ok(()), Some(s), _) => Ok((s, Vec::new(), members)),
            (Ok(()), None, false) => Ok((F32::Commands, groups, members)),
            (Ok(()), None, true) if !members.is_empty() => Ok((F32::All, Vec::new(), members)),
            (Err(e), _, _) => Err(self.err(
                loc_of(&self.files, file, e.span()),
                format!("malformed #[f32(…)]: {e}"),
                EXPECTED,
            )),
            (Ok(()), None, true) => Err(self.err(
                spanned_loc(&self.files, file, attr),
                "empty #[f32()]",
                EXPECTED,
            )),
        }
    }

    /// `#[flight(commands)]` of a system: where it is written, if it is.
    fn flight_attr(&self, file: usize, attrs: &[syn::Attribute]) -> Result<Option<Loc>, GenError> {
        let Some(attr) = attrs.iter().find(|a| a.path().is_ident("flight")) else {
            return Ok(None);
        };
        let loc = spanned_loc(&self.files, file, attr);
        match attr.parse_args::<syn::Ident>() {
            Ok(w) if w == "commands" => Ok(Some(loc)),
            _ => Err(self.err(
                loc,
                "malformed #[flight(…)]",
                "expected `#[flight(commands)]` (the command groups alone are flight code)",
            )),
        }
    }

    /// `#[test_system]` (the feature `test-systems`) or `#[feature(name)]` of a system.
    fn feature_attr(
        &self,
        file: usize,
        attrs: &[syn::Attribute],
    ) -> Result<Option<String>, GenError> {
        let test = attrs.iter().any(|a| a.path().is_ident("test_system"));
        let Some(attr) = attrs.iter().find(|a| a.path().is_ident("feature")) else {
            return Ok(test.then(|| "test-systems".to_string()));
        };
        let loc = spanned_loc(&self.files, file, attr);
        let name = attr
            .parse_args::<syn::Ident>()
            .map_err(|e| {
                self.err(
                    loc,
                    format!("malformed #[feature(…)]: {e}"),
                    "expected `#[feature(name)]`",
                )
            })?
            .to_string();
        if test {
            return Err(self.err(
                loc,
                "a system is behind one feature",
                "and #[test_system] too",
            ));
        }
        Ok(Some(name.replace('_', "-")))
    }
}

/// What `#[f32(…)]` says: which functions, of which command groups, of which members.
type F32Attr = (F32, Vec<(String, Loc)>, Vec<(usize, Loc)>);

/// The `///` lines of an item, joined into one line.
fn doc_of(attrs: &[syn::Attribute]) -> String {
    attrs
        .iter()
        .filter(|a| a.path().is_ident("doc"))
        .filter_map(|a| match &a.meta {
            syn::Meta::NameValue(nv) => match &nv.value {
                syn::Expr::Lit(syn::ExprLit {
                    lit: syn::Lit::Str(s),
                    ..
                }) => Some(s.value().trim().to_string()),
                _ => None,
            },
            _ => None,
        })
        .collect::<Vec<_>>()
        .join(" ")
}
