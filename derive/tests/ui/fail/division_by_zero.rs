#[derive(kanegen_derive::TopModel)]
#[top(surface = |x, y| x / 0.0 + y)]
pub struct S;

fn main() {}
