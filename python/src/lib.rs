//! `kanegen._kanegen`: the native half of the Python package. Thin: every
//! function calls the same library code as the command line (`kanegen`
//! crate), so results and error messages are the CLI's. The Python half
//! (`kanegen/__init__.py`) adds the `Trajectory` wrapper and pandas.
//!
//! Errors: bad input and failed evaluations raise `ValueError` with the
//! CLI's message in Python terms (the keyword `params`, not `--param`; the
//! system as the user named it); nothing panics across the boundary (a
//! panic would still become a Python exception,
//! `pyo3_runtime.PanicException`, not a crash).
//!
//! Ctrl-C: `simulate` and `sweep` run on a worker thread while the calling
//! thread checks Python's signals every 20 ms ([`interruptible`]); a signal
//! handler's exception (KeyboardInterrupt) sets the runs' cancellation flag
//! (`kanegen_runtime::driver::with_cancel`) and is raised with the rows so
//! far attached as its `partial` attribute.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use kanegen_runtime::driver::{DriveConfig, DriveError, Inputs, SystemRun, simulate_system};
use kanegen_runtime::integrate::{IntegrateError, Output};
use kanegen_runtime::simulate::{End, SimConfig, SimError, simulate_into};
use kanegen_runtime::{TopModel, TopParams, checked_xdot};
use kanegen_systems::Error as CliError;
use kanegen_systems::Resolved;
use kanegen_systems::scenario::{Swept, TopOptions};
use kanegen_systems::top::TopOn as Model;
use numpy::ndarray::{Array1, Array2, ArrayViewD, Axis};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArrayDyn, PyReadonlyArrayDyn, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyAny;

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

fn cli(e: CliError) -> PyErr {
    value_error(python_terms(&e.0))
}

/// A command-line message in Python terms: every option `--name` becomes the
/// keyword (`--param` is `params`, `--mu-s` is `mu_s`, `--at` is `t_eval`,
/// `--integrator` is `method`, the flag `--powered` is `powered=True`).
fn python_terms(msg: &str) -> String {
    let mut out = String::with_capacity(msg.len());
    let b = msg.as_bytes();
    let mut i = 0;
    while i < msg.len() {
        let starts_option = msg[i..].starts_with("--")
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'-'))
            && b.get(i + 2).is_some_and(|c| c.is_ascii_lowercase());
        if !starts_option {
            let c = msg[i..].chars().next().unwrap_or(' ');
            out.push(c);
            i += c.len_utf8();
            continue;
        }
        let end = msg[i + 2..]
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '-'))
            .map_or(msg.len(), |k| i + 2 + k);
        let name = &msg[i + 2..end];
        out.push_str(&match name {
            "param" => "params".to_string(),
            "at" => "t_eval".to_string(),
            "integrator" => "method".to_string(),
            "powered" => "powered=True".to_string(),
            "stop-on-slip" => "stop_on_slip=True".to_string(),
            other => other.replace('-', "_"),
        });
        i = end;
    }
    out
}

/// Runs `f` on a worker thread while this thread, the GIL released between
/// checks, runs Python's signal handlers every 20 ms. The first exception
/// a handler raises (KeyboardInterrupt for Ctrl-C) sets `stop` (which the
/// runs in `f` watch through `with_cancel`) and is returned beside `f`'s
/// result once `f` has ended.
fn interruptible<T: Send>(
    py: Python<'_>,
    stop: &AtomicBool,
    f: impl FnOnce() -> T + Send,
) -> (T, Option<PyErr>) {
    use std::sync::mpsc::{RecvTimeoutError, channel};
    let (tx, rx) = channel::<()>();
    std::thread::scope(|scope| {
        let worker = scope.spawn(move || {
            let r = f();
            drop(tx);
            r
        });
        let mut rx = rx;
        let mut pending: Option<PyErr> = None;
        loop {
            // the sender is dropped when `f` returns (or unwinds)
            let (done, back) = py.detach(move || {
                let d = !matches!(
                    rx.recv_timeout(Duration::from_millis(20)),
                    Err(RecvTimeoutError::Timeout)
                );
                (d, rx)
            });
            rx = back;
            if done {
                break;
            }
            if pending.is_none()
                && let Err(e) = py.check_signals()
            {
                stop.store(true, Ordering::Relaxed);
                pending = Some(e);
            }
        }
        match worker.join() {
            Ok(r) => (r, pending),
            Err(panic) => std::panic::resume_unwind(panic),
        }
    })
}

/// `err` with `partial` as its attribute `partial`.
fn with_partial<'py>(py: Python<'py>, err: PyErr, partial: Bound<'py, PyAny>) -> PyErr {
    // an exception that takes no attributes is raised as it is
    let _ = err.value(py).setattr("partial", partial);
    err
}

/// The built-in systems as JSON text (`kanegen systems --json`).
#[pyfunction]
fn systems_json() -> PyResult<String> {
    Ok(kanegen_systems::catalogue::json().map_err(cli)?.to_string())
}

/// The eq. (40) comparison as JSON text (`kanegen eq40 --json`).
#[pyfunction]
fn eq40_json(py: Python<'_>) -> PyResult<String> {
    py.detach(|| {
        let r = kanegen_paper::eq40::report().map_err(|e| e.0)?;
        Ok::<_, String>(kanegen_paper::eq40::json(&r).to_string())
    })
    .map_err(value_error)
}

enum Kind {
    /// The paper's top on a surface, with its parameters.
    Top {
        model: Model,
        params: TopParams,
        /// `surface` as given (a built-in name or an expression).
        surface: String,
    },
    /// Any other built-in system, with parameter and input values.
    Other {
        r: Resolved,
        params: Vec<f64>,
        inputs: Vec<f64>,
    },
}

