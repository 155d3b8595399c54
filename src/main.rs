//! The `kanegen` command-line program.

use clap::{Parser, Subcommand};
use kanegen::cmd;

/// Kane's-method equations of a top with a spherical tip on a curved surface,
/// generated, compiled and integrated.
#[derive(Parser, Debug)]
#[command(name = "kanegen", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Print ẋ for states read from standard input (one per line).
    Xdot(cmd::xdot::Args),
    /// Print the generated Rust module for a surface.
    Emit(cmd::emit::Args),
    /// Integrate the top and write its trajectory as CSV.
    Simulate(cmd::simulate::Args),
}

fn main() {
    let cli = Cli::parse();
    let r = match &cli.command {
        Command::Xdot(a) => cmd::xdot::run(a),
        Command::Emit(a) => cmd::emit::run(a),
        Command::Simulate(a) => cmd::simulate::run(a),
    };
    if let Err(e) = r {
        eprintln!("kanegen: error: {e}");
        std::process::exit(2);
    }
}
