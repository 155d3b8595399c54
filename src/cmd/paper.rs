//! `kanegen paper`: reproduce the paper's results from the generated
//! equations: every Table 2 case unpowered and powered, extended powered
//! runs, the eq. (40) model beside the full one, the critical spins, the
//! eq. (40) term-by-term verdict, figures, `report.md` and `results.json`.

use std::path::{Path, PathBuf};

use indicatif::{ProgressBar, ProgressStyle};
use kanegen_paper::report::fmt_opt;
use kanegen_runtime::TopModel;
use kanegen_runtime::simulate::{Powered, SimConfig, Trajectory};

use super::simulate::{IntegratorArgs, write_atomic};
use super::{CliError, Model};
use crate::plot::{self, Series, SeriesKind};

mod lyapunov;

/// Arguments of `kanegen paper`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Output directory.
    #[arg(long, default_value = "paper-results", allow_hyphen_values = true)]
    pub out: PathBuf,
    /// Integrator and tolerances.
    #[command(flatten)]
    pub integ: IntegratorArgs,
    /// Length of the extended powered runs, s.
    #[arg(long, default_value_t = 120.0, allow_hyphen_values = true)]
    pub extended: f64,
    /// Static friction coefficient for the slip check.
    #[arg(long, default_value_t = 0.3, allow_hyphen_values = true)]
    pub mu_s: f64,
    /// Averaging time of the largest-Lyapunov-exponent estimates, s.
    #[arg(long, default_value_t = 120.0, allow_hyphen_values = true)]
    pub lyapunov: f64,
    /// Hide the progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Also write every Table 2 run's rows to `OUT/data/` in this format
    /// (`csv` or `parquet`): the full model's every step
    /// (`unpowered_case1.csv`, ...), eq. (40) as printed and corrected on
    /// their 0.01 s grid (`..._eq40`, `..._eq40_corrected`); the columns and
    /// events of `kanegen simulate --out`.
    #[arg(long, value_parser = ["csv", "parquet"], allow_hyphen_values = true)]
    pub data: Option<String>,
}

/// The data files `kanegen paper --data EXT` writes for the run of `case`
/// (powered or not): (file name, which trajectory: 0 full, 1 eq. (40) as
/// printed, 2 corrected).
pub fn data_names(case: usize, powered: bool, ext: &str) -> [(String, usize); 3] {
    let stem = format!(
        "{}_case{case}",
        if powered { "powered" } else { "unpowered" }
    );
    [
        (format!("{stem}.{ext}"), 0),
        (format!("{stem}_eq40.{ext}"), 1),
        (format!("{stem}_eq40_corrected.{ext}"), 2),
    ]
}

/// Writes the runs' data files into `dir` (which exists): see [`Args::data`].
/// A run that failed has no file (an earlier run's is removed). Returns
/// the names written.
fn write_data(dir: &Path, runs: &[RunData], ext: &str) -> Result<Vec<String>, CliError> {
    let mut names = Vec::new();
    for r in runs {
        let trs = [&r.full, &r.eq40, &r.eq40_corrected];
        for (name, k) in data_names(r.summary.case, r.summary.powered, ext) {
            let path = dir.join(&name);
            match trs[k] {
                Some(tr) => {
                    super::simulate::write_trajectory(&path, tr, "top", "--data")?;
                    names.push(name);
                }
                // an earlier run's file of a run that failed now goes
                None => match std::fs::remove_file(&path) {
                    Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                        return Err(CliError::arg(
                            "--data",
                            format!("cannot remove the stale `{}`: {e}", path.display()),
                        ));
                    }
                    _ => {}
                },
            }
        }
    }
    Ok(names)
}

pub use kanegen_paper::report::{Results, report};
pub use kanegen_paper::results::*;

fn points(tr: &Trajectory) -> Vec<(f64, f64)> {
    tr.rows.iter().map(|r| (r.x[0], r.x[1])).collect()
}

