//! `kanegen simulate`: integrate a system (the top by default) and write its trajectory as CSV.

use kanegen_runtime::integrate::{Method, Output};
use kanegen_runtime::simulate::{End, Trajectory};

use super::top_args::TopArgs;
use super::{CliError, Model};
use crate::output::{Interrupt, OutLock, OutStream, Target};

/// Arguments of `kanegen simulate`.
#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    /// Table 2 case 1..4 (initial state and duration).
    #[arg(long, conflicts_with = "x0", allow_hyphen_values = true)]
    pub case: Option<usize>,
    /// Initial state q1,q2,q3,q4,q5,u3,u4,u5 (cm, rad, rad/s); with
    /// `--contact coulomb` also 10 numbers q1..q5,u1..u5 (u1 = q1', u2 = q2'),
    /// which may be sliding. In the paper's angles with --orientation
    /// quaternion too (converted to e0..e3, w1..w3).
    #[arg(long, allow_hyphen_values = true)]
    pub x0: Option<String>,
    /// Duration, s (default: the case's, required with --x0).
    #[arg(long, allow_hyphen_values = true)]
    pub duration: Option<f64>,
    /// Evaluate built-ins on the tape instead of the compiled code.
    #[arg(long)]
    pub tape: bool,
    /// The top's options (its scenario's arguments).
    #[command(flatten)]
    pub top: TopArgs,
    /// Integrator and tolerances.
    #[command(flatten)]
    pub integ: IntegratorArgs,
    /// Output only at these times (from the dense output), comma-separated.
    #[arg(long, allow_hyphen_values = true)]
    pub at: Option<String>,
    /// Output on a fixed grid with this spacing, s.
    #[arg(long, conflicts_with = "at", allow_hyphen_values = true)]
    pub grid: Option<f64>,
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

/// The kinetic friction coefficient `--mu-k` defaults to.
pub use kanegen_systems::scenario::DEFAULT_MU_K;

/// Resolved inputs of a run of the top: the library's set-up.
pub use kanegen_systems::scenario::TopRun as Run;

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

    /// The integrator's settings, checked (output: every step).
    pub fn drive(&self) -> Result<kanegen_runtime::driver::DriveConfig, CliError> {
        Ok(kanegen_runtime::driver::DriveConfig {
            method: self.method()?,
            rtol: self.rtol(),
            atol: self.atol(),
            max_steps: self.max_steps()?,
            output: Output::Steps,
        })
    }
}

pub use kanegen_systems::settings::{ATOL_MAX, MAX_ROWS, RTOL_RANGE, method};

impl Args {
    /// Checks and resolves the arguments (the library's [`Run::new`]).
    pub fn resolve(&self) -> Result<Run, CliError> {
        let start = kanegen_systems::scenario::TopStart {
            case: self.case,
            x0: self.x0.as_deref(),
            duration: self.duration,
            at: self.at.as_deref(),
            grid: self.grid,
            params: &self.params,
        };
        Run::new(&start, &self.top.options(), &self.integ.drive()?)
    }
}

/// The CSV header of the top's runs.
pub const TOP_HEADER: &str = "t,q1,q2,q3,q4,q5,u3,u4,u5,fn,ff,energy\n";

/// Appends one row of the top's CSV (fn, ff, energy empty where not
/// computed).
pub fn push_top_row(buf: &mut Vec<u8>, r: &kanegen_runtime::simulate::Row) {
    crate::output::push_record(buf, top_values(r));
}

/// The values of one row of the top's CSV, in [`TOP_HEADER`]'s order.
pub fn top_values(r: &kanegen_runtime::simulate::Row) -> impl Iterator<Item = f64> + Clone + '_ {
    std::iter::once(r.t)
        .chain(r.x.iter().copied())
        .chain([r.fn_, r.ff, r.energy])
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

