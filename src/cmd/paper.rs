//! `kanegen paper`: reproduce the paper's results from the generated
//! equations: every Table 2 case unpowered and powered, extended powered
//! runs, the eq. (40) model beside the full one, the critical spins, the
//! eq. (40) term-by-term verdict, figures, `report.md` and `results.json`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use indicatif::{ProgressBar, ProgressStyle};
use kanegen_runtime::cases::{CASES, Case};
use kanegen_runtime::integrate::{Method, Output};
use kanegen_runtime::simulate::{
    End, EventKind, ModelKind, Powered, SimConfig, Trajectory, radius, simulate, tilt,
};
use kanegen_runtime::{TopModel, TopParams};
use serde::Serialize;

use super::simulate::{IntegratorArgs, write_atomic};
use super::{CliError, Model};
use crate::plot::{self, Series, SeriesKind};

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
    /// Hide the progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// The paper's peak Ff/Fn for the powered cases (section 6).
const PAPER_PEAK: [(usize, f64); 2] = [(3, 0.224), (4, 0.107)];

/// One run's summary, as in the report and results.json.
#[derive(Serialize, Debug, Clone)]
pub struct RunSummary {
    /// Table 2 case.
    pub case: usize,
    /// Powered model.
    pub powered: bool,
    /// Run length asked, s.
    pub duration: f64,
    /// "finished", "fell", "lost_contact" or "error: ...".
    pub outcome: String,
    /// Time reached, s.
    pub t_end: f64,
    /// Time of the fall, s.
    pub fall_time: Option<f64>,
    /// Time of the first loss of contact, s.
    pub lost_contact_time: Option<f64>,
    /// Number of slip events (Ff/Fn crossing above mu_s).
    pub slip_events: usize,
    /// Time of the first slip, s.
    pub first_slip_time: Option<f64>,
    /// Entries into the torque band.
    pub band_entries: usize,
    /// Smallest r, cm.
    pub r_min: f64,
    /// Largest r, cm.
    pub r_max: f64,
    /// Largest tilt acos(cos q3 cos q4), degrees.
    pub max_tilt_deg: f64,
    /// Final spin u5, rad/s.
    pub final_spin: f64,
    /// Peak Ff/Fn over the rows.
    pub peak_friction_ratio: f64,
    /// Its time, s.
    pub peak_friction_ratio_t: f64,
    /// The paper's peak, where it gives one.
    pub paper_peak_friction_ratio: Option<f64>,
    /// Relative energy drift max |E - E0| / |E0| (meaningful unpowered).
    pub energy_drift: f64,
    /// Largest |R_full - R_eq40| over the common time span, cm.
    pub eq40_max_deviation_cm: Option<f64>,
    /// How the eq. (40) run ended.
    pub eq40_outcome: String,
    /// Largest |R_full - R_eq40-corrected| (generated coefficients), cm.
    pub eq40_corrected_max_deviation_cm: Option<f64>,
    /// How the corrected eq. (40) run ended.
    pub eq40_corrected_outcome: String,
    /// Accepted steps.
    pub steps: usize,
    /// Wall time of the full-model run, ms.
    pub wall_ms: f64,
}

/// The whole results.json.
#[derive(Serialize, Debug)]
pub struct Results {
    /// Integrator settings.
    pub integrator: String,
    /// rtol.
    pub rtol: f64,
    /// atol.
    pub atol: f64,
    /// Parameters (Table 1).
    pub params: [f64; 6],
    /// Powered model constants: torque, r3, r4, nu.
    pub powered: [f64; 4],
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
    /// The disagreeing pairs as "row/column".
    pub eq40_disagree: Vec<String>,
    /// Every case, unpowered then powered.
    pub runs: Vec<RunSummary>,
    /// Extended powered runs.
    pub extended: Vec<RunSummary>,
    /// Figure files written.
    pub figures: Vec<String>,
}

struct RunData {
    summary: RunSummary,
    full: Option<Trajectory>,
    eq40: Option<Trajectory>,
    eq40_corrected: Option<Trajectory>,
}

