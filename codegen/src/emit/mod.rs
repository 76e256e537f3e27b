//! Code emission: file skeletons from tera templates and quote, formatted by prettyplease, with
//! a marker where each function body goes; each body is built as a syn syntax tree directly
//! ([`syntax`]), printed by prettyplease on the emitting threads and put in at its marker.
//! Bodies are nearly all of the generated code, and parsing their token text was most of the
//! cost of regeneration. Emission reads the graph and never changes it, so the same instances
//! always give the same bytes.

pub mod bodies;
pub mod body;
pub mod counts;
mod names;
pub mod registry;
mod scope;
pub mod switches;
mod syntax;
pub mod verification;

use crate::error::GenError;
use crate::lang::{CommandGroup, Instance, Shape};
use crate::workers::Workers;
use body::{ident, Float};
use counts::{format_count, unshared_ops, OpCounts};
use proc_macro2::{Literal, TokenStream};
use quote::quote;

const SYSTEM_TEMPLATE: &str = include_str!("../../templates/system.rs.tera");
const LIB_TEMPLATE: &str = include_str!("../../templates/lib.rs.tera");
const VERIFICATION_TEMPLATE: &str = include_str!("../../templates/verification.rs.tera");

/// Lints that generated code trips by construction (folded constants, long flat bodies).
pub const GENERATED_ALLOWS: &str = "#![allow(clippy::approx_constant, clippy::excessive_precision, clippy::manual_range_contains, clippy::too_many_lines, clippy::let_and_return)]";

/// A derivation file as named in the headers.
#[derive(Clone, Debug)]
pub struct SourceInfo {
    pub path: String,
    pub hash: String,
}

/// What one instance costs, for headers and the `cargo regen` report.
#[derive(Clone, Debug)]
pub struct InstanceReport {
    pub function: String,
    /// The flight `eval`'s operations and unshared tree size (none for `#[flight(commands)]`).
    pub eval: Option<(OpCounts, f64)>,
    /// Each command group's function (`eval_command`, `eval_torque_command`), its operations
    /// and unshared tree size.
    pub commands: Vec<(String, OpCounts, f64)>,
    /// The verification part's `eval` (every output): its operations and unshared tree size.
    pub verification: Option<(OpCounts, f64)>,
    pub nodes_total: usize,
    pub nodes_live: usize,
    pub nodes_per_dt_level: Vec<(usize, usize)>,
    pub smoothness: Vec<String>,
}

mod rows {
    /// One row of the header table (tera wants plain serialisable data).
    pub struct Row {
        pub name: String,
        pub c: super::OpCounts,
        pub tree: String,
    }
}

