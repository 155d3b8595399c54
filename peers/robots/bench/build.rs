//! Emits the robot named by `KANEGEN_RACE_URDF` (a .urdf path) as
//! `$OUT_DIR/robot.rs` (struct `Robot`), with its exact Jacobian up to
//! `KANEGEN_RACE_JACOBIAN_MAX` operations (default 1,000,000), and passes
//! the derivation and emission times (all of `model_module`: CSE, the
//! Jacobian, the module's text) and the size to the program.

use std::time::Instant;

use kanegen_codegen::emit::{self, EmitOptions};

fn main() {
    println!("cargo::rerun-if-env-changed=KANEGEN_RACE_URDF");
    println!("cargo::rerun-if-env-changed=KANEGEN_RACE_JACOBIAN_MAX");
    let path = std::env::var("KANEGEN_RACE_URDF").expect("KANEGEN_RACE_URDF: the robot's .urdf");
    println!("cargo::rerun-if-changed={path}");
    let max: usize = std::env::var("KANEGEN_RACE_JACOBIAN_MAX")
        .map(|v| v.parse().expect("KANEGEN_RACE_JACOBIAN_MAX: a number"))
        .unwrap_or(1_000_000);
    let text = std::fs::read_to_string(&path).expect("read the URDF");
    let t0 = Instant::now();
    let model = kanegen_codegen::urdf::read_named("robot", &text).expect("a robot");
    let derive_ms = t0.elapsed().as_secs_f64() * 1e3;
    let t1 = Instant::now();
    let opts = EmitOptions {
        jacobian_max_ops: Some(max),
        ..EmitOptions::runtime()
    };
    // what `Config::compile` does, keeping the statistics
    let (code, stats) = emit::model_module(&model, &opts).expect("emitted");
    let text = emit::file_text(&code, "model: robot");
    let out = std::path::PathBuf::from(std::env::var_os("OUT_DIR").unwrap());
    let written = emit::write_if_changed(&out, "robot", &text).expect("written");
    let emit_ms = t1.elapsed().as_secs_f64() * 1e3;
    println!("cargo::rustc-env=RACE_OPS={}", stats.ops);
    println!("cargo::rustc-env=RACE_CSE_MS={:.1}", stats.cse_ms);
    println!("cargo::rustc-env=RACE_JACOBIAN_MS={:.1}", stats.jacobian_ms);
    let code = std::fs::read_to_string(&written).unwrap();
    println!("cargo::rustc-check-cfg=cfg(has_jacobian)");
    if code.contains("pub fn jacobian(") {
        println!("cargo::rustc-cfg=has_jacobian");
    }
    println!("cargo::rustc-env=RACE_URDF={path}");
    println!("cargo::rustc-env=RACE_DERIVE_MS={derive_ms:.1}");
    println!("cargo::rustc-env=RACE_EMIT_MS={emit_ms:.1}");
    println!("cargo::rustc-env=RACE_RS_BYTES={}", code.len());
}