fn summarize(
    c: &Case,
    powered: bool,
    duration: f64,
    tr: &Result<Trajectory, String>,
    wall_ms: f64,
) -> RunSummary {
    let mut s = RunSummary {
        case: c.number,
        powered,
        duration,
        outcome: String::new(),
        t_end: 0.0,
        fall_time: None,
        lost_contact_time: None,
        slip_events: 0,
        first_slip_time: None,
        band_entries: 0,
        r_min: f64::NAN,
        r_max: f64::NAN,
        max_tilt_deg: f64::NAN,
        final_spin: f64::NAN,
        peak_friction_ratio: f64::NAN,
        peak_friction_ratio_t: f64::NAN,
        paper_peak_friction_ratio: if powered {
            PAPER_PEAK
                .iter()
                .find(|(n, _)| *n == c.number)
                .map(|(_, v)| *v)
        } else {
            None
        },
        energy_drift: f64::NAN,
        eq40_max_deviation_cm: None,
        eq40_outcome: String::new(),
        eq40_corrected_max_deviation_cm: None,
        eq40_corrected_outcome: String::new(),
        steps: 0,
        wall_ms,
    };
    let tr = match tr {
        Ok(t) => t,
        Err(e) => {
            s.outcome = format!("error: {e}");
            return s;
        }
    };
    s.outcome = outcome(tr);
    s.t_end = tr.t_end;
    s.steps = tr.stats.accepted;
    for e in &tr.events {
        match e.kind {
            EventKind::Fell => s.fall_time = Some(e.t),
            EventKind::LostContact => s.lost_contact_time = s.lost_contact_time.or(Some(e.t)),
            EventKind::Slip => {
                s.slip_events += 1;
                s.first_slip_time = s.first_slip_time.or(Some(e.t));
            }
            EventKind::BandEnter => s.band_entries += 1,
            EventKind::BandExit => {}
        }
    }
    let rs = tr.rows.iter().map(|r| radius(&r.x));
    s.r_min = rs.clone().fold(f64::INFINITY, f64::min);
    s.r_max = rs.fold(0.0, f64::max);
    s.max_tilt_deg = tr
        .rows
        .iter()
        .map(|r| tilt(&r.x))
        .fold(0.0, f64::max)
        .to_degrees();
    s.final_spin = tr.x_end[7];
    let e0 = tr.rows.first().map_or(f64::NAN, |r| r.energy);
    s.energy_drift = tr
        .rows
        .iter()
        .map(|r| ((r.energy - e0) / e0).abs())
        .fold(0.0, f64::max);
    let (mut best, mut best_t) = (f64::NEG_INFINITY, f64::NAN);
    for r in &tr.rows {
        if r.fn_ > 0.0 {
            let q = r.ff / r.fn_;
            if q > best {
                best = q;
                best_t = r.t;
            }
        }
    }
    s.peak_friction_ratio = best;
    s.peak_friction_ratio_t = best_t;
    s
}

fn outcome(tr: &Trajectory) -> String {
    match tr.end {
        End::Finished => "finished".into(),
        End::Stopped(k) => k.name().into(),
    }
}

/// Largest distance between R of two grid runs over their common times.
fn max_deviation(a: &Trajectory, b: &Trajectory) -> f64 {
    a.rows
        .iter()
        .zip(&b.rows)
        .filter(|(p, q)| (p.t - q.t).abs() < 1e-9)
        .map(|(p, q)| (p.x[0] - q.x[0]).hypot(p.x[1] - q.x[1]))
        .fold(0.0, f64::max)
}

