//! The benchmark workloads, shared by the criterion benches (`cargo bench`)
//! and the quick in-process `kanegen bench`, so both time the same thing.

use std::hint::black_box;

use kanegen_runtime::cases::case;
use kanegen_runtime::simulate::{Powered, SimConfig, simulate};
use kanegen_runtime::{Top, TopModel, TopParams, eq40};
use rayon::prelude::*;

use kanegen_systems::top::Bowl;

/// Derive the top's Kane equations and bind the bowl (no lowering).
pub fn derive_bowl() -> usize {
    let mut top = kanegen_codegen::top::TopDerivation::derive().expect("the top derives");
    let h = kanegen_codegen::surface::parse_str(
        &mut top.graph,
        kanegen_codegen::surface::builtin("bowl").unwrap_or("0"),
    )
    .expect("the bowl parses");
    let out = top.bind_surface(h);
    top.graph.dag_size(&out.dynamics())
}

/// Derive, lower and emit the bowl's module.
pub fn emit_bowl() -> usize {
    kanegen_codegen::top::model_on("bowl")
        .ok()
        .and_then(|m| {
            kanegen_codegen::emit::model_items(&m, &kanegen_codegen::emit::EmitOptions::runtime())
                .ok()
        })
        .map_or(0, |g| g.stats.ops)
}

/// What a build script does for a built-in system (`pendulum:N`,
/// `bicycle`, `rolling_disk`): derive, lower, emit (the Jacobian too unless
/// `jacobian` is false) and the file's text; returns its length.
pub fn generate_system(name: &str, jacobian: bool) -> usize {
    use kanegen_codegen::emit::{self, EmitOptions};
    let model = match kanegen_systems::model(name) {
        Ok(m) => m,
        Err(_) => return 0,
    };
    let opts = EmitOptions {
        jacobian_max_ops: if jacobian { None } else { Some(0) },
        ..EmitOptions::runtime()
    };
    emit::model_module(&model, &opts).map_or(0, |(code, _)| {
        emit::file_text(&code, &format!("model: {}", model.name)).len()
    })
}

/// The Autolev model file of the bicycle (`models/bicycle.al`).
pub const BICYCLE_AL: &str = include_str!("../models/bicycle.al");

/// SymPy's chaos pendulum test example (BSD licence: the notice is beside
/// it in `codegen/tests/data/autolev/LICENSE-sympy`), a 4-state model file
/// for `kanegen bench`'s whole-process comparison with a built-in system.
pub const CHAOS_PENDULUM_AL: &str = include_str!("../codegen/tests/data/autolev/chaos_pendulum.al");

/// The generated 1,006-line model file of the reader's scale measurement
/// (a 12-link pendulum and 920 assignments,
/// [`kanegen_codegen::autolev::generated::pendulum_file`]).
pub fn autolev_1006_lines() -> String {
    kanegen_codegen::autolev::generated::pendulum_file(12, 920)
}

/// Lex and parse a model file; the number of statements.
pub fn autolev_parse(src: &str) -> usize {
    kanegen_codegen::autolev::parse_only(src).expect("the file parses")
}

/// Parse and evaluate a model file (its assignments, no equations of
/// motion); the number of names it assigns.
pub fn autolev_evaluate(src: &str) -> usize {
    kanegen_codegen::autolev::evaluate(src)
        .expect("the file evaluates")
        .names()
        .len()
}

/// Read a model file into a model (parse, evaluate, Kane's method, the
/// model builder); the size of the model's graph.
pub fn autolev_read(name: &str, src: &str) -> usize {
    kanegen_codegen::autolev::read_named(name, src)
        .expect("the file reads")
        .model
        .graph
        .len()
}

/// The built-in bicycle through the Rust API (`systems::bicycle`: frames,
/// Kane's method, the model builder); the size of the model's graph.
pub fn bicycle_rust() -> usize {
    kanegen_codegen::systems::bicycle()
        .expect("the bicycle derives")
        .graph
        .len()
}

