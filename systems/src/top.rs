//! The built-in surfaces, compiled with `#[derive(TopModel)]`.
//!
//! Each attribute holds the same expression as the entry of the same name in
//! `kanegen_codegen::surface::BUILTINS` (a test checks that they agree with
//! the tape); editing an expression here and running `cargo build`
//! regenerates that model's equations.

use kanegen_runtime::{Top, TopModel};

use crate::Error;
use crate::values::{assignment, values};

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

/// The top's parameters: its model's defaults (Table 1) with `--param
/// name=value` applied, read and checked through the top's `SystemInfo`
/// like every other system's ([`crate::values::values`]: names, the
/// declared domains, duplicates); `tau`, the top's input, is driven by the
/// scenario (`--tau`, `--powered`) and refused here.
pub fn top_params(specs: &[String]) -> Result<kanegen_runtime::TopParams, Error> {
    for spec in specs {
        if assignment(spec)?.0 == "tau" {
            return Err(Error::arg(
                "--param",
                "tau is the top's input: use --tau (xdot) or --powered (simulate)",
            ));
        }
    }
    let mut info = kanegen_runtime::System::<8>::info(&Bowl);
    info.name = "the top".into();
    let v = values(&info, specs)?;
    let at = |name: &str| {
        info.param_index(name)
            .map(|k| v.params[k])
            .ok_or_else(|| Error(format!("the top's model has no parameter `{name}`")))
    };
    Ok(kanegen_runtime::TopParams {
        m: at("m")?,
        g: at("g")?,
        r1: at("r1")?,
        r2: at("r2")?,
        i1: at("I1")?,
        i3: at("I3")?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tops_parameters_come_from_its_model() {
        // the model's declared defaults are Table 1
        assert_eq!(
            top_params(&[]).unwrap(),
            kanegen_runtime::TopParams::paper()
        );
        let p = top_params(&["r2=0.5".into(), "I1=1000".into()]).unwrap();
        assert_eq!((p.r2, p.i1, p.m), (0.5, 1000.0, 2.81));
        // domains, names, duplicates and the input, each refused in one line
        let e = |s: &str| top_params(&[s.to_string()]).unwrap_err().0;
        assert_eq!(e("m=0"), "--param: m = 0 is outside its domain (positive)");
        assert!(e("mass=1").starts_with("--param: `mass` is not a parameter of the top"));
        assert!(e("tau=1").contains("tau is the top's input"));
        let twice = top_params(&["m=1".into(), "m=2".into()]).unwrap_err().0;
        assert_eq!(twice, "--param: `m` is given twice");
    }
}
