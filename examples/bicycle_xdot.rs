//! Times the compiled bicycle's `xdot` (emitted by `build.rs`): the median
//! of 5 runs of 10⁶ calls over 1,024 varied states, results accumulated so
//! the calls are not optimised away. Run with
//! `cargo run --release --example bicycle_xdot`.

use std::hint::black_box;
use std::time::Instant;

use kanegen_systems::generated::bicycle;

fn main() {
    let p = bicycle::PARAMS.map(|q| q.1);
    let states: Vec<[f64; 11]> = (0..1024)
        .map(|i| {
            let s = i as f64 / 1024.0;
            [
                0.1 * s,
                -0.2 * s,
                0.3 - s,
                0.2 * (s - 0.5),
                -1e-3 * s,
                0.3 * (0.5 - s),
                s,
                -s,
                0.5 - s,
                s - 0.4,
                2.0 + 4.0 * s,
            ]
        })
        .collect();
    let n = 1_000_000;
    let mut runs = Vec::new();
    let mut acc = 0.0;
    for _ in 0..5 {
        let t = Instant::now();
        for k in 0..n {
            let xd = bicycle::xdot(black_box(&states[k % 1024]), &p, &[0.0, 0.0]);
            acc += xd[8] + xd[9] + xd[10];
        }
        runs.push(t.elapsed().as_secs_f64() / n as f64 * 1e9);
    }
    runs.sort_by(f64::total_cmp);
    println!(
        "compiled bicycle xdot: median {:.0} ns per call (runs {:?} ns); checksum {acc:e}",
        runs[2],
        runs.iter().map(|r| r.round()).collect::<Vec<_>>(),
    );
}