fn figures(
    out: &Path,
    runs: &[RunData],
    model: &dyn TopModel,
    band: (f64, f64),
) -> Result<Vec<String>, CliError> {
    let mut names = Vec::new();
    let mut save =
        |name: String, f: &dyn Fn(&Path) -> Result<(), plot::PlotError>| -> Result<(), CliError> {
            for ext in ["svg", "png"] {
                let file = format!("{name}.{ext}");
                f(&out.join(&file)).map_err(|e| CliError(e.to_string()))?;
                names.push(file);
            }
            Ok(())
        };
    for rd in runs {
        let s = &rd.summary;
        let Some(full) = &rd.full else { continue };
        let fig = if s.powered { 8 + s.case } else { 4 + s.case };
        let title = format!(
            "Fig. {fig}: {} Case {} (full model{})",
            if s.powered { "powered" } else { "unpowered" },
            s.case,
            if s.case == 3 {
                ", eq. (40) overlaid"
            } else {
                ""
            }
        );
        let fp = points(full);
        let ep = rd.eq40.as_ref().map(points);
        let cp = rd.eq40_corrected.as_ref().map(points);
        let mut series = vec![Series {
            label: "full generated equations",
            points: &fp,
            kind: SeriesKind::Line,
        }];
        // the printed eq. (40) can run away before it falls: show it while it
        // stays near the region the full model visits, so the frame fits the data
        let frame = 1.5 * fp.iter().map(|&(x, y)| x.hypot(y)).fold(0.0, f64::max);
        let ep: Option<Vec<(f64, f64)>> = ep.map(|v| {
            v.into_iter()
                .take_while(|&(x, y)| x.hypot(y) <= frame)
                .collect()
        });
        if s.case == 3 {
            if let Some(ep) = &ep {
                series.push(Series {
                    label: "eq. (40) as printed (until it leaves the frame)",
                    points: ep,
                    kind: SeriesKind::DashedLine,
                });
            }
            if let Some(cp) = &cp {
                series.push(Series {
                    label: "eq. (40) with generated coefficients",
                    points: cp,
                    kind: SeriesKind::Points,
                });
            }
        }
        let band = s.powered.then_some(band);
        save(
            format!(
                "fig{fig:02}_{}_case{}",
                if s.powered { "powered" } else { "unpowered" },
                s.case
            ),
            &|p| plot::trajectory(p, &title, &series, band),
        )?;
    }
    // Fig. 13: Ff/Fn around its peak, powered Case 3
    if let Some(rd) = runs
        .iter()
        .find(|r| r.summary.powered && r.summary.case == 3)
        && let Some(full) = &rd.full
    {
        let tp = rd.summary.peak_friction_ratio_t.unwrap_or(f64::NAN);
        let pts: Vec<(f64, f64)> = full
            .rows
            .iter()
            .filter(|r| (r.t - tp).abs() <= 0.5 && r.fn_ > 0.0)
            .map(|r| (r.t, r.ff / r.fn_))
            .collect();
        let series = [Series {
            label: "Ff/Fn, full model",
            points: &pts,
            kind: SeriesKind::Line,
        }];
        save("fig13_friction_ratio_powered_case3".into(), &|p| {
            plot::time_series(
                p,
                "Fig. 13: Ff/Fn around its peak, powered Case 3",
                "t (s)",
                "Ff / Fn",
                &series,
                Some((0.224, "paper's peak 0.224")),
            )
        })?;
    }
    // Fig. 4: the bowl's profile, eq. (46)
    let prof: Vec<(f64, f64)> = (0..=350)
        .map(|k| k as f64 * 0.01)
        .map(|r| (r, model.surface(r, 0.0).h))
        .collect();
    save("fig04_bowl_profile".into(), &|p| {
        plot::profile(p, "Fig. 4: bowl profile h(r), eq. (46)", &prof, Some(band))
    })?;
    Ok(names)
}

/// The figure files a complete run writes, SVG and PNG.
pub fn figure_names() -> Vec<String> {
    let mut stems = vec!["fig04_bowl_profile".to_string()];
    for (powered, first) in [(false, 5), (true, 9)] {
        for case in 1..=4 {
            stems.push(format!(
                "fig{:02}_{}_case{case}",
                first + case - 1,
                if powered { "powered" } else { "unpowered" }
            ));
        }
    }
    stems.push("fig13_friction_ratio_powered_case3".into());
    stems.push(lyapunov::FIGURE.into());
    stems.extend(super::paper_sliding::FIGURES.map(String::from));
    stems
        .iter()
        .flat_map(|s| [format!("{s}.svg"), format!("{s}.png")])
        .collect()
}

/// True for a file name `kanegen paper` writes figures (and their 3D
/// views) under: `figNN_*.svg`, `figNN_*.png` or `figNN_*.html`.
fn is_figure_name(name: &str) -> bool {
    let b = name.as_bytes();
    b.len() > 6
        && name.starts_with("fig")
        && b[3].is_ascii_digit()
        && b[4].is_ascii_digit()
        && b[5] == b'_'
        && (name.ends_with(".svg") || name.ends_with(".png") || name.ends_with(".html"))
}

/// Removes figures of an earlier run that this run did not write (a case
/// whose run failed now has no figure, not last time's): only files named
/// like kanegen's figures (`figNN_*.svg|png|html`), nothing else in the
/// directory.
fn remove_stale_figures(dir: &Path, written: &[String]) -> Result<(), CliError> {
    let entries = std::fs::read_dir(dir)
        .map_err(|e| CliError::arg("--out", format!("cannot list `{}`: {e}", dir.display())))?;
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if is_figure_name(&name) && !written.contains(&name) {
            std::fs::remove_file(e.path()).map_err(|err| {
                CliError::arg(
                    "--out",
                    format!(
                        "cannot remove the stale figure `{}`: {err}",
                        e.path().display()
                    ),
                )
            })?;
        }
    }
    Ok(())
}

