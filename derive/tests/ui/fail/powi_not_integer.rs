#[derive(kanegen_derive::TopModel)]
#[top(surface = |x, y| x.powi(2.5) + y)]
pub struct S;

fn main() {}
