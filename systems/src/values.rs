//! Values given by name: `name=value` assignments of a system's parameters
//! and inputs, checked against their declared domains, and lists of numbers.

use kanegen_runtime::SystemInfo;

use crate::Error;

/// Parameters and constant inputs of a run, from `--param name=value`.
#[derive(Clone, Debug, PartialEq)]
pub struct Values {
    /// Parameters, in the system's order.
    pub params: Vec<f64>,
    /// Inputs, in the system's order.
    pub inputs: Vec<f64>,
}

/// Splits `name=value` with a finite number.
pub fn assignment(spec: &str) -> Result<(&str, f64), Error> {
    let (name, v) = spec
        .split_once('=')
        .ok_or_else(|| Error::arg("--param", format!("`{spec}`: expected name=value")))?;
    let v: f64 = v
        .trim()
        .parse()
        .ok()
        .filter(|v: &f64| v.is_finite())
        .ok_or_else(|| {
            Error::arg(
                "--param",
                format!("`{spec}`: `{}` is not a finite number", v.trim()),
            )
        })?;
    Ok((name.trim(), v))
}

/// What `--param` may name in `info`, for messages.
pub fn param_names(info: &SystemInfo) -> String {
    let p: Vec<&str> = info.params.iter().map(|q| q.name.as_str()).collect();
    let i: Vec<&str> = info.inputs.iter().map(|q| q.name.as_str()).collect();
    if i.is_empty() {
        format!("parameters: {}", p.join(" "))
    } else {
        format!("parameters: {}; inputs: {}", p.join(" "), i.join(" "))
    }
}

/// The defaults of `info` with `--param` assignments applied (a parameter
/// or an input held constant), the parameters checked against their
/// declared domains ([`SystemInfo::check_params`]).
pub fn values(info: &SystemInfo, specs: &[String]) -> Result<Values, Error> {
    let mut v = Values {
        params: info.defaults(),
        inputs: info.input_defaults(),
    };
    let mut seen = std::collections::BTreeSet::new();
    for spec in specs {
        let (name, x) = assignment(spec)?;
        if !seen.insert(name.to_string()) {
            return Err(Error::arg("--param", format!("`{name}` is given twice")));
        }
        if let Some(k) = info.param_index(name) {
            v.params[k] = x;
        } else if let Some(k) = info.input_index(name) {
            v.inputs[k] = x;
        } else {
            return Err(Error::arg(
                "--param",
                format!(
                    "`{name}` is not a parameter of {} ({})",
                    info.name,
                    param_names(info)
                ),
            ));
        }
    }
    info.check_params(&v.params).map_err(param_error)?;
    Ok(v)
}

/// Parses a state of `info`'s length, in its order.
pub fn state<const N: usize>(s: &str, info: &SystemInfo) -> Result<[f64; N], String> {
    let v = parse_numbers(s)?;
    let got = v.len();
    v.try_into().map_err(|_| {
        format!(
            "expected {N} numbers ({}), found {got}",
            info.state.join(" ")
        )
    })
}

/// A parameter outside its declared domain, as the command line reports
/// it: `--param: m = 0 is outside its domain (positive)`.
pub fn param_error(e: kanegen_runtime::ParamError) -> Error {
    Error::arg("--param", e)
}

/// A friction coefficient outside its domain, named by its option
/// (`--mu-s: mu_s = -1 is outside its domain (positive)`).
pub fn friction_error(e: kanegen_runtime::ParamError) -> Error {
    let opt = if e.name == "mu_k" { "--mu-k" } else { "--mu-s" };
    Error::arg(opt, e)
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
