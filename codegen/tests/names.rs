//! Names that would break the emitted module are refused when the model is
//! built (a typed error naming the clash), and user names that equal the
//! module's own items are bound to other locals, never to a pattern.

use kanegen_codegen::emit::{EmitOptions, file_text, model_module};
use kanegen_codegen::expr::Graph;
use kanegen_codegen::model::{BuildError, Model, ModelBuilder};

/// One particle of mass `mass_name` on a line, pushed by `force_name`.
fn particle(model: &str, mass_name: &str, force_name: &str) -> Result<Model, BuildError> {
    let mut g = Graph::new();
    let q = g.symbol("q");
    let u = g.symbol("u");
    let ue = g.sym(u);
    let m = g.var(mass_name);
    let f = g.var(force_name);
    ModelBuilder::from_parts(model, g, vec![q, u], 1, vec![ue], vec![vec![m]], vec![f])
        .param(mass_name, 2.0, "kg", "mass")
        .input(force_name, 1.0, "N", "force")
        .build()
}

#[test]
fn model_names_whose_struct_cannot_exist_are_refused() {
    for name in ["__", "_1", "self_", "n", "", "1a", "a-b"] {
        match particle(name, "m", "F") {
            Err(BuildError::BadName {
                what: "a model", ..
            }) => {}
            other => panic!("model `{name}`: {other:?}"),
        }
    }
    for name in ["a", "cart_rod", "_x", "top2", "state", "no"] {
        assert!(particle(name, "m", "F").is_ok(), "model `{name}`");
    }
}

#[test]
fn parameters_named_like_the_module_items_are_bound_to_other_names() {
    for (model, mass, force) in [
        ("cart", "N", "NAME"),
        ("cart", "STATE", "PARAMS"),
        ("cart", "Cart", "NU"),
        ("self_made", "DOC", "OUTPUTS"),
    ] {
        let m = particle(model, mass, force).unwrap();
        let (code, _) = model_module(&m, &EmitOptions::runtime()).unwrap();
        let text = file_text(&code, "test");
        assert!(syn::parse_file(&text).is_ok(), "{text}");
        for name in [mass, force] {
            assert!(
                !text.contains(&format!("let {name} =")),
                "`{name}` bound as a local (a pattern against the module's item): {text}"
            );
        }
        // still named in the consts
        assert!(text.contains(&format!("(\"{mass}\", 2.0")), "{text}");
    }
}
