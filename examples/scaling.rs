//! How kanegen's cost grows with the size of the system: PyDy's n-link
//! pendulum on a cart (`kanegen_codegen::systems::pendulum`) at N links.
//! Called by `peers/scaling.sh`, which puts SymPy's KanesMethod beside it.
//!
//! ```text
//! cargo run --release --example scaling -- --json [--n 1,2,4,8,12,16,20]
//!     [--min-reps 10] [--min-secs 1.0]
//!   per N, the best of at least --min-reps repetitions (and at least
//!   --min-secs of repetitions) of what a build script does
//!   (`emit::Config::compile`): derivation (`systems::pendulum(n)`), CSE
//!   (lowering to tapes) and emission (`emit::model_module`, which writes
//!   the module's final text and counts the ops of the loop-free `xdot`,
//!   solve included), then the file's text (`emit::file_text`: the header
//!   lines put before the module); JSON on stdout.
//!
//! cargo run --release --example scaling -- --plot docs/img/scaling.png
//!     [--plot docs/img/scaling.svg] --sympy sympy.json [--kanegen k.json]
//!     [--fit-from 4]
//!   draws time and op count against N on log-log axes (measuring kanegen
//!   first unless --kanegen gives a --json output) with least-squares
//!   exponents over N >= --fit-from; prints the exponents as JSON.
//! ```
//!
//! Times: `derive_ms`, `cse_ms` (the equations' lowering), `jacobian_ms`
//! (the state Jacobian's derivation, lowering and emission), `emit_ms`
//! (writing the module's text and the op count, without the Jacobian's),
//! `pretty_ms` are each the minimum over the repetitions; `pretty_ms` is
//! what remains between emission and the file's final text: it was
//! pretty-printing the emitted tokens (syn and prettyplease, 0.8-1.2 ms at
//! N = 1), and since the emitter writes formatted text it is the copy of
//! the module behind the `@generated` header (microseconds); `equations_ms` is the minimum over
//! repetitions of derive + CSE + emit (the equations of motion, what SymPy's
//! `KanesMethod` derives) and `total_ms` of derive + CSE + Jacobian + emit
//! + pretty (all a build script does).

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

use kanegen::plot::{self, ScalingPanel, Series, SeriesKind};
use kanegen_codegen::emit::{self, EmitOptions, UNROLL_MAX};
use kanegen_codegen::systems;
use serde_json::{Value, json};

const DEFAULT_NS: &str = "1,2,4,8,12,16,20";

struct Args {
    json: bool,
    ns: Vec<usize>,
    min_reps: usize,
    min_secs: f64,
    plots: Vec<PathBuf>,
    sympy: Option<PathBuf>,
    kanegen: Option<PathBuf>,
    fit_from: f64,
}

fn parse_args() -> Result<Args, String> {
    let mut a = Args {
        json: false,
        ns: parse_ns(DEFAULT_NS)?,
        min_reps: 10,
        min_secs: 1.0,
        plots: Vec::new(),
        sympy: None,
        kanegen: None,
        fit_from: 4.0,
    };
    let mut it = std::env::args().skip(1);
    while let Some(arg) = it.next() {
        let mut value = || it.next().ok_or(format!("{arg} needs a value"));
        match arg.as_str() {
            "--json" => a.json = true,
            "--n" => a.ns = parse_ns(&value()?)?,
            "--min-reps" => {
                a.min_reps = value()?.parse().map_err(|e| format!("--min-reps: {e}"))?
            }
            "--min-secs" => {
                a.min_secs = value()?.parse().map_err(|e| format!("--min-secs: {e}"))?
            }
            "--plot" => a.plots.push(value()?.into()),
            "--sympy" => a.sympy = Some(value()?.into()),
            "--kanegen" => a.kanegen = Some(value()?.into()),
            "--fit-from" => {
                a.fit_from = value()?.parse().map_err(|e| format!("--fit-from: {e}"))?
            }
            "-h" | "--help" => {
                return Err(
                    "usage: scaling --json [--n LIST] [--min-reps R] [--min-secs S] | \
                            --plot PATH [--plot PATH] --sympy FILE [--kanegen FILE] [--fit-from N]"
                        .into(),
                );
            }
            _ => return Err(format!("unknown argument {arg}")),
        }
    }
    if !a.json && a.plots.is_empty() {
        return Err("give --json or --plot PATH (see --help)".into());
    }
    if !a.plots.is_empty() && a.sympy.is_none() {
        return Err(
            "--plot needs --sympy FILE (the output of pendulum_sympy.py bench --json)".into(),
        );
    }
    Ok(a)
}

