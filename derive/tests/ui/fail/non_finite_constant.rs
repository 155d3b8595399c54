#[derive(kanegen_derive::TopModel)]
#[top(surface = |x, y| 1e999 * x + y)]
pub struct S;

fn main() {}
