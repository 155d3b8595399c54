//! The work of evaluating a model file, counted deterministically (no
//! timing): the nodes the graph's hash-consing compares
//! (`Graph::intern_work`) per assignment of the generated file of
//! `autolev::generated::pendulum_file` stay the same at two sizes and
//! below a bound, so a hash that sends many sums to one chain, or a
//! re-evaluation that grows with the file, fails here.

use kanegen_codegen::autolev;

fn work(extra: usize) -> (u64, usize) {
    let src = autolev::generated::pendulum_file(12, extra);
    let ws = autolev::evaluate(&src).unwrap_or_else(|e| panic!("{e}"));
    (ws.graph.intern_work(), ws.graph.len())
}

#[test]
fn interning_work_per_line_is_flat_and_bounded() {
    let (w1, n1) = work(200);
    let (w2, _) = work(500);
    let (w3, n3) = work(800);
    // per added assignment, over the first and the second 300 added
    let (d1, d2) = ((w2 - w1) as f64 / 300.0, (w3 - w2) as f64 / 300.0);
    eprintln!(
        "intern comparisons: {w1} (200 assignments, {n1} nodes), {w2} (500), {w3} (800, {n3} nodes): {d1:.1} and {d2:.1} per added line"
    );
    // measured 47.9 per line (2026-12-20)
    assert!(d1 < 60.0 && d2 < 60.0, "{d1}, {d2} comparisons per line");
    // linear: the same work per line further down the file
    assert!((d2 / d1 - 1.0).abs() < 0.1, "{d1} vs {d2} per line");
    // the graph grows by a few nodes per line (measured 3.0)
    let nodes = (n3 - n1) as f64 / 600.0;
    assert!(nodes < 4.0, "{n1} -> {n3} nodes: {nodes} per line");
}
