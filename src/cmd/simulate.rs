//! `kanegen simulate`: integrate a system (the top by default) and write its trajectory as CSV.

use kanegen_runtime::cases;
use kanegen_runtime::integrate::{Method, Output};
use kanegen_runtime::simulate::{End, ModelKind, Powered, SimConfig, Trajectory};

use super::{CliError, Model, parse_numbers};
use crate::output::{Interrupt, OutLock, OutStream, Target};

/// Arguments of `kanegen simulate`.
#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    /// Table 2 case 1..4 (initial state and duration).
    #[arg(long, conflicts_with = "x0", allow_hyphen_values = true)]
    pub case: Option<usize>,
    /// Initial state q1,q2,q3,q4,q5,u3,u4,u5 (cm, rad, rad/s); with
    /// `--contact coulomb` also 10 numbers q1..q5,u1..u5 (u1 = q1', u2 = q2'),
    /// which may be sliding.
    #[arg(long, allow_hyphen_values = true)]
    pub x0: Option<String>,
    /// Duration, s (default: the case's, required with --x0).
    #[arg(long, allow_hyphen_values = true)]
    pub duration: Option<f64>,
    /// Surface h(x, y): a Rust expression in x and y, or a built-in (bowl, flat, paraboloid).
    #[arg(long, default_value = "bowl", allow_hyphen_values = true)]
    pub surface: String,
    /// Evaluate built-ins on the tape instead of the compiled code.
    #[arg(long)]
    pub tape: bool,
    /// Powered model: torque in the band r3 < r < r4 and drag, eqs. (48)-(49).
    #[arg(long)]
    pub powered: bool,
    /// Torque constant in the band, dyne cm.
    #[arg(
        long,
        default_value_t = 85.0,
        allow_hyphen_values = true,
        requires = "powered"
    )]
    pub torque: f64,
    /// Inner radius of the torque band, cm.
    #[arg(
        long,
        default_value_t = 0.6,
        allow_hyphen_values = true,
        requires = "powered"
    )]
    pub r3: f64,
    /// Outer radius of the torque band, cm.
    #[arg(
        long,
        default_value_t = 2.5,
        allow_hyphen_values = true,
        requires = "powered"
    )]
    pub r4: f64,
    /// Aerodynamic drag coefficient nu, 1/s.
    #[arg(
        long,
        default_value_t = 0.09,
        allow_hyphen_values = true,
        requires = "powered"
    )]
    pub nu: f64,
    /// Equations: full (generated), eq40 (the paper's, as printed) or eq40-corrected (eq. 40 with the generated coefficients).
    #[arg(long, default_value = "full", allow_hyphen_values = true)]
    pub model: String,
    /// Integrator and tolerances.
    #[command(flatten)]
    pub integ: IntegratorArgs,
    /// Output only at these times (from the dense output), comma-separated.
    #[arg(long, allow_hyphen_values = true)]
    pub at: Option<String>,
    /// Output on a fixed grid with this spacing, s.
    #[arg(long, conflicts_with = "at", allow_hyphen_values = true)]
    pub grid: Option<f64>,
    /// Fall limit on the tilt acos(cos q3 cos q4), degrees in (0, 180], or
    /// `none` (no fall event: a tippe top turns upside down).
    #[arg(long, default_value = "60", allow_hyphen_values = true, value_parser = fall_limit)]
    pub fall_limit: f64,
    /// Static friction coefficient: the slip check (rolling), or where
    /// sliding starts (coulomb).
    #[arg(long, default_value_t = 0.3, allow_hyphen_values = true)]
    pub mu_s: f64,
    /// The contact: rolling (no slip, the paper's model; slip is only
    /// reported) or coulomb (rolling while the friction needed is within
    /// mu_s Fn, sliding with friction mu_k Fn otherwise, exact switches).
    #[arg(long, default_value = "rolling", allow_hyphen_values = true)]
    pub contact: String,
    /// Kinetic friction coefficient of sliding (with --contact coulomb).
    #[arg(long, default_value_t = DEFAULT_MU_K, allow_hyphen_values = true)]
    pub mu_k: f64,
    /// End the run when the top would slip.
    #[arg(long)]
    pub stop_on_slip: bool,
    /// Write the CSV here (default: standard output).
    #[arg(long, allow_hyphen_values = true)]
    pub out: Option<std::path::PathBuf>,
    /// Also draw the trajectory of R (x = q1, y = q2) to this .svg or .png file.
    #[arg(long, allow_hyphen_values = true)]
    pub plot: Option<std::path::PathBuf>,
    /// Also write an interactive 3D view of the run to this .html file
    /// (the same page as `kanegen view` makes from the CSV).
    #[arg(long, allow_hyphen_values = true)]
    pub view: Option<std::path::PathBuf>,
    // The system; its help lists `kanegen_systems::NAMES`.
    #[arg(
        long,
        default_value = "top",
        allow_hyphen_values = true,
        help = format!(
            "The system: {} (`kanegen systems`). Systems other than the top take --x0 in their listed state order and --duration",
            kanegen_systems::NAMES
        )
    )]
    pub system: String,
    /// Set a parameter (or, for systems other than the top, a constant
    /// input): name=value, repeatable. The top's: m g r1 r2 I1 I3.
    #[arg(long = "param", allow_hyphen_values = true)]
    pub params: Vec<String>,
}

