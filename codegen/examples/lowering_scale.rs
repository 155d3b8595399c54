//! Time and peak memory of the lowering ([`Tape::build`]) against input size,
//! so that its growth can be read off.
//!
//! ```text
//! cargo run --release -p kanegen-codegen --example lowering_scale [-- KIND [MAX]]
//! ```
//!
//! Each measurement runs in a child process of its own (so that the peak
//! resident memory, VmHWM from /proc/self/status, belongs to that size
//! alone). Kinds:
//! - `sin`: the top on the surface `sin(sin(…sin(x)))` (n nested), lowered
//!   like the top's `Model::tapes` does (dynamics, contact, energy, surface);
//!   `derive` is the time to derive and bind, `lower` the four lowerings;
//! - `full`: the same top and surface through the whole code generator
//!   ([`kanegen_codegen::top::model_bound`] and `emit::model_items`, what `kanegen emit` does
//!   after parsing): `derive` is its derivation and binding, `lower` the
//!   lowering of all its tapes plus the emission of the Rust code, `instrs`
//!   the operations of the emitted `xdot`;
//! - `sin-surface`: only h, hx, hy, hxx, hxy, hyy of that surface on (x, y);
//! - `sum`: one polynomial `Σ (k+1)·x^k·y^(n−1−k)` of n terms (Horner);
//! - `prod`: n outputs, output i the product of the 8 symbols
//!   v_i … v_(i+7) (pair sharing over many products);
//! - `wide`: one sum of n products `v_i·v_(i+1)·sin(v_i)` over n symbols.
//!
//! `input MiB` is the resident memory once the input is built, `peak MiB`
//! the peak of the whole process. `dag size` is [`dag_size`] (nodes and operands) of all outputs. A child
//! exceeding the limit of [`Tape::build`] prints its error instead.

use std::process::Command;
use std::time::Instant;

use kanegen_codegen::expr::{Graph, Id, SymId};
use kanegen_codegen::tape::{Tape, dag_size};
use kanegen_codegen::top::TopDerivation;

const KINDS: [&str; 6] = ["sin", "full", "sin-surface", "sum", "prod", "wide"];
const SIZES: [usize; 7] = [50, 100, 200, 400, 800, 1600, 3200];

fn vm_hwm_kib() -> u64 {
    status_kib("VmHWM:")
}

fn status_kib(field: &str) -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with(field))
                .and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
        })
        .unwrap_or(0)
}

fn nested_sin(g: &mut Graph, n: usize) -> Id {
    let mut e = g.var("x");
    for _ in 0..n {
        e = g.sin(e);
    }
    e
}

/// Builds one input of `kind` and size `n` and lowers it; prints
/// `derive_ms lower_ms instrs dag_nodes vmhwm_kib` or `error: ...`.
fn one(kind: &str, n: usize) {
    let t0 = Instant::now();
    let (lower, instrs, nodes) = match kind {
        "sin" => {
            let mut top = TopDerivation::derive().unwrap();
            let h = nested_sin(&mut top.graph, n);
            let out = top.bind_surface(h);
            let inputs = top.inputs();
            let derive = t0.elapsed();
            print!("{} ", status_kib("VmRSS:"));
            let g = &top.graph;
            let sets = [
                out.dynamics(),
                out.surface.to_vec(),
                out.contact(),
                vec![out.energy],
            ];
            let t1 = Instant::now();
            let mut instrs = 0;
            for s in &sets {
                match Tape::build(g, &inputs, s) {
                    Ok(t) => instrs += t.op_count(),
                    Err(e) => return println!("error: {e}"),
                }
            }
            let lower = t1.elapsed();
            let all: Vec<Id> = sets.concat();
            print!("{:.1} ", derive.as_secs_f64() * 1e3);
            (lower, instrs, dag_size(g, &all))
        }
        "full" => {
            let mut top = TopDerivation::derive().unwrap();
            let h = nested_sin(&mut top.graph, n);
            print!("{} ", status_kib("VmRSS:"));
            let opts = kanegen_codegen::emit::EmitOptions::default();
            let m = match kanegen_codegen::top::model_bound(top, h) {
                Ok(m) => m,
                Err(e) => return println!("error: {e}"),
            };
            let out = match kanegen_codegen::emit::model_items(&m, &opts) {
                Ok(out) => out,
                Err(e) => return println!("error: {e}"),
            };
            let st = &out.stats;
            // the Jacobian (its derivatives and lowering) counts as lowering
            let lowering_ms = st.cse_ms + st.jacobian_ms + st.emit_ms;
            let derive = t0.elapsed().as_secs_f64() * 1e3 - lowering_ms;
            print!("{derive:.1} ");
            let mut all = m.dynamics();
            for o in &m.outputs {
                all.extend(&o.values);
            }
            let lower = std::time::Duration::from_secs_f64(lowering_ms / 1e3);
            (lower, st.ops, dag_size(&m.graph, &all))
        }
        _ => {
            let mut g = Graph::new();
            let outs = build_plain(&mut g, kind, n);
            let inputs: Vec<SymId> = (0..g.symbol_count() as u32).map(SymId).collect();
            print!("{} ", status_kib("VmRSS:"));
            print!("{:.1} ", t0.elapsed().as_secs_f64() * 1e3);
            let t1 = Instant::now();
            let t = match Tape::build(&g, &inputs, &outs) {
                Ok(t) => t,
                Err(e) => return println!("error: {e}"),
            };
            (t1.elapsed(), t.op_count(), dag_size(&g, &outs))
        }
    };
    println!(
        "{:.1} {} {} {}",
        lower.as_secs_f64() * 1e3,
        instrs,
        nodes,
        vm_hwm_kib()
    );
}

