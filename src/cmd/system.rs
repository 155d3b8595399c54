//! `--system NAME` for any built-in system other than the top: parameters
//! and inputs by name (`--param name=value`), and the generic forms of
//! `xdot`, `simulate`, `emit` and `sweep` on [`kanegen_systems`].

use kanegen_runtime::driver::{DriveConfig, SystemRun, simulate_system};
use kanegen_runtime::{System, SystemInfo};

use super::{CliError, csv_record, parse_numbers};
use kanegen_systems::Resolved;
use kanegen_systems::with_system;

pub use kanegen_systems::values::{Values, assignment, param_names, state, values};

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
    let model = kanegen_systems::model(name)?;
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

pub use kanegen_systems::catalogue::{catalogue, csv_note, describe};