/// `--fall-limit`: a number of degrees, or `none`
/// ([`kanegen_runtime::simulate::NO_FALL_LIMIT`]).
fn fall_limit(s: &str) -> Result<f64, String> {
    if s == "none" {
        return Ok(kanegen_runtime::simulate::NO_FALL_LIMIT);
    }
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("expected degrees in (0, 180] or none, got `{s}`")),
    }
}

/// The kinetic friction coefficient `--mu-k` defaults to (docs/sliding.md
/// says where the value comes from).
pub const DEFAULT_MU_K: f64 = 0.25;

/// Resolved inputs of a run.
pub struct Run {
    /// Initial state.
    pub x0: [f64; 8],
    /// With `--contact coulomb`: the coefficients and the 10-number
    /// initial state (u1, u2 from the rolling constraint when `--x0` had 8
    /// numbers or `--case` was given).
    pub coulomb: Option<(kanegen_runtime::coulomb::Friction, Option<[f64; 10]>)>,
    /// Duration.
    pub duration: f64,
    /// Settings.
    pub cfg: SimConfig,
}

use kanegen_systems::settings::positive;

/// The integrator options shared by `simulate`, `sweep` and `paper`.
#[derive(clap::Args, Debug, Clone)]
pub struct IntegratorArgs {
    /// Integrator: dop853, dopri5 or rk4 (the paper used a fixed-step Runge-Kutta).
    #[arg(long, default_value = "dop853", allow_hyphen_values = true)]
    pub integrator: String,
    /// Relative tolerance (adaptive integrators), 1e-15 to 0.1; a model file's RELERR if it gives one [default: 1e-10].
    #[arg(long, allow_hyphen_values = true, conflicts_with = "step")]
    pub rtol: Option<f64>,
    /// Absolute tolerance (adaptive integrators), above 0 and at most 1; a model file's ABSERR if it gives one [default: 1e-10].
    #[arg(long, allow_hyphen_values = true, conflicts_with = "step")]
    pub atol: Option<f64>,
    /// Step, s (rk4).
    #[arg(long, allow_hyphen_values = true)]
    pub step: Option<f64>,
    /// Largest number of integrator steps per segment (a run that needs
    /// more stops with "too many steps").
    #[arg(long, default_value_t = 2_000_000, allow_hyphen_values = true)]
    pub max_steps: usize,
}

/// The tolerances when neither the command line nor a model file gives one.
pub const DEFAULT_TOLERANCE: f64 = 1e-10;

impl IntegratorArgs {
    /// `--rtol`, or [`DEFAULT_TOLERANCE`].
    pub fn rtol(&self) -> f64 {
        self.rtol.unwrap_or(DEFAULT_TOLERANCE)
    }

    /// `--atol`, or [`DEFAULT_TOLERANCE`].
    pub fn atol(&self) -> f64 {
        self.atol.unwrap_or(DEFAULT_TOLERANCE)
    }

    /// These options with a system's own defaults (a model file's RELERR
    /// and ABSERR) where the command line gives none.
    pub fn with_defaults(&self, d: &kanegen_systems::RunDefaults) -> IntegratorArgs {
        IntegratorArgs {
            rtol: self.rtol.or(d.rtol),
            atol: self.atol.or(d.atol),
            ..self.clone()
        }
    }

    /// `--max-steps`, at least 1.
    pub fn max_steps(&self) -> Result<usize, CliError> {
        if self.max_steps == 0 {
            return Err(CliError::arg("--max-steps", "expected at least 1"));
        }
        Ok(self.max_steps)
    }

    /// The method, with the tolerances checked.
    pub fn method(&self) -> Result<Method, CliError> {
        method(&self.integrator, self.step, self.rtol(), self.atol())
    }
}

pub use kanegen_systems::settings::{ATOL_MAX, MAX_ROWS, RTOL_RANGE, method};

