//! `kanegen view RUN.csv --out RUN.html`: the interactive 3D view of a
//! finished run ([`crate::view`]). The CSV does not record the system, the
//! surface or the parameters: give them as to `simulate` (`--system`,
//! `--surface`, `--param`, `--powered` with `--r3/--r4`); they are checked
//! against the CSV's energy (or output) columns.

use std::path::{Path, PathBuf};

use super::CliError;
use super::simulate::{output_path, write_atomic};
use super::top_args::TopArgs;
use crate::view::{QuaternionTop, Source};
use kanegen_codegen::top::Orientation;
use kanegen_runtime::TapeSystem;

/// Arguments of `kanegen view`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The run's CSV, as `kanegen simulate` writes it.
    #[arg(allow_hyphen_values = true)]
    pub csv: PathBuf,
    /// Write the HTML page here.
    #[arg(long, allow_hyphen_values = true)]
    pub out: PathBuf,
    // The system the run is of; its help lists `kanegen_systems::NAMES`.
    #[arg(
        long,
        default_value = "top",
        allow_hyphen_values = true,
        help = format!(
            "The system the run is of: {} (`kanegen systems`)",
            kanegen_systems::NAMES
        )
    )]
    pub system: String,
    /// Evaluate built-ins on the tape instead of the compiled code.
    #[arg(long)]
    pub tape: bool,
    /// A parameter of the run, name=value, as given to simulate (repeatable).
    #[arg(long = "param", allow_hyphen_values = true)]
    pub params: Vec<String>,
    /// The top's options, as given to simulate: `--surface`, `--powered`
    /// with `--r3/--r4` (the torque band coloured), `--mu-s` (rows above
    /// it coloured as slip); the others are checked and not used.
    #[command(flatten)]
    pub top: TopArgs,
}

/// The top's models in quaternion coordinates on a surface, for the view
/// of a `--orientation quaternion` run (derived now, on the tape).
pub struct QuaternionModels {
    rolling: TapeSystem<9>,
    sliding: TapeSystem<11>,
}

impl QuaternionModels {
    /// Derives both on `surface` (expression text or built-in name).
    pub fn on(surface: &str) -> Result<QuaternionModels, CliError> {
        let bad = |e: &dyn std::fmt::Display| CliError::arg("--surface", e.to_string());
        let rolling = kanegen_codegen::top::model_on_with(surface, Orientation::Quaternion)
            .map_err(|e| bad(&e))?;
        let sliding = kanegen_codegen::sliding::model_on_with(surface, Orientation::Quaternion)
            .map_err(|e| bad(&e))?;
        Ok(QuaternionModels {
            rolling: TapeSystem::<9>::new(&rolling).map_err(|e| bad(&e))?,
            sliding: TapeSystem::<11>::new(&sliding).map_err(|e| bad(&e))?,
        })
    }

    /// The view's handle on them.
    pub fn top(&self) -> QuaternionTop<'_> {
        QuaternionTop {
            rolling: &self.rolling,
            sliding: &self.sliding,
        }
    }
}

/// Checks a view's path before any work: through [`output_path`], an
/// `.html` name, and not the same file as another output of the command.
pub fn check_path(view: &Path, arg: &str, others: &[(&Path, &str)]) -> Result<PathBuf, CliError> {
    if !matches!(
        view.extension().and_then(|e| e.to_str()),
        Some("html" | "htm")
    ) {
        return Err(CliError::arg(
            arg,
            format!("`{}`: expected an .html file", view.display()),
        ));
    }
    let v = output_path(view, arg)?;
    for (o, name) in others {
        let same = v.as_path() == *o
            || matches!(
                (std::fs::canonicalize(&v), std::fs::canonicalize(o)),
                (Ok(a), Ok(b)) if a == b
            );
        if same {
            return Err(CliError::arg(
                arg,
                format!("the same file as {name}: one would overwrite the other"),
            ));
        }
    }
    Ok(v)
}