/// A mechanical system: the top on a surface, `pendulum:N`,
/// `rolling_disk`, ... (`kanegen.systems()`).
#[pyclass(module = "kanegen._kanegen", name = "NativeSystem", frozen)]
struct PySystem {
    kind: Kind,
    /// A model file's run defaults (its INPUT); none for the built-ins.
    defaults: kanegen_systems::RunDefaults,
    name: String,
    state: Vec<String>,
    params: Vec<(String, f64)>,
    inputs: Vec<String>,
    outputs: Vec<String>,
}

fn top_state() -> Vec<String> {
    ["q1", "q2", "q3", "q4", "q5", "u3", "u4", "u5"]
        .iter()
        .map(|s| s.to_string())
        .collect()
}

/// `x` as rows of length `n`: a 1-D array is one row, a 2-D array its
/// rows.
fn rows<'a>(x: &'a ArrayViewD<'a, f64>, n: usize) -> PyResult<(bool, Vec<Vec<f64>>)> {
    let shape = x.shape();
    let bad = || {
        value_error(format!(
            "x: expected shape ({n},) or (k, {n}), got {:?}",
            shape
        ))
    };
    match shape.len() {
        1 if shape[0] == n => Ok((false, vec![x.iter().copied().collect()])),
        2 if shape[1] == n => Ok((
            true,
            x.axis_iter(Axis(0))
                .map(|r| r.iter().copied().collect())
                .collect(),
        )),
        _ => Err(bad()),
    }
}

fn finite(v: &[f64], what: &str) -> PyResult<()> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(value_error(format!("{what}[{i}] is not finite ({})", v[i]))),
        None => Ok(()),
    }
}

#[pymethods]
impl PySystem {
    /// `System(name="top", surface="bowl", params=None, tape=False)`.
    ///
    /// `name`: `top` or any name of `kanegen.systems()` (`pendulum:3`,
    /// `rolling_disk`). `surface`: for the top, a built-in (bowl, flat,
    /// paraboloid) or an expression in x and y, derived now and run on the
    /// tape. `params`: parameter (or, for other systems, constant input)
    /// values by name; the rest keep their defaults.
    #[new]
    #[pyo3(signature = (name = "top", surface = None, params = None, tape = false))]
    fn new(
        name: &str,
        surface: Option<&str>,
        params: Option<BTreeMap<String, f64>>,
        tape: bool,
    ) -> PyResult<Self> {
        let specs: Vec<String> = params
            .unwrap_or_default()
            .iter()
            .map(|(k, v)| format!("{k}={v:?}"))
            .collect();
        if kanegen_systems::scenario(name) == kanegen_systems::Scenario::RollingTop {
            let surface = surface.unwrap_or("bowl");
            let model = Model::new(surface, tape).map_err(cli)?;
            let p = kanegen_systems::top::top_params(&specs).map_err(cli)?;
            let a = p.as_array();
            let names = ["m", "g", "r1", "r2", "I1", "I3"];
            return Ok(PySystem {
                defaults: Default::default(),
                kind: Kind::Top {
                    model,
                    params: p,
                    surface: surface.to_string(),
                },
                name: name.into(),
                state: top_state(),
                params: names.iter().map(|n| n.to_string()).zip(a).collect(),
                inputs: vec!["tau".into()],
                outputs: vec!["fn".into(), "ff".into(), "energy".into()],
            });
        }
        if surface.is_some() {
            return Err(value_error("surface: only for the top"));
        }
        let r = kanegen_systems::resolve(name, tape).map_err(cli)?;
        PySystem::of_resolved(r, name, &specs)
    }

    /// `System.from_autolev(text, name="autolev", params=None)`: the model
    /// an Autolev file's text describes, derived now and run on the tape
    /// (`name` is the model's name, a Rust identifier). Errors name the
    /// line and column of `text`.
    #[staticmethod]
    #[pyo3(signature = (text, name = "autolev", params = None))]
    fn from_autolev(
        text: &str,
        name: &str,
        params: Option<BTreeMap<String, f64>>,
    ) -> PyResult<Self> {
        let specs: Vec<String> = params
            .unwrap_or_default()
            .iter()
            .map(|(k, v)| format!("{k}={v:?}"))
            .collect();
        let r = kanegen_systems::resolve_autolev("<text>", name, text).map_err(cli)?;
        PySystem::of_resolved(r, name, &specs)
    }

    /// A model file's run defaults (its INPUT): a dict with `x0`,
    /// `duration`, `step`, `rtol`, `atol`, each None when not given (and
    /// for the built-in systems).
    #[getter]
    fn run_defaults(&self) -> BTreeMap<String, Option<Vec<f64>>> {
        let d = &self.defaults;
        let one = |v: Option<f64>| v.map(|v| vec![v]);
        BTreeMap::from([
            ("x0".to_string(), d.x0.clone()),
            ("duration".to_string(), one(d.duration)),
            ("step".to_string(), one(d.step)),
            ("rtol".to_string(), one(d.rtol)),
            ("atol".to_string(), one(d.atol)),
        ])
    }

