//! Golden file of the generated bowl module: a change to the emitted code
//! shows up as a reviewable snapshot diff (`cargo insta review`, or
//! `INSTA_UPDATE=always cargo test -p kanegen-codegen --test snapshot`).

#[test]
fn bowl_module_snapshot() {
    let model = kanegen_codegen::top::model_on("bowl").expect("the bowl derives");
    let (code, _) =
        kanegen_codegen::emit::model_module(&model, &kanegen_codegen::emit::EmitOptions::default())
            .expect("the bowl emits");
    let text = kanegen_codegen::emit::file_text(&code, "model: top on the bowl");
    insta::assert_snapshot!("bowl_module", text);
}
