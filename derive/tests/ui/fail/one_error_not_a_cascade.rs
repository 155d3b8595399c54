use kanegen_runtime::{TopModel, TopParams};

#[derive(kanegen_derive::TopModel)]
#[top(surface = |x, y| x * w)]
pub struct S;

fn main() {
    // the impl still exists, so this use of it adds no second error
    let _ = S.xdot(&[0.0; 8], &TopParams::paper(), 0.0);
}
