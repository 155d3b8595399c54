//! The built-in surfaces, compiled with `#[derive(TopModel)]`.
//!
//! Each attribute holds the same expression as the entry of the same name in
//! `kanegen_codegen::surface::BUILTINS` (a test checks that they agree with
//! the tape); editing an expression here and running `cargo build`
//! regenerates that model's equations.

use kanegen_runtime::{Top, TopModel};

use crate::Error;
use crate::values::{assignment, param_error};

/// The Top Secret bowl, eq. (46): h = 0.0508 − 0.137381 r + 0.119742 r² −
/// 0.038818 r³ + 0.004544 r⁴ with r = √(x² + y²). Not differentiable at r = 0.
#[derive(kanegen_derive::TopModel)]
#[top(surface = |x, y| {
    let r = (x * x + y * y).sqrt();
    0.0508 - 0.137381 * r + 0.119742 * r.powi(2) - 0.038818 * r.powi(3) + 0.004544 * r.powi(4)
})]
pub struct Bowl;

/// The flat horizontal surface h = 0 (the paper's special case, eqs. 24-39).
#[derive(kanegen_derive::TopModel)]
#[top(surface = |x, y| 0.0)]
pub struct Flat;

/// A paraboloid h = 0.05 (x² + y²).
#[derive(kanegen_derive::TopModel)]
#[top(surface = |x, y| 0.05 * (x * x + y * y))]
pub struct Paraboloid;

/// The compiled model of a built-in surface, by name.
pub fn compiled(name: &str) -> Option<&'static dyn TopModel> {
    match name {
        "bowl" => Some(&Bowl),
        "flat" => Some(&Flat),
        "paraboloid" => Some(&Paraboloid),
        _ => None,
    }
}

/// A model for `--surface`: the compiled code for a built-in name (unless
/// `force_tape`), otherwise derived now and run on the tape.
pub enum TopOn {
    /// Compiled built-in.
    Compiled(&'static dyn TopModel),
    /// Derived at run time and run on the tape.
    Tape(Box<Top>),
}

impl TopOn {
    /// Resolves `--surface`.
    pub fn new(surface: &str, force_tape: bool) -> Result<TopOn, Error> {
        if !force_tape && let Some(m) = compiled(surface) {
            return Ok(TopOn::Compiled(m));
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
            Error::arg("--surface", format!("{e}{hint}"))
        })?;
        Ok(TopOn::Tape(Box::new(t)))
    }

    /// The model as a trait object.
    pub fn get(&self) -> &dyn TopModel {
        match self {
            TopOn::Compiled(m) => *m,
            TopOn::Tape(t) => t.as_ref(),
        }
    }
}

/// The top's parameters: Table 1 with `--param name=value` applied (names
/// m g r1 r2 I1 I3), checked against the rolling top's declared domains
/// (`kanegen_codegen::top::PARAM_DOMAINS`).
pub fn top_params(specs: &[String]) -> Result<kanegen_runtime::TopParams, Error> {
    let mut p = kanegen_runtime::TopParams::paper();
    let mut seen = std::collections::BTreeSet::new();
    for spec in specs {
        let (name, v) = assignment(spec)?;
        if !seen.insert(name.to_string()) {
            return Err(Error::arg("--param", format!("`{name}` is given twice")));
        }
        let slot = match name {
            "m" => &mut p.m,
            "g" => &mut p.g,
            "r1" => &mut p.r1,
            "r2" => &mut p.r2,
            "I1" => &mut p.i1,
            "I3" => &mut p.i3,
            "tau" => {
                return Err(Error::arg(
                    "--param",
                    "tau is the top's input: use --tau (xdot) or --powered (simulate)",
                ));
            }
            _ => {
                return Err(Error::arg(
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
