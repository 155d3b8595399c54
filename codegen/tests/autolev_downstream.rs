//! A model read from Autolev goes through everything downstream unchanged:
//! its tapes integrate (energy of the free double pendulum conserved by an
//! RK4 run over the tape's xdot), its outputs evaluate, the emitter writes
//! its Rust module, and its configuration constraint is reported.

use kanegen_codegen::autolev;
use kanegen_codegen::emit::{EmitOptions, model_module};

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/autolev");

fn double_pendulum_with_energy() -> autolev::AutolevModel {
    let mut src = std::fs::read_to_string(format!("{DATA}/double_pendulum.al")).expect("file");
    // gravity is G*N1>, so the potential energy is -m g (x_P + x_R)
    src.push_str("ENERGY = KE() - M*G*DOT(P_O_P>, N1>) - M*G*DOT(P_O_R>, N1>)\nOUTPUT ENERGY\n");
    autolev::read_named("double_pendulum", &src).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn double_pendulum_conserves_energy_on_the_tape() {
    let read = double_pendulum_with_energy();
    let m = &read.model;
    assert_eq!(read.initial_state, [0.1, 0.2, 0.0, 0.0]);
    assert_eq!(read.tfinal, Some(10.0));
    assert_eq!(read.integstp, Some(0.01));
    let tapes = m.tapes().expect("tapes");
    let p = m.defaults();
    let energy_index = m
        .outputs
        .iter()
        .position(|o| o.name == "energy")
        .expect("output");
    let energy = |x: &[f64]| {
        let packed = tapes.pack(x, &p, &[]).expect("pack");
        tapes.outputs[energy_index].eval(&packed)[0]
    };
    // start away from rest so that the energy moves between its forms
    let mut x = vec![1.0, -0.5, 0.3, 1.2];
    let e0 = energy(&x);
    let h = 1e-3;
    let f = |x: &[f64]| tapes.xdot(x, &p, &[]).expect("xdot");
    let add = |x: &[f64], k: &[f64], s: f64| -> Vec<f64> {
        x.iter().zip(k).map(|(a, b)| a + s * b).collect()
    };
    let mut swing = 0.0f64;
    for _ in 0..3000 {
        let k1 = f(&x);
        let k2 = f(&add(&x, &k1, h / 2.0));
        let k3 = f(&add(&x, &k2, h / 2.0));
        let k4 = f(&add(&x, &k3, h));
        for i in 0..4 {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        swing = swing.max((x[0] - 1.0).abs());
    }
    let drift = (energy(&x) - e0).abs() / e0.abs();
    assert!(swing > 0.5, "the pendulum barely moved ({swing})");
    assert!(drift < 1e-9, "energy drift {drift:e} over 3 s");
}

#[test]
fn models_from_autolev_emit_rust() {
    for name in [
        "chaos_pendulum",
        "double_pendulum",
        "mass_spring_damper",
        "non_min_pendulum",
    ] {
        let src = std::fs::read_to_string(format!("{DATA}/{name}.al")).expect("file");
        let read = autolev::read_named(name, &src).unwrap_or_else(|e| panic!("{e}"));
        let (code, _) = model_module(&read.model, &EmitOptions::default()).expect("emits");
        let file = syn::parse_file(&code).expect("the emitted module parses as Rust");
        assert!(!file.items.is_empty());
    }
}

#[test]
fn non_min_pendulum_reports_its_configuration_constraint() {
    let src = std::fs::read_to_string(format!("{DATA}/non_min_pendulum.al")).expect("file");
    let read = autolev::read(&src).unwrap_or_else(|e| panic!("{e}"));
    let m = &read.model;
    assert_eq!(m.state_names(), ["q1", "q2", "q2_d"]);
    assert_eq!(m.dependent_coordinates, [0]);
    let h = m
        .output("configuration_residual")
        .expect("the residual output");
    assert_eq!(h.values.len(), 1);
    let tapes = m.tapes().expect("tapes");
    let i = m
        .outputs
        .iter()
        .position(|o| o.name == "configuration_residual")
        .expect("index");
    let mut p = m.defaults();
    let l = m.params.iter().position(|q| q.name == "l").expect("l");
    p[l] = 2.0;
    // on the circle of radius l the residual vanishes; off it, it does not
    let on = tapes
        .pack(&[2.0 * 0.6, 2.0 * 0.8, 0.3], &p, &[])
        .expect("pack");
    let off = tapes.pack(&[1.0, 1.0, 0.3], &p, &[]).expect("pack");
    assert!(tapes.outputs[i].eval(&on)[0].abs() < 1e-15);
    assert!((tapes.outputs[i].eval(&off)[0] - (2f64.sqrt() - 2.0)).abs() < 1e-15);
    // and q1' keeps the particle on the circle: q1 q1' + q2 q2' = 0
    let xd = tapes.xdot(&[1.2, 1.6, 0.3], &p, &[]).expect("xdot");
    assert!((1.2 * xd[0] + 1.6 * xd[1]).abs() < 1e-14);
}