/// 64 states on the bowl, spread over the region the top visits.
pub fn states() -> Vec<[f64; 8]> {
    (0..64)
        .map(|k| {
            let a = k as f64 * 0.7;
            let r = 0.3 + 2.5 * ((k * 37 % 64) as f64 / 64.0);
            [
                r * a.cos(),
                r * a.sin(),
                0.05 * (1.3 * a).sin(),
                0.04 * (0.9 * a).cos(),
                a,
                0.5 * a.sin(),
                -0.4 * a.cos(),
                314.0 - k as f64,
            ]
        })
        .collect()
}

/// One pass of compiled xdot over `states`.
pub fn xdot_compiled(states: &[[f64; 8]], p: &TopParams) -> f64 {
    states
        .iter()
        .map(|x| black_box(Bowl.xdot(black_box(x), p, 0.0))[5])
        .sum()
}

/// One pass of compiled xdot over `states` where each call waits for the
/// one before: its state is the next state plus 1e-30 times the previous
/// derivative (the same states to the last bit in practice, but a data
/// dependence), as an integrator's stages do. [`xdot_compiled`] lets the
/// processor overlap independent calls; this measures the latency a stage
/// of a step pays.
pub fn xdot_chained(states: &[[f64; 8]], p: &TopParams) -> f64 {
    let mut prev = [0.0f64; 8];
    for x in states {
        let mut y = *x;
        for (yi, d) in y.iter_mut().zip(&prev) {
            *yi += 1e-30 * d;
        }
        prev = Bowl.xdot(black_box(&y), p, 0.0);
    }
    prev[5]
}

/// One pass of tape xdot over `states`.
pub fn xdot_tape(tape: &Top, states: &[[f64; 8]], p: &TopParams) -> f64 {
    states
        .iter()
        .map(|x| black_box(tape.xdot(black_box(x), p, 0.0))[5])
        .sum()
}

/// One pass of the eq. (40) model over `states`.
pub fn xdot_eq40(states: &[[f64; 8]], p: &TopParams) -> f64 {
    states
        .iter()
        .map(|x| black_box(eq40::xdot_as_printed(&Bowl, black_box(x), p, 0.0))[5])
        .sum()
}

/// 30 s of unpowered Case 3, DOP853 at rtol = atol = 1e-10, compiled bowl.
pub fn simulate_case3() -> usize {
    let c = case(3).expect("case 3");
    let tr = simulate(&Bowl, c.x0, 30.0, &SimConfig::default()).expect("case 3 runs");
    tr.stats.accepted
}

/// Powered Case 3 over 30 s, rolling (the paper's contact), steps taken.
pub fn powered_case3_rolling() -> usize {
    let c = case(3).expect("case 3");
    let cfg = SimConfig {
        powered: Some(Powered::paper()),
        ..SimConfig::default()
    };
    simulate(&Bowl, c.x0, 30.0, &cfg)
        .expect("powered case 3 runs")
        .stats
        .accepted
}

/// Powered Case 3 over 30 s as `kanegen simulate --case 3 --powered`
/// runs it (with the energy column), every step's row handed to an output
/// stream ([`crate::output::OutStream::records`]) on `out` (a `.csv` or
/// `.parquet` path, written and committed), or to no stream at all with
/// `None` (the in-process run); rows written.
pub fn powered_case3_written(out: Option<&std::path::Path>) -> usize {
    use crate::cmd::simulate::{TOP_HEADER, top_values};
    let c = case(3).expect("case 3");
    let cfg = SimConfig {
        powered: Some(Powered::paper()),
        ..SimConfig::default()
    };
    let stream = out.map(|p| {
        let s = crate::output::OutStream::open(Some(p), "--out", crate::output::Target::Atomic)
            .expect("an output file");
        s.write(TOP_HEADER.as_bytes());
        s
    });
    let (mut block, mut rows) = (Vec::with_capacity(8192), 0usize);
    kanegen_runtime::simulate::simulate_into(&Bowl, c.x0, 30.0, &cfg, &mut |r| {
        block.extend(top_values(&r));
        rows += 1;
        if block.len() >= 8184 {
            if let Some(s) = &stream {
                s.records(&block, 12);
            }
            black_box(&block);
            block.clear();
        }
    })
    .expect("powered case 3 runs");
    if let Some(s) = stream {
        s.records(&block, 12);
        s.commit().expect("the output is written");
    }
    rows
}

