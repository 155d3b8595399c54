//! Sweeps of the top: many runs over a grid or a seeded random sample of
//! initial conditions, torque band, friction and parameters
//! ([`Plan`], [`Axis`]), one result per run ([`run_one`], [`RunResult`])
//! and its CSV row ([`row`]).
//!
//! Runs are numbered in a fixed order (grid: the last axis varies
//! fastest; random: sample k's values depend only on (seed, k,
//! parameter)), so a sweep's rows are the same whatever the thread count.
//! `kanegen sweep` streams them to a file and Python's `kanegen.sweep`
//! collects them.

use kanegen_runtime::TopModel;
use kanegen_runtime::simulate::{End, EventKind, SimConfig, radius, simulate_into, tilt};
use kanegen_systems::csv::{csv_record, fmt_f64};

use crate::Error;

/// What a sweep of the top can vary: initial state, torque band, friction,
/// and the physical parameters (appended last, so the random streams of
/// the others keep their indices).
pub const NAMES: [&str; 17] = [
    "q1", "q2", "q3", "q4", "u3", "u4", "u5", "torque", "nu", "mu_s", "m", "g", "r1", "r2", "I1",
    "I3", "mu_k",
];

/// Most runs one process computes (after `--shard`): rows are streamed, but
/// a count this large is more often a typo than a plan, and a larger sweep
/// is better split with `--shard` (several processes or machines).
pub const MAX_RUNS: usize = 1_000_000;

/// One swept parameter.
#[derive(Clone, Debug, PartialEq)]
pub enum Axis {
    /// `count` values from `start` to `stop` inclusive.
    Grid {
        /// Index into [`NAMES`].
        which: usize,
        /// First value.
        start: f64,
        /// Last value.
        stop: f64,
        /// Number of values.
        count: usize,
    },
    /// Uniform in `[lo, hi)`.
    Random {
        /// Index into [`NAMES`].
        which: usize,
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
}

impl Axis {
    /// The swept parameter, an index into [`NAMES`].
    pub fn which(&self) -> usize {
        match self {
            Axis::Grid { which, .. } | Axis::Random { which, .. } => *which,
        }
    }
}

fn num(s: &str, spec: &str) -> Result<f64, Error> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(Error::arg(
            "--param",
            format!("`{s}` in `{spec}` is not a finite number"),
        )),
    }
}

/// Parses `name=start:stop:count`, `name=lo..hi` or `name=value` for the top.
pub fn parse_axis(spec: &str) -> Result<Axis, Error> {
    parse_axis_in(spec, &NAMES)
}

/// Parses an axis whose name is one of `names` (its index is the axis's
/// `which`).
pub fn parse_axis_in<S: AsRef<str>>(spec: &str, names: &[S]) -> Result<Axis, Error> {
    let (name, range) = spec.split_once('=').ok_or_else(|| {
        Error::arg(
            "--param",
            format!("`{spec}`: expected name=start:stop:count, name=lo..hi or name=value"),
        )
    })?;
    let which = kanegen_runtime::system::find_name(names.iter().map(|n| n.as_ref()), name.trim())
        .ok_or_else(|| {
        let all: Vec<&str> = names.iter().map(|n| n.as_ref()).collect();
        Error::arg(
            "--param",
            format!(
                "unknown parameter `{}` (one of: {})",
                name.trim(),
                all.join(" ")
            ),
        )
    })?;
    if !range.contains(':') && !range.contains("..") {
        let v = num(range, spec)?;
        return Ok(Axis::Grid {
            which,
            start: v,
            stop: v,
            count: 1,
        });
    }
    if let Some((lo, hi)) = range.split_once("..") {
        let (lo, hi) = (num(lo, spec)?, num(hi, spec)?);
        if hi <= lo {
            return Err(Error::arg("--param", format!("`{spec}`: needs lo < hi")));
        }
        return Ok(Axis::Random { which, lo, hi });
    }
    let parts: Vec<&str> = range.split(':').collect();
    if parts.len() != 3 {
        return Err(Error::arg(
            "--param",
            format!("`{spec}`: expected name=start:stop:count, name=lo..hi or name=value"),
        ));
    }
    let (start, stop) = (num(parts[0], spec)?, num(parts[1], spec)?);
    let count: usize = parts[2]
        .trim()
        .parse()
        .ok()
        .filter(|c| *c >= 1)
        .ok_or_else(|| {
            Error::arg(
                "--param",
                format!("`{spec}`: the count must be a whole number >= 1"),
            )
        })?;
    if count == 1 && start != stop {
        return Err(Error::arg(
            "--param",
            format!("`{spec}`: one value needs start = stop"),
        ));
    }
    Ok(Axis::Grid {
        which,
        start,
        stop,
        count,
    })
}