impl Args {
    /// Checks and resolves the arguments.
    pub fn resolve(&self) -> Result<Run, CliError> {
        let coulomb = match self.contact.as_str() {
            "rolling" => false,
            "coulomb" => true,
            other => {
                return Err(CliError::arg(
                    "--contact",
                    format!("unknown contact `{other}` (rolling, coulomb)"),
                ));
            }
        };
        let mut x10: Option<[f64; 10]> = None;
        let (x0, dur) = match (&self.case, &self.x0) {
            (Some(n), _) => {
                let c = cases::case(*n).ok_or_else(|| {
                    CliError::arg("--case", format!("expected 1, 2, 3 or 4, got {n}"))
                })?;
                (c.x0, self.duration.unwrap_or(c.duration))
            }
            (None, Some(s)) => {
                let v = parse_numbers(s).map_err(|e| CliError::arg("--x0", e))?;
                let v = if v.len() == 10 && coulomb {
                    x10 = Some(std::array::from_fn(|i| v[i]));
                    vec![v[0], v[1], v[2], v[3], v[4], v[7], v[8], v[9]]
                } else {
                    v
                };
                let x: [f64; 8] = v.try_into().map_err(|v: Vec<f64>| {
                    CliError::arg(
                        "--x0",
                        if coulomb {
                            format!(
                                "expected 8 numbers q1,q2,q3,q4,q5,u3,u4,u5 or 10 numbers q1..q5,u1..u5, found {}",
                                v.len()
                            )
                        } else {
                            format!(
                                "expected 8 numbers q1,q2,q3,q4,q5,u3,u4,u5, found {} (10 numbers q1..q5,u1..u5 need --contact coulomb)",
                                v.len()
                            )
                        },
                    )
                })?;
                let d = self
                    .duration
                    .ok_or_else(|| CliError::arg("--duration", "required with --x0"))?;
                (x, d)
            }
            (None, None) => {
                return Err(CliError(
                    "give --case 1..4 or --x0 q1,...,u5 --duration T".into(),
                ));
            }
        };
        let duration = positive("--duration", dur)?;
        let model = ModelKind::parse(&self.model).ok_or_else(|| {
            CliError::arg(
                "--model",
                format!(
                    "unknown model `{}` (full, eq40, eq40-corrected)",
                    self.model
                ),
            )
        })?;
        let method = self.integ.method()?;
        let output = match (&self.at, self.grid) {
            (Some(s), _) => {
                // + 0.0: `--at -0` is the time 0, written as 0
                let ts: Vec<f64> = parse_numbers(s)
                    .map_err(|e| CliError::arg("--at", e))?
                    .into_iter()
                    .map(|t| t + 0.0)
                    .collect();
                if ts.is_empty() {
                    return Err(CliError::arg("--at", "expected at least one time"));
                }
                if ts.len() as f64 > MAX_ROWS {
                    return Err(CliError::arg(
                        "--at",
                        format!("{} times; the limit is {MAX_ROWS:e}", ts.len()),
                    ));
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
                Output::At(ts)
            }
            (None, Some(dt)) => {
                let dt = positive("--grid", dt)?;
                if duration / dt > MAX_ROWS {
                    return Err(CliError::arg(
                        "--grid",
                        format!(
                            "{dt:?} s over {duration:?} s is {:.3e} rows; the limit is {MAX_ROWS:e}",
                            duration / dt
                        ),
                    ));
                }
                Output::Grid(dt)
            }
            (None, None) => Output::Steps,
        };
        let fall = self.fall_limit;
        if !(fall > 0.0 && fall <= 180.0 || fall == kanegen_runtime::simulate::NO_FALL_LIMIT) {
            return Err(CliError::arg(
                "--fall-limit",
                format!("expected degrees in (0, 180] or none, got {fall}"),
            ));
        }
        kanegen_runtime::coulomb::check_mu_s(self.mu_s).map_err(super::friction_error)?;
        let mu_s = self.mu_s;
        let params = super::top_params(&self.params)?;
        let coulomb = if coulomb {
            let friction = kanegen_runtime::coulomb::Friction {
                mu_s,
                mu_k: self.mu_k,
            };
            friction.check().map_err(super::friction_error)?;
            // the sliding top declares its own domains
            params
                .check_in(&kanegen_codegen::sliding::PARAM_DOMAINS)
                .map_err(super::param_error)?;
            if model != ModelKind::Full {
                return Err(CliError::arg(
                    "--contact",
                    "coulomb runs the full model only (not --model eq40 or eq40-corrected)",
                ));
            }
            if self.stop_on_slip {
                return Err(CliError::arg(
                    "--stop-on-slip",
                    "not with --contact coulomb (the top slides instead)",
                ));
            }
            Some((friction, x10))
        } else {
            if self.mu_k != DEFAULT_MU_K {
                return Err(CliError::arg("--mu-k", "only with --contact coulomb"));
            }
            None
        };
        let powered = if self.powered {
            let min_width = 2.0 * kanegen_runtime::simulate::BAND_HYSTERESIS_CM;
            if !(self.r3 >= 0.0 && self.r4 - self.r3 > min_width && self.r4.is_finite()) {
                return Err(CliError::arg(
                    "--r3/--r4",
                    format!(
                        "expected 0 <= r3 < r4 with r4 - r3 > {min_width:e} cm (twice the band edges' hysteresis)"
                    ),
                ));
            }
            if !self.torque.is_finite() {
                return Err(CliError::arg("--torque", "expected a finite number"));
            }
            if !(self.nu >= 0.0 && self.nu.is_finite()) {
                return Err(CliError::arg("--nu", "expected a non-negative number"));
            }
            Some(Powered {
                torque: self.torque,
                r3: self.r3,
                r4: self.r4,
                nu: self.nu,
            })
        } else {
            None
        };
        Ok(Run {
            x0,
            coulomb,
            duration,
            cfg: SimConfig {
                model,
                params,
                powered,
                method,
                rtol: self.integ.rtol(),
                atol: self.integ.atol(),
                max_steps: self.integ.max_steps()?,
                output,
                fall_limit_deg: fall,
                mu_s,
                slip_terminal: self.stop_on_slip,
                ..SimConfig::default()
            },
        })
    }
}

/// The CSV header of the top's runs.
pub const TOP_HEADER: &str = "t,q1,q2,q3,q4,q5,u3,u4,u5,fn,ff,energy\n";

/// Appends one row of the top's CSV (fn, ff, energy empty where not
/// computed).
pub fn push_top_row(buf: &mut Vec<u8>, r: &kanegen_runtime::simulate::Row) {
    let values = std::iter::once(r.t)
        .chain(r.x.iter().copied())
        .chain([r.fn_, r.ff, r.energy]);
    crate::output::push_record(buf, values);
}

/// The CSV text of a trajectory: header, rows, then `# event` lines.
pub fn csv(tr: &Trajectory) -> String {
    let mut b = TOP_HEADER.as_bytes().to_vec();
    for r in &tr.rows {
        push_top_row(&mut b, r);
    }
    push_events(&mut b, &tr.events);
    String::from_utf8(b).unwrap_or_default()
}

/// Appends the `# event t,kind,detail` lines.
fn push_events(b: &mut Vec<u8>, events: &[kanegen_runtime::simulate::Event]) {
    for e in events {
        b.extend_from_slice(b"# event ");
        crate::output::push_f64(b, e.t);
        b.extend_from_slice(format!(",{},{}\n", e.kind.name(), e.detail).as_bytes());
    }
}

/// Rows are handed to the output in blocks of about this many bytes (one
/// lock and one buffered write per block, not per row).
const BLOCK: usize = 1 << 16;

/// Where the CSV goes, for messages: `` `path` `` or standard output.
fn dest(out: Option<&std::path::Path>) -> String {
    out.map_or("standard output".into(), |p| format!("`{}`", p.display()))
}

/// The output stream of a `simulate` run: opened before the run, finished
/// with `# stopped: interrupted (Ctrl-C)` on Ctrl-C.
///
/// `--out F` (a regular file) is written as `F.partial`, where a killed
/// run's rows stay visible, renamed onto `F` at the end (or when the run
/// stops or the disk fills up, ending in `# stopped:`). One process writes
/// it at a time ([`OutLock`]): a second `simulate` or `sweep` on the same
/// `--out` is refused while it runs.
/// Where the CSV goes: `--out`, else standard output, except when the run
/// is asked only for a `--view` or `--plot` (then the rows are not printed:
/// the README's own `--view pendulum.html` example filled the terminal).
fn csv_destination(a: &Args) -> Option<&std::path::Path> {
    match a.out.as_deref() {
        None if a.view.is_some() || a.plot.is_some() => Some(std::path::Path::new("/dev/null")),
        out => out,
    }
}

fn open_stream(out: Option<&std::path::Path>, system: &str) -> Result<OutStream, CliError> {
    let regular = match out {
        Some(p) => {
            let d = output_path(p, "--out")?;
            (!std::fs::metadata(&d).is_ok_and(|m| !m.is_file())).then_some(d)
        }
        None => None,
    };
    let s = match regular {
        Some(d) => {
            let (partial, _) = super::runs::partial_paths(&d);
            let lock = OutLock::acquire(&d, &partial, "--out")?;
            let s = OutStream::open(Some(&d), "--out", Target::Marked { path: partial })?;
            s.hold(lock, Vec::new());
            s
        }
        None => OutStream::open(out, "--out", Target::Atomic)?,
    };
    s.set_columnar(crate::columnar::Columnar {
        meta: crate::columnar::command_meta(system),
        ..Default::default()
    });
    let shown = dest(out);
    s.on_interrupt(Interrupt::Stopped {
        message: Box::new(move || {
            format!(
                "simulation interrupted: the rows so far were written to {shown}, ending in `# stopped: interrupted`"
            )
        }),
    });
    Ok(s)
}

/// A run that failed after `rows` rows: they are kept, the output ends in
/// `# stopped: <cause>`, and the error (exit status 2) says so.
fn stopped(s: &OutStream, out: Option<&std::path::Path>, rows: usize, cause: &str) -> CliError {
    if rows == 0 {
        // nothing was computed: nothing is written
        s.discard();
        return CliError(format!("simulation stopped: {cause}"));
    }
    match s.commit_stopped(cause) {
        Ok(()) => CliError(format!(
            "simulation stopped: {cause} ({rows} rows before it written to {}, {})",
            dest(out),
            match out.is_some_and(crate::columnar::is_parquet) {
                true => "with `kanegen.stopped` in its metadata",
                false => "ending in `# stopped:`",
            }
        )),
        Err(e) => CliError(format!(
            "simulation stopped: {cause} (and the {rows} rows before it could not be written: {e})"
        )),
    }
}

/// Writes `text` to `path` through a temporary file in the same directory,
/// renamed onto `path` at the end, so nothing is half-written. A path that
/// exists and is not a regular file (`/dev/null`, a FIFO, a terminal) is
/// written directly: renaming onto it would replace the device itself.
///
/// The path goes through [`output_path`] first: a symbolic link is written
/// through (the file it points to is replaced, the link stays), a read-only
/// file is refused. A replaced file keeps its permissions.
pub fn write_atomic(path: &std::path::Path, text: &[u8], arg: &str) -> Result<(), CliError> {
    let s = OutStream::open(Some(path), arg, Target::Atomic)?;
    s.write(text);
    s.commit()
}

/// The options that only the top has, if any is set.
fn top_only_option(a: &Args) -> Option<&'static str> {
    let d = (85.0, 0.6, 2.5, 0.09, 60.0, 0.3);
    [
        (a.case.is_some(), "--case"),
        (a.surface != "bowl", "--surface"),
        (a.powered, "--powered"),
        (a.torque != d.0, "--torque"),
        (a.r3 != d.1, "--r3"),
        (a.r4 != d.2, "--r4"),
        (a.nu != d.3, "--nu"),
        (a.model != "full", "--model"),
        (a.fall_limit != d.4, "--fall-limit"),
        (a.mu_s != d.5, "--mu-s"),
        (a.stop_on_slip, "--stop-on-slip"),
        (a.contact != "rolling", "--contact"),
        (a.mu_k != DEFAULT_MU_K, "--mu-k"),
        (a.plot.is_some(), "--plot"),
    ]
    .into_iter()
    .find(|(set, _)| *set)
    .map(|(_, name)| name)
}

