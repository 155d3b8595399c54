//! `kanegen emit`: print the generated module of a system (the top on a surface, or any built-in).

use super::CliError;

/// Arguments of `kanegen emit`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Surface h(x, y): a Rust expression in x and y, or a built-in (bowl, flat, paraboloid).
    #[arg(long, default_value = "bowl", allow_hyphen_values = true)]
    pub surface: String,
    /// Print one JSON object of timings and sizes instead of the code.
    #[arg(long)]
    pub stats: bool,
    // The system; its help lists `kanegen_systems::NAMES`.
    #[arg(
        long,
        default_value = "top",
        allow_hyphen_values = true,
        help = format!(
            "The system: {} (`kanegen systems`); the top's surface from --surface",
            kanegen_systems::NAMES
        )
    )]
    pub system: String,
}

/// Runs the command.
pub fn run(a: &Args) -> Result<(), CliError> {
    let t0 = std::time::Instant::now();
    let model = kanegen_systems::model_on(&a.system, &a.surface)?;
    let derive_ms = t0.elapsed().as_secs_f64() * 1e3;
    let (code, s) =
        kanegen_codegen::emit::model_module(&model, &kanegen_codegen::emit::EmitOptions::runtime())
            .map_err(|e| CliError::arg("--system", e))?;
    if a.stats {
        let j = serde_json::json!({
            "derive_ms": derive_ms,
            "cse_ms": s.cse_ms,
            "emit_ms": s.emit_ms,
            "jacobian_ms": s.jacobian_ms,
            "ops": s.ops,
            "temporaries": s.temporaries,
        });
        println!("{j}");
    } else {
        let what = if kanegen_systems::takes_surface(&a.system) {
            let src = kanegen_codegen::surface::builtin(&a.surface).unwrap_or(&a.surface);
            let src = src.split_whitespace().collect::<Vec<_>>().join(" ");
            format!("model: {}, surface: {src}", model.name)
        } else {
            format!("model: {}", model.name)
        };
        // the module's text is final: nothing is pretty-printed after
        print!("{}", kanegen_codegen::emit::file_text(&code, &what));
    }
    Ok(())
}
