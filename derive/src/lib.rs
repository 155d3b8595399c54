//! `#[derive(TopModel)]`: the equations of motion of the paper's top on the
//! surface written in the attribute, generated at compile time.
//!
//! ```ignore
//! use kanegen_runtime::TopModel;
//! #[derive(kanegen_derive::TopModel)]
//! #[top(surface = |x, y| 0.05 * (x * x + y * y))]
//! pub struct Paraboloid;
//! ```
//!
//! All logic is in `kanegen-codegen`; this crate parses the attribute, calls
//! it, and turns its errors into compile errors at the user's tokens. On
//! error it still emits the impl with the right signatures, so the user sees
//! one error and not a cascade.

use proc_macro::TokenStream;
use proc_macro2::TokenStream as TokenStream2;
use quote::{ToTokens, format_ident, quote};
use syn::{DeriveInput, Expr, parse_macro_input};

/// Derives `kanegen_runtime::System<8>` and `kanegen_runtime::TopSystem`
/// (hence `kanegen_runtime::TopModel`); see the crate documentation.
#[proc_macro_derive(TopModel, attributes(top))]
pub fn derive_top_model(input: TokenStream) -> TokenStream {
    let input = parse_macro_input!(input as DeriveInput);
    let name = &input.ident;
    match expand(&input) {
        Ok(ts) => ts.into(),
        Err(e) => {
            let err = e.to_compile_error();
            let fallback = top_system_impl(name, "");
            let system = fallback_system_impl(name);
            quote!(#err #fallback #system).into()
        }
    }
}

fn surface_attr(input: &DeriveInput) -> syn::Result<Expr> {
    let mut surface = None;
    for attr in input.attrs.iter().filter(|a| a.path().is_ident("top")) {
        attr.parse_nested_meta(|meta| {
            if meta.path.is_ident("surface") {
                if surface.is_some() {
                    return Err(meta.error("`surface` is given twice"));
                }
                surface = Some(meta.value()?.parse::<Expr>()?);
                Ok(())
            } else {
                Err(meta.error("unknown key: expected `surface = |x, y| ...`"))
            }
        })?;
    }
    surface.ok_or_else(|| {
        syn::Error::new_spanned(
            &input.ident,
            "missing #[top(surface = |x, y| ...)]: the surface h(x, y) the top rolls on",
        )
    })
}

fn expand(input: &DeriveInput) -> syn::Result<TokenStream2> {
    if !input.generics.params.is_empty() {
        return Err(syn::Error::new_spanned(
            &input.generics,
            "a TopModel cannot be generic",
        ));
    }
    let surface = surface_attr(input)?;
    // the top is an ordinary model: derive it, bind the surface, emit it
    // with the generic emitter (what `Config::compile` writes)
    let model_error = |m: &dyn std::fmt::Display| syn::Error::new_spanned(&surface, m.to_string());
    let mut top = kanegen_codegen::top::TopDerivation::derive().map_err(|e| model_error(&e))?;
    let h = kanegen_codegen::surface::parse_expr(&mut top.graph, &surface)?;
    let model = kanegen_codegen::top::model_bound(top, h).map_err(|e| model_error(&e))?;
    let items =
        kanegen_codegen::emit::model_items(&model, &kanegen_codegen::emit::EmitOptions::runtime())
            .map_err(|e| model_error(&e))?;
    let name = &input.ident;
    let module = format_ident!("__kanegen_{}", name.to_string().to_lowercase());
    let src = surface.to_token_stream().to_string();
    let imp = top_system_impl(name, &src);
    // the emitter writes text; the macro's tokens are its parse
    let parse = |text: &str| {
        text.parse::<TokenStream2>()
            .map_err(|e| model_error(&format!("the emitted code does not lex: {e}")))
    };
    let tokens = parse(&items.text)?;
    let system = parse(&kanegen_codegen::emit::system_impl(
        &model,
        &name.to_string(),
        &module.to_string(),
        items.jacobian,
    ))?;
    Ok(quote! {
        #[doc(hidden)]
        #[allow(clippy::all, clippy::pedantic, unused_parens, unused_variables, non_snake_case)]
        mod #module {
            #tokens
        }
        #imp
        #system
    })
}

/// `impl TopSystem`: the surface the type was derived for (the rest of the
/// top's interface, `TopModel`, comes with it from the runtime's blanket
/// impl over its `System<8>`).
fn top_system_impl(name: &syn::Ident, src: &str) -> TokenStream2 {
    let rt = quote!(::kanegen_runtime);
    quote! {
        impl #rt::TopSystem for #name {
            fn surface_source(&self) -> &str { #src }
        }
    }
}

/// The `System<8>` impl emitted when the surface has an error: the right
/// signatures, bodies that never run.
fn fallback_system_impl(name: &syn::Ident) -> TokenStream2 {
    let rt = quote!(::kanegen_runtime);
    quote! {
        #[allow(unused_variables)]
        impl #rt::System<8> for #name {
            fn info(&self) -> #rt::SystemInfo { ::core::unimplemented!() }
            fn xdot(&self, x: &[f64; 8], p: &[f64], inp: &[f64]) -> [f64; 8] { ::core::unimplemented!() }
            fn mass_matrix(&self, x: &[f64; 8], p: &[f64], inp: &[f64], out: &mut [f64]) { ::core::unimplemented!() }
            fn forcing(&self, x: &[f64; 8], p: &[f64], inp: &[f64], out: &mut [f64]) { ::core::unimplemented!() }
            fn output(&self, k: usize, x: &[f64; 8], p: &[f64], inp: &[f64], out: &mut [f64]) { ::core::unimplemented!() }
        }
    }
}
