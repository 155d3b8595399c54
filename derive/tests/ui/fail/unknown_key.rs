#[derive(kanegen_derive::TopModel)]
#[top(shape = |x, y| x + y)]
pub struct S;

fn main() {}