    /// The system's name.
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }

    /// State names, in order (coordinates, then speeds).
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.state.clone()
    }

    /// Parameter values by name.
    #[getter]
    fn params(&self) -> BTreeMap<String, f64> {
        self.params.iter().cloned().collect()
    }

    /// Input names (the top: `tau`, the torque about its axis).
    #[getter]
    fn input_names(&self) -> Vec<String> {
        self.inputs.clone()
    }

    /// Output column names of `simulate`.
    #[getter]
    fn output_names(&self) -> Vec<String> {
        self.outputs.clone()
    }

    /// ẋ for one state (shape (n,)) or many (shape (k, n)), vectorized in
    /// Rust with the GIL released. For the top, the torque is `tau` or
    /// `inputs=[tau]`; for other systems `inputs` overrides the constant
    /// inputs (and `tau` is refused).
    #[pyo3(signature = (x, tau = 0.0, inputs = None))]
    fn xdot<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArrayDyn<'py, f64>,
        tau: f64,
        inputs: Option<Vec<f64>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = self.state.len();
        let (tau, inputs) = match (&self.kind, inputs) {
            (Kind::Top { .. }, None) => (tau, None),
            (Kind::Top { .. }, Some(v)) => {
                if tau != 0.0 {
                    return Err(value_error(
                        "give tau or inputs=[tau], not both (the top's one input is tau)",
                    ));
                }
                match v.as_slice() {
                    [t] => (*t, None),
                    _ => {
                        return Err(value_error(format!(
                            "inputs: expected 1 value (the top's input tau), found {}",
                            v.len()
                        )));
                    }
                }
            }
            (Kind::Other { .. }, inputs) => {
                if tau != 0.0 {
                    return Err(value_error(format!(
                        "tau: only for the top; {} takes inputs=[{}]",
                        self.name,
                        self.inputs.join(", ")
                    )));
                }
                (tau, inputs)
            }
        };
        if !tau.is_finite() {
            return Err(value_error(format!("tau: not finite ({tau})")));
        }
        let view = x.as_array();
        let (two_d, states) = rows(&view, n)?;
        let shape = x.shape().to_vec();
        let out: Vec<f64> = py
            .detach(|| -> Result<Vec<f64>, String> {
                let mut out = Vec::with_capacity(states.len() * n);
                for (i, s) in states.iter().enumerate() {
                    let xd = self
                        .xdot_one(s, tau, inputs.as_deref())
                        .map_err(|e| if two_d { format!("row {i}: {e}") } else { e })?;
                    out.extend(xd);
                }
                Ok(out)
            })
            .map_err(value_error)?;
        let a = numpy::ndarray::ArrayD::from_shape_vec(shape, out).map_err(value_error)?;
        Ok(a.into_pyarray(py))
    }

    /// The mass matrix at one state: the top's 3x3 for (u3, u4, u5), or
    /// the system's for its speeds.
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArrayDyn<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let view = x.as_array();
        let (two_d, states) = rows(&view, self.state.len())?;
        if two_d {
            return Err(value_error("x: mass_matrix takes one state, shape (n,)"));
        }
        finite(&states[0], "x")?;
        let m: Vec<Vec<f64>> = match &self.kind {
            Kind::Top { model, params, .. } => {
                let s: [f64; 8] = states[0].clone().try_into().map_err(|_| value_error("x"))?;
                model
                    .get()
                    .mass_matrix(&s, params)
                    .iter()
                    .map(|r| r.to_vec())
                    .collect()
            }
            Kind::Other { r, params, inputs } => {
                kanegen_systems::with_system!(&r.system, sys, N => {
                    let s: [f64; N] = states[0].clone().try_into().map_err(|_| value_error("x"))?;
                    let nu = N - sys.info().n_coordinates;
                    // row-major, nu x nu
                    let mut full = vec![0.0; nu * nu];
                    sys.mass_matrix(&s, params, inputs, &mut full);
                    let m: Vec<Vec<f64>> = full.chunks(nu).map(|r| r.to_vec()).collect();
                    m
                })
            }
        };
        let k = m.len();
        let a = Array2::from_shape_vec((k, k), m.concat()).map_err(value_error)?;
        Ok(a.into_pyarray(py))
    }

    /// `M(x) a − f(x)` at one state and accelerations `a` (one per speed):
    /// for a robot from URDF, the joint efforts that give `a` (inverse
    /// dynamics; the efforts `inputs` are taken as zero unless given). Not
    /// for the top.
    #[pyo3(signature = (x, a, inputs = None))]
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArrayDyn<'py, f64>,
        a: Vec<f64>,
        inputs: Option<Vec<f64>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let view = x.as_array();
        let (two_d, states) = rows(&view, self.state.len())?;
        if two_d {
            return Err(value_error(
                "x: inverse_dynamics takes one state, shape (n,)",
            ));
        }
        finite(&states[0], "x")?;
        finite(&a, "a")?;
        let Kind::Other {
            r,
            params,
            inputs: fixed,
        } = &self.kind
        else {
            return Err(value_error("inverse_dynamics: not for the top"));
        };
        let inp = inputs.unwrap_or_else(|| vec![0.0; fixed.len()]);
        if inp.len() != fixed.len() {
            return Err(value_error(format!(
                "inputs: expected {} values, found {}",
                fixed.len(),
                inp.len()
            )));
        }
        finite(&inp, "inputs")?;
        let out = kanegen_systems::with_system!(&r.system, sys, N => {
            let s: [f64; N] = states[0].clone().try_into().map_err(|_| value_error("x"))?;
            let nu = N - sys.info().n_coordinates;
            if a.len() != nu {
                return Err(value_error(format!(
                    "a: expected {nu} values (one per speed), found {}",
                    a.len()
                )));
            }
            let mut out = vec![0.0; nu];
            sys.inverse_dynamics(&s, params, &inp, &a, &mut out);
            out
        });
        if out.iter().any(|v| !v.is_finite()) {
            return Err(value_error("inverse_dynamics: not finite at this state"));
        }
        Ok(Array1::from_vec(out).into_pyarray(py))
    }

    /// The total energy at one state (shape (n,)) or many (shape (k, n)):
    /// the top's kinetic plus potential energy, or another system's
    /// `energy` output.
    fn energy<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArrayDyn<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let view = x.as_array();
        let (_, states) = rows(&view, self.state.len())?;
        let mut out = Vec::with_capacity(states.len());
        for s in &states {
            finite(s, "x")?;
            out.push(match &self.kind {
                Kind::Top { model, params, .. } => {
                    let x: [f64; 8] = s.clone().try_into().map_err(|_| value_error("x"))?;
                    model.get().energy(&x, params)
                }
                Kind::Other { r, params, inputs } => {
                    kanegen_systems::with_system!(&r.system, sys, N => {
                        let info = sys.info();
                        let k = info
                            .outputs
                            .iter()
                            .position(|o| o.name == "energy")
                            .ok_or_else(|| value_error(format!("{} has no energy output", self.name)))?;
                        let x: [f64; N] = s.clone().try_into().map_err(|_| value_error("x"))?;
                        let mut e = vec![0.0; info.outputs[k].len.max(1)];
                        sys.output(k, &x, params, inputs, &mut e);
                        e[0]
                    })
                }
            });
        }
        Ok(Array1::from_vec(out).into_pyarray(py))
    }

    /// Integrates from `x0` over `[0, duration]` and returns a dict of
    /// arrays (wrapped by `kanegen.Trajectory`): `t`, `x` (rows of the
    /// state), `outputs`, `output_names`, `events` (t, kind, detail),
    /// `status` (0 finished, 1 a terminal event, -1 failure, -2 interrupted),
    /// `message`.
    ///
    /// `method`: dop853, dopri5 or rk4 (with `step`). `t_eval`: output only
    /// at these times (increasing, in `[0, duration]`); `grid`: every `grid`
    /// s; otherwise every accepted step. Either at most 2e6 rows (as the
    /// command line's `--at` and `--grid`), checked before anything is
    /// allocated. Ctrl-C (any exception of a signal handler) stops the run
    /// within about 20 ms and is raised with the rows so far, as this dict
    /// with status -2, in its attribute `partial`.
    /// The top only: `powered` (the paper's torque band and drag; in
    /// quaternion coordinates too, rolling or with the exact law, the drag
    /// there on w3 = omega.d3),
    /// `model` (full, eq40, eq40-corrected), `fall_limit` (degrees),
    /// `mu_s`, `stop_on_slip`, and `orientation` (euler123, quaternion),
    /// `contact` (rolling, coulomb), `friction` (with coulomb: `exact`, the
    /// stick-slip law, in either orientation, or `smooth`,
    /// the law `-mu_k Fn v_P / sqrt(|v_P|^2 + v_eps^2)`), `mu_k`, `v_eps`:
    /// a run in quaternion coordinates or under the smooth law has its own
    /// columns (`state_names`, `output_names` in the dict; docs/tops.md).
    /// The rattleback takes `contact="coulomb"` with `mu_s`, `mu_k` too
    /// (`x0` its 9 numbers, rolling, or the sliding rattleback's 11, e0..e3,
    /// x, y, vx, vy, w1..w3): `kanegen simulate --system rattleback
    /// --contact coulomb`'s run and columns.
    #[pyo3(signature = (x0, duration, rtol = 1e-10, atol = 1e-10, method = "dop853", step = None,
        t_eval = None, grid = None, max_steps = 2_000_000, powered = false, model = "full",
        fall_limit = 60.0, mu_s = 0.3, stop_on_slip = false, orientation = "euler123",
        contact = "rolling", friction = "exact", mu_k = kanegen_systems::scenario::DEFAULT_MU_K,
        v_eps = kanegen_systems::scenario::DEFAULT_V_EPS))]
    #[allow(clippy::too_many_arguments)]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        x0: Vec<f64>,
        duration: f64,
        rtol: f64,
        atol: f64,
        method: &str,
        step: Option<f64>,
        t_eval: Option<Vec<f64>>,
        grid: Option<f64>,
        max_steps: usize,
        powered: bool,
        model: &str,
        fall_limit: f64,
        mu_s: f64,
        stop_on_slip: bool,
        orientation: &str,
        contact: &str,
        friction: &str,
        mu_k: f64,
        v_eps: f64,
    ) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        let n = self.state.len();
        // a sliding top may start from its 10 numbers q1..q5, u1..u5
        let sliding_start =
            matches!(self.kind, Kind::Top { .. }) && contact == "coulomb" && x0.len() == 10
                || kanegen_systems::rattleback::surface_of(&self.name).is_some()
                    && contact == "coulomb"
                    && x0.len() == 11;
        if x0.len() != n && !sliding_start {
            return Err(value_error(format!(
                "x0: expected {n} numbers ({}), found {}",
                self.state.join(","),
                x0.len()
            )));
        }
        finite(&x0, "x0")?;
        if !(duration.is_finite() && duration > 0.0) {
            return Err(value_error(format!(
                "duration: expected a positive number, got {duration}"
            )));
        }
        if max_steps == 0 {
            return Err(value_error("max_steps: expected at least 1"));
        }
        let method = kanegen_systems::settings::method(method, step, rtol, atol).map_err(cli)?;
        let output = output(t_eval, grid, duration)?;
        let drive = DriveConfig {
            method,
            rtol,
            atol,
            max_steps,
            output,
        };
        // the top's options as the command line's: checked by the library
        // (`mu_s = -1 is outside its domain (positive)`, by the keyword)
        let options = TopOptions {
            powered,
            model: model.to_string(),
            fall_limit,
            mu_s,
            stop_on_slip,
            orientation: orientation.to_string(),
            contact: contact.to_string(),
            friction: friction.to_string(),
            mu_k,
            v_eps,
            ..TopOptions::default()
        };
        let setup = match &self.kind {
            Kind::Top {
                params, surface, ..
            } => {
                let scenario = TopOptions {
                    surface: surface.clone(),
                    ..options
                }
                .check()
                .map_err(cli)?;
                let cfg = scenario.config(*params, &drive).map_err(cli)?;
                let friction = scenario.friction;
                if scenario.general() {
                    Setup::General(Box::new(general_run(&x0, duration, scenario, cfg)?))
                } else if let Some(friction) = friction {
                    Setup::Coulomb(
                        Box::new(general_run(&x0, duration, scenario, cfg)?),
                        friction,
                    )
                } else {
                    Setup::Top(cfg)
                }
            }
            // the rattleback under Coulomb friction: the command line's
            // `--system rattleback --contact coulomb`
            Kind::Other { .. }
                if kanegen_systems::rattleback::surface_of(&self.name).is_some()
                    && contact != "rolling" =>
            {
                kanegen_systems::scenario::Contact::parse(contact).map_err(cli)?;
                if options
                    .given()
                    .iter()
                    .any(|n| !matches!(*n, "--contact" | "--mu-s" | "--mu-k"))
                {
                    return Err(value_error(
                        "the rattleback's Coulomb run takes contact, mu_s and mu_k of the top's options",
                    ));
                }
                let friction = kanegen_systems::rattleback::friction(mu_s, mu_k).map_err(cli)?;
                Setup::Rattleback(drive, friction)
            }
            Kind::Other { .. } => {
                if !options.given().is_empty() {
                    return Err(value_error(
                        "powered, model, fall_limit, mu_s, stop_on_slip, orientation, contact, friction, mu_k and v_eps are options of the top",
                    ));
                }
                Setup::Other(drive)
            }
        };
        let stop = Arc::new(AtomicBool::new(false));
        let (res, pending) = interruptible(py, &stop, || {
            kanegen_runtime::driver::with_cancel(&stop, || self.run(&x0, duration, &setup))
        });
        if let Some(e) = pending {
            let partial = match res {
                Ok(run) => run.into_dict(py, n, self.outputs.len())?.into_any(),
                Err(_) => py.None().into_bound(py),
            };
            return Err(with_partial(py, e, partial));
        }
        let run = res.map_err(value_error)?;
        run.into_dict(py, n, self.outputs.len())
    }
}

