//! The paper's question "rolling or sliding?": the Table 2 cases with
//! Coulomb friction at the tip (`kanegen_runtime::coulomb`) beside the
//! rolling runs, extended powered runs for the spin, a sweep over μs and
//! μk, the comparison of each pair of runs, the report's section and its
//! results.json object (`kanegen paper` draws the figures from
//! [`Computed::traces`]).
//!
//! The coefficients: μs = 0.3 is the paper's implied slip check (section
//! 6 names none; kanegen's rolling runs use 0.3); μk = 0.25 (the default
//! of `kanegen simulate --mu-k`) is 0.83 μs. docs/sliding.md says where the
//! values come from.

use std::fmt::Write as _;

use kanegen_runtime::System;
use kanegen_runtime::TopModel;
use kanegen_runtime::cases::{CASES, Case};
use kanegen_runtime::coulomb::{self, CoulombTrajectory, Friction};
use kanegen_runtime::integrate::Output;
use kanegen_runtime::simulate::{End, EventKind, Powered, SimConfig, Trajectory, simulate};
use rayon::prelude::*;
use serde::Serialize;

use crate::markdown::cell;

/// The static coefficient of the comparison.
pub const MU_S: f64 = 0.3;
/// The kinetic coefficient of the comparison.
pub const MU_K: f64 = 0.25;
/// The sweep's static coefficients.
pub const SWEEP_MU_S: [f64; 5] = [0.15, 0.2, 0.3, 0.45, 0.6];
/// The sweep's kinetic coefficients (each with every μs ≥ it).
pub const SWEEP_MU_K: [f64; 6] = [0.1, 0.15, 0.2, 0.3, 0.45, 0.6];
/// Output grid of the compared runs, s.
const GRID: f64 = 0.01;

/// One Table 2 run with Coulomb friction, against the rolling run.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct SlidingRun {
    /// Table 2 case.
    pub case: usize,
    /// Powered model.
    pub powered: bool,
    /// Length, s.
    pub duration: f64,
    /// finished, fell, lost_contact or error.
    pub outcome: String,
    /// Why it failed.
    pub error: Option<String>,
    /// Time it ended, s.
    pub t_end: Option<f64>,
    /// Number of sliding intervals.
    pub slides: usize,
    /// Start of the first, s.
    pub first_slide_t: Option<f64>,
    /// r at the first slide's start, cm.
    pub first_slide_r: Option<f64>,
    /// Total time sliding, s.
    pub time_sliding: f64,
    /// The longest sliding interval, s.
    pub longest_slide: f64,
    /// Largest slip speed, cm/s.
    pub max_slip_speed: f64,
    /// Work sliding friction dissipated, erg.
    pub work_friction: f64,
    /// Work of the motor torque and drag, erg.
    pub work_drive: f64,
    /// Final spin u5 with Coulomb friction, rad/s.
    pub final_spin: Option<f64>,
    /// Final spin u5 of the rolling run, rad/s.
    pub rolling_final_spin: Option<f64>,
    /// How the rolling run ended.
    pub rolling_outcome: String,
    /// The largest Ff/Fn the rolling run needs.
    pub rolling_peak_ratio: Option<f64>,
    /// Largest distance between R in the two runs over the common grid, cm.
    pub max_gap_cm: Option<f64>,
    /// First grid time the distance exceeds 0.1 cm, s.
    pub gap_over_0_1cm_t: Option<f64>,
    /// Largest |E − (E0 + W_drive − W_friction)| over the rows, erg.
    pub energy_balance_error: f64,
}

impl SlidingRun {
    /// A run that has not produced anything (yet): outcome `error`, with
    /// `why` as its error if given.
    fn failed(case: usize, powered: bool, duration: f64, why: Option<&str>) -> SlidingRun {
        SlidingRun {
            case,
            powered,
            duration,
            outcome: "error".into(),
            error: why.map(String::from),
            t_end: None,
            slides: 0,
            first_slide_t: None,
            first_slide_r: None,
            time_sliding: 0.0,
            longest_slide: 0.0,
            max_slip_speed: 0.0,
            work_friction: 0.0,
            work_drive: 0.0,
            final_spin: None,
            rolling_final_spin: None,
            rolling_outcome: "error".into(),
            rolling_peak_ratio: None,
            max_gap_cm: None,
            gap_over_0_1cm_t: None,
            energy_balance_error: 0.0,
        }
    }
}

