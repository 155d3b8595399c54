#[derive(kanegen_derive::TopModel)]
pub struct S;

fn main() {}
