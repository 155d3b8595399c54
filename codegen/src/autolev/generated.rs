//! A generated model file for measuring the reader at scale (the
//! `autolev_scale` example and the `autolev` group of `cargo bench`): an
//! n-link planar pendulum, six statements per link, followed by scalar
//! assignments that each use the one before, a kinematic vector and the
//! trigonometric functions, and their outputs.

use std::fmt::Write as _;

/// The file of an n-link pendulum (`links` ≥ 1) and `extra` assignments:
/// 6 `links` + `extra` + 14 lines (12 links and 920 assignments: 1,006).
pub fn pendulum_file(links: usize, extra: usize) -> String {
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