/// `simulate --system NAME` for a system other than the top.
fn run_system(a: &Args) -> Result<(), CliError> {
    if let Some(opt) = top_only_option(a) {
        return Err(CliError::arg(opt, "only for --system top"));
    }
    let r = kanegen_systems::resolve(&a.system, a.tape)?;
    let info = r.info();
    // a model file's INPUT gives the defaults the command line does not
    let d = &r.defaults;
    let x0 = match (&a.x0, &d.x0) {
        (None, Some(x0)) => x0.clone(),
        _ => super::system::x0(&info, a.x0.as_deref(), false)?,
    };
    let duration = positive(
        "--duration",
        a.duration.or(d.duration).ok_or_else(|| {
            CliError::arg(
                "--duration",
                "required with --system (or TFINAL in the model file's INPUT)",
            )
        })?,
    )?;
    let values = super::system::values(&info, &a.params)?;
    let grid = if a.at.is_none() {
        a.grid.or(d.step)
    } else {
        a.grid
    };
    let output = super::system::output(a.at.as_deref(), grid, duration)?;
    let integ = a.integ.with_defaults(d);
    check_outputs(a.out.as_deref(), None)?;
    let view = check_view(a)?;
    let x0 = super::system::consistent(&a.system, &info, x0, &values)?;
    let spec = super::system::RunSpec {
        x0,
        duration,
        values,
        drive: kanegen_runtime::driver::DriveConfig {
            method: integ.method()?,
            rtol: integ.rtol(),
            atol: integ.atol(),
            max_steps: integ.max_steps()?,
            output,
        },
    };
    let out = open_stream(csv_destination(a), &a.system)?;
    let mut header = super::system::header(&info);
    if let Some(note) = super::system::csv_note(&r.name) {
        header.push_str(note);
    }
    out.write(header.as_bytes());
    // with --view, a copy of the CSV for the page (the same bytes)
    let mut copy = view.as_ref().map(|_| header.clone().into_bytes());
    let t0 = std::time::Instant::now();
    let (mut block, mut rows) = (Vec::with_capacity(2 * BLOCK), 0usize);
    let sum = super::system::simulate(&r, &spec, &mut |row| {
        block.extend_from_slice(row);
        if let Some(c) = &mut copy {
            c.extend_from_slice(row);
        }
        rows += 1;
        if block.len() >= BLOCK {
            out.write(&block);
            block.clear();
        }
    })?;
    out.write(&block);
    let wall = t0.elapsed();
    if let Err(e) = &sum.outcome {
        // the rows computed before the failure are kept, marked as such
        return Err(stopped(&out, a.out.as_deref(), rows, e));
    }
    out.commit()?;
    if let (Some(v), Some(c)) = (&view, copy) {
        let src = crate::view::Source::System {
            system: &r,
            values: &spec.values,
        };
        super::view::write(v, "--view", &String::from_utf8_lossy(&c), &src)?;
    }
    eprintln!(
        "kanegen simulate: {} ({}), finished at t = {:.6} s; {} steps, {} evaluations; wall {:.3} s",
        r.name,
        super::system::describe(&r),
        sum.t_end,
        sum.steps,
        sum.evaluations,
        wall.as_secs_f64()
    );
    Ok(())
}

