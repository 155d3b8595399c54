//! `--system NAME` for any built-in system other than the top: parameters
//! and inputs by name (`--param name=value`), and the generic forms of
//! `xdot`, `simulate`, `emit` and `sweep` on [`crate::systems`].

use kanegen_runtime::driver::{DriveConfig, SystemRun, simulate_system};
use kanegen_runtime::integrate::Output;
use kanegen_runtime::{System, SystemInfo};

use super::{CliError, csv_record, parse_numbers};
use crate::systems::Resolved;
use crate::with_system;

/// Parameters and constant inputs of a run, from `--param name=value`.
#[derive(Clone, Debug, PartialEq)]
pub struct Values {
    /// Parameters, in the system's order.
    pub params: Vec<f64>,
    /// Inputs, in the system's order.
    pub inputs: Vec<f64>,
}

/// Splits `name=value` with a finite number.
pub fn assignment(spec: &str) -> Result<(&str, f64), CliError> {
    let (name, v) = spec
        .split_once('=')
        .ok_or_else(|| CliError::arg("--param", format!("`{spec}`: expected name=value")))?;
    let v: f64 = v
        .trim()
        .parse()
        .ok()
        .filter(|v: &f64| v.is_finite())
        .ok_or_else(|| {
            CliError::arg(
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
pub fn values(info: &SystemInfo, specs: &[String]) -> Result<Values, CliError> {
    let mut v = Values {
        params: info.defaults(),
        inputs: info.input_defaults(),
    };
    let mut seen = std::collections::BTreeSet::new();
    for spec in specs {
        let (name, x) = assignment(spec)?;
        if !seen.insert(name.to_string()) {
            return Err(CliError::arg("--param", format!("`{name}` is given twice")));
        }
        if let Some(k) = info.param_index(name) {
            v.params[k] = x;
        } else if let Some(k) = info.input_index(name) {
            v.inputs[k] = x;
        } else {
            return Err(CliError::arg(
                "--param",
                format!(
                    "`{name}` is not a parameter of {} ({})",
                    info.name,
                    param_names(info)
                ),
            ));
        }
    }
    info.check_params(&v.params).map_err(super::param_error)?;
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

/// `kanegen xdot --system NAME`: states on standard input in the listed
/// order, ẋ out, one line each. Returns the number of failed lines.
pub fn xdot(r: &Resolved, specs: &[String]) -> Result<usize, CliError> {
    let info = r.info();
    let vals = values(&info, specs)?;
    with_system!(&r.system, s, N => xdot_lines::<N>(s.as_ref(), &info, &vals))
}

fn xdot_lines<const N: usize>(
    s: &(dyn System<N> + Send + Sync),
    info: &SystemInfo,
    vals: &Values,
) -> Result<usize, CliError> {
    super::xdot::each_line(|t| {
        let x = state::<N>(t, info)?;
        let xd = s.xdot(&x, &vals.params, &vals.inputs);
        if xd.iter().all(|v| v.is_finite()) {
            Ok(xd.to_vec())
        } else if !kanegen_runtime::system::mass_matrix_positive_definite(
            s,
            &x,
            &vals.params,
            &vals.inputs,
        ) {
            Err("the mass matrix is not positive definite".into())
        } else {
            Err("the state derivative is not finite".into())
        }
    })
}

/// `--x0` for `info`: the state in the listed order, or all zeros when
/// `zeros_by_default` and it is not given.
pub fn x0(
    info: &SystemInfo,
    x0: Option<&str>,
    zeros_by_default: bool,
) -> Result<Vec<f64>, CliError> {
    let v = match x0 {
        Some(s) => parse_numbers(s).map_err(|e| CliError::arg("--x0", e))?,
        None if zeros_by_default => vec![0.0; info.state.len()],
        None => {
            return Err(CliError::arg(
                "--x0",
                format!("required: the initial state {}", info.state.join(",")),
            ));
        }
    };
    if v.len() != info.state.len() {
        return Err(CliError::arg(
            "--x0",
            format!(
                "expected {} numbers ({}), found {}",
                info.state.len(),
                info.state.join(","),
                v.len()
            ),
        ));
    }
    Ok(v)
}

/// The configuration constraints of a system that has them (a
/// `configuration_residual` output, such as the bicycle), derived now for
/// Newton's method; None for other systems.
pub fn configuration_tape(
    name: &str,
    info: &SystemInfo,
) -> Result<Option<kanegen_codegen::constraint::ConfigurationTape>, CliError> {
    use kanegen_codegen::model::CONFIGURATION_RESIDUAL;
    if info.output_index(CONFIGURATION_RESIDUAL).is_none() {
        return Ok(None);
    }
    let model = crate::systems::model(name)?;
    kanegen_codegen::constraint::ConfigurationTape::new(&model)
        .map(Some)
        .map_err(|e| CliError::arg("--system", e))
}

/// `x0` made consistent with the system's configuration constraints: its
/// dependent coordinates (the bicycle's pitch) solved by Newton's method
/// from the given values, the rest as given; a note on standard error when
/// they move. Unchanged for systems without such constraints.
pub fn consistent(
    name: &str,
    info: &SystemInfo,
    x0: Vec<f64>,
    vals: &Values,
) -> Result<Vec<f64>, CliError> {
    let Some(c) = configuration_tape(name, info)? else {
        return Ok(x0);
    };
    let (x, iterations) = c
        .solve(
            &x0,
            &vals.params,
            &vals.inputs,
            kanegen_codegen::constraint::NewtonOptions::default(),
        )
        .map_err(|e| CliError::arg("--x0", e))?;
    for &i in &c.dependent {
        if x[i] != x0[i] {
            eprintln!(
                "note: {} set to {:.17e} by the configuration constraint ({iterations} Newton iterations)",
                info.state[i], x[i]
            );
        }
    }
    Ok(x)
}

/// A generic run's settings.
pub struct RunSpec {
    /// Initial state (in the listed order).
    pub x0: Vec<f64>,
    /// Duration, s.
    pub duration: f64,
    /// Parameters and inputs.
    pub values: Values,
    /// Integrator settings.
    pub drive: DriveConfig,
}

/// How a generic run ended, for reports.
pub struct RunSummary {
    /// `finished`, or the error.
    pub outcome: Result<(), String>,
    /// Final time.
    pub t_end: f64,
    /// Final state.
    pub x_end: Vec<f64>,
    /// Accepted steps.
    pub steps: usize,
    /// Right-hand-side evaluations.
    pub evaluations: usize,
}

/// CSV header of a generic trajectory: t, the state names, the outputs.
pub fn header(info: &SystemInfo) -> String {
    let mut h = vec!["t".to_string()];
    h.extend(info.state.iter().cloned());
    h.extend(info.output_columns());
    csv_record(h)
}

/// Simulates `r` and hands each CSV row (its bytes, ending in a newline)
/// to `sink`.
pub fn simulate(
    r: &Resolved,
    spec: &RunSpec,
    sink: &mut dyn FnMut(&[u8]),
) -> Result<RunSummary, CliError> {
    with_system!(&r.system, s, N => simulate_n::<N>(s.as_ref(), spec, sink))
}

fn simulate_n<const N: usize>(
    s: &(dyn System<N> + Send + Sync),
    spec: &RunSpec,
    sink: &mut dyn FnMut(&[u8]),
) -> Result<RunSummary, CliError> {
    let x0: [f64; N] = spec.x0.clone().try_into().map_err(|v: Vec<f64>| {
        CliError::arg("--x0", format!("expected {N} numbers, found {}", v.len()))
    })?;
    let mut run = SystemRun::new(s);
    run.params = spec.values.params.clone();
    run.inputs = kanegen_runtime::driver::Inputs::Constant(spec.values.inputs.clone());
    // one buffer for every row: no allocation per value or row
    let mut buf = Vec::with_capacity(64 * (N + 1));
    let res = simulate_system(&run, x0, spec.duration, &spec.drive, &mut |row| {
        buf.clear();
        let values = std::iter::once(row.t)
            .chain(row.x.iter().copied())
            .chain(row.outputs.iter().copied());
        crate::output::push_record(&mut buf, values);
        sink(&buf);
    });
    Ok(match res {
        Ok(tr) => RunSummary {
            outcome: Ok(()),
            t_end: tr.outcome.t,
            x_end: tr.outcome.x.to_vec(),
            steps: tr.outcome.stats.accepted,
            evaluations: tr.outcome.stats.evaluations,
        },
        Err(e) => RunSummary {
            outcome: Err(e.to_string()),
            t_end: f64::NAN,
            x_end: vec![f64::NAN; N],
            steps: 0,
            evaluations: 0,
        },
    })
}

/// The output rows of a generic `simulate`: `--at`, `--grid` or every step.
pub fn output(at: Option<&str>, grid: Option<f64>, duration: f64) -> Result<Output, CliError> {
    match (at, grid) {
        (Some(s), _) => {
            let ts = parse_numbers(s).map_err(|e| CliError::arg("--at", e))?;
            if ts.is_empty() {
                return Err(CliError::arg("--at", "expected at least one time"));
            }
            if let Some(t) = ts.iter().find(|t| !(**t >= 0.0 && **t <= duration)) {
                return Err(CliError::arg(
                    "--at",
                    format!("time {t} is outside the run [0, {duration}]"),
                ));
            }
            if ts.windows(2).any(|w| w[1] < w[0]) {
                return Err(CliError::arg("--at", "times must be in increasing order"));
            }
            Ok(Output::At(ts))
        }
        (None, Some(dt)) if dt.is_finite() && dt > 0.0 => Ok(Output::Grid(dt)),
        (None, Some(dt)) => Err(CliError::arg(
            "--grid",
            format!("expected a positive number, got {dt}"),
        )),
        (None, None) => Ok(Output::Steps),
    }
}

/// The info of every built-in system, `top` first (the pendulum for N = 1
/// stands for `pendulum:N`).
pub fn catalogue() -> Result<Vec<(String, SystemInfo, String)>, CliError> {
    let top = kanegen_runtime::System::<8>::info(&crate::builtin::Bowl);
    let mut v = vec![(
        "top".to_string(),
        top,
        "--surface EXPR|bowl|flat|paraboloid; compiled for the built-in surfaces, tape otherwise"
            .to_string(),
    )];
    let sliding = crate::systems::resolve("top_sliding", false)?.info();
    v.push((
        "top_sliding".to_string(),
        sliding,
        "the top with no rolling constraint, friction at the contact an input (compiled on the bowl; `simulate --contact coulomb` runs it with Coulomb friction on any --surface, with the top's fall and loss-of-contact events); `simulate --system top_sliding` watches no events (no fall, no loss of contact: the CSV says so in a `# note:` line)".to_string(),
    ));
    let disk = crate::systems::resolve("rolling_disk", false)?.info();
    v.push(("rolling_disk".into(), disk, "compiled".into()));
    let bike = crate::systems::resolve("bicycle", false)?.info();
    v.push((
        "bicycle".into(),
        bike,
        "compiled; the pitch is dependent (configuration constraint); `kanegen eig` for its linear stability".into(),
    ));
    let rattleback = crate::systems::resolve("rattleback", false)?.info();
    v.push((
        "rattleback".into(),
        rattleback,
        "tape; Kane and Levinson's ellipsoid rolling on a plane, oriented by Euler parameters (e0 dependent on the unit norm); their start is the default --x0 (docs/tops.md)".into(),
    ));
    let p = crate::systems::resolve("pendulum:1", false)?.info();
    v.push((
        "pendulum:N".into(),
        p,
        format!(
            "N = 1..{}; compiled for N = 1..4, tape otherwise; shown for N = 1",
            crate::systems::PENDULUM_CLI_MAX
        ),
    ));
    Ok(v)
}

/// What a generic run of system `name` does not check although the
/// system's physics has such limits, as the `# note:` line its CSV carries
/// after the header (issue 25.6): the generic `--system` path watches no
/// events, and `top_sliding` is the top, which falls and loses contact.
pub fn csv_note(name: &str) -> Option<&'static str> {
    (name == "top_sliding").then_some(
        "# note: --system top_sliding integrates the model as it is and watches no events: \
         no fall (tilt past the fall limit) and no loss of contact (normal force below 0) \
         ends the run, and the friction is the input fx, fy, fz (0 unless given), not \
         Coulomb's law; `kanegen simulate --contact coulomb` runs this model with both \
         events and Coulomb friction\n",
    )
}

/// `compiled` or `tape`.
pub fn describe(r: &Resolved) -> &'static str {
    if r.compiled { "compiled" } else { "tape" }
}
