//! Emits the in-tree systems' equations into OUT_DIR with the build-script
//! path of `kanegen_codegen::emit::Config` (the top's surfaces are emitted
//! by `#[derive(TopModel)]` in `src/top.rs` instead; the sliding top
//! on them is emitted here). Each file is
//! rewritten only when its content changes.

use kanegen_codegen::emit::Config;
use kanegen_codegen::systems;

/// Pendulums compiled in; any other n runs on the tape.
const COMPILED_PENDULUMS: [usize; 4] = [1, 2, 3, 4];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("cargo::rerun-if-changed=build.rs");
    let config = Config::new();
    config.compile(&systems::rolling_disk()?, "rolling_disk")?;
    config.compile(&systems::bicycle()?, "bicycle")?;
    for n in COMPILED_PENDULUMS {
        config.compile(&systems::pendulum(n)?, &format!("pendulum_{n}"))?;
    }
    // the sliding top on the built-in surfaces (src/top.rs compiles
    // the rolling top on the same ones)
    for (name, _) in kanegen_codegen::surface::BUILTINS {
        config.compile(
            &kanegen_codegen::sliding::model_on(name)?,
            &format!("top_sliding_{name}"),
        )?;
    }
    // the repository's model files, compiled from the file alone (the
    // tests compare each with the same file on the tape)
    config.compile_file("../models/double_pendulum.al")?;
    Ok(())
}