/// Runs the command.
pub fn run(a: &Args) -> Result<(), CliError> {
    let method = a.integ.method()?;
    if !(a.extended.is_finite() && a.extended > 0.0) {
        return Err(CliError::arg(
            "--extended",
            "expected a positive number of seconds",
        ));
    }
    // the extended runs keep a row every 0.01 s, as `simulate --grid 0.01`:
    // the same row limit (it aborted allocating 8e14 bytes for 1e12 s)
    let rows = a.extended / 0.01;
    if rows > super::simulate::MAX_ROWS {
        return Err(CliError::arg(
            "--extended",
            format!(
                "{} s is {rows:.3e} rows of 0.01 s; the limit is {:e}",
                a.extended,
                super::simulate::MAX_ROWS
            ),
        ));
    }
    if !(a.mu_s.is_finite() && a.mu_s > 0.0) {
        return Err(CliError::arg("--mu-s", "expected a positive number"));
    }
    if !(a.lyapunov.is_finite() && a.lyapunov > 0.0) {
        return Err(CliError::arg(
            "--lyapunov",
            "expected a positive number of seconds",
        ));
    }
    let most = lyapunov::SEGMENT * kanegen_runtime::lyapunov::MAX_SEGMENTS;
    if a.lyapunov > most {
        return Err(CliError::arg(
            "--lyapunov",
            format!(
                "{} s is more than the estimator's {most:e} s ({:e} segments of {} s)",
                a.lyapunov,
                kanegen_runtime::lyapunov::MAX_SEGMENTS,
                lyapunov::SEGMENT
            ),
        ));
    }
    let out_s = a.out.to_string_lossy();
    if out_s.is_empty() || out_s == "-" || out_s.starts_with("--") {
        return Err(CliError::arg(
            "--out",
            format!(
                "`{out_s}` looks like an option, not a directory (for a directory of that name write ./{out_s})"
            ),
        ));
    }
    std::fs::create_dir_all(&a.out)
        .map_err(|e| CliError::arg("--out", format!("cannot create `{}`: {e}", a.out.display())))?;
    // every file this run writes, checked before the runs (read-only files,
    // a directory where a file goes, an unwritable directory)
    for f in ["results.json", "report.md"]
        .into_iter()
        .map(String::from)
        .chain(figure_names())
        .chain(super::view::paper_view_names())
    {
        super::simulate::output_path(&a.out.join(f), "--out")?;
    }
    if let Some(ext) = &a.data {
        let dir = a.out.join("data");
        std::fs::create_dir_all(&dir).map_err(|e| {
            CliError::arg("--data", format!("cannot create `{}`: {e}", dir.display()))
        })?;
        for case in 1..=4 {
            for powered in [false, true] {
                for (f, _) in data_names(case, powered, ext) {
                    super::simulate::output_path(&dir.join(f), "--data")?;
                }
            }
        }
    }
    let model = Model::new("bowl", false)?;
    let model = model.get();
    let base = SimConfig {
        method,
        rtol: a.integ.rtol(),
        atol: a.integ.atol(),
        max_steps: a.integ.max_steps()?,
        mu_s: a.mu_s,
        ..SimConfig::default()
    };
    let sliding_top = kanegen_systems::sliding_top("bowl", false)?;
    let bar = if a.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(kanegen_paper::experiments::STEPS as u64 + 1)
    };
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let t_start = std::time::Instant::now();
    let mut started = false;
    let ex = kanegen_paper::experiments::run(
        model,
        sliding_top.as_ref(),
        &base,
        a.extended,
        a.lyapunov,
        &mut |step| {
            if std::mem::replace(&mut started, true) {
                bar.inc(1);
            }
            bar.set_message(step.to_string());
        },
    )?;
    bar.inc(1);
    let (runs, lyap, sliding, cmp) = (&ex.runs, &ex.lyapunov, &ex.sliding, &ex.eq40);
    let (fixed, finite) = (cmp.fixed_tip, cmp.finite_tip);
    bar.set_message("figures");
    let pw = Powered::paper();
    // a figure that fails does not lose the runs: results.json and
    // report.md are written first, then the error is returned
    // the 3D view of each Table 2 run, beside its figure
    let traced: Vec<_> = runs
        .iter()
        .filter_map(|r| Some((r.summary.case, r.summary.powered, r.full.as_ref()?)))
        .collect();
    let (figs, views, fig_err) = match figures(&a.out, runs, model, (pw.r3, pw.r4))
        .and_then(|f| Ok([f, lyapunov::figure(&a.out, lyap)?].concat()))
        .and_then(|mut f| {
            f.extend(super::paper_sliding::figures(
                &a.out,
                sliding,
                (pw.r3, pw.r4),
            )?);
            Ok(f)
        })
        .and_then(|f| Ok((f, super::view::paper_views(&a.out, &traced, model, a.mu_s)?)))
    {
        Ok((f, v)) => {
            let written: Vec<String> = f.iter().chain(&v).cloned().collect();
            remove_stale_figures(&a.out, &written)?;
            (f, v, None)
        }
        Err(e) => (Vec::new(), Vec::new(), Some(e)),
    };
    bar.inc(1);
    let results = Results::new(
        &ex,
        &a.integ.integrator,
        method,
        (a.integ.rtol(), a.integ.atol()),
        a.mu_s,
        figs,
    );
    let json = serde_json::to_string_pretty(&results)
        .map_err(|e| CliError(format!("results.json: {e}")))?;
    write_atomic(&a.out.join("results.json"), json.as_bytes(), "--out")?;
    let report = report(
        &results,
        &cmp.markdown_summary,
        method,
        t_start.elapsed().as_secs_f64(),
    );
    write_atomic(&a.out.join("report.md"), report.as_bytes(), "--out")?;
    let data = match &a.data {
        Some(ext) => write_data(&a.out.join("data"), runs, ext)?,
        None => Vec::new(),
    };
    bar.finish_and_clear();
    if let Some(e) = fig_err {
        return Err(CliError(format!(
            "figures: {e} (results.json and report.md were written to {})",
            a.out.display()
        )));
    }
    let wall = t_start.elapsed().as_secs_f64();
    println!(
        "kanegen paper: wrote {}/report.md, results.json, {} figures and {} 3D views (.html){} in {wall:.1} s",
        a.out.display(),
        results.figures.len(),
        views.len(),
        match (&a.data, data.len()) {
            (Some(ext), n) => format!(", {n} {ext} files in data/"),
            (None, _) => String::new(),
        }
    );
    println!(
        "  critical spin: fixed tip {fixed:.2} rad/s (paper 146.67), finite tip {finite:.2} rad/s (paper 134.25)"
    );
    println!(
        "  eq. (40): {} of {} coefficients agree with the generated linearization",
        cmp.agree, cmp.total
    );
    for r in &results.extended {
        let how = match (&r.error, r.fall_time) {
            (Some(e), _) => format!(": {e}"),
            (None, Some(t)) => format!(" at t = {t:.2} s"),
            (None, None) => format!(", {} s without a fall", r.duration),
        };
        println!(
            "  extended powered Case {}: {}{how}",
            r.case,
            r.outcome.name()
        );
    }
    println!("{}", lyapunov::summary_line(&results.lyapunov));
    for r in results
        .runs
        .iter()
        .filter(|r| r.powered && r.paper_peak_friction_ratio.is_some())
    {
        println!(
            "  powered Case {}: peak Ff/Fn {} at t = {} s (paper {})",
            r.case,
            fmt_opt(r.peak_friction_ratio, 3),
            fmt_opt(r.peak_friction_ratio_t, 2),
            fmt_opt(r.paper_peak_friction_ratio, 3)
        );
    }
    println!("{}", super::paper_sliding::summary_line(&results.sliding));
    // a run that failed (a numerical failure, a step limit) is in the
    // report as an error, and the command says so: exit status 2
    let all: Vec<&RunSummary> = results.runs.iter().chain(&results.extended).collect();
    let failed: Vec<&&RunSummary> = all.iter().filter(|r| r.outcome == Outcome::Error).collect();
    let estimates = &results.lyapunov.runs;
    if !estimates.is_empty()
        && estimates
            .iter()
            .all(|r| r.verdict == lyapunov::Verdict::Failed)
    {
        return Err(CliError(format!(
            "no Lyapunov exponent could be estimated (the first: {}); report.md and results.json record it",
            estimates[0].stopped.as_deref().unwrap_or("error")
        )));
    }
    if let Some(first) = failed.first() {
        return Err(CliError(format!(
            "{} of {} runs failed (the first, Case {}{}: {}); report.md and results.json record them",
            failed.len(),
            all.len(),
            first.case,
            if first.powered { " powered" } else { "" },
            first.error.as_deref().unwrap_or("error")
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn figure_names_are_recognised_as_figures() {
        let names = figure_names();
        assert_eq!(names.len(), 28);
        assert!(names.iter().all(|n| is_figure_name(n)));
        assert!(!is_figure_name("report.md") && !is_figure_name("figure.png"));
    }
}
