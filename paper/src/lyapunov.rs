//! The paper's question "are the powered motions chaotic?": the largest
//! Lyapunov exponent of Table 2's Cases 1-4, unpowered and powered, by the
//! two-trajectory method on the full simulation
//! (`kanegen_runtime::lyapunov::top_two_trajectory`: no variational
//! equations, so the powered top's discontinuous torque band is covered),
//! the verdict of each run's convergence, the report's section and what
//! the numbers say (`kanegen paper` draws the running estimates,
//! [`LyapunovSection::curves`], as [`FIGURE`]).

use std::fmt::Write as _;

use kanegen_runtime::TopModel;
use kanegen_runtime::cases::CASES;
use kanegen_runtime::integrate::Method;
use kanegen_runtime::lyapunov::{LargestExponent, TwoTrajectoryConfig, top_two_trajectory};
use kanegen_runtime::simulate::{Powered, SimConfig};
use rayon::prelude::*;
use serde::Serialize;

use crate::markdown::cell;

/// The figure's file stem.
pub const FIGURE: &str = "fig14_lyapunov";

/// The neighbour's start direction in the state (generic: not along an
/// ignorable coordinate); the same as `examples/top_lyapunov.rs`.
const DIRECTION: [f64; 8] = [0.3, -0.5, 0.2, 0.4, -0.1, 0.35, -0.45, 0.3];
/// Separation after each renormalization.
const SEPARATION: f64 = 1e-6;
/// Time between renormalizations, s.
pub const SEGMENT: f64 = 0.1;
/// Time before the averages start, s.
const TRANSIENT: f64 = 1.0;
/// DOP853 tolerances of both trajectories.
const TOL: f64 = 1e-12;
/// The fits use the later part of the span, from this fraction of it on.
const FIT_FROM: f64 = 0.5;
/// A run shorter than this (s of averaging) is too short to say.
const SHORTEST: f64 = 30.0;

/// What the estimate's convergence says of one run.
#[derive(Serialize, Debug, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// λ(t) falls like 1/t: `S = λ t` grows at less than half the final
    /// estimate over the second half and the log-log slope is below −0.5
    /// (a zero exponent; neighbours separate polynomially).
    NoExponentialGrowth,
    /// λ(t) levels off: `S` grows at 70 % of the final estimate or more
    /// and the log-log slope is above −0.3 (a positive exponent).
    ExponentialGrowth,
    /// Neither.
    Undecided,
    /// Less than 30 s of averaging: the run stopped (a fall) before, or the
    /// span asked (`--lyapunov`) is shorter. No verdict is given from so
    /// short a span.
    TooShort,
    /// The estimate could not be computed (its error is in `stopped`).
    Failed,
}

impl Verdict {
    /// The verdict as the report words it.
    pub fn text(self) -> &'static str {
        match self {
            Verdict::NoExponentialGrowth => "falls like 1/t: no exponential growth",
            Verdict::ExponentialGrowth => "levels off: exponential growth",
            Verdict::Undecided => "undecided",
            Verdict::TooShort => "too short to say",
            Verdict::Failed => "failed",
        }
    }
}

/// One run's estimate, in results.json (`lyapunov.runs`).
#[derive(Serialize, Debug, Clone)]
pub struct LyapunovRun {
    /// Table 2 case.
    pub case: usize,
    /// Powered model.
    pub powered: bool,
    /// Averaging time asked, s (after the transient).
    pub duration: f64,
    /// Averaging time reached, s: `duration`, or less when a trajectory
    /// stopped (fell).
    pub span: f64,
    /// Why it stopped early (null when it did not).
    pub stopped: Option<String>,
    /// When the segment that stopped began, s from the start of the run.
    pub stopped_t: Option<f64>,
    /// The estimate at the end of the span, 1/s.
    pub exponent: Option<f64>,
    /// The running estimate after 10 s of averaging, 1/s.
    pub at_10: Option<f64>,
    /// After 20 s, 1/s.
    pub at_20: Option<f64>,
    /// After 30 s, 1/s.
    pub at_30: Option<f64>,
    /// `S = λ t` at the end of the span: the summed logarithm of the
    /// separation's growth.
    pub growth_end: Option<f64>,
    /// Start of the fitted part (half the span), s.
    pub fit_from: Option<f64>,
    /// Least-squares slope of `S(t)` over the fitted part, 1/s.
    pub growth_rate: Option<f64>,
    /// Least-squares slope of `ln λ` against `ln t` over the fitted part.
    pub loglog_slope: Option<f64>,
    /// What the convergence says.
    pub verdict: Verdict,
    /// The running estimate `[t, λ]` every second (t from the end of the
    /// transient).
    pub history: Vec<[f64; 2]>,
}

