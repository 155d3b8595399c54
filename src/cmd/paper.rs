//! `kanegen paper`: reproduce the paper's results from the generated
//! equations: every Table 2 case unpowered and powered, extended powered
//! runs, the eq. (40) model beside the full one, the critical spins, the
//! eq. (40) term-by-term verdict, figures, `report.md` and `results.json`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use indicatif::{ProgressBar, ProgressStyle};
use kanegen_runtime::cases::CASES;
use kanegen_runtime::integrate::Method;
use kanegen_runtime::simulate::{Powered, SimConfig, Trajectory, simulate};
use kanegen_runtime::{TopModel, TopParams};
use serde::Serialize;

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
}

pub use kanegen_paper::results::*;

/// The whole results.json (`docs/results-json.md`).
#[derive(Serialize, Debug)]
pub struct Results {
    /// Layout version, [`SCHEMA_VERSION`].
    pub schema_version: u32,
    /// Integrator: dop853, dopri5 or rk4.
    pub integrator: String,
    /// rtol (adaptive integrators; null for rk4).
    pub rtol: Option<f64>,
    /// atol (adaptive integrators; null for rk4).
    pub atol: Option<f64>,
    /// Fixed step, s (rk4; null otherwise).
    pub step: Option<f64>,
    /// Parameters (Table 1).
    pub params: Table1,
    /// Powered model constants.
    pub powered: PoweredConstants,
    /// mu_s used for the slip check.
    pub mu_s: f64,
    /// Critical spin, fixed tip (generated linearization), rad/s.
    pub fixed_tip_rad_s: f64,
    /// Critical spin, finite tip on a flat surface, rad/s.
    pub finite_tip_rad_s: f64,
    /// eq. (40) pairs that agree, of 42.
    pub eq40_agree: usize,
    /// eq. (40) pairs compared.
    pub eq40_terms: usize,
    /// The disagreeing pairs.
    pub eq40_disagree: Vec<Eq40Pair>,
    /// Every case, unpowered then powered.
    pub runs: Vec<RunSummary>,
    /// Extended powered runs.
    pub extended: Vec<RunSummary>,
    /// The largest Lyapunov exponents ("Are the powered motions chaotic?").
    pub lyapunov: lyapunov::LyapunovSection,
    /// The top with Coulomb friction beside the rolling runs
    /// ([`super::paper_sliding`]).
    pub sliding: super::paper_sliding::SlidingResults,
    /// Figure files written.
    pub figures: Vec<String>,
}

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

/// What the report needs from `kanegen eq40` and `kanegen stability`.
struct Eq40Summary {
    agree: usize,
    total: usize,
    disagree: Vec<Eq40Pair>,
    markdown_summary: String,
    fixed_tip: f64,
    finite_tip: f64,
}