/// Checks an output path before any work is done, and returns the path to
/// write: the argument itself, or for a symbolic link the file it points to
/// (so the link survives the atomic rename). Refused, with exit status 2:
/// a value that looks like an option (`-` or `--...`: a forgotten value), a
/// directory, a read-only file, a dangling link, a directory that does not
/// exist or where a file cannot be created (tried with a probe file that is
/// removed at once). A FIFO or device is accepted as it is (written into,
/// not replaced).
pub fn output_path(path: &std::path::Path, arg: &str) -> Result<std::path::PathBuf, CliError> {
    use std::path::{Path, PathBuf};
    let shown = path.display();
    let s = path.to_string_lossy();
    if s.is_empty() {
        return Err(CliError::arg(arg, "expected a file name"));
    }
    if s == "-" || s.starts_with("--") {
        return Err(CliError::arg(
            arg,
            format!(
                "`{s}` looks like an option, not a file name (for a file of that name write ./{s})"
            ),
        ));
    }
    let mut target: PathBuf = path.to_path_buf();
    if let Ok(lm) = std::fs::symlink_metadata(path)
        && lm.file_type().is_symlink()
    {
        target = std::fs::canonicalize(path).map_err(|e| {
            CliError::arg(
                arg,
                format!("`{shown}` is a symbolic link whose target cannot be resolved: {e}"),
            )
        })?;
    }
    if let Ok(meta) = std::fs::metadata(&target) {
        if meta.is_dir() {
            return Err(CliError::arg(arg, format!("`{shown}` is a directory")));
        }
        if !meta.is_file() {
            return Ok(target);
        }
        // a file the user may not write (mode bits, or for root a file
        // with no write bit at all) is not replaced by the rename, which
        // only needs the directory to be writable
        let writable = std::fs::OpenOptions::new().append(true).open(&target);
        if meta.permissions().readonly() || writable.is_err() {
            return Err(CliError::arg(
                arg,
                format!("`{shown}` is read-only; it is not replaced"),
            ));
        }
    }
    let dir = target
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = target
        .file_name()
        .ok_or_else(|| CliError::arg(arg, format!("`{shown}` is not a file path")))?;
    match std::fs::metadata(dir) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => {
            return Err(CliError::arg(
                arg,
                format!(
                    "cannot write `{shown}`: `{}` is not a directory",
                    dir.display()
                ),
            ));
        }
        Err(e) => {
            return Err(CliError::arg(
                arg,
                format!("cannot write `{shown}`: directory `{}`: {e}", dir.display()),
            ));
        }
    }
    let probe = dir.join(format!(
        ".{}.probe{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    match std::fs::File::create_new(&probe) {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
        }
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
        Err(e) => {
            return Err(CliError::arg(arg, format!("cannot write `{shown}`: {e}")));
        }
    }
    Ok(target)
}

