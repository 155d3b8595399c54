//! `kanegen eq40`: the paper's printed partially linearized equations
//! (40)-(45) against the partial linearization of the generated equations,
//! coefficient by coefficient (the comparison is [`kanegen_paper::eq40`]).

pub use kanegen_paper::eq40::*;

use super::CliError;

/// Arguments of `kanegen eq40`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Print one JSON object {"terms": [...]} with the 42 coefficients of (40)-(42).
    #[arg(long, conflicts_with = "markdown")]
    pub json: bool,
    /// Print the Markdown document (docs/eq40-comparison.md).
    #[arg(long)]
    pub markdown: bool,
}

/// Runs the command.
pub fn run(a: &Args) -> Result<(), CliError> {
    let r = report()?;
    if a.json {
        println!("{}", json(&r));
    } else if a.markdown {
        print!("{}", markdown(&r));
    } else {
        print!("{}", text(&r));
    }
    Ok(())
}