/// Powered Case 3 over 30 s with Coulomb friction (μs 0.3, μk 0.25; it
/// slides for 0.1 s), the compiled rolling and sliding tops, steps taken.
pub fn powered_case3_coulomb() -> usize {
    use kanegen_runtime::coulomb::{self, Friction};
    let c = case(3).expect("case 3");
    let cfg = SimConfig {
        powered: Some(Powered::paper()),
        ..SimConfig::default()
    };
    let sliding = kanegen_systems::generated::top_sliding_bowl::TopSliding;
    let x0 = coulomb::rolling_to_sliding_state(&Bowl, &c.x0, &cfg.params);
    let friction = Friction {
        mu_s: 0.3,
        mu_k: 0.25,
    };
    coulomb::simulate_coulomb(&Bowl, &sliding, x0, 30.0, &cfg, friction, &mut |r| {
        black_box(r);
    })
    .expect("powered case 3 with Coulomb friction runs")
    .stats
    .accepted
}

/// The settings of the `sweep_64` runs: powered, no energy column.
pub fn sweep_64_config() -> SimConfig {
    SimConfig {
        powered: Some(Powered::paper()),
        energy: false,
        ..SimConfig::default()
    }
}

/// Start `k` (0..64) of `sweep_64`: Case 3 with q1 from 0.8 to 2.8 cm.
pub fn sweep_64_start(k: usize) -> [f64; 8] {
    let mut x = case(3).expect("case 3").x0;
    x[0] = 0.8 + 2.0 * k as f64 / 63.0;
    x
}

/// 64 powered runs of 10 s from perturbed Case 3 states on `threads` threads.
pub fn sweep_64(threads: usize) -> usize {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a thread pool");
    let cfg = sweep_64_config();
    pool.install(|| {
        (0..64)
            .into_par_iter()
            // one task per run, as in `kanegen sweep`
            .with_max_len(1)
            .map(|k| {
                let mut steps = 0;
                let x = sweep_64_start(k);
                let _ = kanegen_runtime::simulate::simulate_into(&Bowl, x, 10.0, &cfg, &mut |_| {
                    steps += 1
                });
                steps
            })
            .sum()
    })
}

/// `sweep_64` on `threads` threads, each worker taking the next run from a
/// shared counter as `kanegen sweep` does: (wall seconds, the sum of the
/// runs' own seconds, the sum of their evaluations of the equations of
/// motion).
pub fn sweep_64_timed(threads: usize) -> (f64, f64, usize) {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let cfg = sweep_64_config();
    let next = AtomicUsize::new(0);
    let t0 = std::time::Instant::now();
    let (busy, evals) = std::thread::scope(|s| {
        let hs: Vec<_> = (0..threads)
            .map(|_| {
                s.spawn(|| {
                    let (mut busy, mut evals) = (0.0, 0);
                    loop {
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        if k >= 64 {
                            break (busy, evals);
                        }
                        let t = std::time::Instant::now();
                        if let Ok(tr) = kanegen_runtime::simulate::simulate_into(
                            &Bowl,
                            sweep_64_start(k),
                            10.0,
                            &cfg,
                            &mut |_| {},
                        ) {
                            evals += tr.stats.evaluations;
                        }
                        busy += t.elapsed().as_secs_f64();
                    }
                })
            })
            .collect();
        hs.into_iter()
            .map(|h| h.join().unwrap_or((0.0, 0)))
            .fold((0.0, 0), |a, b| (a.0 + b.0, a.1 + b.1))
    });
    (t0.elapsed().as_secs_f64(), busy, evals)
}

/// The machine's own parallel ceiling: `threads` copies of a fixed
/// floating-point loop with no shared data, each on its own thread. The
/// ratio 2 × time(1 copy) / time(2 copies on 2 threads) is the best speedup
/// any workload can get from the second core here.
pub fn spin(threads: usize) -> f64 {
    let work = || {
        let mut s = 0.0f64;
        for i in 0..20_000_000u64 {
            s += (black_box(i) as f64 * 1e-9).sin();
        }
        s
    };
    std::thread::scope(|sc| {
        let h: Vec<_> = (0..threads).map(|_| sc.spawn(work)).collect();
        h.into_iter().map(|h| h.join().unwrap_or(0.0)).sum()
    })
}
