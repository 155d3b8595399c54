#[derive(kanegen_derive::TopModel)]
#[top(surface = |x, y| x * z)]
pub struct S;

fn main() {}
