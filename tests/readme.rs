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
    // the attribute the README shows is the example's own
    let my_bowl =
        std::fs::read_to_string(format!("{root}/examples/own-system/src/bin/my_bowl.rs")).unwrap();
    let start = my_bowl.find("#[derive(kanegen_derive::TopModel)]").unwrap();
    let end = start + my_bowl[start..].find("pub struct MyBowl;").unwrap();
    assert!(
        section.contains(&my_bowl[start..end]),
        "README.md's derive example is not the one in my_bowl.rs"
    );
}