/// One point of the μs, μk sweep.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct SweepPoint {
    /// Table 2 case (powered).
    pub case: usize,
    /// μs.
    pub mu_s: f64,
    /// μk.
    pub mu_k: f64,
    /// finished, fell, lost_contact or error.
    pub outcome: String,
    /// Sliding intervals.
    pub slides: usize,
    /// Time sliding, s.
    pub time_sliding: f64,
    /// Work dissipated, erg.
    pub work_friction: f64,
    /// Final spin, rad/s.
    pub final_spin: Option<f64>,
}

/// The `sliding` object of results.json.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct SlidingResults {
    /// μs of the comparison.
    pub mu_s: f64,
    /// μk of the comparison.
    pub mu_k: f64,
    /// The spin at which the motor torque and the drag balance, T/(ν I3), rad/s.
    pub balance_spin: f64,
    /// The Table 2 cases, unpowered then powered.
    pub runs: Vec<SlidingRun>,
    /// The powered cases over the extended length.
    pub extended: Vec<SlidingRun>,
    /// The sweep (powered cases, Table 2 lengths).
    pub sweep: Vec<SweepPoint>,
}

/// The computed runs, with the rows the figures need.
pub struct Computed {
    /// The results.
    pub results: SlidingResults,
    /// (case, rolling rows (t, q1, q2, u5), Coulomb rows (t, q1, q2, u5,
    /// sliding)) of the powered Table 2 runs and the extended ones.
    pub traces: Vec<Trace>,
}

/// The rows of one powered comparison, for the figures.
pub struct Trace {
    /// Table 2 case.
    pub case: usize,
    /// One of the extended runs.
    pub extended: bool,
    /// The rolling run's rows (t, q1, q2, u5).
    pub rolling: Vec<[f64; 4]>,
    /// The Coulomb run's rows (t, q1, q2, u5) and whether it was sliding.
    pub coulomb: Vec<([f64; 4], bool)>,
}

fn end_name(e: End) -> String {
    match e {
        End::Finished => "finished".into(),
        End::Stopped(EventKind::Fell) => "fell".into(),
        End::Stopped(EventKind::LostContact) => "lost_contact".into(),
        End::Stopped(k) => k.name().into(),
    }
}

/// A Coulomb run and its rows.
fn coulomb_run(
    model: &dyn TopModel,
    sliding: &(dyn System<10> + Sync),
    c: &Case,
    duration: f64,
    cfg: &SimConfig,
    friction: Friction,
) -> Result<CoulombTrajectory, String> {
    let x0 = coulomb::rolling_to_sliding_state(model, &c.x0, &cfg.params);
    coulomb::simulate_coulomb_rows(model, sliding, x0, duration, cfg, friction)
        .map_err(|e| e.to_string())
}

