//! Deterministic work counts of generation, pinned, so that a change that
//! makes the code generator do twice the work fails here (timings live in
//! the benchmarks: `cargo bench --bench generation`,
//! `cargo run --release --example scaling`).
//!
//! Per system: the nodes of its graph after the derivation, the nodes
//! [`Graph::diff`] looked at while deriving it, the lowering's work on the
//! equations ([`LoweringWork`]: the factored workspace plus the product and
//! sum operands before pair sharing), and the same two for the state
//! Jacobian (the differentiation's node visits and the lowering's work).
//! Each must stay within a factor of 1.5 of the pinned count; a count that
//! falls below half of it fails too, so that an improvement re-pins the
//! baseline (update the table below with the printed counts).

use kanegen_codegen::expr::Graph;
use kanegen_codegen::jacobian::jacobian_exprs;
use kanegen_codegen::model::Model;
use kanegen_codegen::systems;
use kanegen_codegen::tape::{LoweringWork, Tape};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Work {
    nodes: u64,
    derive_diff: u64,
    lower: u64,
    jacobian_diff: u64,
    jacobian_lower: u64,
}

fn lowering(w: LoweringWork) -> u64 {
    (w.factored + w.plans) as u64
}

fn work(model: &Model) -> Work {
    let (_, eq) =
        Tape::build_measured(&model.graph, &model.tape_inputs(), &model.dynamics()).unwrap();
    let mut g: Graph = model.graph.clone();
    let before = g.diff_work();
    let outs = jacobian_exprs(&mut g, model, &model.state);
    let jacobian_diff = g.diff_work() - before;
    let (_, jac) = Tape::build_measured(&g, &model.tape_inputs(), &outs).unwrap();
    Work {
        nodes: model.graph.len() as u64,
        derive_diff: model.graph.diff_work(),
        lower: lowering(eq),
        jacobian_diff,
        jacobian_lower: lowering(jac),
    }
}

fn check(name: &str, got: Work, pinned: Work) {
    let pairs = [
        ("graph nodes", got.nodes, pinned.nodes),
        (
            "derivation's diff visits",
            got.derive_diff,
            pinned.derive_diff,
        ),
        ("equations' lowering", got.lower, pinned.lower),
        (
            "Jacobian's diff visits",
            got.jacobian_diff,
            pinned.jacobian_diff,
        ),
        (
            "Jacobian's lowering",
            got.jacobian_lower,
            pinned.jacobian_lower,
        ),
    ];
    for (what, g, p) in pairs {
        assert!(
            2 * g <= 3 * p.max(1),
            "{name}: {what} {g} is more than 1.5 times the pinned {p} (all: {got:?})"
        );
        assert!(
            2 * g >= p,
            "{name}: {what} {g} is less than half the pinned {p}: re-pin (all: {got:?})"
        );
    }
}

#[test]
fn pendulum_generation_work_is_pinned() {
    for (n, pinned) in [
        (4, PENDULUM_4),
        (8, PENDULUM_8),
        (12, PENDULUM_12),
        (20, PENDULUM_20),
    ] {
        let m = systems::pendulum(n).unwrap();
        let w = work(&m);
        println!("pendulum {n}: {w:?}");
        check(&format!("pendulum {n}"), w, pinned);
    }
}

#[test]
fn bowl_top_and_bicycle_generation_work_is_pinned() {
    let top = kanegen_codegen::top::model_on("bowl").unwrap();
    let w = work(&top);
    println!("top on the bowl: {w:?}");
    check("top on the bowl", w, TOP_BOWL);
    let b = systems::bicycle().unwrap();
    let w = work(&b);
    println!("bicycle: {w:?}");
    check("bicycle", w, BICYCLE);
}

/// The work grows about as the DAG does (N² for the pendulum's dense mass
/// matrix; N³ for its Jacobian, N² entries times N states): from N = 10 to
/// N = 20 no count may grow more than 2^3.5 (Jacobian) or 2^2.7 (the rest).
#[test]
fn pendulum_generation_work_grows_polynomially() {
    let (a, b) = (
        work(&systems::pendulum(10).unwrap()),
        work(&systems::pendulum(20).unwrap()),
    );
    let r = |x: u64, y: u64| y as f64 / x as f64;
    for (what, ratio, limit) in [
        ("nodes", r(a.nodes, b.nodes), 2f64.powf(2.7)),
        (
            "derivation diff",
            r(a.derive_diff, b.derive_diff),
            2f64.powf(2.7),
        ),
        ("lowering", r(a.lower, b.lower), 2f64.powf(2.7)),
        (
            "Jacobian diff",
            r(a.jacobian_diff, b.jacobian_diff),
            2f64.powf(3.5),
        ),
        (
            "Jacobian lowering",
            r(a.jacobian_lower, b.jacobian_lower),
            2f64.powf(3.5),
        ),
    ] {
        assert!(
            ratio <= limit,
            "{what}: N = 20 / N = 10 = {ratio:.2} > {limit:.2}"
        );
    }
}

// Pinned counts, measured at this file's commit (`cargo test -p kanegen-codegen --test generation_work -- --nocapture`
// prints them).
const PENDULUM_4: Work = Work {
    nodes: 302,
    derive_diff: 395,
    lower: 1792,
    jacobian_diff: 4140,
    jacobian_lower: 6517,
};
const PENDULUM_8: Work = Work {
    nodes: 950,
    derive_diff: 1683,
    lower: 7438,
    jacobian_diff: 28872,
    jacobian_lower: 34179,
};
const PENDULUM_12: Work = Work {
    nodes: 2078,
    derive_diff: 4251,
    lower: 18108,
    jacobian_diff: 97604,
    jacobian_lower: 93105,
};
const PENDULUM_20: Work = Work {
    nodes: 6286,
    derive_diff: 14763,
    lower: 59384,
    jacobian_diff: 491484,
    jacobian_lower: 344941,
};
const TOP_BOWL: Work = Work {
    nodes: 556,
    derive_diff: 491,
    lower: 2186,
    jacobian_diff: 3662,
    jacobian_lower: 19377,
};
const BICYCLE: Work = Work {
    nodes: 3600,
    derive_diff: 6117,
    lower: 47071,
    jacobian_diff: 74920,
    jacobian_lower: 426808,
};
