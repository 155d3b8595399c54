//! The built-in surfaces, compiled with `#[derive(TopModel)]`.
//!
//! Each attribute holds the same expression as the entry of the same name in
//! `kanegen_codegen::surface::BUILTINS` (a test checks that they agree with
//! the tape); editing an expression here and running `cargo build`
//! regenerates that model's equations.

use kanegen_runtime::TopModel;

/// The Top Secret bowl, eq. (46): h = 0.0508 − 0.137381 r + 0.119742 r² −
/// 0.038818 r³ + 0.004544 r⁴ with r = √(x² + y²). Not differentiable at r = 0.
#[derive(kanegen_derive::TopModel)]
#[top(surface = |x, y| {
    let r = (x * x + y * y).sqrt();
    0.0508 - 0.137381 * r + 0.119742 * r.powi(2) - 0.038818 * r.powi(3) + 0.004544 * r.powi(4)
})]
pub struct Bowl;

/// The flat horizontal surface h = 0 (the paper's special case, eqs. 24-39).
#[derive(kanegen_derive::TopModel)]
#[top(surface = |x, y| 0.0)]
pub struct Flat;

/// A paraboloid h = 0.05 (x² + y²).
#[derive(kanegen_derive::TopModel)]
#[top(surface = |x, y| 0.05 * (x * x + y * y))]
pub struct Paraboloid;

/// The compiled model of a built-in surface, by name.
pub fn compiled(name: &str) -> Option<&'static dyn TopModel> {
    match name {
        "bowl" => Some(&Bowl),
        "flat" => Some(&Flat),
        "paraboloid" => Some(&Paraboloid),
        _ => None,
    }
}