/// The rows `t_eval` or `grid` ask for, checked as the command line checks
/// `--at` and `--grid` (at most [`kanegen_systems::settings::MAX_ROWS`] rows,
/// before anything is allocated).
fn output(t_eval: Option<Vec<f64>>, grid: Option<f64>, duration: f64) -> PyResult<Output> {
    use kanegen_systems::settings::MAX_ROWS;
    match (t_eval, grid) {
        (Some(_), Some(_)) => Err(value_error("give t_eval or grid, not both")),
        (Some(ts), None) => {
            if ts.is_empty() {
                return Err(value_error("t_eval: expected at least one time"));
            }
            if ts.len() as f64 > MAX_ROWS {
                return Err(value_error(format!(
                    "t_eval: {} times; the limit is {MAX_ROWS:e}",
                    ts.len()
                )));
            }
            if let Some(t) = ts.iter().find(|t| !(**t >= 0.0 && **t <= duration)) {
                return Err(value_error(format!(
                    "t_eval: time {t} is outside the run [0, {duration}]"
                )));
            }
            if ts.windows(2).any(|w| w[1] < w[0]) {
                return Err(value_error("t_eval: times must be in increasing order"));
            }
            // + 0.0: -0.0 is the time 0
            Ok(Output::At(ts.into_iter().map(|t| t + 0.0).collect()))
        }
        (None, Some(dt)) => {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(value_error(format!(
                    "grid: expected a positive number, got {dt}"
                )));
            }
            if duration / dt > MAX_ROWS {
                return Err(value_error(format!(
                    "grid: {dt:?} s over {duration:?} s is {:.3e} rows; the limit is {MAX_ROWS:e}",
                    duration / dt
                )));
            }
            Ok(Output::Grid(dt))
        }
        (None, None) => Ok(Output::Steps),
    }
}