/// The section in results.json (`lyapunov`).
#[derive(Serialize, Debug, Clone)]
pub struct LyapunovSection {
    /// "two_trajectory".
    pub method: String,
    /// Separation of the neighbour after each renormalization (state norm).
    pub separation: f64,
    /// Time between renormalizations, s.
    pub segment: f64,
    /// Time before the averaging, s.
    pub transient: f64,
    /// Averaging time asked, s.
    pub duration: f64,
    /// DOP853 rtol = atol of both trajectories.
    pub tolerance: f64,
    /// Cases 1-4 unpowered, then powered.
    pub runs: Vec<LyapunovRun>,
    /// The running estimates at every segment, for the figure (not in
    /// results.json).
    #[serde(skip)]
    pub curves: Vec<Vec<(f64, f64)>>,
}

/// One run's summary from its estimate (or why it could not start).
pub fn summarize(
    case: usize,
    powered: bool,
    duration: f64,
    r: &Result<LargestExponent, String>,
) -> LyapunovRun {
    let mut run = LyapunovRun {
        case,
        powered,
        duration,
        span: 0.0,
        stopped: None,
        stopped_t: None,
        exponent: None,
        at_10: None,
        at_20: None,
        at_30: None,
        growth_end: None,
        fit_from: None,
        growth_rate: None,
        loglog_slope: None,
        verdict: Verdict::TooShort,
        history: Vec::new(),
    };
    let l = match r {
        Ok(l) => l,
        Err(e) => {
            run.stopped = Some(e.clone());
            run.verdict = Verdict::Failed;
            return run;
        }
    };
    run.span = l.span;
    (run.stopped_t, run.stopped) = match &l.stopped {
        Some((t, why)) => (Some(*t), Some(why.clone())),
        None => (None, None),
    };
    run.exponent = l.exponent.filter(|e| e.is_finite());
    let within = |t: f64| if t <= l.span + 1e-9 { l.at(t) } else { None };
    (run.at_10, run.at_20, run.at_30) = (within(10.0), within(20.0), within(30.0));
    run.growth_end = l.growth_at(l.span).filter(|g| g.is_finite());
    let fit = l.fits(FIT_FROM);
    run.fit_from = fit.map(|f| f.from);
    run.growth_rate = fit.map(|f| f.growth_rate).filter(|g| g.is_finite());
    run.loglog_slope = fit.and_then(|f| f.loglog_slope).filter(|k| k.is_finite());
    run.verdict = match (run.exponent, run.growth_rate, run.loglog_slope) {
        // a verdict needs SHORTEST s of averaging, whatever span was asked
        _ if l.span < SHORTEST - 1e-9 => Verdict::TooShort,
        (Some(e), Some(g), Some(k)) if e > 0.0 && g >= 0.7 * e && k > -0.3 => {
            Verdict::ExponentialGrowth
        }
        (Some(e), Some(g), Some(k)) if g < 0.5 * e && k < -0.5 => Verdict::NoExponentialGrowth,
        (Some(_), Some(_), _) => Verdict::Undecided,
        _ => Verdict::TooShort,
    };
    run.history = l
        .history
        .iter()
        .filter(|(t, _)| ((t + 1e-9) % 1.0) < 1e-6)
        .map(|&(t, e)| [t, e])
        .collect();
    run
}

/// Cases 1-4 unpowered then powered, `duration` s of averaging each, in
/// parallel (rayon).
pub fn compute(model: &dyn TopModel, duration: f64, base: &SimConfig) -> LyapunovSection {
    let cfg = TwoTrajectoryConfig {
        separation: SEPARATION,
        segment: SEGMENT,
        transient: TRANSIENT,
        duration,
    };
    let jobs: Vec<(usize, bool)> = [false, true]
        .into_iter()
        .flat_map(|p| CASES.iter().map(move |c| (c.number, p)))
        .collect();
    let results: Vec<(LyapunovRun, Vec<(f64, f64)>)> = jobs
        .par_iter()
        .map(|&(number, powered)| {
            let Some(c) = CASES.iter().find(|c| c.number == number) else {
                return (
                    summarize(number, powered, duration, &Err("no such case".into())),
                    Vec::new(),
                );
            };
            let sim = SimConfig {
                powered: powered.then(Powered::paper),
                method: Method::Dop853,
                rtol: TOL,
                atol: TOL,
                mu_s: base.mu_s,
                max_steps: base.max_steps,
                params: base.params,
                ..SimConfig::default()
            };
            let r =
                top_two_trajectory(model, c.x0, &DIRECTION, &sim, &cfg).map_err(|e| e.to_string());
            let curve = r.as_ref().map(|l| l.history.clone()).unwrap_or_default();
            (summarize(number, powered, duration, &r), curve)
        })
        .collect();
    let (runs, curves) = results.into_iter().unzip();
    LyapunovSection {
        method: "two_trajectory".into(),
        separation: SEPARATION,
        segment: SEGMENT,
        transient: TRANSIENT,
        duration,
        tolerance: TOL,
        runs,
        curves,
    }
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("–".to_string(), |v| format!("{v:.digits$}"))
}