/// Checks `--out` and `--plot` before any work: each through
/// [`output_path`], and not the same file.
pub fn check_outputs(
    out: Option<&std::path::Path>,
    plot: Option<&std::path::Path>,
) -> Result<(), CliError> {
    let o = out.map(|p| output_path(p, "--out")).transpose()?;
    let p = plot.map(|p| output_path(p, "--plot")).transpose()?;
    if let (Some(o), Some(p)) = (&o, &p) {
        let same = o == p
            || matches!(
                (std::fs::canonicalize(o), std::fs::canonicalize(p)),
                (Ok(a), Ok(b)) if a == b
            );
        if same {
            return Err(CliError::arg(
                "--plot",
                "the same file as --out: one would overwrite the other",
            ));
        }
    }
    Ok(())
}

/// Checks `--view` before any work (an .html file, not `--out` or `--plot`).
fn check_view(a: &Args) -> Result<Option<std::path::PathBuf>, CliError> {
    let Some(v) = &a.view else { return Ok(None) };
    let mut others = Vec::new();
    if let Some(o) = &a.out {
        others.push((o.as_path(), "--out"));
    }
    if let Some(p) = &a.plot {
        others.push((p.as_path(), "--plot"));
    }
    super::view::check_path(v, "--view", &others).map(Some)
}

