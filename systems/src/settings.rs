//! Checked run settings shared by every front end (command line, Python):
//! the integration method and its tolerances, the number of output rows,
//! the number of worker threads.

use kanegen_runtime::ode::{Method, Output};

use crate::Error;

/// The relative tolerances accepted: below 1e-15 no step meets it in f64,
/// above 0.1 there is no error control to speak of (`--rtol 1`).
pub const RTOL_RANGE: (f64, f64) = (1e-15, 0.1);

/// Largest absolute tolerance accepted (the state is in cm, rad and rad/s).
pub const ATOL_MAX: f64 = 1.0;

/// Most output rows `--grid` or `--at` may ask for.
pub const MAX_ROWS: f64 = 2_000_000.0;

/// Parses the method and checks the tolerances.
pub fn method(integrator: &str, step: Option<f64>, rtol: f64, atol: f64) -> Result<Method, Error> {
    if !(RTOL_RANGE.0..=RTOL_RANGE.1).contains(&rtol) {
        return Err(Error::arg(
            "--rtol",
            format!(
                "expected a relative tolerance from {:e} to {}, got {rtol}",
                RTOL_RANGE.0, RTOL_RANGE.1
            ),
        ));
    }
    if !(atol > 0.0 && atol <= ATOL_MAX) {
        return Err(Error::arg(
            "--atol",
            format!("expected an absolute tolerance above 0 and at most {ATOL_MAX}, got {atol}"),
        ));
    }
    if step.is_some() && integrator != "rk4" {
        return Err(Error::arg(
            "--step",
            format!("a fixed step applies to rk4 only, not to `{integrator}` (which is adaptive)"),
        ));
    }
    match integrator {
        "dop853" => Ok(Method::Dop853),
        "dopri5" => Ok(Method::Dopri5),
        "rk4" => {
            let h =
                step.ok_or_else(|| Error::arg("--step", "rk4 needs a step, e.g. --step 1e-4"))?;
            Ok(Method::Rk4 {
                step: positive("--step", h)?,
            })
        }
        other => Err(Error::arg(
            "--integrator",
            format!("unknown integrator `{other}` (dop853, dopri5, rk4)"),
        )),
    }
}

/// `v` if it is a positive finite number, else an error naming `name`.
pub fn positive(name: &str, v: f64) -> Result<f64, Error> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(Error::arg(
            name,
            format!("expected a positive number, got {v}"),
        ))
    }
}

/// Most worker threads.
pub const MAX_THREADS: usize = 1024;

/// The number of worker threads for `--threads`.
pub fn threads(t: Option<usize>) -> Result<usize, Error> {
    match t {
        Some(0) => Err(Error::arg("--threads", "expected at least 1")),
        Some(n) if n > MAX_THREADS => Err(Error::arg(
            "--threads",
            format!("expected at most {MAX_THREADS}, got {n}"),
        )),
        Some(n) => Ok(n),
        None => Ok(std::thread::available_parallelism().map_or(1, |n| n.get())),
    }
}

/// The output rows of a run of `duration` s: every step, `--at` times
/// (comma-separated, in [0, duration], increasing; `-0` is the time 0) or
/// a `--grid` spacing; at most [`MAX_ROWS`] rows either way, checked before
/// anything is allocated.
pub fn output(at: Option<&str>, grid: Option<f64>, duration: f64) -> Result<Output, Error> {
    match (at, grid) {
        (Some(s), _) => {
            // + 0.0: `--at -0` is the time 0, written as 0
            let ts: Vec<f64> = crate::values::parse_numbers(s)
                .map_err(|e| Error::arg("--at", e))?
                .into_iter()
                .map(|t| t + 0.0)
                .collect();
            if ts.is_empty() {
                return Err(Error::arg("--at", "expected at least one time"));
            }
            if ts.len() as f64 > MAX_ROWS {
                return Err(Error::arg(
                    "--at",
                    format!("{} times; the limit is {MAX_ROWS:e}", ts.len()),
                ));
            }
            if let Some(t) = ts.iter().find(|t| !(**t >= 0.0 && **t <= duration)) {
                return Err(Error::arg(
                    "--at",
                    format!("time {t} is outside the run [0, {duration}]"),
                ));
            }
            if ts.windows(2).any(|w| w[1] < w[0]) {
                return Err(Error::arg("--at", "times must be in increasing order"));
            }
            Ok(Output::At(ts))
        }
        (None, Some(dt)) => {
            let dt = positive("--grid", dt)?;
            if duration / dt > MAX_ROWS {
                return Err(Error::arg(
                    "--grid",
                    format!(
                        "{dt:?} s over {duration:?} s is {:.3e} rows; the limit is {MAX_ROWS:e}",
                        duration / dt
                    ),
                ));
            }
            Ok(Output::Grid(dt))
        }
        (None, None) => Ok(Output::Steps),
    }
}
