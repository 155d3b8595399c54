//! A mass matrix that is not positive definite stops every path alike: a
//! model whose second speed carries no inertia (M = [[m, 0], [0, 0]]),
//! emitted with the unrolled and with the looped LDLᵀ (checked in as
//! `tests/generated/massless_*.rs`, compiled here) and on the tape, gives
//! NaN accelerations, never finite numbers, and the driver reports it.
//!
//! Regenerate the checked-in modules after a change to emission with
//! `KANEGEN_BLESS=1 cargo test --test singular_mass`.

use kanegen_codegen::emit::{EmitOptions, file_text, model_module};
use kanegen_codegen::expr::Graph;
use kanegen_codegen::model::{Model, ModelBuilder};
use kanegen_runtime::{System, TapeSystem};

#[allow(dead_code, clippy::all)]
mod unrolled {
    include!("generated/massless_unrolled.rs");
}
#[allow(dead_code, clippy::all)]
mod looped {
    include!("generated/massless_looped.rs");
}

/// q1 of mass m pushed by F; q2 with no inertia at all, pushed by G.
fn massless() -> Model {
    let mut g = Graph::new();
    let q1 = g.symbol("q1");
    let q2 = g.symbol("q2");
    let u1 = g.symbol("u1");
    let u2 = g.symbol("u2");
    let (u1e, u2e) = (g.sym(u1), g.sym(u2));
    let m = g.var("m");
    let f = g.var("F");
    let gg = g.var("G");
    let zero = g.num(0.0);
    ModelBuilder::from_parts(
        "massless",
        g,
        vec![q1, q2, u1, u2],
        2,
        vec![u1e, u2e],
        vec![vec![m, zero], vec![zero, zero]],
        vec![f, gg],
    )
    .param("m", 1.0, "kg", "mass of the first body")
    .input("F", 1.0, "N", "force on the first body")
    .input("G", 1.0, "N", "force on the second, massless one")
    .build()
    .unwrap()
}

fn options(unroll_max: Option<usize>) -> EmitOptions {
    EmitOptions {
        unroll_max,
        ..EmitOptions::runtime()
    }
}

#[test]
fn checked_in_massless_modules_are_current() {
    let model = massless();
    for (file, opts) in [
        ("tests/generated/massless_unrolled.rs", options(None)),
        ("tests/generated/massless_looped.rs", options(Some(0))),
    ] {
        let (code, _) = model_module(&model, &opts).unwrap();
        let text = file_text(
            &code,
            "model: massless (u2 carries no inertia); regenerate with KANEGEN_BLESS=1 cargo test --test singular_mass",
        );
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
        if std::env::var_os("KANEGEN_BLESS").is_some() {
            std::fs::write(&path, &text).unwrap();
        }
        let on_disk = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            on_disk == text,
            "{file} is stale: regenerate with KANEGEN_BLESS=1 cargo test --test singular_mass"
        );
    }
}

#[test]
fn a_speed_without_inertia_gives_nan_on_every_path() {
    let model = massless();
    let tape = TapeSystem::<4>::new(&model).unwrap();
    let x = [0.1, 0.2, 0.3, 0.4];
    let (p, inp) = ([1.0], [1.0, 0.0]);
    let paths: [(&str, [f64; 4]); 3] = [
        ("unrolled", unrolled::xdot(&x, &p, &inp)),
        ("looped", looped::xdot(&x, &p, &inp)),
        ("tape", tape.xdot(&x, &p, &inp)),
    ];
    for (name, xd) in paths {
        // the accelerations are undefined (the tape makes q̇ NaN too)
        assert!(xd[2].is_nan() && xd[3].is_nan(), "{name}: {xd:?}");
    }
    // with the first body's mass negative the pivots are (−1, 0): NaN too
    let p = [-1.0];
    assert!(unrolled::xdot(&x, &p, &inp)[2].is_nan());
    assert!(looped::xdot(&x, &p, &inp)[2].is_nan());
    assert!(tape.xdot(&x, &p, &inp)[2].is_nan());
}

#[test]
fn the_driver_names_the_mass_matrix() {
    use kanegen_runtime::driver::{DriveConfig, SystemRun, simulate_system};
    let model = massless();
    let tape = TapeSystem::<4>::new(&model).unwrap();
    let compiled = unrolled::Massless;
    let systems: [(&str, &dyn System<4>); 2] = [("tape", &tape), ("compiled", &compiled)];
    for (name, s) in systems {
        let run = SystemRun::new(s);
        let err = simulate_system(
            &run,
            [0.1, 0.2, 0.3, 0.4],
            1.0,
            &DriveConfig::default(),
            &mut |_| {},
        )
        .unwrap_err()
        .to_string();
        assert!(
            err.contains("t = 0") && err.contains("the mass matrix is not positive definite"),
            "{name}: {err}"
        );
    }
}
