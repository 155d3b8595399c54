//! The compiled in-tree systems (emitted by `build.rs`) against the same
//! models on the tape, through `kanegen_runtime::System` on both; the
//! determinism of emission; a golden file of the `pendulum_2` module; and a
//! pendulum emitted with the looped LDLᵀ solve (`unroll_max = 0`), checked
//! in as `tests/generated/pendulum_4_looped.rs` and compiled here.
//!
//! Regenerate the checked-in looped module after a change to emission with
//! `KANEGEN_BLESS=1 cargo test --test systems`.

use kanegen_codegen::emit::{EmitOptions, file_text, model_module};
use kanegen_codegen::model::Model;
use kanegen_codegen::sample::Rng;
use kanegen_codegen::systems;
use kanegen_runtime::{System, TapeSystem};
use kanegen_systems::generated::{pendulum_1, pendulum_2, pendulum_3, pendulum_4, rolling_disk};

/// `pendulum_4` emitted with `EmitOptions { unroll_max: Some(0), ..runtime() }`
/// (its consts are unused here; the emitted `output` matches on one arm).
#[allow(dead_code, clippy::single_match)]
mod looped {
    include!("generated/pendulum_4_looped.rs");
}

const LOOPED_FILE: &str = "tests/generated/pendulum_4_looped.rs";

fn looped_options() -> EmitOptions {
    EmitOptions {
        unroll_max: Some(0),
        ..EmitOptions::runtime()
    }
}

/// Norm-wise relative difference max|a − b| / max|b|.
fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let num = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    let den = b.iter().map(|y| y.abs()).fold(0.0, f64::max);
    if den == 0.0 { num } else { num / den }
}

/// A random parameter value by the parameter's name.
fn random_param(rng: &mut Rng, name: &str) -> f64 {
    match name {
        "g" => rng.uniform(9.0, 10.5),
        "r" => rng.uniform(0.05, 0.3),
        _ if name.starts_with('m') || name.starts_with('l') => rng.uniform(0.5, 2.0),
        _ => panic!("unexpected parameter {name}"),
    }
}

/// Worst relative differences (xdot, mass matrix, forcing, outputs) of
/// `compiled` against `model` on the tape at 100 random states, parameters
/// and inputs; `state(rng, k)` draws state component k.
fn compare<const N: usize, C: System<N>>(
    compiled: &C,
    model: &Model,
    seed: u64,
    state: impl Fn(&mut Rng, usize) -> f64,
) -> [f64; 4] {
    let tape = TapeSystem::<N>::new(model).unwrap();
    let info = tape.info();
    assert_eq!(compiled.info(), info, "names, sizes and defaults agree");
    let nu = info.n_speeds();
    let mut rng = Rng(seed);
    let mut worst = [0.0f64; 4];
    for _ in 0..100 {
        let x: [f64; N] = std::array::from_fn(|k| state(&mut rng, k));
        let p: Vec<f64> = info
            .params
            .iter()
            .map(|q| random_param(&mut rng, &q.name))
            .collect();
        let inp: Vec<f64> = info.inputs.iter().map(|_| rng.uniform(-3.0, 3.0)).collect();
        let ctx = || format!("{} at x = {x:?}, p = {p:?}, inp = {inp:?}", info.name);
        let (a, b) = (compiled.xdot(&x, &p, &inp), tape.xdot(&x, &p, &inp));
        assert!(b.iter().all(|v| v.is_finite()), "{}", ctx());
        let e0 = rel_err(&a, &b);
        assert!(e0 < 1e-12, "xdot of {}: {a:?} vs tape {b:?}", ctx());
        let mut ma = vec![f64::NAN; nu * nu];
        let mut mb = vec![f64::NAN; nu * nu];
        compiled.mass_matrix(&x, &p, &inp, &mut ma);
        tape.mass_matrix(&x, &p, &inp, &mut mb);
        let e1 = rel_err(&ma, &mb);
        assert!(
            e1 < 1e-12,
            "mass matrix of {}: {ma:?} vs tape {mb:?}",
            ctx()
        );
        let mut fa = vec![f64::NAN; nu];
        let mut fb = vec![f64::NAN; nu];
        compiled.forcing(&x, &p, &inp, &mut fa);
        tape.forcing(&x, &p, &inp, &mut fb);
        let e2 = rel_err(&fa, &fb);
        assert!(e2 < 1e-12, "forcing of {}: {fa:?} vs tape {fb:?}", ctx());
        let mut e3 = 0.0f64;
        for (k, o) in info.outputs.iter().enumerate() {
            let mut oa = vec![f64::NAN; o.len];
            let mut ob = vec![f64::NAN; o.len];
            compiled.output(k, &x, &p, &inp, &mut oa);
            tape.output(k, &x, &p, &inp, &mut ob);
            let e = rel_err(&oa, &ob);
            assert!(
                e < 1e-12,
                "output {} of {}: {oa:?} vs tape {ob:?}",
                o.name,
                ctx()
            );
            e3 = e3.max(e);
        }
        for (w, e) in worst.iter_mut().zip([e0, e1, e2, e3]) {
            *w = w.max(e);
        }
    }
    worst
}

/// Pendulum states: the cart position and angles in [−π, π], speeds in [−3, 3].
fn pendulum_state(n_coordinates: usize) -> impl Fn(&mut Rng, usize) -> f64 {
    move |rng, k| {
        if k < n_coordinates {
            rng.uniform(-std::f64::consts::PI, std::f64::consts::PI)
        } else {
            rng.uniform(-3.0, 3.0)
        }
    }
}