/// The run of the top as an ordinary system
/// ([`kanegen_systems::general::GeneralTop`]), from `x0` in the paper's
/// angles (8 numbers, or 10 with the Coulomb contact).
fn general_run(
    x0: &[f64],
    duration: f64,
    scenario: kanegen_systems::scenario::TopScenario,
    cfg: SimConfig,
) -> PyResult<kanegen_systems::scenario::TopRun> {
    let (x8, x10) = match x0.len() {
        8 => (std::array::from_fn(|i| x0[i]), None),
        10 => (
            [x0[0], x0[1], x0[2], x0[3], x0[4], x0[7], x0[8], x0[9]],
            Some(std::array::from_fn(|i| x0[i])),
        ),
        k => {
            return Err(value_error(format!(
                "x0: expected 8 numbers q1,q2,q3,q4,q5,u3,u4,u5 (or 10, q1..q5,u1..u5, with contact=\"coulomb\"), found {k}"
            )));
        }
    };
    Ok(kanegen_systems::scenario::TopRun {
        x0: x8,
        x10,
        duration,
        scenario,
        cfg,
    })
}

/// The settings of one run of `simulate`, checked before it starts.
enum Setup {
    /// The top's: the library's [`SimConfig`] of its scenario.
    Top(SimConfig),
    /// The top set up by `GeneralTop` (quaternion coordinates, the smooth
    /// law).
    General(Box<kanegen_systems::scenario::TopRun>),
    /// The paper's top under Coulomb's exact stick-slip law, in the
    /// paper's angles (`kanegen simulate --contact coulomb`'s run).
    Coulomb(
        Box<kanegen_systems::scenario::TopRun>,
        kanegen_runtime::coulomb::Friction,
    ),
    /// Any other system's: the integrator.
    Other(DriveConfig),
    /// The rattleback under Coulomb friction (`kanegen simulate --system
    /// rattleback --contact coulomb`'s run): the integrator and the
    /// coefficients.
    Rattleback(DriveConfig, kanegen_runtime::coulomb::Friction),
}