/// A deterministic uniform number in [0, 1) for (seed, run, parameter):
/// splitmix64 of the combined key, so a run's values do not depend on which
/// thread computes it or in what order.
fn unit(seed: u64, run: u64, which: u64) -> f64 {
    let mut z = seed
        .wrapping_mul(0x9e37_79b9_7f4a_7c15)
        .wrapping_add(run.wrapping_mul(0xbf58_476d_1ce4_e5b9))
        .wrapping_add(which.wrapping_mul(0x94d0_49bb_1331_11eb))
        .wrapping_add(0x632b_e59b_d9b4_e5d1);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}

/// The plan of a sweep: the axes and the number of runs.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The axes, in the order given.
    pub axes: Vec<Axis>,
    /// Random samples per grid point (1 without random axes).
    pub samples: usize,
    /// The seed.
    pub seed: u64,
}

impl Plan {
    /// Number of runs (saturating: see [`Plan::checked_len`]).
    pub fn len(&self) -> usize {
        self.checked_len().unwrap_or(usize::MAX)
    }
    /// Number of runs, None if it overflows.
    pub fn checked_len(&self) -> Option<usize> {
        self.axes
            .iter()
            .map(|a| match a {
                Axis::Grid { count, .. } => *count,
                Axis::Random { .. } => 1,
            })
            .try_fold(self.samples, usize::checked_mul)
    }
    /// True when there is nothing to run.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The values of run `k`, one per axis.
    pub fn values(&self, k: usize) -> Vec<f64> {
        let mut g = k / self.samples;
        let mut out = vec![0.0; self.axes.len()];
        for (i, a) in self.axes.iter().enumerate().rev() {
            out[i] = match a {
                Axis::Grid {
                    start, stop, count, ..
                } => {
                    let j = g % count;
                    g /= count;
                    if *count == 1 {
                        *start
                    } else {
                        start + (stop - start) * j as f64 / (*count - 1) as f64
                    }
                }
                Axis::Random { which, lo, hi } => {
                    lo + (hi - lo) * unit(self.seed, k as u64, *which as u64)
                }
            };
        }
        out
    }
}

/// The outcome of one run, one CSV row.
#[derive(Clone, Debug, PartialEq)]
pub struct RunResult {
    /// The swept values.
    pub values: Vec<f64>,
    /// ran, fell, lost_contact or error.
    pub outcome: &'static str,
    /// Time of the first terminal event, s.
    pub t_event: Option<f64>,
    /// Accepted steps.
    pub steps: usize,
    /// Evaluations of the equations of motion (the integrator's right-hand
    /// side calls; not a column of the row: for the sweep's cost floor,
    /// `docs/sweep-profile.md`).
    pub evaluations: usize,
    /// Peak Ff/Fn.
    pub peak_ratio: f64,
    /// Smallest r, cm.
    pub r_min: f64,
    /// Largest r, cm.
    pub r_max: f64,
    /// Largest tilt, degrees.
    pub max_tilt_deg: f64,
    /// Final spin, rad/s.
    pub final_spin: f64,
    /// Why a run failed (empty otherwise).
    pub detail: String,
    /// Slip events (Ff/Fn rising above mu_s).
    pub slip_events: usize,
    /// Time of the first slip, s.
    pub first_slip_t: Option<f64>,
    /// With Coulomb friction: the time spent sliding, s, and the work
    /// sliding friction dissipated, erg (None for a rolling sweep).
    pub sliding: Option<(f64, f64)>,
}

/// The sliding top and the friction of a `--contact coulomb` sweep.
#[derive(Clone, Copy)]
pub struct CoulombSweep<'a> {
    /// The sliding top on the sweep's surface.
    pub sliding: &'a (dyn kanegen_runtime::System<10> + Sync),
    /// μs, μk (either may be swept).
    pub friction: kanegen_runtime::coulomb::Friction,
}

