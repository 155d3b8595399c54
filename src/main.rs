//! The `kanegen` command-line program.

use clap::{Parser, Subcommand};
use kanegen::cmd;

/// Kane's-method equations of motion, generated, compiled and integrated: the
/// paper's top with a spherical tip on a curved surface, and any other
/// built-in system (`kanegen systems`).
#[derive(Parser, Debug)]
#[command(name = "kanegen", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// List the built-in systems: states, parameters (defaults) and inputs.
    Systems(cmd::systems::Args),
    /// Print ẋ for states read from standard input (one per line).
    Xdot(cmd::xdot::Args),
    /// Print the generated Rust module for a surface.
    Emit(cmd::emit::Args),
    /// Compare the paper's eqs. (40)-(45) with the generated partial linearization.
    Eq40(cmd::eq40::Args),
    /// Critical spin rates from the generated linearization (flat surface).
    Stability(cmd::stability::Args),
    /// Integrate the top and write its trajectory as CSV.
    Simulate(cmd::simulate::Args),
    /// Reproduce the paper's results: report, results.json and figures.
    Paper(cmd::paper::Args),
    /// Run many simulations in parallel over a grid or a random sample.
    Sweep(cmd::sweep::Args),
    /// Quick in-process benchmarks, as one JSON object.
    Bench(cmd::bench::Args),
}

fn main() {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) if !e.use_stderr() => {
            // --help and --version
            print!("{e}");
            return;
        }
        Err(e) => {
            // clap's message, as one line
            let text = e.to_string();
            let first = text.lines().next().unwrap_or("invalid arguments");
            eprintln!("kanegen: {first}");
            std::process::exit(2);
        }
    };
    let r = match &cli.command {
        Command::Systems(a) => cmd::systems::run(a),
        Command::Xdot(a) => cmd::xdot::run(a),
        Command::Emit(a) => cmd::emit::run(a),
        Command::Eq40(a) => cmd::eq40::run(a),
        Command::Stability(a) => cmd::stability::run(a),
        Command::Simulate(a) => cmd::simulate::run(a),
        Command::Paper(a) => cmd::paper::run(a),
        Command::Sweep(a) => cmd::sweep::run(a),
        Command::Bench(a) => cmd::bench::run(a),
    };
    if let Err(e) = r {
        eprintln!("kanegen: error: {e}");
        std::process::exit(2);
    }
}