impl PySystem {
    /// One run of `simulate` (on the worker thread).
    fn run(&self, x0: &[f64], duration: f64, setup: &Setup) -> Result<Run, String> {
        match (&self.kind, setup) {
            (
                Kind::Top {
                    model: m, surface, ..
                },
                Setup::Top(cfg),
            ) => {
                let s: [f64; 8] = x0.try_into().map_err(|_| "x0".to_string())?;
                // the compiled built-ins monomorphized (the integrator then
                // inlines their xdot; through `dyn TopModel` a run of Case 3
                // took about 5% longer), any other surface through the tape
                Ok(match m {
                    Model::Compiled(c) => match surface.as_str() {
                        "bowl" => run_top(&kanegen_systems::top::Bowl, s, duration, cfg),
                        "flat" => run_top(&kanegen_systems::top::Flat, s, duration, cfg),
                        "paraboloid" => {
                            run_top(&kanegen_systems::top::Paraboloid, s, duration, cfg)
                        }
                        _ => run_top(*c, s, duration, cfg),
                    },
                    Model::Tape(t) => run_top(t.as_ref(), s, duration, cfg),
                })
            }
            (Kind::Top { .. }, Setup::General(run)) => Ok(run_general(run)),
            (Kind::Top { model: m, .. }, Setup::Coulomb(run, friction)) => {
                Ok(run_coulomb(m, run, *friction))
            }
            (Kind::Other { params, .. }, Setup::Rattleback(drive, friction)) => Ok(run_rattleback(
                &self.name, x0, duration, params, drive, *friction,
            )),
            (Kind::Other { r, params, inputs }, Setup::Other(drive)) => {
                Ok(kanegen_systems::with_system!(&r.system, sys, N => {
                    run_other::<N>(sys.as_ref(), x0, duration, params, inputs, drive)
                }))
            }
            _ => Err("the run's settings are not this system's".to_string()),
        }
    }

    fn xdot_one(&self, s: &[f64], tau: f64, inputs: Option<&[f64]>) -> Result<Vec<f64>, String> {
        if let Some(i) = s.iter().position(|v| !v.is_finite()) {
            return Err(format!("x[{i}] is not finite ({})", s[i]));
        }
        match &self.kind {
            Kind::Top { model, params, .. } => {
                let x: [f64; 8] = s.try_into().map_err(|_| "x".to_string())?;
                checked_xdot(model.get(), &x, params, tau)
                    .map(|v| v.to_vec())
                    .map_err(|e| e.to_string())
            }
            Kind::Other {
                r,
                params,
                inputs: fixed,
            } => {
                let inp = inputs.unwrap_or(fixed);
                if inp.len() != fixed.len() {
                    return Err(format!(
                        "inputs: expected {} values, found {}",
                        fixed.len(),
                        inp.len()
                    ));
                }
                kanegen_systems::with_system!(&r.system, sys, N => {
                    let x: [f64; N] = s.try_into().map_err(|_| "x".to_string())?;
                    let xd = sys.xdot(&x, params, inp);
                    match xd.iter().position(|v| !v.is_finite()) {
                        Some(i) => Err(format!("the state derivative is not finite (component {i})")),
                        None => Ok(xd.to_vec()),
                    }
                })
            }
        }
    }
}

/// A finished (or failed) run, ready for Python.
#[derive(Default)]
struct Run {
    t: Vec<f64>,
    x: Vec<f64>,
    outputs: Vec<f64>,
    events: Vec<(f64, String, String)>,
    status: i32,
    message: String,
    steps: usize,
    /// A general run's own column names: (state, outputs).
    names: Option<(Vec<String>, Vec<String>)>,
}

impl Run {
    /// A run that ended: its events, steps and how it ended.
    fn ended(&mut self, events: &[kanegen_runtime::simulate::Event], steps: usize, end: End) {
        self.events = events
            .iter()
            .map(|e| (e.t, e.kind.name().to_string(), e.detail.clone()))
            .collect();
        self.steps = steps;
        match end {
            End::Finished => self.message = "finished".into(),
            End::Stopped(k) => {
                self.status = 1;
                self.message = format!("stopped: {}", k.name());
            }
        }
    }

    /// A run that failed: interrupted (-2) or an error (-1).
    fn failed(&mut self, e: &SimError) {
        self.status = if matches!(e, SimError::Integrate(IntegrateError::Interrupted { .. })) {
            -2
        } else {
            -1
        };
        self.message = e.to_string();
    }

    fn into_dict<'py>(
        self,
        py: Python<'py>,
        n: usize,
        no: usize,
    ) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        use pyo3::types::PyDictMethods;
        let (n, no) = self
            .names
            .as_ref()
            .map_or((n, no), |(s, o)| (s.len(), o.len()));
        let k = self.t.len();
        let d = pyo3::types::PyDict::new(py);
        let t: Bound<'py, PyArray1<f64>> = Array1::from_vec(self.t).into_pyarray(py);
        d.set_item("t", t)?;
        d.set_item(
            "x",
            Array2::from_shape_vec((k, n), self.x)
                .map_err(value_error)?
                .into_pyarray(py),
        )?;
        d.set_item(
            "outputs",
            Array2::from_shape_vec((k, no), self.outputs)
                .map_err(value_error)?
                .into_pyarray(py),
        )?;
        d.set_item("events", self.events)?;
        d.set_item("status", self.status)?;
        d.set_item("message", self.message)?;
        d.set_item("steps", self.steps)?;
        if let Some((s, o)) = self.names {
            d.set_item("state_names", s)?;
            d.set_item("output_names", o)?;
        }
        Ok(d)
    }
}

fn run_top<M: TopModel + ?Sized>(model: &M, x0: [f64; 8], duration: f64, cfg: &SimConfig) -> Run {
    let mut run = Run::default();
    let res = simulate_into(model, x0, duration, cfg, &mut |r| {
        run.t.push(r.t);
        run.x.extend(r.x);
        run.outputs.extend([r.fn_, r.ff, r.energy]);
    });
    match res {
        Ok(tr) => run.ended(&tr.events, tr.stats.accepted, tr.end),
        Err(e) => run.failed(&e),
    }
    run
}

