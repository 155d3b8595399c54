#[derive(kanegen_derive::TopModel)]
#[top(surface = |x, y| { let y = 2.0 * x; y })]
pub struct S;

fn main() {}
