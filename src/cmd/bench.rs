//! `kanegen bench`: a quick in-process version of the criterion benchmarks
//! (`cargo bench`), printing one JSON object. Timings are the best of a few
//! repetitions; compare ratios measured in one run on a noisy machine.

use std::time::Instant;

use kanegen_runtime::{Top, TopParams};

use super::CliError;
use crate::workload;

/// Arguments of `kanegen bench`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Print one JSON object (the default form is the same object, pretty-printed).
    #[arg(long)]
    pub json: bool,
}

/// Best wall time of `reps` calls of `f`, seconds.
fn best<T>(reps: usize, mut f: impl FnMut() -> T) -> f64 {
    (0..reps)
        .map(|_| {
            let t = Instant::now();
            std::hint::black_box(f());
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

/// Nanoseconds per state of a pass over `n` states, best of many passes.
fn per_call(n: usize, f: impl FnMut() -> f64) -> f64 {
    best(2000, f) * 1e9 / n as f64
}

/// Runs the command.
pub fn run(a: &Args) -> Result<(), CliError> {
    let generate = || -> Result<kanegen_codegen::emit::Stats, CliError> {
        let t0 = std::time::Instant::now();
        let m = kanegen_codegen::top::model_on("bowl").map_err(|e| CliError(e.to_string()))?;
        let derive_ms = t0.elapsed().as_secs_f64() * 1e3;
        let items =
            kanegen_codegen::emit::model_items(&m, &kanegen_codegen::emit::EmitOptions::runtime())
                .map_err(|e| CliError(e.to_string()))?;
        Ok(kanegen_codegen::emit::Stats {
            derive_ms,
            ..items.stats
        })
    };
    // generation timings: best of 20
    let mut s = generate()?;
    for _ in 0..20 {
        if let Ok(g) = generate() {
            s.derive_ms = s.derive_ms.min(g.derive_ms);
            s.cse_ms = s.cse_ms.min(g.cse_ms);
            s.emit_ms = s.emit_ms.min(g.emit_ms);
            s.jacobian_ms = s.jacobian_ms.min(g.jacobian_ms);
        }
    }
    // the build-script path of the scaling table's largest pendulum and of
    // the bicycle (derive, CSE, emit, the file's text), without and with the
    // Jacobian, best of 5
    let gen_ms = |name: &str, jac: bool| best(5, || workload::generate_system(name, jac)) * 1e3;
    let gen12 = gen_ms("pendulum:12", false);
    let gen12j = gen_ms("pendulum:12", true);
    let gen20 = gen_ms("pendulum:20", false);
    let gen20j = gen_ms("pendulum:20", true);
    let genb = gen_ms("bicycle", false);
    let genbj = gen_ms("bicycle", true);
    let states = workload::states();
    let p = TopParams::paper();
    let tape = Top::on_tape("bowl").map_err(|e| CliError(e.to_string()))?;
    let xdot_ns = per_call(states.len(), || workload::xdot_compiled(&states, &p));
    let chained_ns = per_call(states.len(), || workload::xdot_chained(&states, &p));
    let tape_ns = per_call(states.len(), || workload::xdot_tape(&tape, &states, &p));
    let eq40_ns = per_call(states.len(), || workload::xdot_eq40(&states, &p));
    // best of 40 (0.4 s in all): a burst of load from elsewhere lasts longer
    // than 15 runs of 10 ms
    let sim_ms = best(40, workload::simulate_case3) * 1e3;
    // one and two threads alternated, best of five each: on this shared
    // machine a burst of load from elsewhere then hits both sides alike
    let (mut sweep1, mut sweep2, mut spin1, mut spin2) =
        (f64::INFINITY, f64::INFINITY, f64::INFINITY, f64::INFINITY);
    for _ in 0..5 {
        sweep1 = sweep1.min(best(1, || workload::sweep_64(1)));
        sweep2 = sweep2.min(best(1, || workload::sweep_64(2)));
        spin1 = spin1.min(best(1, || workload::spin(1)));
        spin2 = spin2.min(best(1, || workload::spin(2)));
    }
    let ceiling = spin1 / spin2 * 2.0;
    // the contact models alternated, best of five each
    let (mut roll_ms, mut coul_ms) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..5 {
        roll_ms = roll_ms.min(best(1, workload::powered_case3_rolling) * 1e3);
        coul_ms = coul_ms.min(best(1, workload::powered_case3_coulomb) * 1e3);
    }
    // issue 26 item 3: powered Case 3 in process, every step's row to no
    // stream, to a CSV file, to a Parquet file; alternated, best of five
    let dir = std::env::temp_dir().join(format!("kanegen-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| CliError(e.to_string()))?;
    let (csv_path, pq_path) = (dir.join("case3.csv"), dir.join("case3.parquet"));
    let (mut rows_none, mut rows_csv, mut rows_pq) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
    for _ in 0..5 {
        rows_none = rows_none.min(best(1, || workload::powered_case3_written(None)) * 1e3);
        rows_csv = rows_csv.min(best(1, || workload::powered_case3_written(Some(&csv_path))) * 1e3);
        rows_pq = rows_pq.min(best(1, || workload::powered_case3_written(Some(&pq_path))) * 1e3);
    }
    let _ = std::fs::remove_dir_all(&dir);
    // items 2 and 4: sweep_64 through a shared counter (as `kanegen
    // sweep`), against its evaluation floor (evaluations x xdot_ns), and the
    // two threads' balance (busy / (2 x wall)); alternated, best of three
    let (mut c1, mut c2, mut balance, mut evals) = (f64::INFINITY, f64::INFINITY, 0.0f64, 0);
    for _ in 0..3 {
        let (w, _, e) = workload::sweep_64_timed(1);
        c1 = c1.min(w);
        evals = e;
        let (w, b, _) = workload::sweep_64_timed(2);
        c2 = c2.min(w);
        balance = balance.max(b / (2.0 * w));
    }
    let floor = evals as f64 * xdot_ns * 1e-9;
    let floor_chained = evals as f64 * chained_ns * 1e-9;
    // issue 24: the model-file reader on a generated 1,006-line file (best
    // of 20), the bicycle from its file against the Rust API (best of 10),
    // and `simulate --system chaos_pendulum.al` for 10 s against the
    // built-in of the same size from a tape (`pendulum:1 --tape`, 4
    // states), whole processes, alternated, best of five each
    let src = workload::autolev_1006_lines();
    let al_parse_ms = best(20, || workload::autolev_parse(&src)) * 1e3;
    let al_eval_ms = best(20, || workload::autolev_evaluate(&src)) * 1e3;
    let al_bicycle_ms = best(10, || {
        workload::autolev_read("bicycle", workload::BICYCLE_AL)
    }) * 1e3;
    let rust_bicycle_ms = best(10, workload::bicycle_rust) * 1e3;
    let (file_sim_ms, builtin_sim_ms) = model_file_vs_builtin()?;
    let j = serde_json::json!({
        "derive_ms": s.derive_ms,
        "cse_ms": s.cse_ms,
        "emit_ms": s.emit_ms,
        "jacobian_ms": s.jacobian_ms,
        "generate_pendulum12_ms": gen12,
        "generate_pendulum12_jacobian_ms": gen12j,
        "generate_pendulum20_ms": gen20,
        "generate_pendulum20_jacobian_ms": gen20j,
        "generate_bicycle_ms": genb,
        "generate_bicycle_jacobian_ms": genbj,
        "ops": s.ops,
        "temporaries": s.temporaries,
        "xdot_ns": xdot_ns,
        "tape_ns": tape_ns,
        "eq40_ns": eq40_ns,
        "simulate_case3_ms": sim_ms,
        "powered_case3_rolling_ms": roll_ms,
        "powered_case3_coulomb_ms": coul_ms,
        "coulomb_over_rolling": coul_ms / roll_ms,
        "sweep_1thread_s": sweep1,
        "sweep_2thread_s": sweep2,
        "sweep_speedup": sweep1 / sweep2,
        "parallel_ceiling": ceiling,
        "case3_rows_none_ms": rows_none,
        "case3_rows_csv_ms": rows_csv,
        "case3_rows_parquet_ms": rows_pq,
        "parquet_over_none": rows_pq / rows_none,
        "sweep_64_evaluations": evals,
        "sweep_64_floor_s": floor,
        "sweep_64_counter_1thread_s": c1,
        "sweep_64_counter_2thread_s": c2,
        "sweep_64_over_floor": c1 / floor,
        "xdot_chained_ns": chained_ns,
        "sweep_64_over_chained_floor": c1 / floor_chained,
        "sweep_64_counter_speedup": c1 / c2,
        "sweep_64_balance": balance,
        "threads_available": std::thread::available_parallelism().map_or(1, |n| n.get()),
    });
    // (a second object: one `json!` of every entry passes the macro's
    // recursion limit)
    let reader = serde_json::json!({
        "autolev_1006_lines_parse_ms": al_parse_ms,
        "autolev_1006_lines_parse_evaluate_ms": al_eval_ms,
        "autolev_bicycle_read_ms": al_bicycle_ms,
        "rust_bicycle_derive_ms": rust_bicycle_ms,
        "autolev_bicycle_over_rust": al_bicycle_ms / rust_bicycle_ms,
        "chaos_pendulum_al_simulate_ms": file_sim_ms,
        "pendulum1_tape_simulate_ms": builtin_sim_ms,
        "model_file_over_builtin": file_sim_ms / builtin_sim_ms,
    });
    let mut j = j;
    if let (Some(o), serde_json::Value::Object(r)) = (j.as_object_mut(), reader) {
        o.extend(r);
    }
    if a.json {
        println!("{j}");
    } else {
        println!(
            "{}",
            serde_json::to_string_pretty(&j).map_err(|e| CliError(e.to_string()))?
        );
    }
    Ok(())
}

/// Whole-process wall times (ms) of a 10 s `simulate` of SymPy's chaos
/// pendulum from its model file and of the built-in 4-state `pendulum:1`
/// from a tape, alternated, best of five each.
fn model_file_vs_builtin() -> Result<(f64, f64), CliError> {
    let exe = std::env::current_exe().map_err(|e| CliError(e.to_string()))?;
    let dir = std::env::temp_dir().join(format!("kanegen-bench-al-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| CliError(e.to_string()))?;
    let model = dir.join("chaos_pendulum.al");
    std::fs::write(&model, workload::CHAOS_PENDULUM_AL).map_err(|e| CliError(e.to_string()))?;
    let out = dir.join("out.csv");
    let run = |args: &[&std::ffi::OsStr]| -> Result<f64, CliError> {
        let t = Instant::now();
        let st = std::process::Command::new(&exe)
            .args(args)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .status()
            .map_err(|e| CliError(e.to_string()))?;
        if !st.success() {
            return Err(CliError(format!("bench: `kanegen {args:?}` failed")));
        }
        Ok(t.elapsed().as_secs_f64() * 1e3)
    };
    let file: Vec<&std::ffi::OsStr> = vec![
        "simulate".as_ref(),
        "--system".as_ref(),
        model.as_os_str(),
        "--duration".as_ref(),
        "10".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ];
    let builtin: Vec<&std::ffi::OsStr> = vec![
        "simulate".as_ref(),
        "--system".as_ref(),
        "pendulum:1".as_ref(),
        "--tape".as_ref(),
        "--duration".as_ref(),
        "10".as_ref(),
        // a swing and the model file's 501 rows
        "--x0".as_ref(),
        "0.1,0.5,0,0".as_ref(),
        "--grid".as_ref(),
        "0.02".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ];
    let (mut f, mut b) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..5 {
        f = f.min(run(&file)?);
        b = b.min(run(&builtin)?);
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok((f, b))
}