fn eq40_summary() -> Result<Eq40Summary, CliError> {
    let r = super::eq40::report()?;
    let terms = &r.eq40.terms;
    let disagree: Vec<Eq40Pair> = terms
        .iter()
        .filter(|t| !t.verdict.agrees())
        .map(|t| Eq40Pair {
            row: t.row.to_string(),
            column: t.column.to_string(),
        })
        .collect();
    let flat_ok = r
        .eq34
        .terms
        .iter()
        .chain(&r.eq29.terms)
        .all(|t| t.verdict.agrees());
    let mut md = String::new();
    if disagree.is_empty() {
        md.push_str(
            "Every coefficient of eq. (40) agrees with the generated partial linearization.",
        );
    } else {
        let _ = write!(
            md,
            "The pairs (row/column) that disagree: {}. The term-by-term analysis, with which side is right, is in docs/eq40-comparison.md (`kanegen eq40 --markdown`).",
            disagree
                .iter()
                .map(|p| format!("{}/{}", p.row, p.column))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let _ = write!(
        md,
        " The flat-surface linearizations, eqs. (29)-(31) and (34)-(39): {}.",
        if flat_ok {
            "every coefficient agrees"
        } else {
            "some coefficients disagree (see `kanegen eq40`)"
        }
    );
    Ok(Eq40Summary {
        agree: terms.len() - disagree.len(),
        total: terms.len(),
        disagree,
        markdown_summary: md,
        fixed_tip: r.stability.fixed_tip,
        finite_tip: r.stability.finite_tip,
    })
}

fn fmt_opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("–".to_string(), |v| format!("{v:.digits$}"))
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
    let total = (CASES.len() * 3 + 4) as u64;
    let bar = if a.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(total)
    };
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let t_start = std::time::Instant::now();
    bar.set_message("critical spins and eq. (40) comparison");
    let cmp = eq40_summary()?;
    let (fixed, finite) = (cmp.fixed_tip, cmp.finite_tip);
    bar.inc(1);
    let mut runs = Vec::new();
    for powered in [false, true] {
        for c in &CASES {
            bar.set_message(format!(
                "Case {} {}",
                c.number,
                if powered { "powered" } else { "unpowered" }
            ));
            runs.push(one_run(model, c, powered, c.duration, &base));
            bar.inc(1);
        }
    }
    let mut extended = Vec::new();
    for c in &CASES {
        bar.set_message(format!(
            "extended powered Case {} ({} s)",
            c.number, a.extended
        ));
        let cfg = SimConfig {
            powered: Some(Powered::paper()),
            ..base.clone()
        };
        let t0 = std::time::Instant::now();
        let tr = simulate(model, c.x0, a.extended, &cfg).map_err(|e| e.to_string());
        extended.push(summarize(
            c,
            true,
            a.extended,
            &tr,
            t0.elapsed().as_secs_f64() * 1e3,
        ));
        bar.inc(1);
    }
    bar.set_message(format!("largest Lyapunov exponents ({} s)", a.lyapunov));
    let lyap = lyapunov::compute(model, a.lyapunov, &base);
    bar.inc(1);
    bar.set_message("rolling or sliding: Coulomb friction");
    let sliding_top = kanegen_systems::sliding_top("bowl", false)?;
    let sliding = super::paper_sliding::compute(model, sliding_top.as_ref(), &base, a.extended);
    bar.set_message("figures");
    let pw = Powered::paper();
    // a figure that fails does not lose the runs: results.json and
    // report.md are written first, then the error is returned
    // the 3D view of each Table 2 run, beside its figure
    let traced: Vec<_> = runs
        .iter()
        .filter_map(|r| Some((r.summary.case, r.summary.powered, r.full.as_ref()?)))
        .collect();
    let (figs, views, fig_err) = match figures(&a.out, &runs, model, (pw.r3, pw.r4))
        .and_then(|f| Ok([f, lyapunov::figure(&a.out, &lyap)?].concat()))
        .and_then(|mut f| {
            f.extend(super::paper_sliding::figures(
                &a.out,
                &sliding,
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
    let p = TopParams::paper();
    let pa = p.as_array();
    let (rtol, atol, step) = match method {
        Method::Rk4 { step } => (None, None, Some(step)),
        _ => (Some(a.integ.rtol()), Some(a.integ.atol()), None),
    };
    let results = Results {
        schema_version: SCHEMA_VERSION,
        integrator: a.integ.integrator.clone(),
        rtol,
        atol,
        step,
        params: Table1 {
            m: pa[0],
            g: pa[1],
            r1: pa[2],
            r2: pa[3],
            i1: pa[4],
            i3: pa[5],
        },
        powered: PoweredConstants {
            torque: pw.torque,
            r3: pw.r3,
            r4: pw.r4,
            nu: pw.nu,
        },
        mu_s: a.mu_s,
        fixed_tip_rad_s: fixed,
        finite_tip_rad_s: finite,
        eq40_agree: cmp.agree,
        eq40_terms: cmp.total,
        eq40_disagree: cmp.disagree.clone(),
        runs: runs.iter().map(|r| r.summary.clone()).collect(),
        extended,
        lyapunov: lyap,
        sliding: sliding.results,
        figures: figs,
    };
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
    bar.finish_and_clear();
    if let Some(e) = fig_err {
        return Err(CliError(format!(
            "figures: {e} (results.json and report.md were written to {})",
            a.out.display()
        )));
    }
    let wall = t_start.elapsed().as_secs_f64();
    println!(
        "kanegen paper: wrote {}/report.md, results.json, {} figures and {} 3D views (.html) in {wall:.1} s",
        a.out.display(),
        results.figures.len(),
        views.len()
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

/// A Markdown table cell: `|` escaped and line breaks flattened, so a
/// message cannot change the table's shape.
pub(crate) fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace(['\n', '\r'], " ")
}

/// A range "a – b" or "–".
fn fmt_range(a: Option<f64>, b: Option<f64>, digits: usize) -> String {
    match (a, b) {
        (Some(a), Some(b)) => format!("{a:.digits$} – {b:.digits$}"),
        _ => "–".into(),
    }
}

/// How a run ended, for a table cell: the outcome, with the time it
/// reached or the error message.
fn fmt_end(o: impl Into<Option<Outcome>>, t: Option<f64>, err: Option<&str>) -> String {
    match (o.into(), err) {
        (None, _) => "–".into(),
        (Some(Outcome::Error), Some(e)) => cell(&format!("error: {e}")),
        (Some(o), _) => match t {
            Some(t) => format!("{} at t = {t:.3} s", o.name()),
            None => o.name().to_string(),
        },
    }
}

fn report(r: &Results, eq40_summary: &str, method: Method, wall: f64) -> String {
    let mut s = String::new();
    let integ = match method {
        Method::Rk4 { step } => format!("classical RK4, fixed step {step} s (the paper's scheme)"),
        Method::Dopri5 => format!(
            "Dormand-Prince 5(4), adaptive, rtol = {:e}, atol = {:e}",
            r.rtol.unwrap_or(f64::NAN),
            r.atol.unwrap_or(f64::NAN)
        ),
        Method::Dop853 => format!(
            "DOP853 (Hairer), adaptive, rtol = {:e}, atol = {:e}",
            r.rtol.unwrap_or(f64::NAN),
            r.atol.unwrap_or(f64::NAN)
        ),
    };
    let _ = writeln!(
        s,
        "# kanegen paper: the powered top on a curved surface, reproduced\n"
    );
    let _ = writeln!(
        s,
        "Written by `kanegen paper` in {wall:.1} s of wall time. Every number below was computed in that run; \
         the paper's values stand in their own column.\n"
    );
    let _ = writeln!(s, "## How it was computed\n");
    let _ = writeln!(
        s,
        "- Equations: the **full nonlinear equations generated by kanegen** (Kane's method, rolling constraints, bowl of eq. 46), compiled from `#[derive(TopModel)]`."
    );
    let _ = writeln!(
        s,
        "- The paper integrated its partially linearized eq. (40) for most figures; here the full equations are integrated, and eq. (40) is integrated beside them on the same 0.01 s grid twice: *as printed*, and with the coefficients of the engine's own partial linearization (`--model eq40-corrected`; docs/eq40-comparison.md says where its coefficients differ from the print). Both are overlaid on the Case 3 figures, as the paper overlaid its two models."
    );
    let _ = writeln!(
        s,
        "- Integrator: {integ}. Powered model: torque T = {} dyne cm about the symmetry axis for {} < r < {} cm, drag ν = {} 1/s, acting in the full model as τ = T(r) − ν I3 u5; the band edges are located as events and the integration restarts there.",
        r.powered.torque, r.powered.r3, r.powered.r4, r.powered.nu
    );
    let _ = writeln!(
        s,
        "- Events: fall when the tilt acos(cos q3 cos q4) passes 60°; loss of contact when Fn < 0; slip reported when Ff/Fn > μs = {} (not terminal). The contact force is Z = m(a_M + g c3) from the full model (see docs/contact-force.md for the paper's sign in eqs. 55-56).\n",
        r.mu_s
    );
    let _ = writeln!(
        s,
        "## Table 1: parameters\n\n| m (g) | g (cm/s²) | r1 (cm) | r2 (cm) | I1 (g cm²) | I3 (g cm²) |\n|---|---|---|---|---|---|"
    );
    let p = r.params;
    let _ = writeln!(
        s,
        "| {} | {} | {} | {} | {} | {} |\n",
        p.m, p.g, p.r1, p.r2, p.i1, p.i3
    );
    let _ = writeln!(
        s,
        "## Table 2: initial conditions\n\n| Case | q1 (cm) | q2 (cm) | q3 (rad) | q4 (rad) | u3 (rad/s) | u4 (rad/s) | u5 (rad/s) | length (s) |\n|---|---|---|---|---|---|---|---|---|"
    );
    for c in &CASES {
        let x = c.x0;
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            c.number, x[0], x[1], x[2], x[3], x[5], x[6], x[7], c.duration
        );
    }
    let _ = writeln!(
        s,
        "\n## Critical spin rates (from the generated linearization)\n\n| | kanegen (rad/s) | paper (rad/s) |\n|---|---|---|"
    );
    let _ = writeln!(
        s,
        "| fixed tip, r1 = 0 (eq. 33) | {:.2} | 146.67 |",
        r.fixed_tip_rad_s
    );
    let _ = writeln!(
        s,
        "| finite tip on a flat surface (eqs. 34-37) | {:.2} | 134.25 |\n",
        r.finite_tip_rad_s
    );
    let _ = writeln!(
        s,
        "## Eq. (40): the paper's partial linearization against the generated one\n"
    );
    let _ = writeln!(
        s,
        "{} of {} coefficients agree. {}\n",
        r.eq40_agree,
        r.eq40_terms,
        eq40_summary.trim()
    );
    let _ = writeln!(s, "## The Table 2 cases (full model)\n");
    let _ = writeln!(
        s,
        "| Case | power | outcome | events | r range (cm) | max tilt (°) | final spin (rad/s) | peak Ff/Fn (t, s) | paper peak | energy drift | eq. (40) deviation (cm) | eq. (40) run | eq. (40) corrected deviation (cm) | eq. (40) corrected run |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for x in &r.runs {
        let ev = format!(
            "{} slip{}{}{}",
            x.slip_events,
            x.first_slip_time
                .map_or(String::new(), |t| format!(" (first {t:.2} s)")),
            if x.band_entries > 0 {
                format!(", {} band entries", x.band_entries)
            } else {
                String::new()
            },
            x.fall_time
                .map_or(String::new(), |t| format!(", fell {t:.2} s"))
        );
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} ({}) | {} | {} | {} | {} | {} | {} |",
            x.case,
            if x.powered { "powered" } else { "unpowered" },
            fmt_end(x.outcome, None, x.error.as_deref()),
            ev,
            fmt_range(x.r_min, x.r_max, 3),
            fmt_opt(x.max_tilt_deg, 2),
            fmt_opt(x.final_spin, 2),
            fmt_opt(x.peak_friction_ratio, 3),
            fmt_opt(x.peak_friction_ratio_t, 2),
            fmt_opt(x.paper_peak_friction_ratio, 3),
            match (x.powered, x.energy_drift) {
                (true, _) => "– (powered)".into(),
                (false, Some(d)) => format!("{d:.1e}"),
                (false, None) => "–".into(),
            },
            fmt_opt(x.eq40_max_deviation_cm, 3),
            fmt_end(x.eq40_outcome, x.eq40_t_end, x.eq40_error.as_deref()),
            fmt_opt(x.eq40_corrected_max_deviation_cm, 3),
            fmt_end(
                x.eq40_corrected_outcome,
                x.eq40_corrected_t_end,
                x.eq40_corrected_error.as_deref()
            )
        );
    }
    let _ = writeln!(
        s,
        "\n## Extended powered runs ({} s)\n\nThe paper: \"in extended simulation runs, powered Cases 1 and 2 eventually slow and fall over ... Cases 3 and 4, however, continue indefinitely\".\n\n| Case | outcome | fall time (s) | final spin (rad/s) | r range (cm) | peak Ff/Fn | paper |\n|---|---|---|---|---|---|---|",
        r.extended.first().map_or(0.0, |e| e.duration)
    );
    for x in &r.extended {
        let paper = if x.case <= 2 {
            "slows and falls"
        } else {
            "goes on"
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} |",
            x.case,
            fmt_end(x.outcome, None, x.error.as_deref()),
            fmt_opt(x.fall_time, 2),
            fmt_opt(x.final_spin, 2),
            fmt_range(x.r_min, x.r_max, 3),
            fmt_opt(x.peak_friction_ratio, 3),
            paper
        );
    }
    let _ = writeln!(s);
    s.push_str(&lyapunov::section(&r.lyapunov));
    let _ = writeln!(
        s,
        "\n{}",
        super::paper_sliding::report(&r.sliding, r.extended.first().map_or(0.0, |e| e.duration))
    );
    let _ = writeln!(s, "\n## Figures\n");
    for f in r.figures.iter().filter(|f| f.ends_with(".png")) {
        let _ = writeln!(s, "![{f}]({f})\n");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cells of each Markdown table in `md`: one `Vec` of cell counts
    /// per table (header, separator, rows), splitting on `|` not escaped.
    pub fn table_shapes(md: &str) -> Vec<Vec<usize>> {
        let mut tables: Vec<Vec<usize>> = Vec::new();
        let mut open = false;
        for line in md.lines() {
            let t = line.trim();
            if !t.starts_with('|') {
                open = false;
                continue;
            }
            let mut cells = 0;
            let mut prev = ' ';
            for c in t.chars() {
                if c == '|' && prev != '\\' {
                    cells += 1;
                }
                prev = c;
            }
            if !open {
                tables.push(Vec::new());
                open = true;
            }
            if let Some(last) = tables.last_mut() {
                last.push(cells - 1);
            }
        }
        tables
    }

    /// Every table of report.md has as many cells in each row as in its
    /// header, also when a run failed with a message holding `|` and line
    /// breaks, and every number that could not be computed is `null` in
    /// results.json, never NaN.
    #[test]
    fn report_tables_are_rectangular_and_json_has_no_nan() {
        let bad: Result<Trajectory, String> = Err("stopped | at t = 1\nsecond line".into());
        let mut runs = Vec::new();
        for powered in [false, true] {
            for c in &CASES {
                let mut s = summarize(c, powered, c.duration, &bad, 1.0);
                s.eq40_error = Some("a | b".into());
                s.eq40_corrected_outcome = Some(Outcome::Fell);
                s.eq40_corrected_t_end = Some(2.5);
                s.eq40_corrected_max_deviation_cm = Some(0.25);
                runs.push(s);
            }
        }
        let extended = CASES
            .iter()
            .map(|c| summarize(c, true, 120.0, &bad, 1.0))
            .collect();
        let r = Results {
            schema_version: SCHEMA_VERSION,
            integrator: "dop853".into(),
            rtol: Some(1e-10),
            atol: Some(1e-10),
            step: None,
            params: Table1 {
                m: 1.0,
                g: 981.0,
                r1: 0.1,
                r2: 1.0,
                i1: 1.0,
                i3: 1.0,
            },
            powered: PoweredConstants {
                torque: 85.0,
                r3: 0.6,
                r4: 2.5,
                nu: 0.09,
            },
            mu_s: 0.3,
            fixed_tip_rad_s: 146.67,
            finite_tip_rad_s: 134.25,
            eq40_agree: 40,
            eq40_terms: 42,
            eq40_disagree: vec![Eq40Pair {
                row: "q2dot".into(),
                column: "h1".into(),
            }],
            runs,
            extended,
            lyapunov: lyapunov::failed_section(120.0, "stopped | at t = 1\nsecond line"),
            sliding: super::super::paper_sliding::failed_results("stopped | at t = 1\nsecond line"),
            figures: vec![],
        };
        let md = report(&r, "summary", Method::Dop853, 1.0);
        let shapes = table_shapes(&md);
        assert_eq!(shapes.len(), 11, "{md}");
        for t in &shapes {
            assert!(t.iter().all(|w| *w == t[0]), "ragged table {t:?} in\n{md}");
        }
        let json = serde_json::to_string(&r).unwrap();
        assert!(!json.contains("NaN") && !json.contains("inf"), "{json}");
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        assert_eq!(v["runs"][0]["outcome"], "error");
        assert_eq!(v["runs"][0]["r_min"], serde_json::Value::Null);
        assert_eq!(v["runs"][0]["eq40_corrected_outcome"], "fell");
        assert_eq!(v["params"]["i3"], 1.0);
        assert_eq!(v["powered"]["nu"], 0.09);
        assert_eq!(v["eq40_disagree"][0]["column"], "h1");
    }

    #[test]
    fn figure_names_are_recognised_as_figures() {
        let names = figure_names();
        assert_eq!(names.len(), 28);
        assert!(names.iter().all(|n| is_figure_name(n)));
        assert!(!is_figure_name("report.md") && !is_figure_name("figure.png"));
    }
}
