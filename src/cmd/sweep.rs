//! `kanegen sweep`: many simulations over a grid or a seeded random sample of
//! initial conditions and parameters, in parallel, one CSV row per run.
//!
//! Runs are numbered in a fixed order (grid: the last `--param` varies
//! fastest; random: sample k's values depend only on (seed, k, parameter)),
//! computed in parallel with rayon, and written in index order, so the CSV is
//! byte-identical whatever the thread count or the order in which runs
//! finish. `--shard i/N` computes the i-th of N contiguous slices (i from 0):
//! shard 0 writes the header (even when it has no runs) and a shard with
//! no runs writes nothing else, so the shards' CSVs concatenate into the
//! whole for any N.

use std::path::PathBuf;

use kanegen_runtime::cases;

use super::runs::Seen;
use super::simulate::IntegratorArgs;
use super::top_args::TopArgs;
use super::{CliError, csv_record};
use crate::output::fmt_f64;

pub use kanegen_paper::sweep::*;

/// Arguments of `kanegen sweep`.
#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    /// A swept parameter: `name=start:stop:count` (grid), `name=lo..hi`
    /// (uniform random, with --samples) or `name=value` (held fixed). For the
    /// top: q1 q2 q3 q4 u3 u4 u5 torque nu mu_s m g r1 r2 I1 I3; for another
    /// --system: its state names, parameters and inputs.
    #[arg(long = "param", required = true, allow_hyphen_values = true)]
    pub params: Vec<String>,
    /// Random samples per grid point (needed with `lo..hi` parameters).
    #[arg(long, allow_hyphen_values = true)]
    pub samples: Option<usize>,
    /// Seed of the random sample.
    #[arg(
        long,
        default_value_t = 1,
        allow_hyphen_values = true,
        requires = "samples"
    )]
    pub seed: u64,
    /// Table 2 case giving the values that are not swept.
    #[arg(long, default_value_t = 3, allow_hyphen_values = true)]
    pub case: usize,
    /// Duration of each run, s.
    #[arg(long, default_value_t = 30.0, allow_hyphen_values = true)]
    pub duration: f64,
    /// The top's options (its scenario's arguments).
    #[command(flatten)]
    pub top: TopArgs,
    /// Integrator and tolerances.
    #[command(flatten)]
    pub integ: IntegratorArgs,
    /// Worker threads (default: all cores).
    #[arg(long, allow_hyphen_values = true)]
    pub threads: Option<usize>,
    /// Run only the i-th of N contiguous slices, `i/N` with 0 <= i < N.
    #[arg(long, allow_hyphen_values = true)]
    pub shard: Option<String>,
    /// Write the CSV here (default: standard output).
    #[arg(long, allow_hyphen_values = true)]
    pub out: Option<PathBuf>,
    /// Plot a map of outcome and time to fall (needs exactly two grid parameters).
    #[arg(long, allow_hyphen_values = true)]
    pub plot: Option<PathBuf>,
    /// Hide the progress bar.
    #[arg(long)]
    pub quiet: bool,
    // The system; its help lists `kanegen_systems::NAMES`.
    #[arg(
        long,
        default_value = "top",
        allow_hyphen_values = true,
        help = format!("The system: {} (`kanegen systems`)", kanegen_systems::NAMES)
    )]
    pub system: String,
    /// Base initial state for a system other than the top, in its listed
    /// order (default all zeros); the top's comes from --case.
    #[arg(long, allow_hyphen_values = true)]
    pub x0: Option<String>,
    /// Run a system other than the top on the tape even where it is compiled.
    #[arg(long)]
    pub tape: bool,
    /// Continue an interrupted sweep: the runs kept in `<out>.partial` are
    /// not run again (the same options are required).
    #[arg(long)]
    pub resume: bool,
}

impl Args {
    /// The options that determine the rows (not where they go, how many
    /// threads compute them, or the figure), for `--resume`.
    fn fingerprint(&self) -> String {
        let mut a = self.clone();
        a.out = None;
        a.plot = None;
        a.threads = None;
        a.quiet = false;
        a.resume = false;
        format!("kanegen {} sweep\n{a:?}\n", env!("CARGO_PKG_VERSION"))
    }

