//! Emits the stand-alone LDLT solves that `benches/solve_crossover.rs`
//! times into OUT_DIR (the systems themselves are compiled by
//! `systems/build.rs`, the registry's crate). Each file is rewritten only
//! when its content changes.

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("cargo::rerun-if-changed=build.rs");
    solve_crossover()
}

/// Sizes of the stand-alone solves `benches/solve_crossover.rs` times.
const CROSSOVER_SIZES: [usize; 7] = [2, 4, 6, 8, 12, 16, 21];

/// `$OUT_DIR/solve_crossover.rs`: `ldlt_unrolled_<n>` and `ldlt_looped_<n>`
/// (`kanegen_codegen::emit::solve_fn`) for every n of [`CROSSOVER_SIZES`],
/// and `SIZES`, for finding where the looped solve overtakes the unrolled.
fn solve_crossover() -> Result<(), Box<dyn std::error::Error>> {
    use kanegen_codegen::emit::{file_text, solve_fn, write_if_changed};
    let items = CROSSOVER_SIZES
        .iter()
        .flat_map(|&n| {
            [
                solve_fn(&format!("ldlt_unrolled_{n}"), n, true),
                solve_fn(&format!("ldlt_looped_{n}"), n, false),
            ]
        })
        .collect::<Vec<String>>()
        .join("\n");
    let mut text = file_text(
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
