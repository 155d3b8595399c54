//! Compile-fail tests: every unsupported construct in a surface is one
//! compile error at the offending tokens; and a pass test that a surface with
//! `let` bindings compiles and runs.

#[test]
fn ui() {
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/fail/*.rs");
    t.pass("tests/ui/pass/*.rs");
}
