//! The `kanegen` command-line program.

use clap::{Parser, Subcommand};
use kanegen::cmd;

// mimalloc rather than the system allocator: generation makes and drops
// about a million small vectors and boxed slices for the bicycle (the
// lowering's plans and nodes), where glibc's malloc and free were a fifth
// of the instructions.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// Kane's-method equations of motion for systems of rigid bodies, generated as
/// Rust or a tape and integrated: the powered top on a curved surface, the
/// rolling disk, the Whipple bicycle, n-link pendulums (`kanegen systems`).
/// The about text is the package description in Cargo.toml.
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
    /// Read a model file (Autolev, .al) and print what was understood.
    Check(cmd::check::Args),
    /// Print ẋ for states read from standard input (one per line).
    Xdot(cmd::xdot::Args),
    /// Print the generated Rust module of a system (the top on a surface by default).
    Emit(cmd::emit::Args),
    /// Compare the paper's eqs. (40)-(45) with the generated partial linearization.
    Eq40(cmd::eq40::Args),
    /// Critical spin rates from the generated linearization (flat surface).
    Stability(cmd::stability::Args),
    /// Eigenvalues of a system's exact linearization against speed (the bicycle's Table 2).
    Eig(cmd::eig::Args),
    /// Integrate a system (the top by default) and write its trajectory as CSV.
    Simulate(cmd::simulate::Args),
    /// Reproduce the paper's results: report, results.json and figures.
    Paper(cmd::paper::Args),
    /// Run many simulations in parallel over a grid or a random sample.
    Sweep(cmd::sweep::Args),
    /// Quick in-process benchmarks, as one JSON object.
    Bench(cmd::bench::Args),
    /// Write an interactive 3D view (one HTML file) of a run's CSV.
    View(cmd::view::Args),
}

/// Restores the default action of SIGPIPE (the Rust runtime ignores it), so
/// that writing to a closed pipe (`kanegen paper | head -1`) ends the
/// process quietly the way `cat` and `grep` end: killed by the signal, which
/// the shell reports as status 141 (128 + 13). Without this every `print!`
/// would panic on the broken pipe.
#[cfg(unix)]
fn default_sigpipe() {
    unsafe extern "C" {
        fn signal(signum: i32, handler: usize) -> usize;
    }
    const SIGPIPE: i32 = 13; // Linux, macOS and the BSDs
    const SIG_DFL: usize = 0;
    // SAFETY: called once at the start of main, before any thread exists;
    // SIG_DFL is a valid disposition for SIGPIPE
    unsafe {
        signal(SIGPIPE, SIG_DFL);
    }
}

#[cfg(not(unix))]
fn default_sigpipe() {}

/// clap's error message as one line: its first paragraph (the message and
/// any list of arguments it names), joined.
fn one_line(text: &str) -> String {
    let words: Vec<&str> = text
        .lines()
        .take_while(|l| !l.trim().is_empty())
        .map(str::trim)
        .collect();
    if words.is_empty() {
        "invalid arguments".into()
    } else {
        words.join(" ")
    }
}

fn main() {
    default_sigpipe();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) if !e.use_stderr() => {
            // --help and --version
            print!("{e}");
            return;
        }
        Err(e) => {
            // clap's message, as one line
            eprintln!("kanegen: {}", one_line(&e.to_string()));
            std::process::exit(2);
        }
    };
    let r = match &cli.command {
        Command::Systems(a) => cmd::systems::run(a),
        Command::Check(a) => cmd::check::run(a),
        Command::Xdot(a) => cmd::xdot::run(a),
        Command::Emit(a) => cmd::emit::run(a),
        Command::Eq40(a) => cmd::eq40::run(a),
        Command::Stability(a) => cmd::stability::run(a),
        Command::Eig(a) => cmd::eig::run(a),
        Command::Simulate(a) => cmd::simulate::run(a),
        Command::Paper(a) => cmd::paper::run(a),
        Command::Sweep(a) => cmd::sweep::run(a),
        Command::Bench(a) => cmd::bench::run(a),
        Command::View(a) => cmd::view::run(a),
    };
    if let Err(e) = r {
        eprintln!("kanegen: error: {e}");
        std::process::exit(2);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    /// Every option that takes a value accepts one that begins with `-`
    /// (`--surface "-0.05*x*x"`, `--at -0`, `--r3 -1`), so a negative number
    /// or an expression is never mistaken for a flag.
    #[test]
    fn every_option_with_a_value_accepts_a_leading_hyphen() {
        let cli = Cli::command();
        let mut missing = Vec::new();
        for sub in cli.get_subcommands() {
            for arg in sub.get_arguments() {
                let takes_value = arg.get_action().takes_values();
                if takes_value && !arg.is_allow_hyphen_values_set() {
                    missing.push(format!("{} --{}", sub.get_name(), arg.get_id()));
                }
            }
        }
        assert!(
            missing.is_empty(),
            "without allow_hyphen_values: {missing:?}"
        );
    }

    #[test]
    fn clap_errors_become_one_line() {
        assert_eq!(
            one_line(
                "error: the following required arguments were not provided:\n  --powered\n\nUsage: x\n"
            ),
            "error: the following required arguments were not provided: --powered"
        );
    }
}
