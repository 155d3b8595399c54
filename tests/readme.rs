//! The README's "Your own system" and derive-macro examples are the files of
//! `examples/own-system/` (which `cargo test --workspace` compiles and
//! tests), verbatim: this fails when one changes without the other.

#[test]
fn readme_examples_are_the_example_crate() {
    let root = env!("CARGO_MANIFEST_DIR");
    let readme = std::fs::read_to_string(format!("{root}/README.md")).unwrap();
    for file in [
        "examples/own-system/build.rs",
        "examples/own-system/src/main.rs",
        "examples/own-system/src/bin/my_bowl.rs",
        "examples/own-system/Cargo.toml",
    ] {
        let text = std::fs::read_to_string(format!("{root}/{file}")).unwrap();
        assert!(
            readme.contains(&format!("\n{text}```")),
            "README.md does not show {file} as it is"
        );
    }
}
