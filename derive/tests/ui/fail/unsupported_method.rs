#[derive(kanegen_derive::TopModel)]
#[top(surface = |x, y| x.cbrt() + y)]
pub struct S;

fn main() {}
