//! Compares two emitted modules token for token: for a change to the
//! emitter that must only change formatting (issue 26: the text emitter
//! that replaced the quote-based one).
//!
//! ```text
//! cargo run -p kanegen-codegen --example emitted_tokens -- OLD.rs NEW.rs...
//!   pairs OLD with NEW: OLD as an older `kanegen emit` printed it (the
//!   tokens pretty-printed by prettyplease), NEW as `kanegen emit` prints
//!   it now. Checks that the header lines agree, that NEW lexes and
//!   parses, and that NEW pretty-printed is OLD byte for byte (OLD was
//!   pretty-printed, so a token comparison with it would see the trailing
//!   commas prettyplease adds to broken lists). Exit status 1 on any
//!   difference.
//! cargo run -p kanegen-codegen --example emitted_tokens -- --derive OLD_BOWL.rs
//!   the derive macro's pieces for the bowl: its items (EmitOptions::runtime)
//!   and `system_impl(model, "Bowl", "__kanegen_bowl", true)`, parsed and
//!   pretty-printed, against OLD's items and impl with `self::` read as the
//!   module's path and `Top` as `Bowl` (the quote-based `system_impl`
//!   interpolated both), pretty-printed.
//! ```

use proc_macro2::{Group, Ident, TokenStream, TokenTree};

/// The three header lines and the code.
fn split(text: &str) -> (&str, &str) {
    let mut end = 0;
    for _ in 0..3 {
        end += text[end..].find('\n').map_or(text.len() - end, |k| k + 1);
    }
    text.split_at(end)
}

fn tokens(code: &str, what: &str) -> Result<TokenStream, String> {
    code.parse()
        .map_err(|e| format!("{what}: does not lex: {e}"))
}

/// The first place two token strings differ, with context.
fn first_difference(a: &str, b: &str) -> String {
    let k = a.bytes().zip(b.bytes()).take_while(|(x, y)| x == y).count();
    let lo = k.saturating_sub(120);
    let clip = |s: &str| {
        let mut lo = lo.min(s.len());
        while !s.is_char_boundary(lo) {
            lo -= 1;
        }
        let mut hi = (k + 120).min(s.len());
        while !s.is_char_boundary(hi) {
            hi += 1;
        }
        s[lo..hi].to_string()
    };
    format!("at byte {k}:\n  old: …{}…\n  new: …{}…", clip(a), clip(b))
}

fn compare(old_text: &str, new_text: &str, what: &str) -> Result<(), String> {
    let (oh, oc) = split(old_text);
    let (nh, nc) = split(new_text);
    if oh != nh {
        return Err(format!("{what}: header lines differ:\n{oh}\n{nh}"));
    }
    tokens(nc, what)?;
    let file = syn::parse_file(nc).map_err(|e| format!("{what}: does not parse: {e}"))?;
    let pretty = prettyplease::unparse(&file);
    if pretty != oc {
        return Err(format!(
            "{what}: pretty-printed text differs {}",
            first_difference(oc, &pretty)
        ));
    }
    Ok(())
}

/// `tokens` with every `self` before `::` replaced by `module` and every
/// `from` ident by `to`.
fn rename(tokens: TokenStream, module: &str, from: &str, to: &str) -> TokenStream {
    let toks: Vec<TokenTree> = tokens.into_iter().collect();
    let mut out = Vec::with_capacity(toks.len());
    for (i, t) in toks.iter().enumerate() {
        out.push(match t {
            TokenTree::Group(g) => {
                let mut ng = Group::new(g.delimiter(), rename(g.stream(), module, from, to));
                ng.set_span(g.span());
                TokenTree::Group(ng)
            }
            TokenTree::Ident(id) if id == "self" => {
                let path =
                    matches!(toks.get(i + 1), Some(TokenTree::Punct(p)) if p.as_char() == ':');
                if path {
                    TokenTree::Ident(Ident::new(module, id.span()))
                } else {
                    t.clone()
                }
            }
            TokenTree::Ident(id) if id == from => TokenTree::Ident(Ident::new(to, id.span())),
            _ => t.clone(),
        });
    }
    out.into_iter().collect()
}

fn derive_check(old_text: &str) -> Result<(), String> {
    let model = kanegen_codegen::top::model_on("bowl").map_err(|e| e.to_string())?;
    let items =
        kanegen_codegen::emit::model_items(&model, &kanegen_codegen::emit::EmitOptions::runtime())
            .map_err(|e| e.to_string())?;
    let imp = kanegen_codegen::emit::system_impl(&model, "Bowl", "__kanegen_bowl", items.jacobian);
    // what the macro parses, pretty-printed
    let new = syn::parse_file(&format!("{}\n{imp}", items.text)).map_err(|e| e.to_string())?;
    let new = prettyplease::unparse(&new);
    // the old module: items, the struct, then the impl
    let (_, oc) = split(old_text);
    let mut file = syn::parse_file(oc).map_err(|e| e.to_string())?;
    let n = file.items.len();
    let old_impl = quote::ToTokens::to_token_stream(&file.items[n - 1]);
    let old_impl: syn::Item = syn::parse2(rename(old_impl, "__kanegen_bowl", "Top", "Bowl"))
        .map_err(|e| e.to_string())?;
    file.items.truncate(n - 2);
    file.items.push(old_impl);
    let old = prettyplease::unparse(&file);
    if old != new {
        return Err(format!(
            "derive items and impl differ {}",
            first_difference(&old, &new)
        ));
    }
    Ok(())
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut failed = 0;
    if args.first().map(String::as_str) == Some("--derive") {
        let old = std::fs::read_to_string(&args[1]).expect("read OLD");
        match derive_check(&old) {
            Ok(()) => println!("derive (bowl): equal"),
            Err(e) => {
                println!("{e}");
                failed += 1;
            }
        }
    } else {
        for pair in args.chunks(2) {
            let [old, new] = pair else {
                eprintln!("usage: emitted_tokens OLD NEW [OLD NEW...]");
                std::process::exit(2);
            };
            let read = |p: &str| std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{p}: {e}"));
            match compare(&read(old), &read(new), new) {
                Ok(()) => println!("{new}: equal"),
                Err(e) => {
                    println!("{e}");
                    failed += 1;
                }
            }
        }
    }
    std::process::exit(i32::from(failed > 0));
}
