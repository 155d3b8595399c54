//! The paper's runs as results: how each Table 2 run ended and what it
//! measured ([`RunSummary`], the rows of `results.json`), and eq. (40)'s
//! runs beside the full model ([`eq40_deviation`]).

use kanegen_runtime::TopModel;
use kanegen_runtime::cases::Case;
use kanegen_runtime::integrate::Output;
use kanegen_runtime::simulate::{
    End, EventKind, ModelKind, Powered, SimConfig, Trajectory, radius, simulate, tilt,
};
use serde::Serialize;

/// The paper's peak Ff/Fn for the powered cases (section 6).
pub const PAPER_PEAK: [(usize, f64); 2] = [(3, 0.224), (4, 0.107)];

/// How a run ended, in results.json (`docs/results-json.md`).
#[derive(Serialize, Debug, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Ran to the end of its duration.
    Finished,
    /// The tilt passed the fall limit.
    Fell,
    /// The normal force became negative.
    LostContact,
    /// Ff/Fn passed mu_s with slip terminal.
    Slipped,
    /// The run could not be completed (see the `error` field beside it).
    Error,
}

impl Outcome {
    /// The name, as in results.json.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Finished => "finished",
            Outcome::Fell => "fell",
            Outcome::LostContact => "lost_contact",
            Outcome::Slipped => "slipped",
            Outcome::Error => "error",
        }
    }

    fn of(tr: &Trajectory) -> Outcome {
        match tr.end {
            End::Finished => Outcome::Finished,
            End::Stopped(EventKind::Fell) => Outcome::Fell,
            End::Stopped(EventKind::LostContact) => Outcome::LostContact,
            End::Stopped(EventKind::Slip) => Outcome::Slipped,
            // band events are never terminal
            End::Stopped(
                EventKind::BandEnter
                | EventKind::BandExit
                | EventKind::SlideStart
                | EventKind::Stick,
            ) => Outcome::Error,
        }
    }
}

/// The version of the results.json layout (`docs/results-json.md`).
pub const SCHEMA_VERSION: u32 = 3;

/// One run's summary, as in the report and results.json. A number that
/// could not be computed (a run that failed before its first row) is
/// `None` (JSON `null`), never NaN.
#[derive(Serialize, Debug, Clone)]
pub struct RunSummary {
    /// Table 2 case.
    pub case: usize,
    /// Powered model.
    pub powered: bool,
    /// Run length asked, s.
    pub duration: f64,
    /// How the full-model run ended.
    pub outcome: Outcome,
    /// Why it failed, with outcome `error`.
    pub error: Option<String>,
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
    pub r_min: Option<f64>,
    /// Largest r, cm.
    pub r_max: Option<f64>,
    /// Largest tilt acos(cos q3 cos q4), degrees.
    pub max_tilt_deg: Option<f64>,
    /// Final spin u5, rad/s.
    pub final_spin: Option<f64>,
    /// Peak Ff/Fn over the rows.
    pub peak_friction_ratio: Option<f64>,
    /// Its time, s.
    pub peak_friction_ratio_t: Option<f64>,
    /// The paper's peak, where it gives one.
    pub paper_peak_friction_ratio: Option<f64>,
    /// Relative energy drift max |E - E0| / |E0| (unpowered runs only).
    pub energy_drift: Option<f64>,
    /// Largest |R_full - R_eq40| over the common time span, cm.
    pub eq40_max_deviation_cm: Option<f64>,
    /// How the eq. (40) run ended (null where it was not run: the extended runs).
    pub eq40_outcome: Option<Outcome>,
    /// The time it reached, s.
    pub eq40_t_end: Option<f64>,
    /// Why it failed, with outcome `error`.
    pub eq40_error: Option<String>,
    /// Largest |R_full - R_eq40-corrected| (generated coefficients), cm.
    pub eq40_corrected_max_deviation_cm: Option<f64>,
    /// How the corrected eq. (40) run ended (null where it was not run).
    pub eq40_corrected_outcome: Option<Outcome>,
    /// The time it reached, s.
    pub eq40_corrected_t_end: Option<f64>,
    /// Why it failed, with outcome `error`.
    pub eq40_corrected_error: Option<String>,
    /// Accepted steps.
    pub steps: usize,
    /// Wall time of the full-model run, ms.
    pub wall_ms: f64,
}

/// Table 1, by name.
#[derive(Serialize, Debug, Clone, Copy)]
pub struct Table1 {
    /// Mass, g.
    pub m: f64,
    /// Gravity, cm/s².
    pub g: f64,
    /// Tip radius, cm.
    pub r1: f64,
    /// Tip centre to mass centre, cm.
    pub r2: f64,
    /// Transverse moment of inertia, g cm².
    pub i1: f64,
    /// Axial moment of inertia, g cm².
    pub i3: f64,
}

/// The powered model's constants, by name.
#[derive(Serialize, Debug, Clone, Copy)]
pub struct PoweredConstants {
    /// Torque in the band, dyne cm.
    pub torque: f64,
    /// Inner radius of the band, cm.
    pub r3: f64,
    /// Outer radius of the band, cm.
    pub r4: f64,
    /// Drag, 1/s.
    pub nu: f64,
}