    /// Where the runs of this process go.
    fn spec(&self, lo: usize, hi: usize, header: String) -> super::runs::Spec<'_> {
        // shard 0 only (checked by `plan_and_range` already)
        let writes_header = self
            .shard
            .as_deref()
            .is_none_or(|s| parse_shard(s).is_ok_and(|(i, _)| i == 0));
        let columnar = crate::columnar::Columnar {
            header: (!writes_header).then(|| header.clone()),
            text: vec!["outcome".into(), "detail".into()],
            meta: crate::columnar::command_meta(&self.system),
        };
        super::runs::Spec {
            lo,
            hi,
            header,
            writes_header,
            columnar,
            out: self.out.as_deref(),
            resume: self.resume,
            fingerprint: self.fingerprint(),
            threads: self.threads,
            quiet: self.quiet,
        }
    }
}

fn parse_shard(s: &str) -> Result<(usize, usize), CliError> {
    let bad = || CliError::arg("--shard", format!("`{s}`: expected i/N with 0 <= i < N"));
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if n == 0 || i >= n {
        return Err(bad());
    }
    Ok((i, n))
}

/// What a finished row says, for the summary line and the map: the first
/// two swept values, the outcome, the time of the terminal event.
#[derive(Clone, Debug, PartialEq)]
pub struct Cell {
    /// The first swept value (NaN without one).
    pub x: f64,
    /// The second swept value (NaN without one).
    pub y: f64,
    /// The outcome column.
    pub outcome: String,
    /// The time of the terminal event.
    pub t_event: Option<f64>,
}

impl Cell {
    fn of(r: &RunResult) -> Cell {
        Cell {
            x: r.values.first().copied().unwrap_or(f64::NAN),
            y: r.values.get(1).copied().unwrap_or(f64::NAN),
            outcome: r.outcome.to_string(),
            t_event: r.t_event,
        }
    }

    /// Reads a row written by [`row`] back (for a resumed sweep).
    fn parse(line: &str, axes: usize) -> Cell {
        let rec = csv::ReaderBuilder::new()
            .has_headers(false)
            .from_reader(line.as_bytes())
            .records()
            .next()
            .and_then(Result::ok)
            .unwrap_or_default();
        let num = |i: usize| rec.get(i).and_then(|f| f.parse::<f64>().ok());
        Cell {
            x: if axes > 0 {
                num(0).unwrap_or(f64::NAN)
            } else {
                f64::NAN
            },
            y: if axes > 1 {
                num(1).unwrap_or(f64::NAN)
            } else {
                f64::NAN
            },
            outcome: rec.get(axes).unwrap_or("error").to_string(),
            t_event: num(axes + 1),
        }
    }
}