/// One Table 2 case rolling and with Coulomb friction (μs [`MU_S`], μk
/// [`MU_K`]) on the same grid, and what differs between them.
pub fn compare(
    model: &dyn TopModel,
    sliding: &(dyn System<10> + Sync),
    c: &Case,
    powered: bool,
    duration: f64,
    base: &SimConfig,
    extended: bool,
) -> (SlidingRun, Trace) {
    let cfg = SimConfig {
        powered: powered.then(Powered::paper),
        output: Output::Grid(GRID),
        ..base.clone()
    };
    let roll: Result<Trajectory, String> =
        simulate(model, c.x0, duration, &cfg).map_err(|e| e.to_string());
    let coul = coulomb_run(
        model,
        sliding,
        c,
        duration,
        &cfg,
        Friction {
            mu_s: MU_S,
            mu_k: MU_K,
        },
    );
    let mut run = SlidingRun::failed(c.number, powered, duration, None);
    let mut trace = Trace {
        case: c.number,
        extended,
        rolling: Vec::new(),
        coulomb: Vec::new(),
    };
    if let Ok(r) = &roll {
        run.rolling_outcome = end_name(r.end);
        run.rolling_final_spin = Some(r.x_end[7]);
        run.rolling_peak_ratio = r
            .rows
            .iter()
            .filter(|w| w.fn_ > 0.0)
            .map(|w| w.ff / w.fn_)
            .reduce(f64::max);
        trace.rolling = r
            .rows
            .iter()
            .map(|w| [w.t, w.x[0], w.x[1], w.x[7]])
            .collect();
    }
    match &coul {
        Ok(k) => {
            run.outcome = end_name(k.end);
            run.t_end = Some(k.t_end);
            run.slides = k.sliding_intervals.len();
            run.first_slide_t = k.sliding_intervals.first().map(|i| i.0);
            run.time_sliding = k.time_sliding;
            run.longest_slide = k
                .sliding_intervals
                .iter()
                .map(|(a, b)| b - a)
                .fold(0.0, f64::max);
            run.max_slip_speed = k.rows.iter().map(|r| r.slip_speed).fold(0.0, f64::max);
            run.work_friction = k.x_end[11];
            run.work_drive = k.x_end[10];
            run.final_spin = Some(k.x_end[9]);
            run.energy_balance_error = k
                .rows
                .iter()
                .map(|r| (r.energy - (k.energy0 + r.work_drive - r.work_friction)).abs())
                .fold(0.0, f64::max);
            if let Some(t0) = run.first_slide_t {
                // the row at the slide's start is rolling's last
                run.first_slide_r = k
                    .events
                    .iter()
                    .find(|e| e.kind == EventKind::SlideStart && e.t == t0)
                    .and_then(|_| k.rows.iter().rev().find(|r| r.t <= t0))
                    .map(|r| r.x[0].hypot(r.x[1]));
            }
            trace.coulomb = k
                .rows
                .iter()
                .map(|r| ([r.t, r.x[0], r.x[1], r.x[9]], r.sliding))
                .collect();
        }
        Err(e) => run.error = Some(e.clone()),
    }
    if !trace.rolling.is_empty() && !trace.coulomb.is_empty() {
        let mut gap = 0.0f64;
        for (a, (b, _)) in trace.rolling.iter().zip(&trace.coulomb) {
            if a[0] != b[0] {
                break;
            }
            let d = (a[1] - b[1]).hypot(a[2] - b[2]);
            gap = gap.max(d);
            if d > 0.1 && run.gap_over_0_1cm_t.is_none() {
                run.gap_over_0_1cm_t = Some(a[0]);
            }
        }
        run.max_gap_cm = Some(gap);
    }
    (run, trace)
}

/// Runs everything in parallel: the Table 2 comparisons, the extended
/// powered ones (`extended` s) and the sweep.
pub fn compute(
    model: &dyn TopModel,
    sliding: &(dyn System<10> + Sync),
    base: &SimConfig,
    extended: f64,
) -> Computed {
    let mut jobs: Vec<(usize, bool, f64, bool)> = Vec::new();
    for powered in [false, true] {
        for c in &CASES {
            jobs.push((c.number, powered, c.duration, false));
        }
    }
    for c in &CASES {
        jobs.push((c.number, true, extended, true));
    }
    let case = |n: usize| {
        CASES
            .iter()
            .find(|c| c.number == n)
            .copied()
            .expect("a Table 2 case")
    };
    let done: Vec<(SlidingRun, Trace)> = jobs
        .par_iter()
        .map(|&(n, powered, d, ext)| compare(model, sliding, &case(n), powered, d, base, ext))
        .collect();
    let mut sweep_jobs = Vec::new();
    for c in &CASES {
        for &mu_s in &SWEEP_MU_S {
            for &mu_k in SWEEP_MU_K.iter().filter(|&&k| k <= mu_s) {
                sweep_jobs.push((c.number, mu_s, mu_k));
            }
        }
    }
    let sweep: Vec<SweepPoint> = sweep_jobs
        .par_iter()
        .map(|&(n, mu_s, mu_k)| {
            let c = case(n);
            let cfg = SimConfig {
                powered: Some(Powered::paper()),
                output: Output::At(vec![c.duration]),
                energy: false,
                mu_s,
                ..base.clone()
            };
            let r = coulomb_run(
                model,
                sliding,
                &c,
                c.duration,
                &cfg,
                Friction { mu_s, mu_k },
            );
            match r {
                Ok(k) => SweepPoint {
                    case: n,
                    mu_s,
                    mu_k,
                    outcome: end_name(k.end),
                    slides: k.sliding_intervals.len(),
                    time_sliding: k.time_sliding,
                    work_friction: k.x_end[11],
                    final_spin: Some(k.x_end[9]),
                },
                Err(_) => SweepPoint {
                    case: n,
                    mu_s,
                    mu_k,
                    outcome: "error".into(),
                    slides: 0,
                    time_sliding: f64::NAN,
                    work_friction: f64::NAN,
                    final_spin: None,
                },
            }
        })
        .collect();
    let pw = Powered::paper();
    let mut runs = Vec::new();
    let mut ext = Vec::new();
    let mut traces = Vec::new();
    for (r, t) in done {
        // the figures show the powered runs
        if r.powered {
            traces.push(t);
        }
        if r.duration == extended && r.powered && traces.last().is_some_and(|t| t.extended) {
            ext.push(r);
        } else {
            runs.push(r);
        }
    }
    Computed {
        results: SlidingResults {
            mu_s: MU_S,
            mu_k: MU_K,
            balance_spin: pw.torque / (pw.nu * base.params.i3),
            runs,
            extended: ext,
            sweep,
        },
        traces,
    }
}

