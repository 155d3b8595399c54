//! Where the looped LDLᵀ solve overtakes the unrolled one: `cargo bench
//! --bench solve_crossover`. The emitted `xdot` solves M u̇ = f unrolled up
//! to `kanegen_codegen::emit::UNROLL_MAX` speeds and by loops over stack
//! arrays beyond; `build.rs` emits both forms as stand-alone functions
//! (`kanegen_codegen::emit::solve_fn`) for the sizes in `gen::SIZES`, and
//! this times them on the same random symmetric positive definite matrices
//! (a batch of [`BATCH`] per iteration, so the figure is per solve with
//! fresh data; inputs go through `black_box`).
//!
//! Before timing, both forms are checked against each other and for the
//! residual ‖M w − f‖ on every matrix.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};

#[cfg(not(clippy))]
#[allow(dead_code, clippy::all)]
mod generated {
    include!(concat!(env!("OUT_DIR"), "/solve_crossover.rs"));
}

/// Under clippy the generated solves are replaced by stubs of the same
/// signatures: clippy spent over 20 minutes of CPU on the 3,000 generated
/// lines here (the emitter that writes them is linted in kanegen-codegen).
#[cfg(clippy)]
mod generated {
    macro_rules! stubs {
        ($($n:literal => $u:ident, $l:ident;)*) => {
            $(
                pub fn $u(_: &[f64; $n * ($n + 1) / 2], f: &[f64; $n]) -> [f64; $n] {
                    *f
                }
                pub fn $l(_: &[f64; $n * ($n + 1) / 2], f: &[f64; $n]) -> [f64; $n] {
                    *f
                }
            )*
            pub const SIZES: [usize; 7] = [$($n),*];
        };
    }
    stubs! {
        2 => ldlt_unrolled_2, ldlt_looped_2;
        4 => ldlt_unrolled_4, ldlt_looped_4;
        6 => ldlt_unrolled_6, ldlt_looped_6;
        8 => ldlt_unrolled_8, ldlt_looped_8;
        12 => ldlt_unrolled_12, ldlt_looped_12;
        16 => ldlt_unrolled_16, ldlt_looped_16;
        21 => ldlt_unrolled_21, ldlt_looped_21;
    }
}

/// Matrices per iteration.
const BATCH: usize = 64;

/// xorshift64*, uniform in [-1, 1).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let v = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d);
        (v >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// One system: packed upper triangle by rows, dense M, f.
type System = (Vec<f64>, Vec<Vec<f64>>, Vec<f64>);

/// One system with fixed sizes: packed M, f, dense M.
type Fixed<const P: usize, const N: usize> = ([f64; P], [f64; N], Vec<Vec<f64>>);

/// `BATCH` random SPD systems of size `n` (M = B Bᵀ + n I).
fn systems(n: usize, seed: u64) -> Vec<System> {
    let mut rng = Rng(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1);
    (0..BATCH)
        .map(|_| {
            let b: Vec<Vec<f64>> = (0..n)
                .map(|_| (0..n).map(|_| rng.next()).collect())
                .collect();
            let m: Vec<Vec<f64>> = (0..n)
                .map(|i| {
                    (0..n)
                        .map(|j| {
                            let s: f64 = (0..n).map(|k| b[i][k] * b[j][k]).sum();
                            s + if i == j { n as f64 } else { 0.0 }
                        })
                        .collect()
                })
                .collect();
            let packed = (0..n).flat_map(|r| m[r][r..].to_vec()).collect();
            let f = (0..n).map(|_| rng.next()).collect();
            (packed, m, f)
        })
        .collect()
}

macro_rules! sizes {
    ($group:expr, $( $n:literal => $unrolled:ident, $looped:ident );* $(;)?) => {{
        let mut seen = Vec::new();
        $(
            seen.push($n);
            bench_size::<$n, { $n * ($n + 1) / 2 }>(
                $group,
                generated::$unrolled,
                generated::$looped,
            );
        )*
        assert_eq!(seen, generated::SIZES, "the bench and build.rs disagree on the sizes");
    }};
}

fn bench_size<const N: usize, const P: usize>(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    unrolled: impl Fn(&[f64; P], &[f64; N]) -> [f64; N] + Copy,
    looped: impl Fn(&[f64; P], &[f64; N]) -> [f64; N] + Copy,
) {
    let data: Vec<Fixed<P, N>> = systems(N, N as u64)
        .into_iter()
        .map(|(a, m, f)| (a.try_into().unwrap(), f.try_into().unwrap(), m))
        .collect();
    // both forms agree and solve the system
    for (a, f, m) in &data {
        let (wu, wl) = (unrolled(a, f), looped(a, f));
        for i in 0..N {
            let r: f64 = (0..N).map(|j| m[i][j] * wu[j]).sum::<f64>() - f[i];
            assert!(r.abs() < 1e-10, "n = {N}: residual {r}");
            assert!(
                (wu[i] - wl[i]).abs() <= 1e-12 * (1.0 + wu[i].abs()),
                "n = {N}: unrolled {} vs looped {}",
                wu[i],
                wl[i]
            );
        }
    }
    group.throughput(Throughput::Elements(BATCH as u64));
    time(group, "unrolled", &data, unrolled);
    time(group, "looped", &data, looped);
}

/// Times one form (generic over the function, so the call can be inlined
/// as in `xdot`).
fn time<const N: usize, const P: usize, F: Fn(&[f64; P], &[f64; N]) -> [f64; N]>(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    data: &[Fixed<P, N>],
    solve: F,
) {
    group.bench_with_input(BenchmarkId::new(name, N), data, |b, data| {
        b.iter(|| {
            let mut acc = 0.0;
            for (a, f, _) in data {
                acc += solve(black_box(a), black_box(f))[0];
            }
            acc
        })
    });
}

fn crossover(c: &mut Criterion) {
    let mut group = c.benchmark_group("ldlt_solve");
    group
        .warm_up_time(Duration::from_millis(700))
        .measurement_time(Duration::from_secs(2))
        .sample_size(40);
    sizes!(&mut group,
        2 => ldlt_unrolled_2, ldlt_looped_2;
        4 => ldlt_unrolled_4, ldlt_looped_4;
        6 => ldlt_unrolled_6, ldlt_looped_6;
        8 => ldlt_unrolled_8, ldlt_looped_8;
        12 => ldlt_unrolled_12, ldlt_looped_12;
        16 => ldlt_unrolled_16, ldlt_looped_16;
        21 => ldlt_unrolled_21, ldlt_looped_21;
    );
    group.finish();
}

criterion_group!(benches, crossover);
criterion_main!(benches);