/// Runs a sweep of the top, streaming its rows to `--out` (or standard
/// output), and returns the plan and a [`Cell`] per row of the output.
pub fn sweep(a: &Args) -> Result<(Plan, Vec<Cell>), CliError> {
    let axes = a
        .params
        .iter()
        .map(|p| parse_axis(p))
        .collect::<Result<Vec<_>, _>>()?;
    let mut seen = [false; NAMES.len()];
    for ax in &axes {
        if std::mem::replace(&mut seen[ax.which()], true) {
            return Err(CliError::arg(
                "--param",
                format!("`{}` is given twice", NAMES[ax.which()]),
            ));
        }
    }
    // a swept coefficient and its fixed option: which one was meant? (the
    // sweep used to override the option silently)
    let given = a.top.options().given();
    for (name, flag) in [
        ("mu_s", "--mu-s"),
        ("mu_k", "--mu-k"),
        ("torque", "--torque"),
        ("nu", "--nu"),
    ] {
        if given.contains(&flag) && axes.iter().any(|x| NAMES[x.which()] == name) {
            return Err(CliError::arg(
                flag,
                format!("{name} is also swept (--param {name}=...): give one of them"),
            ));
        }
    }
    // the top's options, then every swept value, before the first run
    let swept = kanegen_systems::scenario::Swept {
        mu_s_max: Some(mu_s_max(&axes, a.top.mu_s)),
        mu_k: axes.iter().any(|x| NAMES[x.which()] == "mu_k"),
    };
    let scenario = a.top.options().check_swept(swept)?;
    scenario.paper_path_only("kanegen sweep")?;
    let coulomb = scenario.friction.is_some();
    check_axes(&axes, scenario.mu_s, coulomb)?;
    if scenario.powered.is_none()
        && axes
            .iter()
            .any(|x| matches!(NAMES[x.which()], "torque" | "nu"))
    {
        return Err(CliError::arg(
            "--param",
            "torque and nu are parameters of the powered model: add --powered",
        ));
    }
    let (plan, lo, hi) = plan_and_range(a, axes)?;

    let c = cases::case(a.case)
        .ok_or_else(|| CliError::arg("--case", format!("expected 1, 2, 3 or 4, got {}", a.case)))?;
    if !(a.duration.is_finite() && a.duration > 0.0) {
        return Err(CliError::arg(
            "--duration",
            format!("expected a positive number, got {}", a.duration),
        ));
    }
    let sliding = if coulomb {
        Some(scenario.sliding(false)?)
    } else {
        None
    };
    let csweep = sliding
        .as_ref()
        .zip(scenario.friction)
        .map(|(s, friction)| CoulombSweep {
            sliding: s.as_ref(),
            friction,
        });
    let model = scenario.top(false)?;
    let model = model.get();
    let mut base = scenario.config(super::top_params(&[])?, &a.integ.drive()?)?;
    // the energy of a row is not reported
    base.energy = false;
    let spec = a.spec(lo, hi, header_for(&plan, coulomb));
    let axes = plan.axes.len();
    let mut cells = Vec::with_capacity(hi - lo);
    super::runs::run_all(
        &spec,
        &|k| prefix(&plan, k),
        &|k| {
            let r = run_one_with(model, csweep, &plan, k, c.x0, a.duration, &base);
            (row(&r), Cell::of(&r))
        },
        &mut |seen| {
            cells.push(match seen {
                Seen::Resumed(line) => Cell::parse(&line, axes),
                Seen::New(c) => c,
            })
        },
    )?;
    Ok((plan, cells))
}

/// The plan of `axes` with the sweep's `--samples` and `--seed`, and the
/// range of run indices this process computes (all, or its `--shard`).
fn plan_and_range(a: &Args, axes: Vec<Axis>) -> Result<(Plan, usize, usize), CliError> {
    let random = axes.iter().any(|a| matches!(a, Axis::Random { .. }));
    let samples = match (random, a.samples) {
        (true, Some(n)) if n >= 1 => n,
        (true, _) => {
            return Err(CliError::arg(
                "--samples",
                "random parameters (lo..hi) need --samples N >= 1",
            ));
        }
        (false, Some(_)) => {
            return Err(CliError::arg(
                "--samples",
                "only with random parameters (name=lo..hi)",
            ));
        }
        (false, None) => 1,
    };
    let plan = Plan {
        axes,
        samples,
        seed: a.seed,
    };
    let total = plan.checked_len().ok_or_else(|| {
        CliError::arg(
            "--param",
            "the number of runs (the product of the counts and --samples) overflows",
        )
    })?;
    let (lo, hi) = match &a.shard {
        Some(s) => {
            let (i, n) = parse_shard(s)?;
            shard_range(i, n, total)
        }
        None => (0, total),
    };
    if hi - lo > MAX_RUNS {
        let shards = total.div_ceil(MAX_RUNS);
        return Err(CliError::arg(
            if a.shard.is_some() {
                "--shard"
            } else {
                "--param"
            },
            format!(
                "{} runs in one process; the limit is {MAX_RUNS}: split the sweep of {total} runs with --shard i/N, N >= {shards}",
                hi - lo
            ),
        ));
    }
    Ok((plan, lo, hi))
}

