//! Runs the `simulate_case3` workload N times (default 1) and prints the
//! fastest and the median run in ms: for A/B comparisons of two builds on
//! this noisy machine, and for profilers that count instructions
//! (`valgrind --tool=callgrind`), which are stable where wall time is not.
fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let mut ms = Vec::with_capacity(n);
    for _ in 0..n {
        let t = std::time::Instant::now();
        std::hint::black_box(kanegen::workload::simulate_case3());
        ms.push(t.elapsed().as_secs_f64() * 1e3);
    }
    ms.sort_by(f64::total_cmp);
    println!("min {:.3} ms, median {:.3} ms", ms[0], ms[n / 2]);
}
