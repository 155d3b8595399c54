//! Times the Autolev reader on a generated file of about 1,000 lines: an
//! n-link planar pendulum (six statements per link) followed by scalar
//! assignments and outputs, read into a model and its tapes. Prints the
//! line count and the time of each stage (no timing is asserted anywhere):
//!
//!     cargo run --release -p kanegen-codegen --example autolev_scale [LINKS] [EXTRA]

use std::fmt::Write as _;
use std::time::Instant;

fn file(links: usize, extra: usize) -> String {
    let mut s = String::new();
    s.push_str("% generated: an n-link pendulum\nNEWTONIAN N\nPOINT O\nCONSTANTS G, L+, M+\n");
    let _ = writeln!(s, "MOTIONVARIABLES' Q{{{links}}}', U{{{links}}}'");
    let _ = writeln!(s, "FRAMES A{{{links}}}");
    let _ = writeln!(s, "PARTICLES P{{{links}}}");
    s.push_str("V_O_N> = 0>\n");
    for i in 1..=links {
        let prev = if i == 1 {
            "O".to_string()
        } else {
            format!("P{}", i - 1)
        };
        let _ = writeln!(s, "SIMPROT(N, A{i}, 3, Q{i})");
        let _ = writeln!(s, "W_A{i}_N> = U{i}*N3>");
        let _ = writeln!(s, "P_{prev}_P{i}> = L*A{i}1>");
        let _ = writeln!(s, "V2PTS(N, A{i}, {prev}, P{i})");
        let _ = writeln!(s, "MASS P{i} = M");
        let _ = writeln!(s, "Q{i}' = U{i}");
    }
    s.push_str("GRAVITY(G*N1>)\nZERO = FR() + FRSTAR()\nKANE()\n");
    s.push_str("E0 = KE()\n");
    for k in 1..=extra {
        let i = (k % links) + 1;
        let _ = writeln!(
            s,
            "E{k} = E{}*0.5 + SIN(Q{i})*COS(Q{i}) - DOT(P_O_P{i}>, N1>)",
            k - 1
        );
    }
    let _ = writeln!(s, "OUTPUT E0, E{extra}");
    s.push_str("INPUT G = 9.81, L = 1, M = 1, TFINAL = 1\n");
    s
}

fn main() {
    let mut args = std::env::args().skip(1);
    let links: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(12);
    let extra: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(920);
    let src = file(links, extra);
    let lines = src.lines().count();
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