fn parse_ns(s: &str) -> Result<Vec<usize>, String> {
    s.split(',')
        .filter(|v| !v.trim().is_empty())
        .map(|v| v.trim().parse().map_err(|e| format!("--n {v}: {e}")))
        .collect()
}

/// One N: the best times over the repetitions and the sizes.
fn measure(n: usize, min_reps: usize, min_secs: f64) -> Result<Value, String> {
    let opts = EmitOptions::runtime();
    let inf = f64::INFINITY;
    let (mut derive, mut cse, mut emit_ms, mut pretty, mut total) = (inf, inf, inf, inf, inf);
    let (mut jacobian, mut equations) = (inf, inf);
    let (mut ops, mut temps, mut bytes, mut reps) = (0, 0, 0, 0);
    let start = Instant::now();
    while reps < min_reps || start.elapsed().as_secs_f64() < min_secs {
        let t0 = Instant::now();
        let model = systems::pendulum(n).map_err(|e| e.to_string())?;
        let d = t0.elapsed().as_secs_f64() * 1e3;
        let (code, st) = emit::model_module(&model, &opts).map_err(|e| e.to_string())?;
        let t1 = Instant::now();
        let text = emit::file_text(&code, &format!("model: {}", model.name));
        let p = t1.elapsed().as_secs_f64() * 1e3;
        black_box(&text);
        derive = derive.min(d);
        cse = f64::min(cse, st.cse_ms);
        emit_ms = f64::min(emit_ms, st.emit_ms);
        jacobian = f64::min(jacobian, st.jacobian_ms);
        pretty = f64::min(pretty, p);
        equations = f64::min(equations, d + st.cse_ms + st.emit_ms);
        total = f64::min(total, d + st.cse_ms + st.jacobian_ms + st.emit_ms + p);
        (ops, temps, bytes) = (st.ops, st.temporaries, text.len());
        reps += 1;
    }
    let speeds = n + 1;
    Ok(json!({
        "n": n, "speeds": speeds, "reps": reps,
        "derive_ms": derive, "cse_ms": cse, "emit_ms": emit_ms, "pretty_ms": pretty,
        "jacobian_ms": jacobian, "equations_ms": equations,
        "total_ms": total, "ops": ops, "temporaries": temps, "pretty_bytes": bytes,
        "solve": if speeds <= UNROLL_MAX { "unrolled" } else { "looped" },
    }))
}

fn measure_all(a: &Args) -> Result<Value, String> {
    let mut rows = Vec::new();
    for &n in &a.ns {
        let r = measure(n, a.min_reps, a.min_secs)?;
        eprintln!(
            "kanegen N={n}: derive {:.3} ms, cse {:.3} ms, emit {:.3} ms, equations {:.3} ms, \
             jacobian {:.3} ms, pretty {:.3} ms, total {:.3} ms, ops {} ({} reps)",
            r["derive_ms"].as_f64().unwrap_or(f64::NAN),
            r["cse_ms"].as_f64().unwrap_or(f64::NAN),
            r["emit_ms"].as_f64().unwrap_or(f64::NAN),
            r["equations_ms"].as_f64().unwrap_or(f64::NAN),
            r["jacobian_ms"].as_f64().unwrap_or(f64::NAN),
            r["pretty_ms"].as_f64().unwrap_or(f64::NAN),
            r["total_ms"].as_f64().unwrap_or(f64::NAN),
            r["ops"],
            r["reps"]
        );
        rows.push(r);
    }
    Ok(json!({
        "system": "systems::pendulum(n), EmitOptions::runtime()",
        "unroll_max": UNROLL_MAX,
        "min_reps": a.min_reps, "min_secs": a.min_secs,
        "rows": rows,
    }))
}

/// The last line of `path` that is a JSON object (the scripts log to
/// stderr, but be lenient).
fn read_json(path: &PathBuf) -> Result<Value, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let line = text
        .lines()
        .rev()
        .find(|l| l.trim_start().starts_with('{'))
        .ok_or(format!("{}: no JSON object", path.display()))?;
    serde_json::from_str(line).map_err(|e| format!("{}: {e}", path.display()))
}