/// One coefficient of eq. (40) that disagrees.
#[derive(Serialize, Debug, Clone)]
pub struct Eq40Pair {
    /// The row (equation).
    pub row: String,
    /// The column (variable).
    pub column: String,
}

pub struct RunData {
    /// What the run measured.
    pub summary: RunSummary,
    /// The full model's run, unless it failed.
    pub full: Option<Trajectory>,
    /// Eq. (40) as printed, on a 0.01 s grid.
    pub eq40: Option<Trajectory>,
    /// Eq. (40) with the generated coefficients, on a 0.01 s grid.
    pub eq40_corrected: Option<Trajectory>,
}

pub fn summarize(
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
        outcome: Outcome::Error,
        error: None,
        t_end: 0.0,
        fall_time: None,
        lost_contact_time: None,
        slip_events: 0,
        first_slip_time: None,
        band_entries: 0,
        r_min: None,
        r_max: None,
        max_tilt_deg: None,
        final_spin: None,
        peak_friction_ratio: None,
        peak_friction_ratio_t: None,
        paper_peak_friction_ratio: if powered {
            PAPER_PEAK
                .iter()
                .find(|(n, _)| *n == c.number)
                .map(|(_, v)| *v)
        } else {
            None
        },
        energy_drift: None,
        eq40_max_deviation_cm: None,
        eq40_outcome: None,
        eq40_t_end: None,
        eq40_error: None,
        eq40_corrected_max_deviation_cm: None,
        eq40_corrected_outcome: None,
        eq40_corrected_t_end: None,
        eq40_corrected_error: None,
        steps: 0,
        wall_ms,
    };
    let tr = match tr {
        Ok(t) => t,
        Err(e) => {
            s.outcome = Outcome::Error;
            s.error = Some(e.clone());
            return s;
        }
    };
    s.outcome = Outcome::of(tr);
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
            EventKind::BandExit | EventKind::SlideStart | EventKind::Stick => {}
        }
    }
    let finite = |v: f64| v.is_finite().then_some(v);
    let rs = tr.rows.iter().map(|r| radius(&r.x));
    s.r_min = finite(rs.clone().fold(f64::INFINITY, f64::min));
    s.r_max = finite(rs.fold(f64::NEG_INFINITY, f64::max));
    s.max_tilt_deg = finite(
        tr.rows
            .iter()
            .map(|r| tilt(&r.x))
            .fold(f64::NEG_INFINITY, f64::max)
            .to_degrees(),
    );
    s.final_spin = finite(tr.x_end[7]);
    let e0 = tr.rows.first().map_or(f64::NAN, |r| r.energy);
    s.energy_drift = if powered {
        None
    } else {
        finite(
            tr.rows
                .iter()
                .map(|r| ((r.energy - e0) / e0).abs())
                .fold(f64::NEG_INFINITY, f64::max),
        )
    };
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
    s.peak_friction_ratio = finite(best);
    s.peak_friction_ratio_t = finite(best_t);
    s
}

/// Largest distance between R of two grid runs over their common times.
pub fn max_deviation(a: &Trajectory, b: &Trajectory) -> f64 {
    a.rows
        .iter()
        .zip(&b.rows)
        .filter(|(p, q)| (p.t - q.t).abs() < 1e-9)
        .map(|(p, q)| (p.x[0] - q.x[0]).hypot(p.x[1] - q.x[1]))
        .fold(0.0, f64::max)
}

pub fn one_run(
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
    (summary.eq40_outcome, summary.eq40_t_end, summary.eq40_error) =
        match (&dev.printed, dev.printed_end) {
            (Ok(_), Some((o, t))) => (Some(o), Some(t), None),
            (Err(e), _) => (Some(Outcome::Error), None, Some(e.clone())),
            (Ok(_), None) => (None, None, None),
        };
    summary.eq40_corrected_max_deviation_cm = dev.corrected.as_ref().ok().map(|d| d.0);
    (
        summary.eq40_corrected_outcome,
        summary.eq40_corrected_t_end,
        summary.eq40_corrected_error,
    ) = match (&dev.corrected, dev.corrected_end) {
        (Ok(_), Some((o, t))) => (Some(o), Some(t), None),
        (Err(e), _) => (Some(Outcome::Error), None, Some(e.clone())),
        (Ok(_), None) => (None, None, None),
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
    /// How the printed run ended and the time it reached.
    pub printed_end: Option<(Outcome, f64)>,
    /// How the corrected run ended and the time it reached.
    pub corrected_end: Option<(Outcome, f64)>,
    /// The printed run.
    pub printed_run: Option<Trajectory>,
    /// The corrected run.
    pub corrected_run: Option<Trajectory>,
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
        let end = match e.end {
            End::Finished => "finished",
            End::Stopped(k) => k.name(),
        };
        Ok((max_deviation(f, e), format!("{end} at t = {:.3} s", e.t_end)))
    };
    let end = |r: &Result<Trajectory, kanegen_runtime::simulate::SimError>| {
        r.as_ref().ok().map(|t| (Outcome::of(t), t.t_end))
    };
    Deviation {
        printed: summary(&p),
        corrected: summary(&q),
        printed_end: end(&p),
        corrected_end: end(&q),
        printed_run: p.ok(),
        corrected_run: q.ok(),
    }
}