/// Runs one point of the sweep.
pub fn run_one(
    model: &dyn TopModel,
    plan: &Plan,
    k: usize,
    x_base: [f64; 8],
    duration: f64,
    base: &SimConfig,
) -> RunResult {
    run_one_with(model, None, plan, k, x_base, duration, base)
}

/// Runs one point of the sweep, rolling or (with `coulomb`) with Coulomb
/// friction.
pub fn run_one_with(
    model: &dyn TopModel,
    coulomb: Option<CoulombSweep<'_>>,
    plan: &Plan,
    k: usize,
    x_base: [f64; 8],
    duration: f64,
    base: &SimConfig,
) -> RunResult {
    let values = plan.values(k);
    let mut x0 = x_base;
    let mut cfg = base.clone();
    let mut friction = coulomb.map(|c| c.friction);
    for (a, v) in plan.axes.iter().zip(&values) {
        match NAMES[a.which()] {
            "q1" => x0[0] = *v,
            "q2" => x0[1] = *v,
            "q3" => x0[2] = *v,
            "q4" => x0[3] = *v,
            "u3" => x0[5] = *v,
            "u4" => x0[6] = *v,
            "u5" => x0[7] = *v,
            "torque" => cfg.powered.iter_mut().for_each(|p| p.torque = *v),
            "nu" => cfg.powered.iter_mut().for_each(|p| p.nu = *v),
            "mu_s" => {
                cfg.mu_s = *v;
                friction.iter_mut().for_each(|f| f.mu_s = *v);
            }
            "mu_k" => friction.iter_mut().for_each(|f| f.mu_k = *v),
            "m" => cfg.params.m = *v,
            "g" => cfg.params.g = *v,
            "r1" => cfg.params.r1 = *v,
            "r2" => cfg.params.r2 = *v,
            "I1" => cfg.params.i1 = *v,
            _ => cfg.params.i3 = *v,
        }
    }
    if let (Some(c), Some(friction)) = (coulomb, friction) {
        return run_coulomb(model, c.sliding, friction, values, x0, duration, &cfg);
    }
    let mut ext = Extent::new();
    let res = simulate_into(model, x0, duration, &cfg, &mut |r| {
        ext.add(r.fn_, r.ff, &r.x)
    });
    let mut out = ext.result(values, None);
    match res {
        Ok(tr) => {
            out.steps = tr.stats.accepted;
            out.evaluations = tr.stats.evaluations;
            out.final_spin = tr.x_end[7];
            for e in tr.events.iter().filter(|e| e.kind == EventKind::Slip) {
                out.slip_events += 1;
                out.first_slip_t = out.first_slip_t.or(Some(e.t));
            }
            if let End::Stopped(kind) = tr.end {
                out.outcome = match kind {
                    EventKind::Fell => "fell",
                    EventKind::LostContact => "lost_contact",
                    _ => "slipped",
                };
                out.t_event = Some(tr.t_end);
            }
        }
        Err(e) => {
            out.outcome = "error";
            out.detail = e.to_string();
        }
    }
    out
}

/// What a sweep row reports of a run's rows: peak Ff/Fn, the range of r,
/// the largest tilt. NaN until a row is seen (f64::max and min ignore
/// NaN): a run that fails before its first row leaves these fields empty.
struct Extent {
    peak: f64,
    rmin: f64,
    rmax: f64,
    tmax: f64,
}

impl Extent {
    fn new() -> Extent {
        Extent {
            peak: f64::NAN,
            rmin: f64::NAN,
            rmax: f64::NAN,
            tmax: f64::NAN,
        }
    }

    fn add(&mut self, fnorm: f64, ff: f64, x8: &[f64; 8]) {
        if fnorm > 0.0 {
            self.peak = self.peak.max(ff / fnorm);
        }
        let rr = radius(x8);
        self.rmin = self.rmin.min(rr);
        self.rmax = self.rmax.max(rr);
        self.tmax = self.tmax.max(tilt(x8));
    }

