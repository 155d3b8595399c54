#[derive(kanegen_derive::TopModel)]
#[top(surface = |x| x * x)]
pub struct S;

fn main() {}
