//! criterion benchmarks: `cargo bench`. The workloads are in
//! `kanegen::workload`, shared with `kanegen bench`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use kanegen::workload;
use kanegen_runtime::{TapeTop, TopParams};

fn derive(c: &mut Criterion) {
    c.bench_function("derive_bowl", |b| {
        b.iter(|| black_box(workload::derive_bowl()))
    });
    c.bench_function("emit_bowl", |b| b.iter(|| black_box(workload::emit_bowl())));
}

fn xdot(c: &mut Criterion) {
    let states = workload::states();
    let p = TopParams::paper();
    let tape = TapeTop::new("bowl").expect("the bowl tape");
    let mut g = c.benchmark_group("xdot_bowl");
    g.throughput(criterion::Throughput::Elements(states.len() as u64));
    g.bench_function("compiled", |b| {
        b.iter(|| workload::xdot_compiled(&states, &p))
    });
    g.bench_function("tape", |b| {
        b.iter(|| workload::xdot_tape(&tape, &states, &p))
    });
    g.bench_function("eq40", |b| b.iter(|| workload::xdot_eq40(&states, &p)));
    g.finish();
}

fn simulate(c: &mut Criterion) {
    let mut g = c.benchmark_group("simulate");
    g.sample_size(20);
    g.bench_function("simulate_case3", |b| {
        b.iter(|| black_box(workload::simulate_case3()))
    });
    g.finish();
    let mut g = c.benchmark_group("sweep_64");
    g.sample_size(10);
    g.bench_function("1_thread", |b| b.iter(|| black_box(workload::sweep_64(1))));
    g.bench_function("2_threads", |b| b.iter(|| black_box(workload::sweep_64(2))));
    g.finish();
}

criterion_group! {
    name = benches;
    // no plots: criterion's plotters backend needs system fonts
    config = Criterion::default().without_plots();
    targets = derive, xdot, simulate
}
criterion_main!(benches);
