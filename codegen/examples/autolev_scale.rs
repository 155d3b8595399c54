//! Times the Autolev reader on a generated file of about 1,000 lines: an
//! n-link planar pendulum (six statements per link) followed by scalar
//! assignments and outputs, read into a model and its tapes. Prints the
//! line count and the time of each stage (no timing is asserted anywhere):
//!
//!     cargo run --release -p kanegen-codegen --example autolev_scale [LINKS] [EXTRA]

use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1);
    let links: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(12);
    let extra: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(920);
    let src = kanegen_codegen::autolev::generated::pendulum_file(links, extra);
    let lines = src.lines().count();
    // the size of what the assignments build: the graph and the largest sum
    let ws = kanegen_codegen::autolev::evaluate(&src).unwrap_or_else(|e| panic!("{e}"));
    let widest = (1..=extra)
        .filter_map(|k| match ws.get(&format!("e{k}")) {
            Some(kanegen_codegen::autolev::Item::Scalar(id)) => match ws.graph.node(*id) {
                kanegen_codegen::expr::Node::Add(_, t) => Some(t.len()),
                _ => None,
            },
            _ => None,
        })
        .max()
        .unwrap_or(0);
    println!(
        "evaluated: a graph of {} nodes, the widest E{{k}} a sum of {widest} terms",
        ws.graph.len()
    );
    let t0 = Instant::now();
    let n = kanegen_codegen::autolev::parse_only(&src).expect("parses");
    let t1 = Instant::now();
    let read = kanegen_codegen::autolev::read(&src).unwrap_or_else(|e| panic!("{e}"));
    let t2 = Instant::now();
    let tapes = read.model.tapes().expect("tapes");
    let t3 = Instant::now();
    let x = vec![0.1; read.model.n_state()];
    let xd = tapes.xdot(&x, &read.model.defaults(), &[]).expect("xdot");
    assert!(xd.iter().all(|v| v.is_finite()));
    println!(
        "{lines} lines, {n} statements, {links} links, state of {}",
        read.model.n_state()
    );
    println!("parse: {:.2} ms", (t1 - t0).as_secs_f64() * 1e3);
    println!(
        "read (parse + evaluate + Kane + model): {:.1} ms",
        (t2 - t1).as_secs_f64() * 1e3
    );
    println!("tapes: {:.1} ms", (t3 - t2).as_secs_f64() * 1e3);
}