/// Runs the command.
pub fn run(a: &Args) -> Result<(), CliError> {
    if kanegen_systems::scenario(&a.system) == kanegen_systems::Scenario::Plain {
        return run_system(a);
    }
    let r = a.resolve()?;
    if let Some(p) = &a.plot
        && !matches!(p.extension().and_then(|e| e.to_str()), Some("png" | "svg"))
    {
        return Err(CliError::arg(
            "--plot",
            format!("`{}`: expected a .png or .svg file", p.display()),
        ));
    }
    check_outputs(a.out.as_deref(), a.plot.as_deref())?;
    let view = check_view(a)?;
    let model = Model::new(&a.surface, a.tape)?;
    if let Some((friction, x10)) = r.coulomb {
        return run_coulomb(a, &r, &model, friction, x10, view);
    }
    let out = open_stream(csv_destination(a), &a.system)?;
    let mut w = RowWriter::new(&out, TOP_HEADER, a.plot.is_some(), view.is_some());
    let t0 = std::time::Instant::now();
    let res = kanegen_runtime::simulate::simulate_into(
        model.get(),
        r.x0,
        r.duration,
        &r.cfg,
        &mut |row| w.row((row.x[0], row.x[1]), |b| push_top_row(b, &row)),
    );
    // the rows computed before a failure are kept, marked as such
    let tr = res.map_err(|e| w.stopped(a.out.as_deref(), &e.to_string()))?;
    let wall = t0.elapsed();
    let (path, copy) = w.finish(&tr.events)?;
    let title = format!(
        "{} model{}, surface {}, {:.1} s",
        r.cfg.model.name(),
        if r.cfg.powered.is_some() {
            ", powered"
        } else {
            ""
        },
        a.surface.chars().take(40).collect::<String>(),
        tr.t_end
    );
    view_and_plot(a, &r, &model, r.cfg.mu_s, (view, copy), &title, &path)?;
    let end = match tr.end {
        End::Finished => "finished".to_string(),
        End::Stopped(k) => format!("stopped: {}", k.name()),
    };
    eprintln!(
        "kanegen simulate: {} model, {} at t = {:.6} s; {} events; {} steps ({} rejected), {} evaluations, {} segments; wall {:.3} s",
        r.cfg.model.name(),
        end,
        tr.t_end,
        tr.events.len(),
        tr.stats.accepted,
        tr.stats.rejected,
        tr.stats.evaluations,
        tr.segments,
        wall.as_secs_f64()
    );
    Ok(())
}

/// What [`RowWriter::finish`] hands back: the path of R (empty unless
/// `--plot`) and the CSV copy for `--view`.
type Finished = (Vec<(f64, f64)>, Option<Vec<u8>>);

/// The rows of a top's run on their way out: written in blocks of about
/// [`BLOCK`] bytes, counted, and, when asked, the path of R kept for
/// `--plot` and a copy of the CSV for `--view` (the same bytes).
struct RowWriter<'a> {
    out: &'a OutStream,
    block: Vec<u8>,
    rows: usize,
    path: Option<Vec<(f64, f64)>>,
    copy: Option<Vec<u8>>,
}