fn one_run(
    model: &dyn TopModel,
    c: &Case,
    powered: bool,
    duration: f64,
    base: &SimConfig,
) -> RunData {
    let cfg = SimConfig {
        powered: powered.then(Powered::paper),
        ..base.clone()
    };
    let t0 = std::time::Instant::now();
    let full = simulate(model, c.x0, duration, &cfg).map_err(|e| e.to_string());
    let wall_ms = t0.elapsed().as_secs_f64() * 1e3;
    let mut summary = summarize(c, powered, duration, &full, wall_ms);
    let dev = eq40_deviation(model, c, powered, duration, &cfg);
    summary.eq40_max_deviation_cm = dev.printed.as_ref().ok().map(|d| d.0);
    summary.eq40_outcome = match &dev.printed {
        Ok((_, o)) => o.clone(),
        Err(e) => format!("error: {e}"),
    };
    summary.eq40_corrected_max_deviation_cm = dev.corrected.as_ref().ok().map(|d| d.0);
    summary.eq40_corrected_outcome = match &dev.corrected {
        Ok((_, o)) => o.clone(),
        Err(e) => format!("error: {e}"),
    };
    RunData {
        summary,
        full: full.ok(),
        eq40: dev.printed_run,
        eq40_corrected: dev.corrected_run,
    }
}

/// The eq. (40) models beside the full one on a 0.01 s grid: the largest
/// |R_full − R_eq40| (cm) over the common span and how each run ended.
pub struct Deviation {
    /// Eq. (40) as printed: (largest deviation, outcome).
    pub printed: Result<(f64, String), String>,
    /// Eq. (40) with the generated coefficients.
    pub corrected: Result<(f64, String), String>,
    printed_run: Option<Trajectory>,
    corrected_run: Option<Trajectory>,
}

