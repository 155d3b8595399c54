//! Compile-fail tests: every unsupported construct in a surface is one
//! compile error at the offending tokens. (The passing surface is the
//! ordinary test `lets_and_methods.rs`: with no pass case here, trybuild only
//! runs `cargo check` and builds no code for the runtime in its own target.)

#[test]
fn ui() {
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/fail/*.rs");
}
