//! The subcommands. Each returns `Result<(), CliError>`; `main` prints the
//! error as one line and exits with status 2.

pub mod bench;
pub mod check;
pub mod eig;
pub mod emit;
pub mod eq40;
pub mod paper;
pub mod paper_sliding;
pub mod runs;
pub mod simulate;
pub mod stability;
pub mod sweep;
pub mod system;
pub mod systems;
pub mod view;
pub mod xdot;

use kanegen_runtime::{Top, TopModel};

/// A command-line error: printed as one line, exit status 2.
#[derive(Debug)]
pub struct CliError(pub String);

impl std::fmt::Display for CliError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl CliError {
    /// An error about one argument.
    pub fn arg(name: &str, msg: impl std::fmt::Display) -> CliError {
        CliError(format!("{name}: {msg}"))
    }
}

/// A model for `--surface`: the compiled code for a built-in name (unless
/// `force_tape`), otherwise derived now and run on the tape.
pub enum Model {
    /// Compiled built-in.
    Compiled(&'static dyn TopModel),
    /// Derived at run time and run on the tape.
    Tape(Box<Top>),
}

impl Model {
    /// Resolves `--surface`.
    pub fn new(surface: &str, force_tape: bool) -> Result<Model, CliError> {
        if !force_tape && let Some(m) = crate::builtin::compiled(surface) {
            return Ok(Model::Compiled(m));
        }
        let t = Top::on_tape(surface).map_err(|e| {
            let hint = if surface
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_')
            {
                " (built-ins: bowl, flat, paraboloid)"
            } else {
                ""
            };
            CliError::arg("--surface", format!("{e}{hint}"))
        })?;
        Ok(Model::Tape(Box::new(t)))
    }

    /// The model as a trait object.
    pub fn get(&self) -> &dyn TopModel {
        match self {
            Model::Compiled(m) => *m,
            Model::Tape(t) => t.as_ref(),
        }
    }
}

/// The top's parameters: Table 1 with `--param name=value` applied (names
/// m g r1 r2 I1 I3), checked against the rolling top's declared domains
/// (`kanegen_codegen::top::PARAM_DOMAINS`).
pub fn top_params(specs: &[String]) -> Result<kanegen_runtime::TopParams, CliError> {
    let mut p = kanegen_runtime::TopParams::paper();
    let mut seen = std::collections::BTreeSet::new();
    for spec in specs {
        let (name, v) = system::assignment(spec)?;
        if !seen.insert(name.to_string()) {
            return Err(CliError::arg("--param", format!("`{name}` is given twice")));
        }
        let slot = match name {
            "m" => &mut p.m,
            "g" => &mut p.g,
            "r1" => &mut p.r1,
            "r2" => &mut p.r2,
            "I1" => &mut p.i1,
            "I3" => &mut p.i3,
            "tau" => {
                return Err(CliError::arg(
                    "--param",
                    "tau is the top's input: use --tau (xdot) or --powered (simulate)",
                ));
            }
            _ => {
                return Err(CliError::arg(
                    "--param",
                    format!("`{name}` is not a parameter of the top (parameters: m g r1 r2 I1 I3)"),
                ));
            }
        };
        *slot = v;
    }
    p.check().map_err(param_error)?;
    Ok(p)
}

/// A parameter outside its declared domain, as the command line reports
/// it: `--param: m = 0 is outside its domain (positive)`.
pub fn param_error(e: kanegen_runtime::ParamError) -> CliError {
    CliError::arg("--param", e)
}

/// A friction coefficient outside its domain, named by its option
/// (`--mu-s: mu_s = -1 is outside its domain (positive)`).
pub fn friction_error(e: kanegen_runtime::ParamError) -> CliError {
    let opt = if e.name == "mu_k" { "--mu-k" } else { "--mu-s" };
    CliError::arg(opt, e)
}

/// Parses a list of numbers separated by commas and/or spaces.
pub fn parse_numbers(s: &str) -> Result<Vec<f64>, String> {
    s.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .map(|t| match t.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(_) => Err(format!("`{t}` is not a finite number")),
            Err(_) => Err(format!("`{t}` is not a number")),
        })
        .collect()
}

/// One CSV record, quoted where a field needs it (the csv crate), ending in
/// a newline.
pub fn csv_record<I, T>(fields: I) -> String
where
    I: IntoIterator<Item = T>,
    T: AsRef<[u8]>,
{
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    // writing to a Vec cannot fail
    let _ = w.write_record(fields);
    let bytes = w.into_inner().unwrap_or_default();
    String::from_utf8(bytes).unwrap_or_default()
}