impl<'a> RowWriter<'a> {
    fn new(out: &'a OutStream, header: &str, path: bool, copy: bool) -> RowWriter<'a> {
        out.write(header.as_bytes());
        RowWriter {
            out,
            block: Vec::with_capacity(2 * BLOCK),
            rows: 0,
            path: path.then(Vec::new),
            copy: copy.then(|| header.as_bytes().to_vec()),
        }
    }

    /// One row, `write` appending its CSV line; `r` is (q1, q2).
    #[inline]
    fn row(&mut self, r: (f64, f64), write: impl Fn(&mut Vec<u8>)) {
        write(&mut self.block);
        self.rows += 1;
        if self.block.len() >= BLOCK {
            self.out.write(&self.block);
            self.block.clear();
        }
        if let Some(p) = &mut self.path {
            p.push(r);
        }
        if let Some(c) = &mut self.copy {
            write(c);
        }
    }

    /// The run failed: the rows so far are written, ending in `# stopped:`.
    fn stopped(&mut self, out: Option<&std::path::Path>, cause: &str) -> CliError {
        self.out.write(&self.block);
        self.block.clear();
        stopped(self.out, out, self.rows, cause)
    }

    /// The run finished: the last rows and the events are written and the
    /// output committed; returns the path and the copy with its events.
    fn finish(mut self, events: &[kanegen_runtime::simulate::Event]) -> Result<Finished, CliError> {
        self.out.write(&self.block);
        self.block.clear();
        push_events(&mut self.block, events);
        self.out.write(&self.block);
        self.out.commit()?;
        if let Some(c) = &mut self.copy {
            push_events(c, events);
        }
        Ok((self.path.unwrap_or_default(), self.copy))
    }
}

/// After a top's run: the 3D view (`--view`, from the copy of the CSV with
/// its events) and the plot of R's path (`--plot`), when asked.
#[allow(clippy::too_many_arguments)]
fn view_and_plot(
    a: &Args,
    r: &Run,
    model: &Model,
    mu_s: f64,
    (view, copy): (Option<std::path::PathBuf>, Option<Vec<u8>>),
    title: &str,
    path: &[(f64, f64)],
) -> Result<(), CliError> {
    let band = r.cfg.powered.map(|p| (p.r3, p.r4));
    if let (Some(v), Some(c)) = (&view, copy) {
        let src = crate::view::Source::Top {
            model: model.get(),
            surface: &a.surface,
            params: r.cfg.params,
            band,
            mu_s,
        };
        super::view::write(v, "--view", &String::from_utf8_lossy(&c), &src)?;
    }
    if let Some(p) = &a.plot {
        let p = &output_path(p, "--plot")?;
        let series = [crate::plot::Series {
            label: "R",
            points: path,
            kind: crate::plot::SeriesKind::Line,
        }];
        crate::plot::trajectory(p, title, &series, band).map_err(|e| CliError::arg("--plot", e))?;
    }
    Ok(())
}

/// The CSV header of a run with `--contact coulomb`: the 10-number state,
/// `sliding` (1 while sliding, 0 while rolling), the slip speed |v_P|, the
/// normal and friction forces, the energy, the work of the motor torque
/// and drag, and the work sliding friction dissipated.
pub const COULOMB_HEADER: &str =
    "t,q1,q2,q3,q4,q5,u1,u2,u3,u4,u5,sliding,slip_speed,fn,ff,energy,work_drive,work_friction\n";

/// Appends one row of a Coulomb run's CSV.
pub fn push_coulomb_row(buf: &mut Vec<u8>, r: &kanegen_runtime::coulomb::CoulombRow) {
    let values = std::iter::once(r.t).chain(r.x.iter().copied()).chain([
        if r.sliding { 1.0 } else { 0.0 },
        r.slip_speed,
        r.fn_,
        r.ff,
        r.energy,
        r.work_drive,
        r.work_friction,
    ]);
    crate::output::push_record(buf, values);
}

/// `simulate --contact coulomb`.
fn run_coulomb(
    a: &Args,
    r: &Run,
    model: &Model,
    friction: kanegen_runtime::coulomb::Friction,
    x10: Option<[f64; 10]>,
    view: Option<std::path::PathBuf>,
) -> Result<(), CliError> {
    use kanegen_runtime::coulomb;
    let sliding = kanegen_systems::sliding_top(&a.surface, a.tape)?;
    let x0 =
        x10.unwrap_or_else(|| coulomb::rolling_to_sliding_state(model.get(), &r.x0, &r.cfg.params));
    let out = open_stream(csv_destination(a), &a.system)?;
    let mut w = RowWriter::new(&out, COULOMB_HEADER, a.plot.is_some(), view.is_some());
    let t0 = std::time::Instant::now();
    let res = coulomb::simulate_coulomb(
        model.get(),
        sliding.as_ref(),
        x0,
        r.duration,
        &r.cfg,
        friction,
        &mut |row| w.row((row.x[0], row.x[1]), |b| push_coulomb_row(b, &row)),
    );
    let tr = res.map_err(|e| w.stopped(a.out.as_deref(), &e.to_string()))?;
    let wall = t0.elapsed();
    let (path, copy) = w.finish(&tr.events)?;
    let title = format!(
        "Coulomb contact (mu_s {}, mu_k {}){}, surface {}, {:.1} s",
        friction.mu_s,
        friction.mu_k,
        if r.cfg.powered.is_some() {
            ", powered"
        } else {
            ""
        },
        a.surface.chars().take(40).collect::<String>(),
        tr.t_end
    );
    view_and_plot(a, r, model, friction.mu_s, (view, copy), &title, &path)?;
    let end = match tr.end {
        End::Finished => "finished".to_string(),
        End::Stopped(k) => format!("stopped: {}", k.name()),
    };
    let (wd, wf) = (tr.x_end[10], tr.x_end[11]);
    eprintln!(
        "kanegen simulate: coulomb contact (mu_s {}, mu_k {}), {} at t = {:.6} s; sliding {:.6} s in {} intervals; drive work {:.6e} erg, friction work {:.6e} erg; {} events; {} steps ({} rejected), {} segments; wall {:.3} s",
        friction.mu_s,
        friction.mu_k,
        end,
        tr.t_end,
        tr.time_sliding,
        tr.sliding_intervals.len(),
        wd,
        wf,
        tr.events.len(),
        tr.stats.accepted,
        tr.stats.rejected,
        tr.segments,
        wall.as_secs_f64()
    );
    Ok(())
}
