//! The verification part of a system with `#[verification]` outputs (the V̇ identities): a file
//! of its own, `<system>_verification.rs`, that the system's file declares as `verification`
//! behind the generated crate's `verification` feature. It holds `Outputs` with every output,
//! an `eval` per instance that computes them all, the registry's `eval` over the instances, and
//! `From<&verification::Outputs>` for the system's `Outputs` (which `eval` returns without the
//! verification outputs). Flight code, the C ABI's commands and the Cortex-M build never
//! compile it; tests, the simulator and `slung eval` do.

use super::body::{Bodies, Float};
use super::{c_named, c_struct, doc_attr, ident, rust_type, signature};
use crate::lang::{Instance, Shape};
use proc_macro2::{Literal, TokenStream};
use quote::quote;

/// The file the system's verification part is written to.
pub fn file_name(system: &str) -> String {
    format!("{system}_verification.rs")
}

/// The declaration of the part in the system's file. A system behind a feature of its own
/// (`#[feature(team)]`) has its part behind `<feature>-verification` (which the generated
/// crate's Cargo.toml defines as the feature and `verification`): a build that flies the
/// family and verifies the single-vehicle chains (the simulator, `slung eval`, Python) then
/// compiles the family's commands without its identities, half of its code.
pub fn declaration(system: &str, feature: Option<&str>) -> TokenStream {
    let path = file_name(system);
    let gate = match feature {
        None => "verification".to_string(),
        Some(f) => format!("{f}-verification"),
    };
    let first = doc_attr(
        " Every output, the `#[verification]` ones (the V̇ identities) among them: what tests,",
    );
    let second = doc_attr(&format!(
        " the simulator and `slung eval` read; behind the `{gate}` feature."
    ));
    quote! {
        #first
        #second
        #[cfg(feature = #gate)]
        #[path = #path]
        pub mod verification;
    }
}

/// The part's types: `Outputs` with every output (the C ABI's `<System>Outputs`), its
/// `Fields`, and the conversion to the system's `Outputs`.
pub fn types(inst: &Instance) -> TokenStream {
    let f = quote!(F);
    let fields = inst.outputs.iter().map(|o| {
        let n = ident(&o.name);
        let t = rust_type(o.value.shape, &f);
        let doc = doc_attr(&format!(
            " `{}`{}",
            o.name,
            if o.verification {
                " (`#[verification]`)"
            } else {
                ""
            }
        ));
        quote!(#doc pub #n: #t)
    });
    let shapes: Vec<(String, Shape)> = inst
        .outputs
        .iter()
        .map(|o| (o.name.clone(), o.value.shape))
        .collect();
    let (name, c_name) = c_named(inst, "Outputs");
    let doc = " Everything the derivation outputs.";
    let outputs = c_struct(doc, (&name, &c_name), fields.collect(), &shapes);
    let flight = inst.outputs.iter().filter(|o| !o.verification).map(|o| {
        let n = ident(&o.name);
        quote!(#n: o.#n)
    });
    let any_params = (!inst.params.is_empty()).then(|| quote!(AnyParams,));
    let state = (!inst.states.is_empty()).then(|| quote!(State,));
    quote! {
        use super::{#any_params #state Instance};
        #outputs
        impl<F: Copy> From<&#c_name<F>> for super::Outputs<F> {
            /// The outputs that `eval` computes.
            fn from(o: &#c_name<F>) -> Self {
                super::Outputs { #(#flight),* }
            }
        }
    }
}

/// One instance's module in the part, with the markers of its bodies and the bodies' texts.
pub fn instance_module(inst: &Instance, bodies: Bodies) -> (TokenStream, Vec<String>, usize) {
    let module = ident(&inst.variant);
    let mut texts = Vec::new();
    let mut marker = |text: String| {
        let i = Literal::usize_unsuffixed(texts.len());
        texts.push(text);
        quote!(__slung_body!(#i))
    };
    let b64 = bodies.f64;
    let ops = b64.counts.total();
    let s64 = signature(inst, Float::F64, b64.reads_params, quote!(Outputs<f64>));
    let t64 = marker(b64.text);
    let eval32 = bodies.f32.map(|b| {
        let s32 = signature(inst, Float::F32, b.reads_params, quote!(Outputs<f32>));
        let t32 = marker(b.text);
        quote! {
            /// Evaluates every output in `f32`, computing in `f32` throughout.
            #[cfg(feature = "f32")]
            pub fn eval_f32 #s32 { #t32 }
        }
    });
    let params = (!inst.params.is_empty()).then(|| quote!(pub use super::super::#module::Params;));
    let state = (!inst.states.is_empty()).then(|| {
        quote!(
            use super::State;
        )
    });
    let doc = format!(" `{}::{}`: every output.", inst.system, inst.variant);
    let n_ops = Literal::usize_unsuffixed(ops);
    let tokens = quote! {
        #[doc = #doc]
        pub mod #module {
            #params
            #state
            pub use super::Outputs;
            /// Arithmetic operations, square roots, trigonometric calls and branches per call.
            pub const OPERATIONS: usize = #n_ops;
            /// Evaluates every output in `f64`, the `#[verification]` ones among them.
            pub fn eval #s64 { #t64 }
            #eval32
        }
    };
    (tokens, texts, ops)
}