fn kanegen_series(k: &Value, key: &str) -> Vec<(f64, f64)> {
    k["rows"]
        .as_array()
        .map(|rows| {
            rows.iter()
                .filter_map(|r| Some((r["n"].as_f64()?, r[key].as_f64()?)))
                .collect()
        })
        .unwrap_or_default()
}

fn sympy_series(s: &Value, key: &str, scale: f64) -> Vec<(f64, f64)> {
    let (Some(n), Some(v)) = (s["n"].as_array(), s[key].as_array()) else {
        return Vec::new();
    };
    n.iter()
        .zip(v)
        .filter_map(|(n, v)| Some((n.as_f64()?, v.as_f64()? * scale)))
        .collect()
}

fn draw(a: &Args, k: &Value, s: &Value) -> Result<Value, String> {
    let k_total = kanegen_series(k, "total_ms");
    let k_eq = kanegen_series(k, "equations_ms");
    let s_derive = sympy_series(s, "derive_s", 1e3);
    let k_ops = kanegen_series(k, "ops");
    let s_ops = sympy_series(s, "cse_ops", 1.0);
    let time = [
        Series {
            label: "kanegen all a build script does (with the Jacobian and pretty-print)",
            points: &k_total,
            kind: SeriesKind::Line,
        },
        Series {
            label: "kanegen equations of motion (derive + CSE + emit)",
            points: &k_eq,
            kind: SeriesKind::Line,
        },
        Series {
            label: "SymPy KanesMethod derivation",
            points: &s_derive,
            kind: SeriesKind::Line,
        },
    ];
    let ops = [
        Series {
            label: "kanegen xdot (M, f and LDLᵀ solve)",
            points: &k_ops,
            kind: SeriesKind::Line,
        },
        Series {
            label: "SymPy cse of M and f (no solve)",
            points: &s_ops,
            kind: SeriesKind::Line,
        },
    ];
    let panels = [
        ScalingPanel {
            title: "time",
            y_label: "time (ms, best of repetitions)",
            series: &time,
        },
        ScalingPanel {
            title: "size of the generated code",
            y_label: "operations (after CSE)",
            series: &ops,
        },
    ];
    let title = format!(
        "n-link pendulum on a cart: cost against N (dashed: power laws fitted over N ≥ {})",
        a.fit_from
    );
    for p in &a.plots {
        plot::scaling(p, &title, "N (links)", &panels, a.fit_from).map_err(|e| e.to_string())?;
        eprintln!("wrote {}", p.display());
    }
    let fit = |pts: &[(f64, f64)]| plot::loglog_fit(pts, a.fit_from).map(|f| f.0);
    let mut exps = serde_json::Map::new();
    for key in [
        "derive_ms",
        "cse_ms",
        "emit_ms",
        "equations_ms",
        "jacobian_ms",
        "pretty_ms",
        "total_ms",
        "ops",
    ] {
        exps.insert(
            format!("kanegen_{key}"),
            json!(fit(&kanegen_series(k, key))),
        );
    }
    for (key, scale) in [("derive_s", 1.0), ("cse_s", 1.0), ("cse_ops", 1.0)] {
        exps.insert(
            format!("sympy_{key}"),
            json!(fit(&sympy_series(s, key, scale))),
        );
    }
    Ok(json!({ "fit_from": a.fit_from, "exponents": exps }))
}

fn run() -> Result<(), String> {
    let a = parse_args()?;
    let mut measured = None;
    if a.json {
        let k = measure_all(&a)?;
        println!("{k}");
        measured = Some(k);
    }
    if !a.plots.is_empty() {
        let k = match (&a.kanegen, measured) {
            (Some(p), _) => read_json(p)?,
            (None, Some(k)) => k,
            (None, None) => measure_all(&a)?,
        };
        let s = read_json(a.sympy.as_ref().expect("checked in parse_args"))?;
        println!("{}", draw(&a, &k, &s)?);
    }
    Ok(())
}

fn main() {
    if let Err(e) = run() {
        eprintln!("scaling: {e}");
        std::process::exit(2);
    }
}
