//! `docs/own-system.md` shows the files of `examples/own-system/` (which
//! `cargo test --workspace` compiles and tests) verbatim, and the README's
//! "Your own system" section points to it: this fails when a file changes
//! without the page, or the README loses its way there.

#[test]
fn own_system_page_shows_the_example_crate() {
    let root = env!("CARGO_MANIFEST_DIR");
    let page = std::fs::read_to_string(format!("{root}/docs/own-system.md")).unwrap();
    for file in [
        "examples/own-system/build.rs",
        "examples/own-system/src/main.rs",
        "examples/own-system/src/bin/my_bowl.rs",
        "examples/own-system/Cargo.toml",
    ] {
        let text = std::fs::read_to_string(format!("{root}/{file}")).unwrap();
        assert!(
            page.contains(&format!("\n{text}```")),
            "docs/own-system.md does not show {file} as it is"
        );
    }
}

#[test]
fn readme_points_to_the_own_system_page() {
    let root = env!("CARGO_MANIFEST_DIR");
    let readme = std::fs::read_to_string(format!("{root}/README.md")).unwrap();
    let section = readme
        .split("\n## Your own system\n")
        .nth(1)
        .expect("README.md has a section \"## Your own system\"");
    let section = section.split("\n## ").next().unwrap();
    assert!(
        section.contains("(docs/own-system.md)"),
        "README.md's \"Your own system\" does not link docs/own-system.md"
    );
    // the model file the section starts with is the repository's, verbatim
    // (tests/model_files.rs runs that file)
    let al = std::fs::read_to_string(format!("{root}/models/double_pendulum.al")).unwrap();
    assert!(
        section.contains(&format!("```\n{al}```")),
        "README.md's \"Your own system\" does not show models/double_pendulum.al as it is"
    );
}