pub(crate) fn rust_type(shape: Shape, ty: &TokenStream) -> TokenStream {
    match shape {
        Shape::Scalar => quote!(#ty),
        Shape::Array(elem, n) => {
            let e = rust_type(*elem, ty);
            let n = Literal::usize_unsuffixed(n);
            quote!([#e; #n])
        }
        s => {
            let n = Literal::usize_unsuffixed(s.len());
            quote!([#ty; #n])
        }
    }
}

fn doc_attr(text: &str) -> TokenStream {
    quote!(#[doc = #text])
}

/// The command groups of an instance's outputs: the default group first, then by name.
pub fn command_groups(inst: &Instance) -> Vec<CommandGroup> {
    let mut g: Vec<CommandGroup> = inst
        .outputs
        .iter()
        .flat_map(|o| o.commands.iter().cloned())
        .collect();
    g.sort();
    g.dedup();
    g
}

/// One command function of an instance: a group's outputs, as derived or under one of the
/// system's `#[specialize]`s (the index into `Instance::specializations`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CommandFn {
    pub group: CommandGroup,
    pub spec: Option<usize>,
}

impl CommandFn {
    /// `eval_command`, `eval_rates_command_unobserved`, …
    pub fn fn_name(&self, inst: &Instance) -> String {
        match self.spec {
            None => self.group.fn_name(),
            Some(k) => format!("{}_{}", self.group.fn_name(), inst.specializations[k].name),
        }
    }

    /// `COMMAND_OPERATIONS`, `RATES_COMMAND_UNOBSERVED_OPERATIONS`, …
    pub fn ops_const(&self, inst: &Instance) -> String {
        let base = self.group.ops_const();
        match self.spec {
            None => base,
            Some(k) => {
                let stem = base.strip_suffix("_OPERATIONS").unwrap_or(&base);
                let spec = inst.specializations[k].name.to_uppercase();
                format!("{stem}_{spec}_OPERATIONS")
            }
        }
    }

    /// The doc comment of the function in `float`: `lead` (what it evaluates) then the
    /// specialization's constants.
    pub fn doc(&self, inst: &Instance, lead: &str, float: &str) -> String {
        let group = self.group.attribute();
        let lead = lead.replace("{group}", &group);
        match self.spec {
            None => format!(" {lead} in `{float}`."),
            Some(k) => {
                let s = &inst.specializations[k];
                format!(
                    " {lead} in `{float}`, taking {} (`#[specialize({})]`): it reads none of them.",
                    s.describe(),
                    s.name
                )
            }
        }
    }

    /// The output's value in this function.
    pub fn value<'a>(&self, o: &'a crate::lang::Output) -> &'a crate::lang::Value {
        match self.spec {
            None => &o.value,
            Some(k) => &o.specialized[k],
        }
    }

    /// The components of the group's outputs in this function.
    pub fn roots(&self, inst: &Instance) -> Vec<crate::graph::Id> {
        inst.outputs
            .iter()
            .filter(|o| o.in_group(&self.group))
            .flat_map(|o| self.value(o).c.iter().copied())
            .collect()
    }
}

/// The command functions of an instance: each group (in the order of [`command_groups`]) as
/// derived, then under each specialization.
pub fn command_fns(inst: &Instance) -> Vec<CommandFn> {
    command_groups(inst)
        .into_iter()
        .flat_map(|group| {
            let n = inst.specializations.len();
            let name = group.name.clone();
            let twins =
                (0..n).filter(move |&k| inst.specializations[k].applies_to(name.as_deref()));
            std::iter::once(None)
                .chain(twins.map(Some))
                .map(move |spec| CommandFn {
                    group: group.clone(),
                    spec,
                })
        })
        .collect()
}

/// A type's Rust name and the name it is declared under: the same with the system's name in
/// front (`quad2d::State` is `quad2d::Quad2dState`), unique across systems, so that cbindgen,
/// which knows no modules, can put every system's types in one C header. `#[repr(C)]` on them
/// makes them the C ABI's own types.
pub fn c_named(inst: &Instance, name: &str) -> (proc_macro2::Ident, proc_macro2::Ident) {
    (
        ident(name),
        ident(&format!("{}{name}", registry::camel(&inst.system))),
    )
}

/// A generated struct over the float `F`: `#[repr(C)]`, declared under its C name with the
/// Rust name as an alias ([`c_named`]), with its doc comment, fields and `Fields` impl.
pub fn c_struct(
    doc: &str,
    (name, c_name): (&proc_macro2::Ident, &proc_macro2::Ident),
    fields: Vec<TokenStream>,
    shapes: &[(String, Shape)],
) -> TokenStream {
    let doc = doc_attr(doc);
    let fields_of = fields_impl(c_name, shapes);
    quote! {
        #doc
        #[derive(Clone, Copy, Debug, Default, PartialEq)]
        #[repr(C)]
        pub struct #c_name<F> { #(#fields),* }
        #[doc = " The C ABI's name is the system's (cbindgen has one namespace)."]
        pub type #name<F> = #c_name<F>;
        #fields_of
    }
}

/// `impl Fields<F>` of a generated struct: each field's numbers with its name and index.
pub fn fields_impl(c_name: &proc_macro2::Ident, fields: &[(String, Shape)]) -> TokenStream {
    let calls = fields.iter().map(|(name, shape)| {
        let n = ident(name);
        match shape {
            Shape::Scalar => quote!(f(#name, None, self.#n);),
            // An array of vectors: the components numbered through (member · width + k).
            Shape::Array(elem, _) if **elem != Shape::Scalar => quote! {
                for (i, x) in self.#n.iter().flatten().enumerate() {
                    f(#name, Some(i), *x);
                }
            },
            _ => quote! {
                for (i, x) in self.#n.iter().enumerate() {
                    f(#name, Some(i), *x);
                }
            },
        }
    });
    quote! {
        impl<F: Copy> crate::registry::Fields<F> for #c_name<F> {
            #[allow(unused_mut, unused_variables)]
            fn visit(&self, mut f: impl FnMut(&'static str, Option<usize>, F)) {
                #(#calls)*
            }
        }
    }
}

/// The state, reference-order and output declarations of an instance.
fn layout_types(inst: &Instance) -> TokenStream {
    let f = quote!(F);
    let states = inst.states.iter().map(|s| {
        let n = ident(&s.name);
        let t = rust_type(s.shape, &f);
        quote!(pub #n: #t)
    });
    let field = |o: &crate::lang::Output| {
        let n = ident(&o.name);
        let t = rust_type(o.value.shape, &f);
        let text = format!(
            " `{}`{}",
            o.name,
            if o.continuous.is_some() {
                " (required to be continuous)"
            } else {
                ""
            }
        );
        let doc = doc_attr(&text);
        quote!(#doc pub #n: #t)
    };
    // `eval`'s outputs: all but the verification part's.
    let flight: Vec<&crate::lang::Output> =
        inst.outputs.iter().filter(|o| !o.verification).collect();
    let outputs = flight.iter().copied().map(field);
    let shapes = |outputs: Vec<&crate::lang::Output>| -> Vec<(String, Shape)> {
        outputs
            .into_iter()
            .map(|o| (o.name.clone(), o.value.shape))
            .collect()
    };
    let command_structs = command_groups(inst).into_iter().map(|g| {
        let in_group: Vec<_> = inst.outputs.iter().filter(|o| o.in_group(&g)).collect();
        let (name, c_name) = c_named(inst, &g.struct_name());
        let doc = format!(
            " The `{}` outputs alone: what `{}` computes.",
            g.attribute(),
            g.fn_name()
        );
        let fields = in_group.iter().copied().map(field).collect();
        c_struct(&doc, (&name, &c_name), fields, &shapes(in_group))
    });
    let order_consts = inst.refs.iter().map(|r| {
        let n = ident(&format!("{}_ORDER", r.name.to_uppercase()));
        let o = Literal::usize_unsuffixed(r.order);
        let doc = doc_attr(&format!(
            " Highest derivative of `{}` that the outputs need (the jet has this many + 1 entries).",
            r.name
        ));
        quote!(#doc pub const #n: usize = #o;)
    });
    let state_struct = (!inst.states.is_empty()).then(|| {
        let (name, c_name) = c_named(inst, "State");
        let state_shapes: Vec<(String, Shape)> = inst
            .states
            .iter()
            .map(|s| (s.name.clone(), s.shape))
            .collect();
        let doc = " The state (matrices row-major).";
        c_struct(doc, (&name, &c_name), states.collect(), &state_shapes)
    });
    // With a verification part, whose `Outputs` is the C ABI's `<System>Outputs` (every
    // output, as before the part existed), these are `<System>FlightOutputs`.
    let (outputs_name, outputs_c_name) = match inst.has_verification() {
        true => (ident("Outputs"), c_named(inst, "FlightOutputs").1),
        false => c_named(inst, "Outputs"),
    };
    let outputs_doc = match inst.has_verification() {
        true => " Every output but the `#[verification]` ones (in `verification::Outputs`): what `eval` computes.",
        false => " Everything the derivation outputs.",
    };
    let names = (&outputs_name, &outputs_c_name);
    let outputs_struct = c_struct(outputs_doc, names, outputs.collect(), &shapes(flight));
    quote! {
        #state_struct
        #outputs_struct
        #(#command_structs)*
        #(#order_consts)*
    }
}

/// What the state, reference and output types of an instance look like.
fn layout_key(inst: &Instance) -> Vec<(String, Shape, usize)> {
    let s = inst
        .states
        .iter()
        .map(|s| (format!("s:{}", s.name), s.shape, 0));
    let r = inst
        .refs
        .iter()
        .map(|r| (format!("r:{}", r.name), r.shape, r.order));
    let o = inst.outputs.iter().map(|o| {
        let groups: Vec<String> = o.commands.iter().map(|g| g.attribute()).collect();
        (
            format!("o:{}:{}", o.name, groups.join(",")),
            o.value.shape,
            0,
        )
    });
    s.chain(r).chain(o).collect()
}

/// The state and output types shared by all instances of a system, if their layouts agree.
pub fn shared_layout(instances: &[&Instance]) -> Option<TokenStream> {
    let first = instances.first()?;
    let key = layout_key(first);
    instances
        .iter()
        .all(|i| layout_key(i) == key)
        .then(|| layout_types(first))
}

/// One instance's module: its items, with a [`BODY_MARKER`] call where each function body goes,
/// and the bodies as formatted text, in the order of their markers.
pub struct Module {
    pub tokens: TokenStream,
    pub bodies: Vec<String>,
    pub report: InstanceReport,
    /// The instance's module in the system's verification part, with its bodies.
    pub verification: Option<(TokenStream, Vec<String>)>,
}

/// The macro standing for a body in a module's items until the items are formatted: prettyplease
/// prints `__slung_body!(i)` on a line of its own, which the `i`th body's text then replaces.
const BODY_MARKER: &str = "__slung_body!";

/// The arguments and return type of one of an instance's functions in `fl`: its `Params`
/// (`_params` when the body reads none), `State` and reference jets, returning `ret`.
fn signature(inst: &Instance, fl: Float, reads_params: bool, ret: TokenStream) -> TokenStream {
    let ty = fl.ty();
    let mut args = Vec::new();
    if !inst.params.is_empty() {
        let n = if reads_params {
            quote!(params)
        } else {
            quote!(_params)
        };
        args.push(quote!(#n: &Params<#ty>));
    }
    if !inst.states.is_empty() {
        args.push(quote!(state: &State<#ty>));
    }
    for r in &inst.refs {
        let n = ident(&r.name);
        let len = Literal::usize_unsuffixed(r.order + 1);
        let elem = rust_type(r.shape, &ty);
        args.push(quote!(#n: &[#elem; #len]));
    }
    quote!((#(#args),*) -> #ret)
}

/// The module of one instance: its types and its `eval` / `eval_f32` functions, and
/// `eval_switches` over the switching functions `switches` (see [`switches::surfaces`]), with
/// the function bodies `bodies` ([`bodies::emit_all`]). With `shared`, the state and output
/// types come from the system's module.
pub fn instance_module(
    inst: &Instance,
    shared: bool,
    switches: &[crate::graph::Id],
    bodies: bodies::InstanceBodies,
) -> Module {
    let bodies::InstanceBodies {
        eval,
        verification: full,
        commands,
        switches: sw,
    } = bodies;
    // The bodies' texts, each stood for by a marker in the module's tokens.
    let texts: std::cell::RefCell<Vec<String>> = Default::default();
    let marker = |text: String| {
        let mut texts = texts.borrow_mut();
        let i = Literal::usize_unsuffixed(texts.len());
        texts.push(text);
        quote!(__slung_body!(#i))
    };
    let module = ident(&inst.variant);
    let params = inst.params.iter().map(|p| {
        let n = ident(&p.name);
        let t = rust_type(p.shape, &quote!(F));
        quote!(pub #n: #t)
    });
    let groups = command_groups(inst);
    let layout = if shared {
        let consts = inst
            .refs
            .iter()
            .map(|r| ident(&format!("{}_ORDER", r.name.to_uppercase())));
        let state = (!inst.states.is_empty()).then(|| quote!(State,));
        let commands = groups.iter().map(|g| ident(&g.struct_name()));
        quote!(pub use super::{#state Outputs, #(#commands,)* #(#consts),*};)
    } else {
        layout_types(inst)
    };
    let signature =
        |fl: Float, reads_params: bool, ret: TokenStream| signature(inst, fl, reads_params, ret);
    let params_struct = (!inst.params.is_empty()).then(|| {
        quote! {
            /// Runtime parameters.
            #[derive(Clone, Copy, Debug, Default, PartialEq)]
            pub struct Params<F> { #(#params),* }
        }
    });
    // An `f32` twin, behind the generated crate's `f32` feature.
    let twin32 = |b: Option<body::Body>, ret: TokenStream, name: &str, doc: &str| {
        b.map(|b| {
            let sig = signature(Float::F32, b.reads_params, ret);
            let (id, doc, text) = (ident(name), doc_attr(doc), marker(b.text));
            quote! {
                #doc
                #[cfg(feature = "f32")]
                pub fn #id #sig { #text }
            }
        })
    };
    let eval_counts = eval.as_ref().map(|b| b.f64.counts);
    let eval_fns = eval.map(|eval| {
        let b64 = eval.f64;
        let eval_doc = doc_attr(match inst.has_verification() {
            true => " Evaluates every output but the `#[verification]` ones in `f64`.",
            false => " Evaluates every output in `f64`.",
        });
        let s64 = signature(Float::F64, b64.reads_params, quote!(Outputs<f64>));
        let ops = Literal::usize_unsuffixed(b64.counts.total());
        let t64 = marker(b64.text);
        let eval32 = twin32(
            eval.f32,
            quote!(Outputs<f32>),
            "eval_f32",
            match inst.has_verification() {
                true => " Evaluates every output but the `#[verification]` ones in `f32`, computing in `f32` throughout.",
                false => " Evaluates every output in `f32`, computing in `f32` throughout.",
            },
        );
        quote! {
            /// Arithmetic operations, square roots, trigonometric calls and branches per call.
            pub const OPERATIONS: usize = #ops;
            #eval_doc
            pub fn eval #s64 { #t64 }
            #eval32
        }
    });
    let mut command_reports = Vec::new();
    let command_fns: Vec<TokenStream> = command_fns(inst)
        .iter()
        .zip(commands)
        .map(|(f, c)| {
            let st = ident(&f.group.struct_name());
            let c64 = c.f64;
            let sig64 = signature(Float::F64, c64.reads_params, quote!(#st<f64>));
            let t64 = marker(c64.text);
            let ops = Literal::usize_unsuffixed(c64.counts.total());
            let f64_name = f.fn_name(inst);
            command_reports.push((
                f64_name.clone(),
                c64.counts,
                unshared_ops(&inst.graph, &f.roots(inst)),
            ));
            let d_ops = doc_attr(&format!(" Operations per call of `{f64_name}`."));
            let d64 = match f.spec {
                None => format!(
                    " Evaluates only the `{}` outputs in `f64` (the same values as `{}`).",
                    f.group.attribute(),
                    match inst.has_flight_eval() {
                        true => "eval",
                        false => "verification::eval",
                    }
                ),
                Some(_) => f.doc(inst, "Evaluates only the `{group}` outputs", "f64"),
            };
            let d64 = doc_attr(&d64);
            let c32 = twin32(
                c.f32,
                quote!(#st<f32>),
                &format!("{f64_name}_f32"),
                &f.doc(inst, "Evaluates only the `{group}` outputs", "f32"),
            );
            let (c_ops, f64_id) = (ident(&f.ops_const(inst)), ident(&f64_name));
            quote! {
                #d_ops
                pub const #c_ops: usize = #ops;
                #d64
                pub fn #f64_id #sig64 { #t64 }
                #c32
            }
        })
        .collect();
    let n_sw = Literal::usize_unsuffixed(switches.len());
    let sig_sw = signature(Float::F64, sw.reads_params, quote!([f64; #n_sw]));
    let t_sw = marker(sw.text);
    let name = format!("{}::{}", inst.system, inst.variant);
    let bind_doc = if inst.bindings.is_empty() {
        format!(" `{}`.", inst.system)
    } else {
        let b: Vec<String> = inst
            .bindings
            .iter()
            .map(|(a, m)| format!("{a} = `{m}`"))
            .collect();
        format!(" `{}` with {}.", inst.system, b.join(", "))
    };
    let tokens = quote! {
        #[doc = #bind_doc]
        pub mod #module {
            #params_struct
            #layout
            #eval_fns
            #(#command_fns)*
            /// Number of switching functions: the comparisons the outputs branch on.
            pub const SWITCHES: usize = #n_sw;
            /// The switching functions x − c of every comparison x ⋚ c that the outputs branch
            /// on: where one changes sign, the outputs are only piecewise smooth.
            #[allow(unused_variables)] // an instance without branches reads nothing
            pub fn eval_switches #sig_sw { #t_sw }
        }
    };
    let roots_of = |outputs: &mut dyn Iterator<Item = &crate::lang::Output>| -> Vec<_> {
        outputs.flat_map(|o| o.value.c.iter().copied()).collect()
    };
    let flight_roots = roots_of(&mut inst.outputs.iter().filter(|o| !o.verification));
    let all_roots = roots_of(&mut inst.outputs.iter());
    let full_counts = full.as_ref().map(|b| b.f64.counts);
    let verification = full.map(|b| {
        let (tokens, texts, _) = verification::instance_module(inst, b);
        (tokens, texts)
    });
    let report = InstanceReport {
        function: name.clone(),
        eval: eval_counts.map(|c| (c, unshared_ops(&inst.graph, &flight_roots))),
        commands: command_reports,
        verification: full_counts.map(|c| (c, unshared_ops(&inst.graph, &all_roots))),
        nodes_total: inst.stats.nodes_total,
        nodes_live: inst.stats.nodes_live,
        nodes_per_dt_level: inst.stats.nodes_per_dt_level.clone(),
        smoothness: inst
            .outputs
            .iter()
            .map(|o| {
                format!(
                    "{name}::{}: {} ({})",
                    o.name,
                    o.continuity.describe(),
                    o.continuity.describe_orders()
                )
            })
            .collect(),
    };
    Module {
        tokens,
        bodies: texts.into_inner(),
        report,
        verification,
    }
}

fn render(template: &str, name: &str, ctx: &tera::Context) -> Result<String, GenError> {
    let mut t = tera::Tera::default();
    t.autoescape_on(vec![]);
    t.add_raw_template(name, template)
        .map_err(|e| GenError::Template(format!("template {name}: {e:?}")))?;
    t.render(name, ctx)
        .map_err(|e| GenError::Template(format!("template {name}: {e:?}")))
}

fn pretty(src: &str, name: &str) -> Result<String, GenError> {
    let file = syn::parse_file(src)
        .map_err(|e| GenError::Template(format!("generated {name} does not parse: {e}")))?;
    Ok(prettyplease::unparse(&file))
}

/// The file of one system, with all its instances; `about` is its doc comment and `#[f32]`.
pub fn system_file(
    system: &str,
    (doc, f32): (&str, crate::lang::F32),
    files: &[SourceInfo],
    shared: Option<&TokenStream>,
    registry: &TokenStream,
    modules: &[Module],
) -> Result<String, GenError> {
    // A row per function: `eval` (named by the instance) and, below it, each command group's.
    let rows: Vec<rows::Row> = modules
        .iter()
        .flat_map(|Module { report: r, .. }| {
            let eval = r.eval.map(|(c, tree)| rows::Row {
                name: r.function.clone(),
                c,
                tree: format_count(tree),
            });
            let commands = r.commands.iter().map(|(f, c, tree)| rows::Row {
                name: format!("{}::{f}", r.function),
                c: *c,
                tree: format_count(*tree),
            });
            let full = r.verification.map(|(c, tree)| rows::Row {
                name: r.function.replacen("::", "::verification::", 1) + "::eval",
                c,
                tree: format_count(tree),
            });
            eval.into_iter().chain(full).chain(commands)
        })
        .collect();
    let mut ctx = tera::Context::new();
    ctx.insert("system", system);
    ctx.insert("doc", doc);
    let twins = match f32 {
        crate::lang::F32::None => "",
        crate::lang::F32::Commands => {
            "the `…_f32` twins of the commands, behind the `f32` feature, are the same code in `f32`; "
        }
        crate::lang::F32::All => {
            "`eval_f32` and the `…_f32` twins of the commands, behind the `f32` feature, are the same code in `f32`; "
        }
    };
    ctx.insert("twins", twins);
    ctx.insert("files", &source_list(files));
    let rows: Vec<std::collections::BTreeMap<&str, String>> = rows
        .iter()
        .map(|r| {
            [
                ("name", r.name.clone()),
                ("add", r.c.add.to_string()),
                ("mul", r.c.mul.to_string()),
                ("div", r.c.div.to_string()),
                ("neg", r.c.neg.to_string()),
                ("sqrt", r.c.sqrt.to_string()),
                ("trig", r.c.trig.to_string()),
                ("branch", r.c.branch.to_string()),
                ("total", r.c.total().to_string()),
                ("tree", r.tree.clone()),
            ]
            .into_iter()
            .collect()
        })
        .collect();
    ctx.insert("rows", &rows);
    let smooth: Vec<String> = modules
        .iter()
        .flat_map(|m| m.report.smoothness.iter().cloned())
        .collect();
    ctx.insert("smoothness", &smooth);
    ctx.insert("body", "");
    let header = render(SYSTEM_TEMPLATE, "system.rs", &ctx)?;
    // As text: token streams cannot cross threads.
    let no_bodies: &[String] = &[];
    let parts: Vec<(String, &[String])> = shared
        .into_iter()
        .chain(std::iter::once(registry))
        .map(|t| (t.to_string(), no_bodies))
        .chain(
            modules
                .iter()
                .map(|m| (m.tokens.to_string(), m.bodies.as_slice())),
        )
        .collect();
    let body = pretty_parts(&parts, system)?;
    Ok(format!("{}\n{body}", header.trim_end()))
}

/// The derivation files of a header, as the templates list them.
fn source_list(files: &[SourceInfo]) -> Vec<std::collections::BTreeMap<&'static str, String>> {
    files
        .iter()
        .map(|f| {
            [("path", f.path.clone()), ("hash", f.hash.clone())]
                .into_iter()
                .collect()
        })
        .collect()
}

/// The verification part of a system ([`verification`]): its header, types, dispatch and the
/// instances' modules.
pub fn verification_file(
    system: &str,
    files: &[SourceInfo],
    types: &TokenStream,
    dispatch: Option<&TokenStream>,
    modules: &[Module],
) -> Result<String, GenError> {
    let mut ctx = tera::Context::new();
    ctx.insert("system", system);
    ctx.insert("files", &source_list(files));
    let header = render(VERIFICATION_TEMPLATE, "verification.rs", &ctx)?;
    let no_bodies: &[String] = &[];
    let parts: Vec<(String, &[String])> = std::iter::once(types)
        .chain(dispatch)
        .map(|t| (t.to_string(), no_bodies))
        .chain(modules.iter().filter_map(|m| {
            m.verification
                .as_ref()
                .map(|(t, b)| (t.to_string(), b.as_slice()))
        }))
        .collect();
    let body = pretty_parts(&parts, system)?;
    Ok(format!("{}\n{body}", header.trim_end()))
}

/// Stack of each formatting thread: syn parses and drops the items recursively (the bodies,
/// with their deep select nesting, are not parsed any more; the margin is kept).
const FORMAT_STACK_BYTES: usize = 256 << 20;

/// Formats token streams of whole items, each on a thread of its own, puts in the bodies their
/// markers stand for, and joins them in order. The modules are independent.
fn pretty_parts(parts: &[(String, &[String])], name: &str) -> Result<String, GenError> {
    let format = |(src, bodies): &(String, &[String])| -> Result<String, GenError> {
        let file = syn::parse_file(src)
            .map_err(|e| GenError::Template(format!("generated {name} does not parse: {e}")))?;
        splice_bodies(&prettyplease::unparse(&file), bodies)
            .ok_or_else(|| GenError::Internal(format!("a body marker of {name} was misplaced")))
    };
    let formatters = Workers {
        name: "slung-format",
        what: "formatting",
        stack_bytes: FORMAT_STACK_BYTES,
    };
    let texts = formatters.map(parts.len(), |i| format(&parts[i]))?;
    texts.into_iter().collect()
}

/// `skeleton` with each line `__slung_body!(i)` replaced by `bodies[i]`; `None` when a marker
/// is not where a body's statements go, or a body has no marker or several.
fn splice_bodies(skeleton: &str, bodies: &[String]) -> Option<String> {
    let extra: usize = bodies.iter().map(String::len).sum();
    let mut out = String::with_capacity(skeleton.len() + extra);
    let mut spliced = 0;
    for line in skeleton.split_inclusive('\n') {
        let code = line.trim_start();
        let Some(call) = code.strip_prefix(BODY_MARKER) else {
            out.push_str(line);
            continue;
        };
        let index = call.strip_prefix('(')?.trim_end().strip_suffix(')')?;
        let body = bodies.get(index.parse::<usize>().ok()?)?;
        if line.len() - code.len() != body::BODY_INDENT {
            return None;
        }
        out.push_str(body);
        spliced += 1;
    }
    (spliced == bodies.len()).then_some(out)
}

/// `registry.rs` of the generated crate: the alias enums ([`registry::alias_enums`]).
pub fn registry_file(tokens: &TokenStream) -> Result<String, GenError> {
    pretty(&tokens.to_string(), "registry.rs")
}

/// `lib.rs` of the generated crate: one module per system, each behind its feature if it has
/// one (`#[test_system]`: `test-systems`; `#[feature(name)]`).
pub fn lib_file(modules: &[(String, Option<String>)]) -> Result<String, GenError> {
    let mut ctx = tera::Context::new();
    let modules: Vec<std::collections::BTreeMap<&str, String>> = modules
        .iter()
        .map(|(name, feature)| {
            [
                ("name", name.clone()),
                ("feature", feature.clone().unwrap_or_default()),
            ]
            .into_iter()
            .collect()
        })
        .collect();
    ctx.insert("modules", &modules);
    ctx.insert("allows", GENERATED_ALLOWS);
    let src = render(LIB_TEMPLATE, "lib.rs", &ctx)?;
    pretty(&src, "lib.rs")
}
