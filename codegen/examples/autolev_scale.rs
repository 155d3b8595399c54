//! Times the Autolev reader on a generated file of about 1,000 lines: an
//! n-link planar pendulum (six statements per link) followed by scalar
//! assignments and outputs, read into a model and its tapes. Prints the
//! line count and the time of each stage (no timing is asserted anywhere):
//!
//!     cargo run --release -p kanegen-codegen --example autolev_scale [LINKS] [EXTRA] [REPS]
//!
//! With REPS > 1 each stage is repeated and the best time printed (the
//! first call of a process pays for page faults and cold caches).

use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1);
    let links: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(12);
    let extra: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(920);
    let reps: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(1).max(1);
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
    // best of `reps` for each stage
    let best = |f: &mut dyn FnMut()| {
        (0..reps)
            .map(|_| {
                let t = Instant::now();
                f();
                t.elapsed().as_secs_f64() * 1e3
            })
            .fold(f64::INFINITY, f64::min)
    };
    let mut n = 0;
    let parse_ms = best(&mut || n = kanegen_codegen::autolev::parse_only(&src).expect("parses"));
    let eval_ms = best(&mut || {
        std::hint::black_box(kanegen_codegen::autolev::evaluate(&src).expect("evaluates"));
    });
    let mut read = None;
    let read_ms = best(&mut || read = Some(kanegen_codegen::autolev::read(&src).expect("reads")));
    let read = read.expect("read at least once");
    let mut tapes = None;
    let tapes_ms = best(&mut || tapes = Some(read.model.tapes().expect("tapes")));
    let tapes = tapes.expect("tapes at least once");
    let x = vec![0.1; read.model.n_state()];
    let xd = tapes.xdot(&x, &read.model.defaults(), &[]).expect("xdot");
    assert!(xd.iter().all(|v| v.is_finite()));
    println!(
        "{lines} lines, {n} statements, {links} links, state of {}",
        read.model.n_state()
    );
    println!("best of {reps}:");
    println!("parse: {parse_ms:.2} ms");
    println!("parse + evaluate: {eval_ms:.2} ms");
    println!("read (parse + evaluate + Kane + model): {read_ms:.1} ms");
    println!("tapes: {tapes_ms:.1} ms");
}