/// `kanegen sweep --system NAME` for a system other than the top: axes over
/// its state names, parameters and inputs (held constant during a run),
/// around `--x0`; one row per run: the swept values, `ran` or `error`, the
/// final time, the steps, the final state, and the error.
fn run_system_sweep(a: &Args) -> Result<(), CliError> {
    a.top
        .options()
        .only_for_the_top(&[(a.case != 3, "--case"), (a.plot.is_some(), "--plot")])?;
    super::simulate::check_outputs(a.out.as_deref(), None)?;
    let t0 = std::time::Instant::now();
    let r = kanegen_systems::resolve(&a.system, a.tape)?;
    let info = r.info();
    let mut names: Vec<String> = info.state.clone();
    names.extend(info.params.iter().map(|q| q.name.clone()));
    names.extend(info.inputs.iter().map(|q| q.name.clone()));
    let axes = a
        .params
        .iter()
        .map(|p| parse_axis_in(p, &names))
        .collect::<Result<Vec<_>, _>>()?;
    let mut seen = vec![false; names.len()];
    for ax in &axes {
        if std::mem::replace(&mut seen[ax.which()], true) {
            return Err(CliError::arg(
                "--param",
                format!("`{}` is given twice", names[ax.which()]),
            ));
        }
    }
    // the swept parameters in their declared domains, before the first run
    for ax in &axes {
        let i = ax.which();
        if let Some(q) = i
            .checked_sub(info.state.len())
            .and_then(|k| info.params.get(k))
        {
            check_axis_domain(ax, &q.name, q.domain).map_err(super::param_error)?;
        }
    }
    // a model file's INPUT: its initial state and tolerances by default
    let x0 = match (&a.x0, &r.defaults.x0) {
        (None, Some(x0)) => x0.clone(),
        _ => super::system::x0(&info, a.x0.as_deref(), true)?,
    };
    let integ = a.integ.with_defaults(&r.defaults);
    if !(a.duration.is_finite() && a.duration > 0.0) {
        return Err(CliError::arg(
            "--duration",
            format!("expected a positive number, got {}", a.duration),
        ));
    }
    let (plan, lo, hi) = plan_and_range(a, axes)?;
    let base = super::system::values(&info, &[])?;
    let drive = kanegen_runtime::driver::DriveConfig {
        method: integ.method()?,
        rtol: integ.rtol(),
        atol: integ.atol(),
        max_steps: integ.max_steps()?,
        // only the final state is reported
        output: kanegen_runtime::integrate::Output::At(vec![]),
    };
    let (ns, np) = (info.state.len(), info.params.len());
    // a system with configuration constraints: each run's dependent
    // coordinates are solved from its other values (Newton's method)
    let config = super::system::configuration_tape(&a.system, &info)?;
    let mut h: Vec<String> = plan.axes.iter().map(|x| names[x.which()].clone()).collect();
    h.extend(["outcome".into(), "t_end".into(), "steps".into()]);
    h.extend(info.state.iter().map(|s| format!("end_{s}")));
    h.push("detail".into());
    let spec = a.spec(lo, hi, csv_record(h));
    let axes = plan.axes.len();
    let (mut runs, mut errors) = (0usize, 0usize);
    super::runs::run_all(
        &spec,
        &|k| prefix(&plan, k),
        &|k| {
            let values = plan.values(k);
            let mut spec = super::system::RunSpec {
                x0: x0.clone(),
                duration: a.duration,
                values: base.clone(),
                drive: drive.clone(),
            };
            for (ax, v) in plan.axes.iter().zip(&values) {
                match ax.which() {
                    i if i < ns => spec.x0[i] = *v,
                    i if i < ns + np => spec.values.params[i - ns] = *v,
                    i => spec.values.inputs[i - ns - np] = *v,
                }
            }
            let consistent = match &config {
                Some(c) => c
                    .solve(
                        &spec.x0,
                        &spec.values.params,
                        &spec.values.inputs,
                        kanegen_codegen::constraint::NewtonOptions::default(),
                    )
                    .map(|(x, _)| spec.x0 = x)
                    .map_err(|e| CliError(format!("initial state: {e}"))),
                None => Ok(()),
            };
            let sum = consistent.and_then(|()| super::system::simulate(&r, &spec, &mut |_| {}));
            let mut f: Vec<String> = values.iter().map(|v| fmt_f64(*v)).collect();
            let failed = !matches!(&sum, Ok(s) if s.outcome.is_ok());
            match sum {
                Ok(s) => {
                    let (outcome, detail) = match s.outcome {
                        Ok(()) => ("ran", String::new()),
                        Err(e) => ("error", e),
                    };
                    f.push(outcome.into());
                    f.push(csv_field(s.t_end));
                    f.push(s.steps.to_string());
                    f.extend(s.x_end.iter().map(|v| csv_field(*v)));
                    f.push(detail.replace(['\n', '\r'], " "));
                }
                Err(e) => {
                    f.push("error".into());
                    f.extend(std::iter::repeat_n(String::new(), 2 + ns));
                    f.push(e.to_string().replace(['\n', '\r'], " "));
                }
            }
            (csv_record(f), failed)
        },
        &mut |seen| {
            runs += 1;
            errors += usize::from(match seen {
                Seen::Resumed(line) => Cell::parse(&line, axes).outcome == "error",
                Seen::New(failed) => failed,
            });
        },
    )?;
    eprintln!(
        "kanegen sweep: {} ({}): {} runs ({} errors) in {:.2} s",
        r.name,
        super::system::describe(&r),
        runs,
        errors,
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}

/// Runs the command.
pub fn run(a: &Args) -> Result<(), CliError> {
    if kanegen_systems::scenario(&a.system) == kanegen_systems::Scenario::Plain {
        return run_system_sweep(a);
    }
    if let Some(p) = &a.plot {
        // fail before the sweep, not after it
        let grid = a.params.iter().filter(|s| !s.contains("..")).count();
        if grid != 2 || a.params.len() != 2 {
            return Err(CliError::arg(
                "--plot",
                "a map needs exactly two grid parameters (name=start:stop:count)",
            ));
        }
        match p.extension().and_then(|e| e.to_str()) {
            Some("png" | "svg") => {}
            _ => {
                return Err(CliError::arg(
                    "--plot",
                    format!("`{}`: expected a .png or .svg file", p.display()),
                ));
            }
        }
    }
    // every output path checked before the sweep, not after it
    super::simulate::check_outputs(a.out.as_deref(), a.plot.as_deref())?;
    let t0 = std::time::Instant::now();
    let (plan, cells) = sweep(a)?;
    // the map after the CSV: the finished runs are saved even if it fails
    if let Some(p) = &a.plot {
        let p = &super::simulate::output_path(p, "--plot")?;
        let cats = ["ran", "fell", "lost_contact", "slipped", "error"];
        let map: Vec<crate::plot::MapCell> = cells
            .iter()
            .map(|c| crate::plot::MapCell {
                x: c.x,
                y: c.y,
                category: cats.iter().position(|k| *k == c.outcome).unwrap_or(4),
                value: c.t_event,
            })
            .collect();
        let names: Vec<&str> = plan.axes.iter().map(|x| NAMES[x.which()]).collect();
        crate::plot::outcome_map(
            p,
            &format!("Sweep: outcome and time to fall ({} runs)", cells.len()),
            names[0],
            names[1],
            &map,
            &cats,
            "time of the terminal event (s)",
        )
        .map_err(|e| CliError::arg("--plot", e))?;
    }
    let fell = cells.iter().filter(|c| c.outcome == "fell").count();
    let errors = cells.iter().filter(|c| c.outcome == "error").count();
    eprintln!(
        "kanegen sweep: {} runs ({} fell, {} errors) in {:.2} s",
        cells.len(),
        fell,
        errors,
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}