    /// A row for `values` that ran (the outcome and counts to be filled).
    fn result(&self, values: Vec<f64>, sliding: Option<(f64, f64)>) -> RunResult {
        RunResult {
            values,
            outcome: "ran",
            t_event: None,
            steps: 0,
            evaluations: 0,
            peak_ratio: self.peak,
            r_min: self.rmin,
            r_max: self.rmax,
            max_tilt_deg: self.tmax.to_degrees(),
            final_spin: f64::NAN,
            detail: String::new(),
            slip_events: 0,
            first_slip_t: None,
            sliding,
        }
    }
}

/// One run with Coulomb friction: as [`run_one_with`]'s rolling run, with
/// `slip_events` and `first_slip_t` counting the slides.
fn run_coulomb(
    model: &dyn TopModel,
    sliding: &(dyn kanegen_runtime::System<10> + Sync),
    friction: kanegen_runtime::coulomb::Friction,
    values: Vec<f64>,
    x0: [f64; 8],
    duration: f64,
    cfg: &SimConfig,
) -> RunResult {
    use kanegen_runtime::coulomb;
    let mut ext = Extent::new();
    let mut sink = |r: coulomb::CoulombRow| {
        let x8 = [
            r.x[0], r.x[1], r.x[2], r.x[3], r.x[4], r.x[7], r.x[8], r.x[9],
        ];
        ext.add(r.fn_, r.ff, &x8);
    };
    let x10 = coulomb::rolling_to_sliding_state(model, &x0, &cfg.params);
    let res = coulomb::simulate_coulomb(model, sliding, x10, duration, cfg, friction, &mut sink);
    let mut out = ext.result(values, Some((f64::NAN, f64::NAN)));
    match res {
        Ok(tr) => {
            out.steps = tr.stats.accepted;
            out.evaluations = tr.stats.evaluations;
            out.final_spin = tr.x_end[9];
            for e in tr.events.iter().filter(|e| e.kind == EventKind::SlideStart) {
                out.slip_events += 1;
                out.first_slip_t = out.first_slip_t.or(Some(e.t));
            }
            out.sliding = Some((tr.time_sliding, tr.x_end[11]));
            if let End::Stopped(kind) = tr.end {
                out.outcome = match kind {
                    EventKind::Fell => "fell",
                    _ => "lost_contact",
                };
                out.t_event = Some(tr.t_end);
            }
        }
        Err(e) => {
            out.outcome = "error";
            out.detail = e.to_string();
        }
    }
    out
}

/// A number as a CSV field (shortest round-trip; empty when not finite).
pub fn csv_field(v: f64) -> String {
    fmt_f64(v)
}

/// How run k's row begins: its swept values.
pub fn prefix(plan: &Plan, k: usize) -> String {
    let mut s = String::new();
    for v in plan.values(k) {
        s.push_str(&fmt_f64(v));
        s.push(',');
    }
    s
}

/// The CSV header for these axes.
pub fn header(plan: &Plan) -> String {
    header_for(plan, false)
}

/// The CSV header for these axes, with the sliding columns of a
/// `--contact coulomb` sweep (`time_sliding`, `work_friction`, before
/// `detail`) when `coulomb`.
pub fn header_for(plan: &Plan, coulomb: bool) -> String {
    let mut h: Vec<&str> = plan.axes.iter().map(|a| NAMES[a.which()]).collect();
    h.extend([
        "outcome",
        "t_event",
        "steps",
        "peak_ff_fn",
        "r_min",
        "r_max",
        "max_tilt_deg",
        "final_spin",
        "slip_events",
        "first_slip_t",
    ]);
    if coulomb {
        h.extend(["time_sliding", "work_friction"]);
    }
    h.push("detail");
    csv_record(h)
}

/// One CSV row.
pub fn row(r: &RunResult) -> String {
    let mut f: Vec<String> = r.values.iter().map(|v| fmt_f64(*v)).collect();
    f.push(r.outcome.to_string());
    f.push(r.t_event.map_or(String::new(), fmt_f64));
    f.push(r.steps.to_string());
    for v in [r.peak_ratio, r.r_min, r.r_max, r.max_tilt_deg, r.final_spin] {
        f.push(csv_field(v));
    }
    f.push(r.slip_events.to_string());
    f.push(r.first_slip_t.map_or(String::new(), fmt_f64));
    if let Some((t, w)) = r.sliding {
        f.push(csv_field(t));
        f.push(csv_field(w));
    }
    // one row, one line (a multi-line message would break --resume's reading)
    f.push(r.detail.replace(['\n', '\r'], " "));
    csv_record(f)
}