/// Results where every run failed with `why` (for the report's tests).
pub fn failed_results(why: &str) -> SlidingResults {
    let failed = |case, powered, duration| SlidingRun::failed(case, powered, duration, Some(why));
    SlidingResults {
        mu_s: MU_S,
        mu_k: MU_K,
        balance_spin: 1102.7,
        runs: [false, true]
            .iter()
            .flat_map(|&p| CASES.iter().map(move |c| failed(c.number, p, c.duration)))
            .collect(),
        extended: CASES
            .iter()
            .map(|c| failed(c.number, true, 120.0))
            .collect(),
        sweep: vec![SweepPoint {
            case: 3,
            mu_s: 0.3,
            mu_k: 0.25,
            outcome: "error".into(),
            slides: 0,
            time_sliding: f64::NAN,
            work_friction: f64::NAN,
            final_spin: None,
        }],
    }
}

/// One line for `kanegen paper`'s summary: which Table 2 runs slide, when
/// and for how long, and what it costs.
pub fn summary_line(r: &SlidingResults) -> String {
    let slid: Vec<String> = r
        .runs
        .iter()
        .filter(|x| x.slides > 0)
        .map(|x| {
            format!(
                "{} Case {} slides {:.3} s from t = {} s ({:.3e} erg)",
                if x.powered { "powered" } else { "unpowered" },
                x.case,
                x.time_sliding,
                opt(x.first_slide_t, 2),
                x.work_friction
            )
        })
        .collect();
    let failed = r.runs.iter().filter(|x| x.error.is_some()).count();
    format!(
        "  with Coulomb friction (mu_s {}, mu_k {}): {}{}",
        r.mu_s,
        r.mu_k,
        if slid.is_empty() {
            "no Table 2 run slides".to_string()
        } else {
            slid.join("; ")
        },
        if failed > 0 {
            format!("; {failed} runs failed")
        } else {
            String::new()
        }
    )
}

fn opt(v: Option<f64>, d: usize) -> String {
    v.map_or("–".into(), |v| format!("{v:.d$}"))
}

