//! Compiled built-in models against the tape, and a new surface defined with
//! the derive macro in this test (so that editing the attribute regenerates it).

use kanegen::builtin::{Bowl, Flat, Paraboloid};
use kanegen_runtime::{TapeTop, TopModel, TopParams};

use kanegen_codegen::sample::Rng;

/// Random top states over the region of interest.
trait States {
    fn state(&mut self) -> [f64; 8];
}
impl States for Rng {
    fn state(&mut self) -> [f64; 8] {
        [
            self.uniform(-3.0, 3.0),
            self.uniform(-3.0, 3.0),
            self.uniform(-0.8, 0.8),
            self.uniform(-0.8, 0.8),
            self.uniform(-3.0, 3.0),
            self.uniform(-20.0, 20.0),
            self.uniform(-20.0, 20.0),
            self.uniform(-300.0, 300.0),
        ]
    }
}

fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale.max(1e-300)
}

/// Largest relative difference between two models' outputs over random states.
fn compare(a: &dyn TopModel, b: &dyn TopModel, n: usize) -> f64 {
    let p = TopParams::paper();
    let mut rng = Rng(0x1234_5678_9abc_def1);
    let mut worst = 0.0f64;
    for _ in 0..n {
        let x = rng.state();
        let tau = rng.uniform(-100.0, 100.0);
        let (xa, xb) = (a.xdot(&x, &p, tau), b.xdot(&x, &p, tau));
        let scale = xb.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for k in 0..8 {
            worst = worst.max(rel(xa[k], xb[k], scale));
        }
        let (sa, sb) = (a.surface(x[0], x[1]), b.surface(x[0], x[1]));
        for (u, v) in [
            (sa.h, sb.h),
            (sa.hx, sb.hx),
            (sa.hxx, sb.hxx),
            (sa.hxy, sb.hxy),
            (sa.hyy, sb.hyy),
        ] {
            worst = worst.max(rel(u, v, v.abs().max(1e-3)));
        }
        let (ea, eb) = (a.energy(&x, &p), b.energy(&x, &p));
        worst = worst.max(rel(ea, eb, eb.abs()));
        let (ca, cb) = (a.contact(&x, &p), b.contact(&x, &p));
        let cs = cb.accel0.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        for k in 0..3 {
            worst = worst.max(rel(ca.accel0[k], cb.accel0[k], cs));
        }
    }
    worst
}

#[test]
fn compiled_builtins_agree_with_the_tape() {
    for (name, compiled) in [
        ("bowl", &Bowl as &dyn TopModel),
        ("flat", &Flat),
        ("paraboloid", &Paraboloid),
    ] {
        let tape = TapeTop::new(name).unwrap();
        let w = compare(compiled, &tape, 200);
        assert!(w < 1e-13, "{name}: compiled and tape differ by {w:e}");
    }
}

/// A surface defined here, with `let` bindings: a tilted plane with a bump.
#[derive(kanegen_derive::TopModel)]
#[top(surface = |x, y| {
    let bump = (-(x * x + 0.5 * y * y)).exp();
    0.02 * x - 0.01 * y + 0.3 * bump + 0.01 * (x * y).sin()
})]
struct Bump;

#[test]
fn a_new_surface_from_the_derive_macro_matches_the_tape() {
    let tape = TapeTop::new(
        "{ let bump = (-(x * x + 0.5 * y * y)).exp(); 0.02 * x - 0.01 * y + 0.3 * bump + 0.01 * (x * y).sin() }",
    )
    .unwrap();
    let w = compare(&Bump, &tape, 200);
    assert!(w < 1e-13, "derived Bump and tape differ by {w:e}");
    // and it is not some other surface
    let flat = TapeTop::new("flat").unwrap();
    assert!(compare(&Bump, &flat, 20) > 1e-6);
}