/// The runs `[lo, hi)` of shard `i` of `n` over `len` runs, without
/// overflow (the products are taken in 128 bits).
pub fn shard_range(i: usize, n: usize, len: usize) -> (usize, usize) {
    let at = |k: usize| ((k as u128 * len as u128) / n as u128) as usize;
    (at(i), at(i + 1))
}

/// The smallest and largest value of an axis.
fn span(a: &Axis) -> (f64, f64) {
    match *a {
        Axis::Grid { start, stop, .. } => (start.min(stop), start.max(stop)),
        Axis::Random { lo, hi, .. } => (lo, hi),
    }
}

/// Checks the values of `a`, named `name`, against `domain`: a grid's two
/// ends, a random range's `[lo, hi)` ([`kanegen_runtime::system::check_range`]).
pub fn check_axis_domain(
    a: &Axis,
    name: &str,
    domain: kanegen_runtime::Domain,
) -> Result<(), kanegen_runtime::ParamError> {
    match *a {
        Axis::Grid { start, stop, .. } => {
            kanegen_runtime::system::check_range(name, domain, start, stop, false)
        }
        Axis::Random { lo, hi, .. } => {
            kanegen_runtime::system::check_range(name, domain, lo, hi, true)
        }
    }
}

/// The largest static friction coefficient of a sweep: the swept
/// `mu_s`'s highest value, or the fixed `mu_s`. `mu_k` may not exceed it;
/// when both are swept, a pair with `mu_k` above its run's `mu_s` is that
/// run's error (`Friction::check`), the other runs go on.
pub fn mu_s_max(axes: &[Axis], mu_s: f64) -> f64 {
    axes.iter()
        .find(|a| NAMES[a.which()] == "mu_s")
        .map_or(mu_s, |a| span(a).1)
}

/// Checks the top's swept values before the first run, each against what
/// the model declares: finite spans, `nu` >= 0, the top's parameters in
/// their domains (the rolling top's, and with `sliding` the sliding top's
/// too), `mu_s` positive and `mu_k` from 0 to the fixed `mu_s` (to the
/// largest swept `mu_s` when both are swept: see [`mu_s_max`]). The first
/// bad value is reported.
pub fn check_axes(axes: &[Axis], mu_s: f64, sliding: bool) -> Result<(), Error> {
    for a in axes {
        let name = NAMES[a.which()];
        let (lo, hi) = span(a);
        if !(hi - lo).is_finite() {
            return Err(Error::arg(
                "--param",
                format!("`{name}`: the range {lo:?} to {hi:?} is too wide to step through"),
            ));
        }
    }
    axes_in_domains(axes, mu_s, sliding).map_err(kanegen_systems::values::param_error)
}

/// The domain part of [`check_axes`] (for callers that name the argument
/// themselves, as the Python binding does).
pub fn axes_in_domains(
    axes: &[Axis],
    mu_s: f64,
    sliding: bool,
) -> Result<(), kanegen_runtime::ParamError> {
    use kanegen_codegen::top::{PARAM_DOMAINS, PARAM_NAMES};
    for a in axes {
        let name = NAMES[a.which()];
        if let Some(k) = PARAM_NAMES.iter().position(|n| *n == name) {
            check_axis_domain(a, name, PARAM_DOMAINS[k])?;
            if sliding {
                check_axis_domain(a, name, kanegen_codegen::sliding::PARAM_DOMAINS[k])?;
            }
        }
        match name {
            "mu_s" => check_axis_domain(a, name, kanegen_runtime::coulomb::MU_S_DOMAIN)?,
            "mu_k" => {
                let top = mu_s_max(axes, mu_s);
                check_axis_domain(a, name, kanegen_runtime::coulomb::mu_k_domain(top))?
            }
            "nu" => check_axis_domain(a, name, kanegen_runtime::Domain::NonNegative)?,
            _ => {}
        }
    }
    Ok(())
}