/// The report's section.
pub fn report(r: &SlidingResults, extended: f64) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "## Rolling or sliding? The top with Coulomb friction at the tip\n"
    );
    let _ = writeln!(
        s,
        "The paper assumes rolling and checks it against \"a practical coefficient of static friction\" without naming one; Kane and Levinson (1978), whom it cites, let a spherical tip roll and slide. Here the same engine derives the **sliding top** (no rolling constraint: q1..q5 with five independent speeds, friction an input, the normal force from the row of an auxiliary speed along the normal; `kanegen_codegen::sliding`), and the run switches between the two models exactly: rolling while the friction rolling needs is within μs Fn, sliding with friction μk Fn against the slip otherwise (the slip's start direction solved for consistency with kinetic friction), back to rolling where the slip speed reaches zero and rolling needs at most μs Fn (`kanegen simulate --contact coulomb`; docs/sliding.md). μs = {} (the slip check of the rolling runs), μk = {} (a hard tip on a smooth plastic: docs/sliding.md gives the sources); a sweep over both follows.\n",
        r.mu_s, r.mu_k
    );
    let _ = writeln!(
        s,
        "| Case | power | outcome (rolling) | slides | first slide (s, r cm) | time sliding (s) | longest (s) | max slip speed (cm/s) | friction work (erg) | motor work (erg) | final spin (rad/s) Coulomb / rolling | max distance of R from the rolling run (cm) | > 0.1 cm from (s) | energy balance error (erg) |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for x in r.runs.iter().chain(&r.extended) {
        let _ = writeln!(
            s,
            "| {} | {}{} | {} ({}) | {} | {} | {:.4} | {:.4} | {:.3} | {:.4e} | {:.4e} | {} / {} | {} | {} | {:.1e} |",
            x.case,
            if x.powered { "powered" } else { "unpowered" },
            if r.extended.contains(x) {
                format!(", {extended} s")
            } else {
                String::new()
            },
            x.error
                .as_deref()
                .map_or(x.outcome.clone(), |e| cell(&format!("error: {e}"))),
            x.rolling_outcome,
            x.slides,
            match (x.first_slide_t, x.first_slide_r) {
                (Some(t), Some(rr)) => format!("{t:.3}, {rr:.3}"),
                (Some(t), None) => format!("{t:.3}"),
                _ => "–".into(),
            },
            x.time_sliding,
            x.longest_slide,
            x.max_slip_speed,
            x.work_friction,
            x.work_drive,
            opt(x.final_spin, 1),
            opt(x.rolling_final_spin, 1),
            opt(x.max_gap_cm, 3),
            opt(x.gap_over_0_1cm_t, 2),
            x.energy_balance_error
        );
    }
    // the sweep, case by case: slides / time sliding (s) / work (erg)
    let _ = writeln!(
        s,
        "\n**Sweep** (powered, Table 2 lengths; each cell: slides / time sliding in s / friction work in erg / final spin in rad/s; μk ≤ μs, since with μk > μs no slip can start consistently):\n"
    );
    for c in &CASES {
        let _ = write!(s, "Case {}:\n\n| μs \\ μk |", c.number);
        for k in SWEEP_MU_K {
            let _ = write!(s, " {k} |");
        }
        let _ = writeln!(s, "\n|---|{}", "---|".repeat(SWEEP_MU_K.len()));
        for ms in SWEEP_MU_S {
            let _ = write!(s, "| {ms} |");
            for k in SWEEP_MU_K {
                match r
                    .sweep
                    .iter()
                    .find(|p| p.case == c.number && p.mu_s == ms && p.mu_k == k)
                {
                    Some(p) if p.outcome == "error" => {
                        let _ = write!(s, " error |");
                    }
                    Some(p) => {
                        let _ = write!(
                            s,
                            " {} / {:.3} / {:.0} / {}{} |",
                            p.slides,
                            p.time_sliding,
                            p.work_friction,
                            opt(p.final_spin, 0),
                            if p.outcome == "finished" {
                                String::new()
                            } else {
                                format!(" ({})", p.outcome)
                            }
                        );
                    }
                    None => {
                        let _ = write!(s, " |");
                    }
                }
            }
            let _ = writeln!(s);
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(s, "{}", verdict(r, extended));
    s
}

/// The answer, from the numbers.
fn verdict(r: &SlidingResults, extended: f64) -> String {
    let mut s = String::from("**What follows.** ");
    let sliding_runs: Vec<&SlidingRun> = r.runs.iter().filter(|x| x.slides > 0).collect();
    let total_time: f64 = r.runs.iter().map(|x| x.duration).sum();
    let t_sl: f64 = r.runs.iter().map(|x| x.time_sliding).sum();
    let wf: f64 = r.runs.iter().map(|x| x.work_friction).sum();
    // the energy sliding takes, against the motor's in the run that slides
    // longest
    let longest = r
        .runs
        .iter()
        .filter(|x| x.slides > 0)
        .max_by(|a, b| a.time_sliding.total_cmp(&b.time_sliding));
    let _ = write!(
        s,
        "With μs = {} the top slides in {} of the {} Table 2 runs ({}), {:.3} s in all over {:.0} s of motion, and sliding dissipates {:.4e} erg in all. ",
        r.mu_s,
        sliding_runs.len(),
        r.runs.len(),
        if sliding_runs.is_empty() {
            "none".to_string()
        } else {
            sliding_runs
                .iter()
                .map(|x| {
                    format!(
                        "{} Case {}",
                        if x.powered { "powered" } else { "unpowered" },
                        x.case
                    )
                })
                .collect::<Vec<_>>()
                .join(", ")
        },
        t_sl,
        total_time,
        wf
    );
    let mut wd = 0.0;
    if let Some(x) = longest {
        wd = x.work_drive;
        let _ = write!(
            s,
            "In {} Case {} (the longest slide, {:.3} s from t = {} s at r = {} cm) that is {:.4e} erg, {:.3}% of the net work of the motor torque and drag over the run ({:.4e} erg). ",
            if x.powered { "powered" } else { "unpowered" },
            x.case,
            x.time_sliding,
            opt(x.first_slide_t, 3),
            opt(x.first_slide_r, 3),
            x.work_friction,
            if x.work_drive > 0.0 {
                100.0 * x.work_friction / x.work_drive
            } else {
                f64::NAN
            },
            x.work_drive
        );
    }
    let peak = r
        .runs
        .iter()
        .find(|x| x.powered && x.case == 3)
        .and_then(|x| x.rolling_peak_ratio);
    if sliding_runs.is_empty() {
        let _ = write!(
            s,
            "Rolling holds throughout at this μs, as the paper concluded. "
        );
    } else {
        let _ = write!(
            s,
            "So the paper's conclusion that rolling \"is a reasonable model\" and that the powered top's near-vertical motion \"essentially eliminates the possibility of any significant sliding\" holds for the energy{}, but not for the motion itself: where the friction rolling needs passes μs Fn (in powered Case 3 rolling needs up to Ff/Fn = {} on a 0.01 s grid; the paper printed 0.224), the top does slide, briefly, ",
            if wd > 0.0 && wf < 0.01 * wd {
                " and the spin"
            } else {
                ""
            },
            opt(peak, 3)
        );
    }
    if let Some(x) = r.runs.iter().find(|x| x.powered && x.case == 3) {
        let _ = write!(
            s,
            "and in powered Case 3 the path after the slide at {} s is no longer the rolling one (R is {} cm from the rolling run at most, more than 0.1 cm from {} s on). ",
            opt(x.first_slide_t, 2),
            opt(x.max_gap_cm, 2),
            opt(x.gap_over_0_1cm_t, 2)
        );
    }
    let ext: Vec<String> = r
        .extended
        .iter()
        .filter(|x| x.outcome == "finished" || x.rolling_outcome == "finished")
        .map(|x| {
            format!(
                "Case {}: {} (Coulomb) and {} (rolling) rad/s",
                x.case,
                opt(x.final_spin, 1),
                opt(x.rolling_final_spin, 1)
            )
        })
        .collect();
    let rising = r
        .extended
        .iter()
        .filter(|x| x.outcome == "finished")
        .filter_map(|x| x.final_spin)
        .collect::<Vec<_>>();
    let all_rise = !rising.is_empty() && rising.iter().all(|&w| w > 2.0 * 314.0);
    let _ = writeln!(
        s,
        "{} toward the torque/drag balance T/(ν I3) = {:.1} rad/s: after {extended} s, {}. {}The paper's rolling model and the Coulomb model are both kept as derived; they differ where the numbers above say.",
        if all_rise {
            "The spin still rises"
        } else {
            "The spin does not rise in every run"
        },
        r.balance_spin,
        if ext.is_empty() {
            "no run lasted".to_string()
        } else {
            ext.join("; ")
        },
        if all_rise {
            "Sliding dissipation at the tip is therefore not what keeps the observed toy near 314 rad/s: with either contact model the powered top spins up to the balance, far above it. "
        } else {
            ""
        }
    );
    s
}
