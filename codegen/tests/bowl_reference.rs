//! The bowl's state derivative against independent SymPy values
//! (KanesMethod on the same system, PAPER_PARAMS, τ = 0), and the size of the
//! emitted `xdot`.

// the SymPy values are kept digit for digit as printed (17 significant digits)
#![allow(clippy::excessive_precision)]

use kanegen_codegen::top::{PAPER_PARAMS, model_on};

/// (state, xdot) pairs computed with SymPy.
const SYMPY: [([f64; 8], [f64; 8]); 3] = [
    (
        [1.5, 0.0, 0.05, 0.0, 0.0, 0.0, 0.0, 314.0],
        [
            -1.0041564481537206,
            -0.42475531524187254,
            0.0,
            0.0,
            314.0,
            43.358317107340753,
            -1.5225896870841311,
            0.055791129786167522,
        ],
    ),
    (
        [0.5, 1.0, -0.01, 0.033, 0.2, 0.025, -0.011, 314.0],
        [
            0.3834339141873388,
            -0.75626356842145481,
            0.025,
            -0.011,
            314.0,
            -6.3124379059942175,
            31.999540965514321,
            0.20654462020009859,
        ],
    ),
    (
        [2.0, -0.7, 0.3, -0.2, 1.0, 1.5, -2.0, 150.0],
        [
            -2.9616384870546697,
            1.6408582645572671,
            1.5,
            -2.0,
            150.0,
            396.01418108859747,
            -69.624230873020906,
            88.821161332063056,
        ],
    ),
];

#[test]
fn bowl_xdot_matches_sympy() {
    let model = model_on("bowl").unwrap().tapes().unwrap();
    for (x, want) in SYMPY {
        let got = model.xdot(&x, &PAPER_PARAMS, &[0.0]).unwrap();
        for k in 0..8 {
            let err = (got[k] - want[k]).abs();
            assert!(
                err <= 1e-12 * want[k].abs(),
                "state {x:?}, component {k}: {} vs SymPy {} (relative {})",
                got[k],
                want[k],
                err / want[k].abs().max(f64::MIN_POSITIVE)
            );
        }
    }
}

#[test]
fn bowl_emitted_xdot_is_small() {
    let g = kanegen_codegen::emit::model_items(
        &model_on("bowl").unwrap(),
        &kanegen_codegen::emit::EmitOptions::runtime(),
    )
    .unwrap();
    eprintln!(
        "bowl xdot: {} ops, {} temporaries",
        g.stats.ops, g.stats.temporaries
    );
    assert!(g.stats.ops <= 300, "bowl xdot has {} ops", g.stats.ops);
}
