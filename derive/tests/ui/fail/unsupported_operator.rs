#[derive(kanegen_derive::TopModel)]
#[top(surface = |x, y| x % y)]
pub struct S;

fn main() {}