/// A run of the paper's top under Coulomb's exact stick-slip law in the
/// paper's angles: the library's run, as `kanegen simulate --contact
/// coulomb`'s, with its CSV's columns (the 10-number state q1..q5,
/// u1..u5, then sliding, slip_speed, fn, ff, energy, work_drive,
/// work_friction).
fn run_coulomb(
    model: &Model,
    tr: &kanegen_systems::scenario::TopRun,
    friction: kanegen_runtime::coulomb::Friction,
) -> Run {
    let mut run = Run::default();
    let sliding = match tr.scenario.sliding(matches!(model, Model::Tape(_))) {
        Ok(s) => s,
        Err(e) => {
            run.status = -1;
            run.message = python_terms(&e.to_string());
            return run;
        }
    };
    let states = ["q1", "q2", "q3", "q4", "q5", "u1", "u2", "u3", "u4", "u5"];
    run.names = Some((
        states.map(String::from).to_vec(),
        kanegen_runtime::coulomb::CoulombRow::<10>::OUTPUT_NAMES
            .map(String::from)
            .to_vec(),
    ));
    let x0 = tr.sliding_x0(model.get());
    let res = kanegen_runtime::coulomb::simulate_coulomb(
        model.get(),
        sliding.as_ref(),
        x0,
        tr.duration,
        &tr.cfg,
        friction,
        &mut |r| {
            run.t.push(r.t);
            run.x.extend(r.x);
            run.outputs.extend(r.outputs());
        },
    );
    match res {
        Ok(tr) => run.ended(&tr.events, tr.stats.accepted, tr.end),
        Err(e) => run.failed(&e),
    }
    run
}

/// A run of the rattleback under Coulomb friction, as `kanegen simulate
/// --system rattleback --contact coulomb`'s (`kanegen_systems::rattleback`):
/// from its 9 numbers (rolling) or 11 (e0..e3, x, y, vx, vy, w1..w3), its
/// CSV's columns (the 11-number state, then sliding, slip_speed, fn, ff,
/// energy, work_drive, work_friction, spin, configuration_residual).
fn run_rattleback(
    name: &str,
    x0: &[f64],
    duration: f64,
    params: &[f64],
    drive: &DriveConfig,
    friction: kanegen_runtime::coulomb::Friction,
) -> Run {
    let mut run = Run::default();
    let c = match kanegen_systems::rattleback::Coulomb::of(name) {
        Ok(c) => c,
        Err(e) => {
            run.status = -1;
            run.message = python_terms(&e.0);
            return run;
        }
    };
    let start = match c.start(x0, params) {
        Ok(x) => x,
        Err(e) => {
            run.status = -1;
            run.message = python_terms(&e.0);
            return run;
        }
    };
    let cols = kanegen_systems::rattleback::columns();
    let ns = kanegen_runtime::coulomb::SLIDING_RATTLEBACK_STATE.len();
    run.names = Some((
        cols[..ns].iter().map(|s| s.to_string()).collect(),
        cols[ns..].iter().map(|s| s.to_string()).collect(),
    ));
    let (mut t, mut x, mut o) = (Vec::new(), Vec::new(), Vec::new());
    let res = c.simulate(params, start, duration, drive, friction, &mut |ti, v| {
        t.push(ti);
        x.extend_from_slice(&v[..ns]);
        o.extend_from_slice(&v[ns..]);
    });
    (run.t, run.x, run.outputs) = (t, x, o);
    match res {
        Ok(tr) => run.ended(&tr.events, tr.stats.accepted, tr.end),
        Err(e) => run.failed(&e),
    }
    run
}

/// A run of the top set up by `GeneralTop` (quaternion coordinates under
/// any contact, the smooth law): the library's set-up and run, as
/// `kanegen simulate`'s.
fn run_general(tr: &kanegen_systems::scenario::TopRun) -> Run {
    let mut run = Run::default();
    let g = match kanegen_systems::general::GeneralTop::new(tr, false) {
        Ok(g) => g,
        Err(e) => {
            run.status = -1;
            run.message = python_terms(&e.0);
            return run;
        }
    };
    let ns = g.state_names().len();
    run.names = Some((
        g.state_names(),
        g.extra_columns().into_iter().map(String::from).collect(),
    ));
    let res = g.simulate(tr, &mut |t, v| {
        run.t.push(t);
        run.x.extend_from_slice(&v[..ns]);
        run.outputs.extend_from_slice(&v[ns..]);
    });
    match res {
        Ok(out) => run.ended(&out.events, out.stats.accepted, out.end),
        Err(e) => run.failed(&e),
    }
    run
}

fn run_other<const N: usize>(
    sys: &(dyn kanegen_runtime::System<N> + Send + Sync),
    x0: &[f64],
    duration: f64,
    params: &[f64],
    inputs: &[f64],
    drive: &DriveConfig,
) -> Run {
    let mut run = Run::default();
    let Ok(x0) = <[f64; N]>::try_from(x0) else {
        run.status = -1;
        run.message = format!("x0: expected {N} numbers");
        return run;
    };
    let mut sr = SystemRun::new(sys);
    sr.params = params.to_vec();
    sr.inputs = Inputs::Constant(inputs.to_vec());
    let res = simulate_system(&sr, x0, duration, drive, &mut |row| {
        run.t.push(row.t);
        run.x.extend(row.x);
        run.outputs.extend(&row.outputs);
    });
    match res {
        Ok(tr) => {
            run.steps = tr.outcome.stats.accepted;
            run.message = "finished".into();
        }
        Err(e) => {
            run.status = if matches!(e, DriveError::Integrate(IntegrateError::Interrupted { .. })) {
                -2
            } else {
                -1
            };
            run.message = e.to_string();
        }
    }
    run
}

/// A sweep of the top (`kanegen sweep`): `params` as on the command line
/// (`q1=0.5:2.5:11`, `u5=150..320` with `samples`), run on `threads`
/// threads with the GIL released. Returns the CSV text the command line
/// writes (the same bytes); `kanegen.sweep` turns it into columns. Ctrl-C
/// stops the runs under way and raises KeyboardInterrupt with the CSV text
/// of the runs finished before it (header first) as its attribute
/// `partial`.
#[pyfunction]
#[pyo3(signature = (params, case = 3, powered = false, duration = 30.0, surface = "bowl",
    samples = None, seed = 1, threads = None, mu_s = 0.3, stop_on_slip = false,
    rtol = 1e-10, atol = 1e-10, model = "full"))]
