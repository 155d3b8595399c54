#[derive(kanegen_derive::TopModel)]
#[top(surface = |x, y| x + "one")]
pub struct S;

fn main() {}