/// Builds the page of a run and writes it to `path`.
pub fn write(path: &Path, arg: &str, csv_text: &str, src: &Source) -> Result<String, CliError> {
    let scene = crate::view::scene(csv_text, src).map_err(|e| CliError(format!("view: {e}")))?;
    let html = scene.html();
    write_atomic(path, html.as_bytes(), arg)?;
    Ok(crate::view::describe(&scene, html.len()))
}

/// Runs the command.
pub fn run(a: &Args) -> Result<(), CliError> {
    let out = check_path(&a.out, "--out", &[(a.csv.as_path(), "the CSV")])?;
    let options = a.top.options();
    let is_top = kanegen_systems::scenario(&a.system) == kanegen_systems::Scenario::RollingTop;
    let scenario = if is_top {
        // any orientation and friction law: the run's models check its rows
        Some(options.check()?)
    } else {
        options.only_for_the_top(&[])?;
        None
    };
    let text = std::fs::read_to_string(&a.csv)
        .map_err(|e| CliError(format!("cannot read `{}`: {e}", a.csv.display())))?;
    let summary = if let Some(scenario) = scenario {
        let model = scenario.top(a.tape)?;
        let q = if scenario.orientation == Orientation::Quaternion {
            Some(QuaternionModels::on(&scenario.surface)?)
        } else {
            None
        };
        // the smooth law in the paper's angles: the sliding top's energy
        let sliding = if q.is_none() && scenario.smooth.is_some() {
            Some(scenario.sliding(a.tape)?)
        } else {
            None
        };
        let src = Source::Top {
            model: model.get(),
            surface: &scenario.surface,
            params: super::top_params(&a.params)?,
            band: scenario.band(),
            mu_s: scenario.mu_s,
            quaternion: q.as_ref().map(QuaternionModels::top),
            sliding: sliding
                .as_deref()
                .map(|s| s as &dyn kanegen_runtime::System<10>),
        };
        write(&out, "--out", &text, &src)?
    } else {
        let r = kanegen_systems::resolve(&a.system, a.tape)?;
        let values = super::system::values(&r.info(), &a.params)?;
        let src = Source::System {
            system: &r,
            values: &values,
        };
        write(&out, "--out", &text, &src)?
    };
    eprintln!("kanegen view: wrote {} ({summary})", a.out.display());
    Ok(())
}

/// The view `kanegen paper` writes for a Table 2 case, beside its figure
/// (`fig11_powered_case3.html` beside `fig11_powered_case3.png`).
pub fn paper_view_name(case: usize, powered: bool) -> String {
    let fig = if powered { 8 + case } else { 4 + case };
    format!(
        "fig{fig:02}_{}_case{case}.html",
        if powered { "powered" } else { "unpowered" }
    )
}

/// The names of every view `kanegen paper` writes.
pub fn paper_view_names() -> Vec<String> {
    [false, true]
        .into_iter()
        .flat_map(|p| (1..=4).map(move |c| paper_view_name(c, p)))
        .collect()
}

/// Writes the view of each run of `kanegen paper` (case, powered, its
/// trajectory) into `dir`; returns the names written.
pub fn paper_views(
    dir: &Path,
    runs: &[(usize, bool, &kanegen_runtime::simulate::Trajectory)],
    model: &dyn kanegen_runtime::TopModel,
    mu_s: f64,
) -> Result<Vec<String>, CliError> {
    let pw = kanegen_runtime::simulate::Powered::paper();
    let mut names = Vec::new();
    for &(case, powered, tr) in runs {
        let name = paper_view_name(case, powered);
        let src = Source::Top {
            model,
            surface: "bowl",
            params: kanegen_runtime::TopParams::paper(),
            band: powered.then_some((pw.r3, pw.r4)),
            mu_s,
            quaternion: None,
            sliding: None,
        };
        let text = super::simulate::csv(tr);
        write(&dir.join(&name), "--out", &text, &src)?;
        names.push(name);
    }
    Ok(names)
}
