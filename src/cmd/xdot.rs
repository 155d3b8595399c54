//! `kanegen xdot`: the state derivative for states read from standard input.

use std::io::{BufRead, Write};

use kanegen_runtime::checked_xdot;

use kanegen_systems::Scenario;

use super::{CliError, parse_numbers};

/// Arguments of `kanegen xdot`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Surface h(x, y): a Rust expression in x and y, or a built-in (bowl, flat, paraboloid).
    #[arg(long, default_value = "bowl", allow_hyphen_values = true)]
    pub surface: String,
    /// Applied torque about the symmetry axis, dyne cm.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub tau: f64,
    /// Evaluate built-ins on the tape instead of the compiled code.
    #[arg(long)]
    pub tape: bool,
    // The system; its help lists `kanegen_systems::NAMES`.
    #[arg(
        long,
        default_value = "top",
        allow_hyphen_values = true,
        help = format!("The system: {} (`kanegen systems`)", kanegen_systems::NAMES)
    )]
    pub system: String,
    /// Set a parameter (or, for systems other than the top, a constant
    /// input): name=value, repeatable. The top's: m g r1 r2 I1 I3.
    #[arg(long = "param", allow_hyphen_values = true)]
    pub params: Vec<String>,
}

impl Args {
    /// The top's options `xdot` takes: the surface (the torque is `--tau`).
    fn top_options(&self) -> kanegen_systems::scenario::TopOptions {
        kanegen_systems::scenario::TopOptions {
            surface: self.surface.clone(),
            ..Default::default()
        }
    }
}

/// Reads states (8 numbers a line: q1 q2 q3 q4 q5 u3 u4 u5, spaces or commas)
/// and prints ẋ for each with 17 significant digits. A bad line gets one
/// error line on standard error and the next line is read; the exit status is
/// 2 if any line failed.
pub fn run(a: &Args) -> Result<(), CliError> {
    if !a.tau.is_finite() {
        return Err(CliError::arg("--tau", "expected a finite number"));
    }
    if kanegen_systems::scenario(&a.system) == Scenario::Plain {
        a.top_options()
            .only_for_the_top(&[(a.tau != 0.0, "--tau")])?;
        let r = kanegen_systems::resolve(&a.system, a.tape)?;
        let failed = super::system::xdot(&r, &a.params)?;
        if failed > 0 {
            return Err(CliError(format!("{failed} line(s) could not be evaluated")));
        }
        return Ok(());
    }
    let model = a.top_options().check()?.top(a.tape)?;
    let m = model.get();
    let p = super::top_params(&a.params)?;
    let failed = each_line(|t| {
        let v = parse_numbers(t)?;
        let x: [f64; 8] = v.try_into().map_err(|v: Vec<f64>| {
            format!(
                "expected 8 numbers (q1 q2 q3 q4 q5 u3 u4 u5), found {}",
                v.len()
            )
        })?;
        checked_xdot(m, &x, &p, a.tau)
            .map(|xd| xd.to_vec())
            .map_err(|e| e.to_string())
    })?;
    if failed > 0 {
        return Err(CliError(format!("{failed} line(s) could not be evaluated")));
    }
    Ok(())
}

/// Reads standard input line by line (blank lines and `#` comments
/// skipped), prints `f(line)` with 17 significant digits, or one error line
/// on standard error naming the line; returns how many lines failed.
pub fn each_line(mut f: impl FnMut(&str) -> Result<Vec<f64>, String>) -> Result<usize, CliError> {
    let stdin = std::io::stdin();
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    let mut failed = 0usize;
    // lines as bytes: a line that is not UTF-8 is an error for that line
    // (named), not the end of all input
    for (n, line) in stdin.lock().split(b'\n').enumerate() {
        let line = line.map_err(|e| CliError(format!("standard input: {e}")))?;
        let Ok(line) = String::from_utf8(line) else {
            failed += 1;
            out.flush().ok();
            eprintln!("kanegen: error: line {}: not valid UTF-8", n + 1);
            continue;
        };
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        match f(t) {
            Ok(xd) => {
                let s: Vec<String> = xd.iter().map(|v| crate::output::fmt_f64(*v)).collect();
                writeln!(out, "{}", s.join(" "))
                    .map_err(|e| CliError(format!("standard output: {e}")))?;
            }
            Err(e) => {
                failed += 1;
                out.flush().ok();
                eprintln!("kanegen: error: line {}: {e}", n + 1);
            }
        }
    }
    out.flush()
        .map_err(|e| CliError(format!("standard output: {e}")))?;
    Ok(failed)
}