fn report(name: &str, w: [f64; 4]) {
    eprintln!(
        "{name}: compiled vs tape, 100 states: xdot {:.1e}, mass matrix {:.1e}, forcing {:.1e}, outputs {:.1e}",
        w[0], w[1], w[2], w[3]
    );
}

#[test]
fn compiled_pendulums_agree_with_the_tape() {
    let w = compare::<4, _>(
        &pendulum_1::Pendulum1,
        &systems::pendulum(1).unwrap(),
        101,
        pendulum_state(2),
    );
    report("pendulum_1", w);
    let w = compare::<6, _>(
        &pendulum_2::Pendulum2,
        &systems::pendulum(2).unwrap(),
        102,
        pendulum_state(3),
    );
    report("pendulum_2", w);
    let w = compare::<8, _>(
        &pendulum_3::Pendulum3,
        &systems::pendulum(3).unwrap(),
        103,
        pendulum_state(4),
    );
    report("pendulum_3", w);
    let w = compare::<10, _>(
        &pendulum_4::Pendulum4,
        &systems::pendulum(4).unwrap(),
        104,
        pendulum_state(5),
    );
    report("pendulum_4", w);
}

#[test]
fn compiled_looped_pendulum_agrees_with_the_tape() {
    let w = compare::<10, _>(
        &looped::Pendulum4,
        &systems::pendulum(4).unwrap(),
        204,
        pendulum_state(5),
    );
    report("pendulum_4 (looped LDLT)", w);
}

#[test]
fn compiled_rolling_disk_agrees_with_the_tape() {
    let w = compare::<8, _>(
        &rolling_disk::RollingDisk,
        &systems::rolling_disk().unwrap(),
        105,
        |rng, k| match k {
            1 => rng.uniform(-1.2, 1.2),
            0..=4 => rng.uniform(-3.0, 3.0),
            _ => rng.uniform(-10.0, 10.0),
        },
    );
    report("rolling_disk", w);
}

/// Compiled xdot (unrolled and looped) is NaN, not garbage, when the mass
/// matrix is not positive definite.
#[test]
fn compiled_xdot_is_nan_when_the_mass_matrix_is_not_positive_definite() {
    let info = pendulum_4::Pendulum4.info();
    let x = [0.1, 0.2, -0.3, 0.4, 0.5, 0.3, -0.2, 0.1, 0.6, -0.4];
    for (name, v) in [("m4", 0.0), ("m2", -1.0), ("m0", -9.0)] {
        let mut p = info.defaults();
        p[info.param_index(name).unwrap()] = v;
        for (what, xd) in [
            ("unrolled", pendulum_4::Pendulum4.xdot(&x, &p, &[0.0])),
            ("looped", looped::Pendulum4.xdot(&x, &p, &[0.0])),
        ] {
            assert!(
                xd[info.n_coordinates..].iter().all(|v| v.is_nan()),
                "{what}, {name} = {v}: {xd:?}"
            );
        }
    }
}

/// The module text as `emit::Config::compile` writes it.
fn module_text(model: &Model, opts: &EmitOptions, what: &str) -> String {
    let (code, _) = model_module(model, opts).unwrap();
    file_text(&code, what)
}

#[test]
fn emission_is_deterministic_and_matches_the_build_script() {
    // what systems/build.rs wrote
    let built = kanegen_systems::generated::SOURCES;
    for (name, from_build) in built {
        // two derivations and two emissions, from scratch
        let fresh = || {
            let model = match name.strip_prefix("pendulum_") {
                Some(n) => systems::pendulum(n.parse().unwrap()).unwrap(),
                None => systems::rolling_disk().unwrap(),
            };
            module_text(
                &model,
                &EmitOptions::runtime(),
                &format!("model: {}", model.name),
            )
        };
        let (a, b) = (fresh(), fresh());
        assert!(a == b, "{name}: two emissions differ");
        assert!(
            a == from_build,
            "{name}: differs from systems/build.rs's output"
        );
    }
}

#[test]
fn pendulum_2_module_snapshot() {
    let model = systems::pendulum(2).unwrap();
    let (code, _) = model_module(&model, &EmitOptions::runtime()).unwrap();
    let text = file_text(&code, "model: pendulum_2");
    insta::assert_snapshot!("pendulum_2_module", text);
}

/// The checked-in looped module is what emission gives now.
#[test]
fn checked_in_looped_module_is_current() {
    let model = systems::pendulum(4).unwrap();
    let text = module_text(
        &model,
        &looped_options(),
        "model: pendulum_4, unroll_max 0 (the looped LDLT solve); regenerate with KANEGEN_BLESS=1 cargo test --test systems",
    );
    assert!(text.contains("for j in 0..5"), "the solve is looped");
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(LOOPED_FILE);
    if std::env::var_os("KANEGEN_BLESS").is_some() {
        std::fs::write(&path, &text).unwrap();
    }
    let on_disk = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        on_disk == text,
        "{LOOPED_FILE} is stale: regenerate with KANEGEN_BLESS=1 cargo test --test systems"
    );
}

/// `pendulum:01` and `pendulum:+1` name the compiled pendulum:1, not a tape
/// derived anew (issue 25.12).
#[test]
fn pendulum_names_with_leading_zeros_resolve_to_the_compiled_system() {
    for name in ["pendulum:1", "pendulum:01", "pendulum:+1", "pendulum:004"] {
        let r = kanegen_systems::resolve(name, false).unwrap();
        assert!(r.compiled, "{name} ran on the tape");
    }
    assert!(
        !kanegen_systems::resolve("pendulum:05", false)
            .unwrap()
            .compiled
    );
}
