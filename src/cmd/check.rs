//! `kanegen check FILE.al`: what kanegen understood of a model file (the
//! states in order, the parameters with their defaults, units and domains,
//! the inputs, outputs and constraints, the run defaults of its `INPUT`,
//! the statements it ignored and why), how long the reading and the
//! derivation took, and the size of the lowered `xdot`; the first error
//! (with its line, column and a caret) and exit status 2 otherwise.

use super::CliError;

/// Arguments of `kanegen check`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The model file (Autolev, `.al`).
    #[arg(allow_hyphen_values = true)]
    pub file: String,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// What `check` reports, as JSON.
pub fn report(path: &str) -> Result<serde_json::Value, CliError> {
    if !kanegen_systems::is_model_file(path) {
        return Err(CliError::arg(
            "FILE",
            format!("`{path}`: expected an Autolev model file (.al)"),
        ));
    }
    let t0 = std::time::Instant::now();
    let m = kanegen_systems::model_file(path)?;
    let read_ms = t0.elapsed().as_secs_f64() * 1e3;
    let model = &m.model;
    let t1 = std::time::Instant::now();
    let items = kanegen_codegen::emit::model_items(
        model,
        &kanegen_codegen::emit::EmitOptions {
            jacobian_max_ops: Some(0),
            ..kanegen_codegen::emit::EmitOptions::runtime()
        },
    )
    .map_err(|e| CliError(format!("{path}: {e}")))?;
    let lower_ms = t1.elapsed().as_secs_f64() * 1e3;
    let info = kanegen_runtime::SystemInfo::of_model(model);
    let defaults = kanegen_systems::run_defaults(&m);
    let dependent_speeds = model.n_coordinates - model.n_speeds();
    let configuration = model.configuration.len();
    let ignored: Vec<serde_json::Value> = m
        .ignored
        .iter()
        .map(|i| serde_json::json!({"line": i.line, "statement": i.statement, "reason": i.reason}))
        .collect();
    Ok(serde_json::json!({
        "file": path,
        "name": model.name,
        "state": info.state,
        "coordinates": info.n_coordinates,
        "initial_state": m.initial_state,
        "params": info.params,
        "inputs": info.inputs,
        "outputs": info.outputs,
        "motion_constraints": dependent_speeds - configuration.min(dependent_speeds),
        "configuration_constraints": configuration,
        "duration": defaults.duration,
        "output_step": defaults.step,
        "rtol": defaults.rtol,
        "atol": defaults.atol,
        "ignored": ignored,
        "read_ms": read_ms,
        "lower_ms": lower_ms,
        "xdot_ops": items.stats.ops,
    }))
}

/// Runs the command.
pub fn run(a: &Args) -> Result<(), CliError> {
    let r = report(&a.file)?;
    if a.json {
        println!("{r}");
        return Ok(());
    }
    let list = |v: &serde_json::Value| -> Vec<String> {
        v.as_array()
            .map(|a| {
                a.iter()
                    .map(|x| x.as_str().map_or_else(|| x.to_string(), str::to_string))
                    .collect()
            })
            .unwrap_or_default()
    };
    let quantities = |v: &serde_json::Value| -> String {
        let a = v.as_array().cloned().unwrap_or_default();
        if a.is_empty() {
            return "none".into();
        }
        a.iter()
            .map(|q| {
                let unit = q["unit"].as_str().unwrap_or("");
                let unit = if unit.is_empty() || unit == "1" {
                    String::new()
                } else {
                    format!(" {unit}")
                };
                format!(
                    "{} = {}{unit} ({})",
                    q["name"].as_str().unwrap_or(""),
                    q["default"],
                    q["domain"].as_str().unwrap_or("")
                )
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!(
        "{}: model `{}`, read and derived in {:.1} ms; xdot lowered in {:.1} ms to {} operations",
        a.file,
        r["name"].as_str().unwrap_or(""),
        r["read_ms"].as_f64().unwrap_or(0.0),
        r["lower_ms"].as_f64().unwrap_or(0.0),
        r["xdot_ops"]
    );
    let state = list(&r["state"]);
    let x0: Vec<String> = state
        .iter()
        .zip(list(&r["initial_state"]))
        .map(|(n, v)| format!("{n} = {v}"))
        .collect();
    println!(
        "  states: {} ({} coordinates)",
        state.join(" "),
        r["coordinates"]
    );
    println!(
        "  initial state (INPUT, 0 where not given): {}",
        x0.join(", ")
    );
    println!("  parameters: {}", quantities(&r["params"]));
    println!("  inputs: {}", quantities(&r["inputs"]));
    let outs: Vec<String> = r["outputs"]
        .as_array()
        .cloned()
        .unwrap_or_default()
        .iter()
        .map(|o| format!("{} ({})", o["name"].as_str().unwrap_or(""), o["len"]))
        .collect();
    println!(
        "  outputs: {}",
        if outs.is_empty() {
            "none".into()
        } else {
            outs.join(", ")
        }
    );
    println!(
        "  constraints: {} motion, {} configuration",
        r["motion_constraints"], r["configuration_constraints"]
    );
    let opt = |k: &str| {
        r[k].as_f64().map_or("not given".to_string(), |v| {
            if v != 0.0 && !(1e-3..1e6).contains(&v.abs()) {
                format!("{v:e}")
            } else {
                format!("{v}")
            }
        })
    };
    println!(
        "  run defaults: duration {}, output step {}, rtol {}, atol {}",
        opt("duration"),
        opt("output_step"),
        opt("rtol"),
        opt("atol")
    );
    let ignored = r["ignored"].as_array().cloned().unwrap_or_default();
    if ignored.is_empty() {
        println!("  ignored statements: none");
    } else {
        println!("  ignored statements:");
        for i in &ignored {
            println!(
                "    line {}: {}: {}",
                i["line"],
                i["statement"].as_str().unwrap_or(""),
                i["reason"].as_str().unwrap_or("")
            );
        }
    }
    Ok(())
}