fn power(powered: bool) -> &'static str {
    if powered { "powered" } else { "unpowered" }
}

/// The report's section, Markdown.
pub fn section(l: &LyapunovSection) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "## Are the powered motions chaotic?\n");
    let _ = writeln!(
        s,
        "The paper calls the powered trajectories \"markedly different and seemingly unpredictable\" (Conclusions). The largest Lyapunov exponent answers whether they are chaotic: positive for chaos (neighbouring trajectories separate exponentially), zero for regular motion. It is estimated here by the two-trajectory method on the full generated equations, which needs no variational equations and so covers the powered top, whose torque jumps at the band edges: a neighbour {:e} away in the state, both integrated by DOP853 at rtol = atol = {:e} with the band edges located as events, every {} s the logarithm of the separation's growth summed into S(t) and the neighbour pulled back; the estimate is λ(t) = S(t)/t, after a {} s transient, over {} s of averaging (less where a run falls: the span column). A zero exponent shows as λ(t) falling like 1/t (S about constant, or growing like ln t); a positive one as λ(t) levelling off, with S growing at that rate. The fits are least squares over the second half of each span.\n",
        l.separation, l.tolerance, l.segment, l.transient, l.duration
    );
    let _ = writeln!(
        s,
        "| Case | power | span (s) | ended | λ at 10 s | λ at 20 s | λ at 30 s | λ at the end (1/s) | S = λ t at the end | growth rate of S (1/s) | log-log slope of λ | convergence |\n|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for r in &l.runs {
        let ended = match (&r.stopped, r.stopped_t) {
            (Some(why), Some(t)) => cell(&format!("{why} (segment from t = {t:.1} s)")),
            (Some(why), None) => cell(&format!("error: {why}")),
            (None, _) => "finished".into(),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {:.1} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.case,
            power(r.powered),
            r.span,
            ended,
            opt(r.at_10, 4),
            opt(r.at_20, 4),
            opt(r.at_30, 4),
            opt(r.exponent, 4),
            opt(r.growth_end, 2),
            opt(r.growth_rate, 4),
            opt(r.loglog_slope, 2),
            r.verdict.text()
        );
    }
    let _ = writeln!(s, "\n{}\n", answer(l));
    let _ = writeln!(
        s,
        "The running estimates λ(t) of the eight runs on log-log axes, with the 1/t line of a zero exponent: [{FIGURE}.png]({FIGURE}.png) (Fig. 14, under Figures).\n"
    );
    s
}

/// The command's one-line summary.
pub fn summary_line(l: &LyapunovSection) -> String {
    let runs: Vec<String> = l
        .runs
        .iter()
        .filter(|r| r.powered)
        .map(|r| {
            format!(
                "Case {} {} ({})",
                r.case,
                match r.exponent {
                    Some(e) => format!("{e:.4} 1/s after {:.1} s", r.span),
                    None => "–".into(),
                },
                r.verdict.text()
            )
        })
        .collect();
    format!("  largest Lyapunov exponent, powered: {}", runs.join("; "))
}

/// A section whose eight runs all failed with `why` (for the report's
/// tests).
pub fn failed_section(duration: f64, why: &str) -> LyapunovSection {
    let runs = [false, true]
        .into_iter()
        .flat_map(|p| CASES.iter().map(move |c| (c.number, p)))
        .map(|(n, p)| summarize(n, p, duration, &Err(why.to_string())))
        .collect::<Vec<_>>();
    LyapunovSection {
        method: "two_trajectory".into(),
        separation: SEPARATION,
        segment: SEGMENT,
        transient: TRANSIENT,
        duration,
        tolerance: TOL,
        curves: vec![Vec::new(); runs.len()],
        runs,
    }
}