/// Runs the full model and both eq. (40) variants from Case `c`.
pub fn eq40_deviation(
    model: &dyn TopModel,
    c: &Case,
    powered: bool,
    duration: f64,
    base: &SimConfig,
) -> Deviation {
    let grid = SimConfig {
        output: Output::Grid(0.01),
        powered: powered.then(Powered::paper),
        ..base.clone()
    };
    let full = simulate(model, c.x0, duration, &grid).map_err(|e| e.to_string());
    let other = |kind: ModelKind| {
        simulate(
            model,
            c.x0,
            duration,
            &SimConfig {
                model: kind,
                ..grid.clone()
            },
        )
    };
    let (p, q) = (other(ModelKind::Eq40), other(ModelKind::Eq40Corrected));
    let summary = |r: &Result<Trajectory, kanegen_runtime::simulate::SimError>| -> Result<(f64, String), String> {
        let f = full.as_ref().map_err(|e| format!("full model: {e}"))?;
        let e = r.as_ref().map_err(|e| e.to_string())?;
        Ok((max_deviation(f, e), format!("{} at t = {:.3} s", outcome(e), e.t_end)))
    };
    Deviation {
        printed: summary(&p),
        corrected: summary(&q),
        printed_run: p.ok(),
        corrected_run: q.ok(),
    }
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
        let tp = rd.summary.peak_friction_ratio_t;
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

/// What the report needs from `kanegen eq40` and `kanegen stability`.
struct Eq40Summary {
    agree: usize,
    total: usize,
    disagree: Vec<String>,
    markdown_summary: String,
    fixed_tip: f64,
    finite_tip: f64,
}

fn eq40_summary() -> Result<Eq40Summary, CliError> {
    let r = super::eq40::report()?;
    let terms = &r.eq40.terms;
    let disagree: Vec<String> = terms
        .iter()
        .filter(|t| !t.verdict.agrees())
        .map(|t| format!("{}/{}", t.row, t.column))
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
            disagree.join(", ")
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
    if !(a.mu_s.is_finite() && a.mu_s > 0.0) {
        return Err(CliError::arg("--mu-s", "expected a positive number"));
    }
    std::fs::create_dir_all(&a.out)
        .map_err(|e| CliError::arg("--out", format!("cannot create `{}`: {e}", a.out.display())))?;
    let model = Model::new("bowl", false)?;
    let model = model.get();
    let base = SimConfig {
        method,
        rtol: a.integ.rtol,
        atol: a.integ.atol,
        mu_s: a.mu_s,
        ..SimConfig::default()
    };
    let total = (CASES.len() * 3 + 3) as u64;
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
    bar.set_message("figures");
    let pw = Powered::paper();
    let figs = figures(&a.out, &runs, model, (pw.r3, pw.r4))?;
    bar.inc(1);
    let p = TopParams::paper();
    let results = Results {
        integrator: a.integ.integrator.clone(),
        rtol: a.integ.rtol,
        atol: a.integ.atol,
        params: p.as_array(),
        powered: [pw.torque, pw.r3, pw.r4, pw.nu],
        mu_s: a.mu_s,
        fixed_tip_rad_s: fixed,
        finite_tip_rad_s: finite,
        eq40_agree: cmp.agree,
        eq40_terms: cmp.total,
        eq40_disagree: cmp.disagree.clone(),
        runs: runs.iter().map(|r| r.summary.clone()).collect(),
        extended,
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
    let wall = t_start.elapsed().as_secs_f64();
    println!(
        "kanegen paper: wrote {}/report.md, results.json and {} figures in {wall:.1} s",
        a.out.display(),
        results.figures.len()
    );
    println!(
        "  critical spin: fixed tip {fixed:.2} rad/s (paper 146.67), finite tip {finite:.2} rad/s (paper 134.25)"
    );
    println!(
        "  eq. (40): {} of {} coefficients agree with the generated linearization",
        cmp.agree, cmp.total
    );
    for r in &results.extended {
        println!(
            "  extended powered Case {}: {}{}",
            r.case,
            r.outcome,
            r.fall_time
                .map_or(format!(", {} s without a fall", r.duration), |t| format!(
                    " at t = {t:.2} s"
                ))
        );
    }
    for r in results
        .runs
        .iter()
        .filter(|r| r.powered && r.paper_peak_friction_ratio.is_some())
    {
        println!(
            "  powered Case {}: peak Ff/Fn {:.3} at t = {:.2} s (paper {:.3})",
            r.case,
            r.peak_friction_ratio,
            r.peak_friction_ratio_t,
            r.paper_peak_friction_ratio.unwrap_or(f64::NAN)
        );
    }
    Ok(())
}

fn report(r: &Results, eq40_summary: &str, method: Method, wall: f64) -> String {
    let mut s = String::new();
    let integ = match method {
        Method::Rk4 { step } => format!("classical RK4, fixed step {step} s (the paper's scheme)"),
        Method::Dopri5 => format!(
            "Dormand-Prince 5(4), adaptive, rtol = {}, atol = {}",
            r.rtol, r.atol
        ),
        Method::Dop853 => format!(
            "DOP853 (Hairer), adaptive, rtol = {}, atol = {}",
            r.rtol, r.atol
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
        r.powered[0], r.powered[1], r.powered[2], r.powered[3]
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
        p[0], p[1], p[2], p[3], p[4], p[5]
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
        "| Case | power | outcome | events | r range (cm) | max tilt (°) | final spin (rad/s) | peak Ff/Fn (t, s) | paper peak | energy drift | eq. (40) deviation (cm) | eq. (40) run |\n|---|---|---|---|---|---|---|---|---|---|---|---|"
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
            "| {} | {} | {} | {} | {:.3} – {:.3} | {:.2} | {:.2} | {:.3} ({:.2}) | {} | {} | {} | {} | {} | {} |",
            x.case,
            if x.powered { "powered" } else { "unpowered" },
            x.outcome,
            ev,
            x.r_min,
            x.r_max,
            x.max_tilt_deg,
            x.final_spin,
            x.peak_friction_ratio,
            x.peak_friction_ratio_t,
            fmt_opt(x.paper_peak_friction_ratio, 3),
            if x.powered {
                "– (powered)".into()
            } else {
                format!("{:.1e}", x.energy_drift)
            },
            fmt_opt(x.eq40_max_deviation_cm, 3),
            x.eq40_outcome,
            fmt_opt(x.eq40_corrected_max_deviation_cm, 3),
            x.eq40_corrected_outcome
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
            "| {} | {} | {} | {:.2} | {:.3} – {:.3} | {:.3} | {} |",
            x.case,
            x.outcome,
            fmt_opt(x.fall_time, 2),
            x.final_spin,
            x.r_min,
            x.r_max,
            x.peak_friction_ratio,
            paper
        );
    }
    let _ = writeln!(s, "\n## Figures\n");
    for f in r.figures.iter().filter(|f| f.ends_with(".png")) {
        let _ = writeln!(s, "![{f}]({f})\n");
    }
    s
}
