//! criterion benchmarks: `cargo bench`. The workloads are in
//! `kanegen::workload`, shared with `kanegen bench`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use kanegen::workload;
use kanegen_runtime::{Top, TopModel, TopParams};

fn derive(c: &mut Criterion) {
    c.bench_function("derive_bowl", |b| {
        b.iter(|| black_box(workload::derive_bowl()))
    });
    c.bench_function("emit_bowl", |b| b.iter(|| black_box(workload::emit_bowl())));
}

/// The build-script path (derive, CSE, emit, pretty-print) for the systems
/// of the scaling table, with and without the state Jacobian.
fn generation(c: &mut Criterion) {
    let mut g = c.benchmark_group("generation");
    g.sample_size(10);
    for name in ["pendulum:12", "pendulum:20", "bicycle"] {
        for jac in [false, true] {
            let id = format!("{name}{}", if jac { "+jacobian" } else { "" });
            g.bench_function(id, |b| {
                b.iter(|| black_box(workload::generate_system(name, jac)))
            });
        }
    }
    g.finish();
}

/// The Autolev reader: a generated 1,006-line file parsed, evaluated and
/// read into a model, and the bicycle's model file against the built-in
/// bicycle derived through the Rust API (issue 24's goals: the first under
/// 10 ms, the file within 2x of the API).
fn autolev(c: &mut Criterion) {
    let src = workload::autolev_1006_lines();
    let mut g = c.benchmark_group("autolev");
    g.bench_function("parse_1006_lines", |b| {
        b.iter(|| black_box(workload::autolev_parse(&src)))
    });
    g.bench_function("evaluate_1006_lines", |b| {
        b.iter(|| black_box(workload::autolev_evaluate(&src)))
    });
    g.bench_function("read_1006_lines", |b| {
        b.iter(|| black_box(workload::autolev_read("pendulum_12", &src)))
    });
    g.bench_function("bicycle_file", |b| {
        b.iter(|| black_box(workload::autolev_read("bicycle", workload::BICYCLE_AL)))
    });
    g.bench_function("bicycle_rust_api", |b| {
        b.iter(|| black_box(workload::bicycle_rust()))
    });
    g.finish();
}

fn xdot(c: &mut Criterion) {
    let states = workload::states();
    let p = TopParams::paper();
    let tape = Top::on_tape("bowl").expect("the bowl tape");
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

/// The 3x3 symmetric positive definite solve inside xdot: the unrolled LDLᵀ
/// the emitter inlines, the unrolled Cholesky of the tape path, nalgebra's
/// Cholesky on a stack `Matrix3`.
fn solve3(c: &mut Criterion) {
    use kanegen_codegen::top::{solve_ldlt3, solve_spd3};
    use nalgebra::{Matrix3, Vector3};
    let mats: Vec<([f64; 6], [f64; 3])> = workload::states()
        .iter()
        .map(|x| {
            let m = kanegen_systems::top::Bowl.mass_matrix(x, &TopParams::paper());
            let f = kanegen_systems::top::Bowl.forcing(x, &TopParams::paper(), 0.0);
            ([m[0][0], m[0][1], m[0][2], m[1][1], m[1][2], m[2][2]], f)
        })
        .collect();
    let mut g = c.benchmark_group("solve3");
    g.throughput(criterion::Throughput::Elements(mats.len() as u64));
    g.bench_function("ldlt_unrolled", |b| {
        b.iter(|| {
            mats.iter()
                .map(|(m, f)| solve_ldlt3(black_box(m), black_box(f))[0])
                .sum::<f64>()
        })
    });
    g.bench_function("cholesky_unrolled", |b| {
        b.iter(|| {
            mats.iter()
                .map(|(m, f)| solve_spd3(black_box(m), black_box(f)).map_or(0.0, |x| x[0]))
                .sum::<f64>()
        })
    });
    g.bench_function("nalgebra_cholesky", |b| {
        b.iter(|| {
            mats.iter()
                .map(|(m, f)| {
                    let m = black_box(m);
                    let a = Matrix3::new(m[0], m[1], m[2], m[1], m[3], m[4], m[2], m[4], m[5]);
                    a.cholesky()
                        .map_or(0.0, |ch| ch.solve(&Vector3::from(*black_box(f)))[0])
                })
                .sum::<f64>()
        })
    });
    g.finish();
}

fn simulate(c: &mut Criterion) {
    let mut g = c.benchmark_group("simulate");
    g.sample_size(20);
    g.bench_function("simulate_case3", |b| {
        b.iter(|| black_box(workload::simulate_case3()))
    });
    g.bench_function("powered_case3_rolling", |b| {
        b.iter(|| black_box(workload::powered_case3_rolling()))
    });
    g.bench_function("powered_case3_coulomb", |b| {
        b.iter(|| black_box(workload::powered_case3_coulomb()))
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
    targets = derive, generation, autolev, xdot, solve3, simulate
}
criterion_main!(benches);