fn build_plain(g: &mut Graph, kind: &str, n: usize) -> Vec<Id> {
    match kind {
        "sin-surface" => {
            let xs = g.symbol("x");
            let ys = g.symbol("y");
            let h = nested_sin(g, n);
            let hx = g.diff(h, xs);
            let hy = g.diff(h, ys);
            let hxx = g.diff(hx, xs);
            let hxy = g.diff(hx, ys);
            let hyy = g.diff(hy, ys);
            vec![h, hx, hy, hxx, hxy, hyy]
        }
        "sum" => {
            let x = g.var("x");
            let y = g.var("y");
            let terms: Vec<(Id, f64)> = (0..n)
                .map(|k| {
                    let p = g.mul_factors(&[(x, k as f64), (y, (n - 1 - k) as f64)]);
                    (p, (k + 1) as f64)
                })
                .collect();
            vec![g.add_terms(0.0, &terms)]
        }
        "prod" => {
            let v: Vec<Id> = (0..n + 8).map(|i| g.var(&format!("v{i}"))).collect();
            (0..n).map(|i| g.product(&v[i..i + 8])).collect()
        }
        "wide" => {
            let v: Vec<Id> = (0..n + 1).map(|i| g.var(&format!("v{i}"))).collect();
            let terms: Vec<Id> = (0..n)
                .map(|i| {
                    let s = g.sin(v[i]);
                    g.product(&[v[i], v[i + 1], s])
                })
                .collect();
            vec![g.sum(&terms)]
        }
        _ => panic!("unknown kind {kind}"),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("--one") {
        return one(&args[1], args[2].parse().unwrap());
    }
    let kinds: Vec<&str> = match args.first() {
        Some(k) => vec![k.as_str()],
        None => KINDS.to_vec(),
    };
    let max: usize = args.get(1).map_or(usize::MAX, |m| m.parse().unwrap());
    let exe = std::env::current_exe().unwrap();
    for kind in kinds {
        println!("{kind}:");
        println!(
            "{:>6} {:>10} {:>10} {:>8} {:>9} {:>10} {:>9}",
            "n", "derive ms", "lower ms", "instrs", "dag size", "input MiB", "peak MiB"
        );
        for &n in SIZES.iter().filter(|&&n| n <= max) {
            let out = Command::new(&exe)
                .args(["--one", kind, &n.to_string()])
                .output()
                .unwrap();
            let text = String::from_utf8_lossy(&out.stdout);
            let f: Vec<&str> = text.split_whitespace().collect();
            if !out.status.success() || f.len() < 6 {
                println!("{n:>6} {}", text.trim());
                continue;
            }
            let mib = |s: &str| s.parse::<f64>().unwrap_or(0.0) / 1024.0;
            println!(
                "{n:>6} {:>10} {:>10} {:>8} {:>9} {:>10.1} {:>9.1}",
                f[1],
                f[2],
                f[3],
                f[4],
                mib(f[0]),
                mib(f[5])
            );
        }
    }
}