/// The answer, from the numbers.
fn answer(l: &LyapunovSection) -> String {
    let list = |rs: &[&LyapunovRun]| {
        rs.iter()
            .map(|r| r.case.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let of = |powered: bool, v: Verdict| -> Vec<&LyapunovRun> {
        l.runs
            .iter()
            .filter(|r| r.powered == powered && r.verdict == v)
            .collect()
    };
    let powered: Vec<&LyapunovRun> = l.runs.iter().filter(|r| r.powered).collect();
    let long: Vec<&LyapunovRun> = powered
        .iter()
        .copied()
        .filter(|r| !matches!(r.verdict, Verdict::TooShort | Verdict::Failed))
        .collect();
    let failed = of(true, Verdict::Failed);
    let regular = of(true, Verdict::NoExponentialGrowth);
    let chaotic = of(true, Verdict::ExponentialGrowth);
    // runs that stopped (fell) before a verdict's span; a short span asked
    // is said above
    let short: Vec<&LyapunovRun> = of(true, Verdict::TooShort)
        .into_iter()
        .filter(|r| r.stopped.is_some())
        .collect();
    let span = long.iter().map(|r| r.span).fold(f64::INFINITY, f64::min);
    let bound = long.iter().filter_map(|r| r.exponent).fold(0.0, f64::max);
    let flat = long
        .iter()
        .filter_map(|r| r.growth_rate)
        .fold(0.0, |m: f64, g| m.max(g.abs()));
    let mut a = String::from("**Answer.** ");
    if !chaotic.is_empty() {
        let _ = write!(
            a,
            "Yes for powered Case{} {}: the estimate levels off at {} 1/s and S grows at that rate over the second half of the run.",
            if chaotic.len() > 1 { "s" } else { "" },
            list(&chaotic),
            chaotic
                .iter()
                .map(|r| opt(r.exponent, 3))
                .collect::<Vec<_>>()
                .join(", ")
        );
    } else if !long.is_empty() && regular.len() == long.len() {
        let _ = write!(
            a,
            "No evidence of chaos. In powered Case{} {}, which run the whole {span:.0} s, the estimate falls like 1/t (log-log slopes {}; S grows at {} 1/s over the second half against final estimates of {} 1/s): neighbouring powered trajectories separate, but polynomially, as neighbouring regular (quasi-periodic) motions do, not exponentially. Their sensitivity to the start is real, but it is not chaos over these runs; a positive exponent below about {bound:.2} 1/s (the largest final estimate) cannot be excluded from {span:.0} s, though S's flat second half (its slope at most {flat:.4} 1/s in magnitude) suggests that any exponent is far smaller.",
            if long.len() > 1 { "s" } else { "" },
            list(&long),
            long.iter()
                .map(|r| opt(r.loglog_slope, 2))
                .collect::<Vec<_>>()
                .join(", "),
            long.iter()
                .map(|r| opt(r.growth_rate, 4))
                .collect::<Vec<_>>()
                .join(", "),
            long.iter()
                .map(|r| opt(r.exponent, 4))
                .collect::<Vec<_>>()
                .join(", "),
        );
        let _ = write!(
            a,
            " S = λ t is {} at 30 s and {} at the end.",
            long.iter()
                .map(|r| opt(r.at_30.map(|e| 30.0 * e), 2))
                .collect::<Vec<_>>()
                .join(", "),
            long.iter()
                .map(|r| opt(r.growth_end, 2))
                .collect::<Vec<_>>()
                .join(", "),
        );
    } else if long.is_empty() && failed.len() == powered.len() {
        a.push_str("Not decided: no powered estimate could be computed (see the ended column).");
    } else if long.is_empty() && l.duration < SHORTEST {
        let _ = write!(
            a,
            "Not decided: a verdict needs at least {SHORTEST:.0} s of averaging, and {} s was asked (`--lyapunov`).",
            l.duration
        );
    } else if long.is_empty() {
        a.push_str("Not decided: no powered run lasted long enough.");
    } else {
        let _ = write!(
            a,
            "Not decided over {span:.0} s: the powered estimates neither fall like 1/t throughout nor level off (see the convergence column); a longer `--lyapunov` span is needed."
        );
    }
    if !failed.is_empty() && failed.len() < powered.len() {
        let _ = write!(
            a,
            " Powered Case{} {} failed (see the ended column).",
            if failed.len() > 1 { "s" } else { "" },
            list(&failed),
        );
    }
    if !short.is_empty() {
        let _ = write!(
            a,
            " Powered Case{} {} stop{} after {} s of averaging (see the ended column); their estimates stay high ({} 1/s at the end, S growing at {} 1/s over the second half): neighbours separate fast while the top slows toward its fall, a transient motion that ends; a run so short says nothing about long-time chaos.",
            if short.len() > 1 { "s" } else { "" },
            list(&short),
            if short.len() > 1 { "" } else { "s" },
            short
                .iter()
                .map(|r| format!("{:.1}", r.span))
                .collect::<Vec<_>>()
                .join(", "),
            short
                .iter()
                .map(|r| opt(r.exponent, 2))
                .collect::<Vec<_>>()
                .join(", "),
            short
                .iter()
                .map(|r| opt(r.growth_rate, 2))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let unp: Vec<&LyapunovRun> = l
        .runs
        .iter()
        .filter(|r| !r.powered && !matches!(r.verdict, Verdict::TooShort | Verdict::Failed))
        .collect();
    let unp_regular = of(false, Verdict::NoExponentialGrowth);
    if !unp.is_empty() {
        let _ = write!(
            a,
            " The unpowered runs, for comparison: {} of {} fall like 1/t.",
            unp_regular.len(),
            unp.len()
        );
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An estimate with S(t) = `s(t)` every 0.1 s up to `span`.
    fn estimate(span: f64, s: impl Fn(f64) -> f64, stopped: bool) -> LargestExponent {
        let history: Vec<(f64, f64)> = (1..=(span / 0.1).round() as usize)
            .map(|k| {
                let t = k as f64 * 0.1;
                (t, s(t) / t)
            })
            .collect();
        LargestExponent {
            exponent: history.last().map(|h| h.1),
            span,
            history,
            stopped: stopped.then(|| (span + 1.0, "fell at t = 0.01 s of the segment".into())),
        }
    }

    #[test]
    fn verdicts_follow_the_growth_of_s() {
        // S constant after a jump: zero exponent
        let flat = summarize(
            3,
            true,
            120.0,
            &Ok(estimate(120.0, |t| 9.0 + (-t).exp(), false)),
        );
        assert_eq!(flat.verdict, Verdict::NoExponentialGrowth, "{flat:?}");
        assert!((flat.at_30.unwrap() - 9.0 / 30.0).abs() < 1e-9);
        assert_eq!(flat.history.len(), 120);
        // S growing like ln t: zero exponent too
        let log = summarize(
            1,
            false,
            120.0,
            &Ok(estimate(120.0, |t| 2.0 + t.ln(), false)),
        );
        assert_eq!(log.verdict, Verdict::NoExponentialGrowth, "{log:?}");
        // S growing at 0.3 1/s: a positive exponent
        let growing = summarize(
            4,
            true,
            120.0,
            &Ok(estimate(120.0, |t| 2.0 + 0.3 * t, false)),
        );
        assert_eq!(growing.verdict, Verdict::ExponentialGrowth, "{growing:?}");
        assert!((growing.growth_rate.unwrap() - 0.3).abs() < 1e-9);
        // a fall after 11 s
        let short = summarize(1, true, 120.0, &Ok(estimate(11.0, |t| 0.5 * t, true)));
        assert_eq!(short.verdict, Verdict::TooShort);
        assert!(short.at_20.is_none() && short.stopped.is_some() && short.stopped_t == Some(12.0));
        // the answer says so
        let mut l = failed_section(120.0, "x");
        l.runs = vec![flat.clone(), growing.clone(), short.clone()];
        assert!(
            answer(&l).starts_with("**Answer.** Yes for powered Case 4"),
            "{}",
            answer(&l)
        );
        l.runs = vec![flat, short];
        let a = answer(&l);
        assert!(a.starts_with("**Answer.** No evidence of chaos"), "{a}");
        assert!(a.contains("Powered Case 1 stops after 11.0 s"), "{a}");
    }

    #[test]
    fn no_verdict_from_a_short_span_and_failures_are_failures() {
        // 0.5 s of averaging asked and reached: S grows like ln t, but no
        // verdict is given from so short a span
        let brief = summarize(1, true, 0.5, &Ok(estimate(0.5, |t| 2.0 + t.ln(), false)));
        assert_eq!(brief.verdict, Verdict::TooShort, "{brief:?}");
        let mut l = failed_section(0.5, "x");
        for r in l.runs.iter_mut().filter(|r| r.powered) {
            *r = brief.clone();
        }
        let a = answer(&l);
        assert!(
            a.contains("a verdict needs at least 30 s of averaging"),
            "{a}"
        );
        assert!(!a.contains("slows toward its fall"), "{a}");
        // every estimate failed: the answer says so, not a fall
        let l = failed_section(1e12, "more than 1e8 segments");
        assert!(l.runs.iter().all(|r| r.verdict == Verdict::Failed));
        let a = answer(&l);
        assert!(a.contains("no powered estimate could be computed"), "{a}");
        assert!(!a.contains("slows toward its fall"), "{a}");
        assert!(
            summary_line(&l).contains("(failed)"),
            "{}",
            summary_line(&l)
        );
    }
}
