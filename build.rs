//! Emits the in-tree systems' equations into OUT_DIR with the build-script
//! path of `kanegen_codegen::emit::Config` (the top's surfaces are emitted
//! by `#[derive(TopModel)]` in `src/builtin.rs` instead). Each file is
//! rewritten only when its content changes.

use kanegen_codegen::emit::Config;
use kanegen_codegen::systems;

/// Pendulums compiled in; any other n runs on the tape.
const COMPILED_PENDULUMS: [usize; 4] = [1, 2, 3, 4];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("cargo::rerun-if-changed=build.rs");
    let config = Config::new();
    config.compile(&systems::rolling_disk()?, "rolling_disk")?;
    for n in COMPILED_PENDULUMS {
        config.compile(&systems::pendulum(n)?, &format!("pendulum_{n}"))?;
    }
    Ok(())
}