/// Writes a top's trajectory to `path` as `simulate --out` writes a run:
/// CSV, or Parquet for a `.parquet` path, with the header, the rows and the
/// `# event` lines (Parquet: in its metadata, with `system`); the file
/// appears whole or not at all.
pub fn write_trajectory(
    path: &std::path::Path,
    tr: &Trajectory,
    system: &str,
    arg: &str,
) -> Result<(), CliError> {
    let s = OutStream::open(Some(path), arg, Target::Atomic)?;
    s.set_columnar(crate::columnar::Columnar {
        meta: crate::columnar::command_meta(system),
        ..Default::default()
    });
    let mut w = RowWriter::new(&s, TOP_HEADER, false, false);
    for r in &tr.rows {
        w.row((r.x[0], r.x[1]), top_values(r));
    }
    w.finish(&tr.events).map(|_| ())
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

/// `simulate --system NAME` for a system other than the top.
fn run_system(a: &Args) -> Result<(), CliError> {
    if kanegen_systems::rattleback::surface_of(&a.system).is_some() {
        if a.top.contact != "rolling" {
            return run_rattleback_coulomb(a);
        }
        if let Some(opt) = a
            .top
            .options()
            .given()
            .into_iter()
            .find(|n| matches!(*n, "--mu-s" | "--mu-k"))
        {
            return Err(CliError::arg(
                opt,
                "only with --contact coulomb (the rattleback rolls without slip otherwise)",
            ));
        }
    }
    a.top
        .options()
        .only_for_the_top(&[(a.case.is_some(), "--case"), (a.plot.is_some(), "--plot")])?;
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
    let output = kanegen_systems::settings::output(a.at.as_deref(), grid, duration)?;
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

/// `simulate --system rattleback --contact coulomb`: Kane and Levinson's
/// rattleback rolling while the friction it needs is within mu_s Fn and
/// sliding under mu_k Fn otherwise, the top's Coulomb run
/// (`kanegen_runtime::coulomb::simulate_coulomb_rattleback`). The CSV: t,
/// the sliding rattleback's state, the Coulomb run's columns, spin and
/// configuration_residual ([`kanegen_systems::rattleback::columns`]), then
/// the `# event` lines.
fn run_rattleback_coulomb(a: &Args) -> Result<(), CliError> {
    kanegen_systems::scenario::Contact::parse(&a.top.contact)?;
    let also = [(a.case.is_some(), "--case"), (a.plot.is_some(), "--plot")];
    let given = a.top.options().given();
    let stray = also
        .iter()
        .filter(|(set, _)| *set)
        .map(|(_, n)| *n)
        .chain(
            given
                .into_iter()
                .filter(|n| !matches!(*n, "--contact" | "--mu-s" | "--mu-k")),
        )
        .next();
    if let Some(opt) = stray {
        return Err(CliError::arg(
            opt,
            "not with --system rattleback (its Coulomb run takes --mu-s and --mu-k)",
        ));
    }
    let view = check_view(a)?;
    let friction = kanegen_systems::rattleback::friction(a.top.mu_s, a.top.mu_k)?;
    let r = kanegen_systems::resolve(&a.system, a.tape)?;
    let d = &r.defaults;
    let c = kanegen_systems::rattleback::Coulomb::of(&a.system)?;
    let info = c.info();
    let values = super::system::values(&info, &a.params)?;
    let duration = positive(
        "--duration",
        a.duration
            .or(d.duration)
            .ok_or_else(|| CliError::arg("--duration", "required with --system"))?,
    )?;
    let x0 = match (&a.x0, &d.x0) {
        (None, Some(x0)) => x0.clone(),
        (None, None) => return Err(CliError::arg("--x0", "required")),
        (Some(s), _) => {
            kanegen_systems::values::parse_numbers(s).map_err(|e| CliError::arg("--x0", e))?
        }
    };
    if !x0.iter().all(|v| v.is_finite()) {
        return Err(CliError::arg("--x0", "expected finite numbers"));
    }
    // the unit norm as the rolling run makes it (e0 from e1..e3), on the
    // coordinates and rates of either start
    let x0 = match x0.len() {
        9 => super::system::consistent(&a.system, &info, x0, &values)?,
        11 => {
            let x9: Vec<f64> = x0[..6].iter().chain(&x0[8..]).copied().collect();
            let x9 = super::system::consistent(&a.system, &info, x9, &values)?;
            let mut x = x0.clone();
            x[..6].copy_from_slice(&x9[..6]);
            x
        }
        _ => x0,
    };
    let start = c.start(&x0, &values.params)?;
    let output = kanegen_systems::settings::output(a.at.as_deref(), a.grid, duration)?;
    let integ = a.integ.with_defaults(d);
    check_outputs(a.out.as_deref(), None)?;
    let drive = kanegen_runtime::driver::DriveConfig {
        method: integ.method()?,
        rtol: integ.rtol(),
        atol: integ.atol(),
        max_steps: integ.max_steps()?,
        output,
    };
    let header = format!("t,{}\n", kanegen_systems::rattleback::columns().join(","));
    let out = open_stream(csv_destination(a), &a.system)?;
    let mut w = RowWriter::new(&out, &header, false, view.is_some());
    let t0 = std::time::Instant::now();
    let res = c.simulate(
        &values.params,
        start,
        duration,
        &drive,
        friction,
        &mut |t, v| w.row((v[4], v[5]), std::iter::once(t).chain(v.iter().copied())),
    );
    let tr = res.map_err(|e| w.stopped(a.out.as_deref(), &e.to_string()))?;
    let wall = t0.elapsed();
    let (_, copy) = w.finish(&tr.events)?;
    // the view of the rolling rattleback's scene (sliding rows are marked
    // by the CSV's `sliding` column)
    if let (Some(v), Some(c)) = (&view, copy) {
        let src = crate::view::Source::System {
            system: &r,
            values: &values,
        };
        super::view::write(v, "--view", &String::from_utf8_lossy(&c), &src)?;
    }
    let end = match tr.end {
        End::Finished => "finished".to_string(),
        End::Stopped(k) => format!("stopped: {}", k.name()),
    };
    eprintln!(
        "kanegen simulate: {}, coulomb contact (mu_s {}, mu_k {}), {} at t = {:.6} s; sliding {:.6} s in {} intervals; friction work {:.6e} J of E0 = {:.6e} J; {} events; {} steps ({} rejected), {} segments; wall {:.3} s",
        a.system,
        friction.mu_s,
        friction.mu_k,
        end,
        tr.t_end,
        tr.time_sliding,
        tr.sliding_intervals.len(),
        tr.work_friction(),
        tr.energy0,
        tr.events.len(),
        tr.stats.accepted,
        tr.stats.rejected,
        tr.segments,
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
    if r.scenario.general() {
        return run_general(a, &r, view);
    }
    let model = r.scenario.top(a.tape)?;
    if let Some(friction) = r.scenario.friction {
        return run_coulomb(a, &r, &model, friction, view);
    }
    let out = open_stream(csv_destination(a), &a.system)?;
    let mut w = RowWriter::new(&out, TOP_HEADER, a.plot.is_some(), view.is_some());
    let t0 = std::time::Instant::now();
    let res = kanegen_runtime::simulate::simulate_into(
        model.get(),
        r.x0,
        r.duration,
        &r.cfg,
        &mut |row| w.row((row.x[0], row.x[1]), top_values(&row)),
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
        r.scenario.surface.chars().take(40).collect::<String>(),
        tr.t_end
    );
    view_and_plot(a, &r, &model, (view, copy), &title, &path)?;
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

/// The rows of a top's run on their way out: their values handed to the
/// output ([`OutStream::records`]: CSV text or Parquet columns) in blocks
/// of about [`BLOCK`] bytes, counted, and, when asked, the path of R kept
/// for `--plot` and a copy of the CSV for `--view` (the same bytes).
struct RowWriter<'a> {
    out: &'a OutStream,
    /// The values of the rows not yet handed over, `width` a row.
    block: Vec<f64>,
    width: usize,
    rows: usize,
    path: Option<Vec<(f64, f64)>>,
    copy: Option<Vec<u8>>,
}

impl<'a> RowWriter<'a> {
    fn new(out: &'a OutStream, header: &str, path: bool, copy: bool) -> RowWriter<'a> {
        out.write(header.as_bytes());
        RowWriter {
            out,
            block: Vec::with_capacity(BLOCK / 8 + 64),
            width: header.split(',').count(),
            rows: 0,
            path: path.then(Vec::new),
            copy: copy.then(|| header.as_bytes().to_vec()),
        }
    }

    /// One row, its values (the header's width of them); `r` is (q1, q2).
    #[inline]
    fn row(&mut self, r: (f64, f64), values: impl Iterator<Item = f64> + Clone) {
        if let Some(c) = &mut self.copy {
            crate::output::push_record(c, values.clone());
        }
        self.block.extend(values);
        self.rows += 1;
        if self.block.len() * 8 >= BLOCK {
            self.hand_over();
        }
        if let Some(p) = &mut self.path {
            p.push(r);
        }
    }

    fn hand_over(&mut self) {
        self.out.records(&self.block, self.width);
        self.block.clear();
    }

    /// The run failed: the rows so far are written, ending in `# stopped:`.
    fn stopped(&mut self, out: Option<&std::path::Path>, cause: &str) -> CliError {
        self.hand_over();
        stopped(self.out, out, self.rows, cause)
    }

    /// The run finished: the last rows and the events are written and the
    /// output committed; returns the path and the copy with its events.
    fn finish(mut self, events: &[kanegen_runtime::simulate::Event]) -> Result<Finished, CliError> {
        self.hand_over();
        let mut lines = Vec::new();
        push_events(&mut lines, events);
        self.out.write(&lines);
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
    (view, copy): (Option<std::path::PathBuf>, Option<Vec<u8>>),
    title: &str,
    path: &[(f64, f64)],
) -> Result<(), CliError> {
    let band = r.scenario.band();
    if let (Some(v), Some(c)) = (&view, copy) {
        let src = crate::view::Source::Top {
            model: model.get(),
            surface: &r.scenario.surface,
            params: r.cfg.params,
            band,
            mu_s: r.scenario.mu_s,
            quaternion: None,
            sliding: None,
        };
        super::view::write(v, "--view", &String::from_utf8_lossy(&c), &src)?;
    }
    plot_path(a, title, path, band)
}

/// `--plot`: the path of R, when asked.
fn plot_path(
    a: &Args,
    title: &str,
    path: &[(f64, f64)],
    band: Option<(f64, f64)>,
) -> Result<(), CliError> {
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

/// `simulate` of the top set up by
/// [`kanegen_systems::general::GeneralTop`]: `--orientation quaternion`
/// (rolling, or `--contact coulomb` under the exact or the smooth law)
/// and the smooth law in the paper's angles. The CSV: t, the state, then
/// [`kanegen_runtime::general::extra_columns`] (docs/tops.md), then the
/// `# event` lines.
fn run_general(a: &Args, r: &Run, view: Option<std::path::PathBuf>) -> Result<(), CliError> {
    let quaternion = r.scenario.orientation == kanegen_codegen::top::Orientation::Quaternion;
    // the view's models (the quaternion top's, or the sliding top in the
    // paper's angles, and the surface's compiled top for its mesh) before
    // the run, so that a bad surface fails first
    let view_models = match &view {
        Some(_) => Some((
            if quaternion {
                Some(super::view::QuaternionModels::on(&r.scenario.surface)?)
            } else {
                None
            },
            if quaternion {
                None
            } else {
                Some(r.scenario.sliding(a.tape)?)
            },
            r.scenario.top(a.tape)?,
        )),
        None => None,
    };
    let g = kanegen_systems::general::GeneralTop::new(r, a.tape)?;
    let header = format!("{}\n", g.columns().join(","));
    let out = open_stream(csv_destination(a), &a.system)?;
    let mut w = RowWriter::new(&out, &header, a.plot.is_some(), view.is_some());
    let t0 = std::time::Instant::now();
    let res = g.simulate(r, &mut |t, v| {
        w.row((v[0], v[1]), std::iter::once(t).chain(v.iter().copied()))
    });
    let tr = res.map_err(|e| w.stopped(a.out.as_deref(), &e.to_string()))?;
    let wall = t0.elapsed();
    let (path, copy) = w.finish(&tr.events)?;
    if let (Some(v), Some(c), Some((q, sliding, model))) = (&view, copy, &view_models) {
        let src = crate::view::Source::Top {
            model: model.get(),
            surface: &r.scenario.surface,
            params: r.cfg.params,
            band: r.scenario.band(),
            mu_s: r.scenario.mu_s,
            quaternion: q.as_ref().map(|q| q.top()),
            sliding: sliding
                .as_deref()
                .map(|s| s as &dyn kanegen_runtime::System<10>),
        };
        super::view::write(v, "--view", &String::from_utf8_lossy(&c), &src)?;
    }
    let what = format!(
        "{} top, {}",
        if g.quaternion() {
            "quaternion"
        } else {
            "euler123"
        },
        match (r.scenario.smooth, r.scenario.friction) {
            (Some(law), _) => format!(
                "smooth friction (mu_k {}, v_eps {} cm/s)",
                law.mu, law.v_eps
            ),
            (None, Some(f)) => format!("coulomb contact (mu_s {}, mu_k {})", f.mu_s, f.mu_k),
            (None, None) => "rolling".to_string(),
        }
    );
    let title = format!(
        "{what}, surface {}, {:.1} s",
        r.scenario.surface.chars().take(40).collect::<String>(),
        tr.t_end
    );
    plot_path(a, &title, &path, None)?;
    let end = match tr.end {
        End::Finished => "finished".to_string(),
        End::Stopped(k) => format!("stopped: {}", k.name()),
    };
    let exact = tr.exact.as_ref().map_or(String::new(), |x| {
        format!(
            "; sliding {:.6} s in {} intervals; drive work {:.6e} erg, friction work {:.6e} erg; {} segments",
            x.time_sliding,
            x.sliding_intervals.len(),
            x.work_drive,
            x.work_friction,
            x.segments
        )
    });
    eprintln!(
        "kanegen simulate: {what}, {end} at t = {:.6} s{exact}; {} events; {} steps ({} rejected), {} evaluations; wall {:.3} s",
        tr.t_end,
        tr.events.len(),
        tr.stats.accepted,
        tr.stats.rejected,
        tr.stats.evaluations,
        wall.as_secs_f64()
    );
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
    crate::output::push_record(buf, coulomb_values(r));
}

/// The values of one row of a Coulomb run's CSV, in [`COULOMB_HEADER`]'s
/// order.
fn coulomb_values(
    r: &kanegen_runtime::coulomb::CoulombRow,
) -> impl Iterator<Item = f64> + Clone + '_ {
    std::iter::once(r.t)
        .chain(r.x.iter().copied())
        .chain(r.outputs())
}

/// `simulate --contact coulomb`.
fn run_coulomb(
    a: &Args,
    r: &Run,
    model: &Model,
    friction: kanegen_runtime::coulomb::Friction,
    view: Option<std::path::PathBuf>,
) -> Result<(), CliError> {
    use kanegen_runtime::coulomb;
    let sliding = r.scenario.sliding(a.tape)?;
    let x0 = r.sliding_x0(model.get());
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
        &mut |row| w.row((row.x[0], row.x[1]), coulomb_values(&row)),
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
        r.scenario.surface.chars().take(40).collect::<String>(),
        tr.t_end
    );
    view_and_plot(a, r, model, (view, copy), &title, &path)?;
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
