//! Golden file of the generated bowl module: a change to the emitted code
//! shows up as a reviewable snapshot diff (`cargo insta review`, or
//! `INSTA_UPDATE=always cargo test -p kanegen-codegen --test snapshot`).

#[test]
fn bowl_module_snapshot() {
    let g = kanegen_codegen::emit::generate("bowl").expect("the bowl generates");
    let text = kanegen_codegen::emit::pretty(
        &g.tokens,
        kanegen_codegen::surface::builtin("bowl").unwrap_or("bowl"),
    );
    insta::assert_snapshot!("bowl_module", text);
}
