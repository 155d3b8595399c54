//! The paper's report: the whole of results.json ([`Results`],
//! `docs/results-json.md`), the eq. (40) comparison's summary and
//! report.md's text, from the runs of [`crate::experiments`].

use std::fmt::Write as _;

use kanegen_runtime::TopParams;
use kanegen_runtime::cases::CASES;
use kanegen_runtime::integrate::Method;
use kanegen_runtime::simulate::Powered;
use serde::Serialize;

use crate::Error;
use crate::experiments::Experiments;
use crate::markdown::cell;
use crate::results::{Eq40Pair, Outcome, PoweredConstants, RunSummary, SCHEMA_VERSION, Table1};

/// The whole results.json (`docs/results-json.md`).
#[derive(Serialize, Debug)]
pub struct Results {
    /// Layout version, [`crate::results::SCHEMA_VERSION`].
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
    pub lyapunov: crate::lyapunov::LyapunovSection,
    /// The top with Coulomb friction beside the rolling runs
    /// ([`crate::sliding`]).
    pub sliding: crate::sliding::SlidingResults,
    /// Figure files written.
    pub figures: Vec<String>,
}

impl Results {
    /// results.json from the runs `ex`, the integrator (`integrator` its
    /// name; `rtol` and `atol` recorded for the adaptive ones), the μs of
    /// the slip check and the figure files written.
    pub fn new(
        ex: &Experiments,
        integrator: &str,
        method: Method,
        (rtol, atol): (f64, f64),
        mu_s: f64,
        figures: Vec<String>,
    ) -> Results {
        let pa = TopParams::paper().as_array();
        let pw = Powered::paper();
        let (rtol, atol, step) = match method {
            Method::Rk4 { step } => (None, None, Some(step)),
            _ => (Some(rtol), Some(atol), None),
        };
        Results {
            schema_version: SCHEMA_VERSION,
            integrator: integrator.to_string(),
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
            mu_s,
            fixed_tip_rad_s: ex.eq40.fixed_tip,
            finite_tip_rad_s: ex.eq40.finite_tip,
            eq40_agree: ex.eq40.agree,
            eq40_terms: ex.eq40.total,
            eq40_disagree: ex.eq40.disagree.clone(),
            runs: ex.runs.iter().map(|r| r.summary.clone()).collect(),
            extended: ex.extended.clone(),
            lyapunov: ex.lyapunov.clone(),
            sliding: ex.sliding.results.clone(),
            figures,
        }
    }
}

/// What the report needs from the eq. (40) comparison and the critical
/// spins.
pub struct Eq40Summary {
    /// Coefficients of eq. (40) that agree.
    pub agree: usize,
    /// Coefficients compared.
    pub total: usize,
    /// The pairs that disagree.
    pub disagree: Vec<Eq40Pair>,
    /// The report's paragraph.
    pub markdown_summary: String,
    /// Critical spin, fixed tip, rad/s.
    pub fixed_tip: f64,
    /// Critical spin, finite tip, rad/s.
    pub finite_tip: f64,
}

/// Compares eq. (40) and the flat linearizations, and computes the critical
/// spins ([`crate::eq40::report`]).
pub fn eq40_summary() -> Result<Eq40Summary, Error> {
    let r = crate::eq40::report()?;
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

/// A number to `digits` decimals, or "–".
pub fn fmt_opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("–".to_string(), |v| format!("{v:.digits$}"))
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

/// report.md: every section, from the results, the eq. (40) paragraph,
/// the integrator and the wall time of the run.
pub fn report(r: &Results, eq40_summary: &str, method: Method, wall: f64) -> String {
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
    s.push_str(&crate::lyapunov::section(&r.lyapunov));
    let _ = writeln!(
        s,
        "\n{}",
        crate::sliding::report(&r.sliding, r.extended.first().map_or(0.0, |e| e.duration))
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
    use crate::results::summarize;
    use kanegen_runtime::simulate::Trajectory;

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
            lyapunov: crate::lyapunov::failed_section(120.0, "stopped | at t = 1\nsecond line"),
            sliding: crate::sliding::failed_results("stopped | at t = 1\nsecond line"),
            figures: vec![],
        };
        let md = report(&r, "summary", Method::Dop853, 1.0);
        let shapes = crate::markdown::table_shapes(&md);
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
}