#[allow(clippy::too_many_arguments)]
fn sweep_csv(
    py: Python<'_>,
    params: Vec<String>,
    case: usize,
    powered: bool,
    duration: f64,
    surface: &str,
    samples: Option<usize>,
    seed: u64,
    threads: Option<usize>,
    mu_s: f64,
    stop_on_slip: bool,
    rtol: f64,
    atol: f64,
    model: &str,
) -> PyResult<String> {
    use kanegen_paper::sweep;
    let axes = params
        .iter()
        .map(|p| sweep::parse_axis(p))
        .collect::<Result<Vec<_>, _>>()
        .map_err(cli)?;
    // every swept value in its domain before the first run (the same
    // check as `kanegen sweep`; the message names the keyword)
    let scenario = TopOptions {
        surface: surface.to_string(),
        powered,
        model: model.to_string(),
        mu_s,
        stop_on_slip,
        ..TopOptions::default()
    }
    .check_swept(Swept {
        mu_s_max: Some(sweep::mu_s_max(&axes, mu_s)),
        mu_k: false,
    })
    .map_err(cli)?;
    sweep::axes_in_domains(&axes, mu_s, false).map_err(|e| value_error(format!("params: {e}")))?;
    sweep::check_axes(&axes, mu_s, false).map_err(cli)?;
    // every parameter used or refused (the command line refuses these too)
    let swept = |names: &[&str]| {
        axes.iter()
            .any(|a| names.contains(&sweep::NAMES[a.which()]))
    };
    if swept(&["mu_k"]) {
        return Err(value_error(
            "params: mu_k is the kinetic friction of the sliding top, which kanegen.sweep does not run (it sweeps the rolling top, which has no mu_k; the command line's sweep runs the sliding one with its option contact coulomb)",
        ));
    }
    if !powered && swept(&["torque", "nu"]) {
        return Err(value_error(
            "params: torque and nu are parameters of the powered model: add powered=True",
        ));
    }
    let random = axes.iter().any(|a| matches!(a, sweep::Axis::Random { .. }));
    let samples = match (random, samples) {
        (true, Some(n)) if n >= 1 => n,
        (true, _) => {
            return Err(value_error(
                "samples: random parameters (lo..hi) need samples >= 1",
            ));
        }
        (false, Some(_)) => {
            return Err(value_error(
                "samples: only with random parameters (name=lo..hi)",
            ));
        }
        (false, None) => 1,
    };
    let plan = sweep::Plan {
        axes,
        samples,
        seed,
    };
    let total = plan
        .checked_len()
        .filter(|n| *n <= sweep::MAX_RUNS)
        .ok_or_else(|| value_error(format!("params: more than {} runs", sweep::MAX_RUNS)))?;
    let c = kanegen_runtime::cases::case(case)
        .ok_or_else(|| value_error(format!("case: expected 1, 2, 3 or 4, got {case}")))?;
    if !(duration.is_finite() && duration > 0.0) {
        return Err(value_error(format!(
            "duration: expected a positive number, got {duration}"
        )));
    }
    let method = kanegen_systems::settings::method("dop853", None, rtol, atol).map_err(cli)?;
    let m = scenario.top(false).map_err(cli)?;
    let params = kanegen_systems::top::top_params(&[]).map_err(cli)?;
    let drive = DriveConfig {
        method,
        rtol,
        atol,
        max_steps: SimConfig::default().max_steps,
        output: Output::Steps,
    };
    let mut base = scenario.config(params, &drive).map_err(cli)?;
    // the energy of a row is not reported
    base.energy = false;
    let nthreads = kanegen_systems::settings::threads(threads).map_err(cli)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(nthreads)
        .build()
        .map_err(value_error)?;
    let stop = Arc::new(AtomicBool::new(false));
    let (rows, pending): (Vec<Option<String>>, _) = interruptible(py, &stop, || {
        use rayon::prelude::*;
        pool.install(|| {
            (0..total)
                .into_par_iter()
                .with_max_len(1)
                .map(|k| {
                    if stop.load(Ordering::Relaxed) {
                        return None;
                    }
                    let r = kanegen_runtime::driver::with_cancel(&stop, || {
                        sweep::run_one(m.get(), &plan, k, c.x0, duration, &base)
                    });
                    // a run the interruption cut short is no result
                    let cut = r.outcome == "error" && r.detail.starts_with("interrupted at t");
                    (!(cut && stop.load(Ordering::Relaxed))).then(|| sweep::row(&r))
                })
                .collect()
        })
    });
    let mut text = sweep::header(&plan);
    for r in rows.iter().flatten() {
        text.push_str(r);
    }
    if let Some(e) = pending {
        let partial = pyo3::types::PyString::new(py, &text).into_any();
        return Err(with_partial(py, e, partial));
    }
    Ok(text)
}

/// The native module.
#[pymodule]
fn _kanegen(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySystem>()?;
    m.add_function(wrap_pyfunction!(systems_json, m)?)?;
    m.add_function(wrap_pyfunction!(eq40_json, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_csv, m)?)?;
    Ok(())
}

impl PySystem {
    /// A system other than the top, with `specs` (`name=value`) applied.
    fn of_resolved(r: kanegen_systems::Resolved, name: &str, specs: &[String]) -> PyResult<Self> {
        let mut info = r.info();
        // messages name the system as the user did (`pendulum:3`)
        info.name = name.to_string();
        let v = kanegen_systems::values::values(&info, specs).map_err(cli)?;
        Ok(PySystem {
            defaults: r.defaults.clone(),
            name: r.name.clone(),
            state: info.state.clone(),
            params: info
                .params
                .iter()
                .map(|q| q.name.clone())
                .zip(v.params.iter().copied())
                .collect(),
            inputs: info.inputs.iter().map(|q| q.name.clone()).collect(),
            outputs: info.output_columns(),
            kind: Kind::Other {
                r,
                params: v.params,
                inputs: v.inputs,
            },
        })
    }
}
