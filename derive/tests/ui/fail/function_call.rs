#[derive(kanegen_derive::TopModel)]
#[top(surface = |x, y| sin(x) + y)]
pub struct S;

fn main() {}
