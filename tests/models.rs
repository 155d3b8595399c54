//! Compiled built-in models against the tape, and a new surface defined with
//! the derive macro in this test (so that editing the attribute regenerates it).

use kanegen_runtime::{Top, TopModel, TopParams};
use kanegen_systems::top::{Bowl, Flat, Paraboloid};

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
        let tape = Top::on_tape(name).unwrap();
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
    let tape = Top::on_tape(
        "{ let bump = (-(x * x + 0.5 * y * y)).exp(); 0.02 * x - 0.01 * y + 0.3 * bump + 0.01 * (x * y).sin() }",
    )
    .unwrap();
    let w = compare(&Bump, &tape, 200);
    assert!(w < 1e-13, "derived Bump and tape differ by {w:e}");
    // and it is not some other surface
    let flat = Top::on_tape("flat").unwrap();
    assert!(compare(&Bump, &flat, 20) > 1e-6);
}

/// The compiled bowl (sine and cosine from `libm`, its own operation order)
/// and the tape (std's, the tape's order) differ in the last bits of every
/// derivative. Over powered 30 s runs that start near the band's outer edge
/// and cross it again and again, that must not change what happens: the
/// same outcome, fall times within 1e-6 s. (Before the band events had
/// hysteresis these four runs fell seconds apart, or one not at all.)
#[test]
#[allow(clippy::excessive_precision)] // the starts as the sweep's CSV wrote them
fn compiled_and_tape_runs_agree_across_the_band_edge() {
    use kanegen_runtime::simulate::{Powered, SimConfig, simulate};
    let tape = Top::on_tape("bowl").unwrap();
    let cfg = SimConfig {
        powered: Some(Powered::paper()),
        energy: false,
        ..SimConfig::default()
    };
    for (q1, u5) in [
        (2.615_623_961_017_169_7, 333.308_964_702_105_81),
        (2.534_506_543_632_718_8, 293.865_232_444_123_36),
        (2.517_029_625_564_075_2, 249.430_910_464_210_51),
        (2.410_683_514_674_409, 229.882_895_560_809_17),
    ] {
        let x0 = [q1, 0.0, 0.05, 0.0, 0.0, 0.0, 0.0, u5];
        let a = simulate(&Bowl, x0, 30.0, &cfg).unwrap();
        let b = simulate(&tape, x0, 30.0, &cfg).unwrap();
        assert_eq!(a.end, b.end, "q1 = {q1}, u5 = {u5}");
        assert!(
            (a.t_end - b.t_end).abs() < 1e-6,
            "q1 = {q1}, u5 = {u5}: {} vs {}",
            a.t_end,
            b.t_end
        );
        let kinds = |t: &kanegen_runtime::simulate::Trajectory| -> Vec<_> {
            t.events.iter().map(|e| e.kind).collect()
        };
        assert_eq!(kinds(&a), kinds(&b), "q1 = {q1}, u5 = {u5}");
    }
}
