//! Emits the in-tree systems' equations into OUT_DIR with the build-script
//! path of `kanegen_codegen::emit::Config` (the top's surfaces are emitted
//! by `#[derive(TopModel)]` in `src/builtin.rs` instead; the sliding top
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
    // the sliding top on the built-in surfaces (src/builtin.rs compiles
    // the rolling top on the same ones)
    for (name, _) in kanegen_codegen::surface::BUILTINS {
        config.compile(
            &kanegen_codegen::sliding::model_on(name)?,
            &format!("top_sliding_{name}"),
        )?;
    }
    // the repository's model files, compiled from the file alone (the
    // tests compare each with the same file on the tape)
    config.compile_file("models/double_pendulum.al")?;
    solve_crossover()?;
    Ok(())
}

/// Sizes of the stand-alone solves `benches/solve_crossover.rs` times.
const CROSSOVER_SIZES: [usize; 7] = [2, 4, 6, 8, 12, 16, 21];

/// `$OUT_DIR/solve_crossover.rs`: `ldlt_unrolled_<n>` and `ldlt_looped_<n>`
/// (`kanegen_codegen::emit::solve_fn`) for every n of [`CROSSOVER_SIZES`],
/// and `SIZES`, for finding where the looped solve overtakes the unrolled.
fn solve_crossover() -> Result<(), Box<dyn std::error::Error>> {
    use kanegen_codegen::emit::{pretty_items, solve_fn, write_if_changed};
    let items = CROSSOVER_SIZES
        .iter()
        .flat_map(|&n| {
            [
                solve_fn(&format!("ldlt_unrolled_{n}"), n, true),
                solve_fn(&format!("ldlt_looped_{n}"), n, false),
            ]
        })
        .reduce(|mut all, f| {
            all.extend(f);
            all
        })
        .expect("CROSSOVER_SIZES is not empty");
    let mut text = pretty_items(
        &items,
        "LDLT solves, unrolled and looped (benches/solve_crossover.rs)",
    );
    text += &format!(
        "\n/// The sizes emitted in both forms.\npub const SIZES: [usize; {}] = {:?};\n",
        CROSSOVER_SIZES.len(),
        CROSSOVER_SIZES
    );
    let dir = std::path::PathBuf::from(std::env::var("OUT_DIR")?);
    write_if_changed(&dir, "solve_crossover", &text)?;
    Ok(())
}
