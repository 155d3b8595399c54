//! Simulations of the top: the model (full generated equations or eq. 40),
//! the powered torque band, events, and the rows a user reads.
//!
//! The torque of the powered model, τ = T(r) − ν I₃ u₅ with T = T₀ inside the
//! band r₃ < r < r₄, is discontinuous at the band's edges, so the band edges
//! are terminal events of the integrator: each segment is integrated with the
//! band state fixed, stopped exactly at the crossing, and restarted on the
//! other side. The state changes only once r is [`BAND_HYSTERESIS_CM`] past
//! an edge (a segment inside the band ends where r falls to r₃ − δ or rises
//! to r₄ + δ; one outside ends at r₄ − δ or r₃ + δ), so a restart on the
//! edge never starts with an event value of the wrong sign, and a
//! trajectory that grazes the edge just after a crossing is still seen to
//! go back. Falling (the tilt acos(cos q₃ cos q₄) passing a limit) and loss
//! of contact (Fn < 0) end the run; slipping (Ff/Fn > μs) is reported and ends
//! the run only if asked.

use crate::contact::{ContactForce, contact_force};
use crate::driver::{
    DriveConfig, DriveEnd, DriveError, Emit, EventDef, Problem, Transition, drive,
};
use crate::eq40;
use crate::events::Direction;
use crate::models::{TopModel, TopParams, diagnose};
use crate::ode::{IntegrateError, Method, Output, Stats};

/// Which equations are integrated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModelKind {
    /// The full nonlinear generated equations.
    Full,
    /// The paper's eqs. (40)-(45) (and 48) exactly as printed.
    Eq40,
    /// Eq. (40)'s structure with the generated coefficients.
    Eq40Corrected,
}

impl ModelKind {
    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Full => "full",
            ModelKind::Eq40 => "eq40",
            ModelKind::Eq40Corrected => "eq40-corrected",
        }
    }

    /// Parses a command-line name.
    pub fn parse(s: &str) -> Option<ModelKind> {
        [ModelKind::Full, ModelKind::Eq40, ModelKind::Eq40Corrected]
            .into_iter()
            .find(|k| k.name() == s)
    }
}

/// The powered model's torque and drag, eqs. (48)-(49) in the full model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Powered {
    /// Torque constant T₀ inside the band, dyne cm (paper: about 85).
    pub torque: f64,
    /// Inner band radius r₃, cm (0.6).
    pub r3: f64,
    /// Outer band radius r₄, cm (2.5).
    pub r4: f64,
    /// Aerodynamic drag coefficient ν, 1/s (0.09).
    pub nu: f64,
}

impl Powered {
    /// The paper's values: 85 dyne cm, 0.6 cm, 2.5 cm, 0.09 1/s.
    pub fn paper() -> Powered {
        Powered {
            torque: 85.0,
            r3: 0.6,
            r4: 2.5,
            nu: 0.09,
        }
    }
}

/// Settings of a simulation.
#[derive(Clone, Debug, PartialEq)]
pub struct SimConfig {
    /// The equations.
    pub model: ModelKind,
    /// Physical parameters.
    pub params: TopParams,
    /// Torque band and drag; None: unpowered.
    pub powered: Option<Powered>,
    /// Integrator.
    pub method: Method,
    /// Relative tolerance (adaptive methods).
    pub rtol: f64,
    /// Absolute tolerance (adaptive methods).
    pub atol: f64,
    /// Output rows.
    pub output: Output,
    /// Fall limit on the tilt acos(cos q3 cos q4), degrees; infinite for
    /// none ([`NO_FALL_LIMIT`]: the tilt may reach 180°, the top upside
    /// down, as a tippe top does).
    pub fall_limit_deg: f64,
    /// Static friction coefficient for the slip check.
    pub mu_s: f64,
    /// End the run when the top would slip.
    pub slip_terminal: bool,
    /// Largest number of steps per segment.
    pub max_steps: usize,
    /// Compute the energy of each row (off saves time in sweeps).
    pub energy: bool,
}

impl SimConfig {
    /// The driver's settings of these (integrator, tolerances, step limit,
    /// output rows): one place for every run of the top.
    pub fn drive_config(&self) -> DriveConfig {
        DriveConfig {
            method: self.method,
            rtol: self.rtol,
            atol: self.atol,
            max_steps: self.max_steps,
            output: self.output.clone(),
        }
    }
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            model: ModelKind::Full,
            params: TopParams::paper(),
            powered: None,
            method: Method::Dop853,
            rtol: 1e-10,
            atol: 1e-10,
            output: Output::Steps,
            fall_limit_deg: 60.0,
            mu_s: 0.3,
            slip_terminal: false,
            max_steps: 2_000_000,
            energy: true,
        }
    }
}

/// What happened during a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EventKind {
    /// Entered the torque band.
    BandEnter,
    /// Left the torque band.
    BandExit,
    /// The tilt passed the fall limit (terminal).
    Fell,
    /// The normal force became negative (terminal).
    LostContact,
    /// Ff/Fn exceeded μs (terminal only if asked).
    Slip,
    /// With Coulomb friction: rolling needed more than μs Fn, the tip
    /// slides from here ([`crate::coulomb`]).
    SlideStart,
    /// With Coulomb friction: the slip speed reached zero.
    Stick,
}

impl EventKind {
    /// Short name, as in the CSV comments.
    pub fn name(self) -> &'static str {
        match self {
            EventKind::BandEnter => "band_enter",
            EventKind::BandExit => "band_exit",
            EventKind::Fell => "fell",
            EventKind::LostContact => "lost_contact",
            EventKind::Slip => "slip",
            EventKind::SlideStart => "slide",
            EventKind::Stick => "stick",
        }
    }
}

/// One located event.
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    /// Time, s.
    pub t: f64,
    /// Kind.
    pub kind: EventKind,
    /// Human-readable detail.
    pub detail: String,
}

/// One output row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row {
    /// Time, s.
    pub t: f64,
    /// State.
    pub x: [f64; 8],
    /// Normal force, dyne.
    pub fn_: f64,
    /// Friction force, dyne.
    pub ff: f64,
    /// Energy, erg.
    pub energy: f64,
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum End {
    /// Reached the final time.
    Finished,
    /// A terminal event.
    Stopped(EventKind),
}

/// The result of a run.
#[derive(Clone, Debug)]
pub struct Trajectory {
    /// Output rows.
    pub rows: Vec<Row>,
    /// Events in time order.
    pub events: Vec<Event>,
    /// How it ended.
    pub end: End,
    /// Final time reached.
    pub t_end: f64,
    /// Final state.
    pub x_end: [f64; 8],
    /// Work, summed over segments.
    pub stats: Stats,
    /// Number of integration segments (band restarts + 1).
    pub segments: usize,
}

/// A run that could not be completed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// Bad settings or initial state.
    #[error("invalid simulation input: {0}")]
    Invalid(String),
    /// The integrator failed (with time, state and cause).
    #[error("{0}")]
    Integrate(#[from] IntegrateError),
}

impl From<DriveError> for SimError {
    fn from(e: DriveError) -> SimError {
        match e {
            DriveError::Invalid(s) => SimError::Invalid(s),
            DriveError::Integrate(e) => SimError::Integrate(e),
        }
    }
}

/// How far past a torque-band edge r must get before the band state
/// changes, cm (δ above). Without it, a restart on the edge took the sign
/// of r − r₄ from rounding: where it came out on the wrong side and the
/// trajectory grazed back across the edge within the first step, the exit
/// went unseen and the torque stayed on outside the band (for 1.4 s in one
/// run of a 1,000-run sweep). 1e-9 cm is far below anything the band's
/// position means physically, and far above the rounding of a located
/// crossing (|Δr| about |ṙ| times the event time tolerance).
pub const BAND_HYSTERESIS_CM: f64 = 1e-9;

/// r = √(q1² + q2²).
pub fn radius(x: &[f64; 8]) -> f64 {
    x[0].hypot(x[1])
}

/// The tilt of the symmetry axis from the vertical, acos(cos q3 cos q4), rad.
pub fn tilt(x: &[f64; 8]) -> f64 {
    (x[2].cos() * x[3].cos()).clamp(-1.0, 1.0).acos()
}

/// dr/dt of r = √(q1² + q2²) in the model being run (eq. (40) as printed
/// has q̇1, q̇2 of its own); 0 where the model cannot be evaluated (the run
/// then stops at once with that error).
fn radial_rate<M: TopModel + ?Sized>(model: &M, cfg: &SimConfig, x: &[f64; 8]) -> f64 {
    TopProblem::new(model, cfg, 0.0)
        .eval(x)
        .map_or(0.0, |xd| x[0] * xd[0] + x[1] * xd[1])
}

/// The events of the top's runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum TopEvent {
    Fell,
    LostContact,
    Slip,
    BandR3,
    BandR4,
}

/// The top as a [`Problem`] of the driver: the mode is whether the top is
/// inside the torque band.
struct TopProblem<'a, M: TopModel + ?Sized> {
    model: &'a M,
    cfg: &'a SimConfig,
    /// cos of the fall limit: the fall event compares cos(tilt) = cos q3
    /// cos q4 with it (the same crossing as tilt = limit, without an acos
    /// per step).
    cos_fall: f64,
    /// Torque constant in force during this segment (0 outside the band).
    band_torque: std::cell::Cell<f64>,
    /// The last contact force computed (the contact and slip events ask for
    /// the same state one after the other).
    cache: std::cell::Cell<Option<([f64; 8], Option<ContactForce>)>>,
    /// The last full-model ẋ (the integrator's FSAL evaluation at a step end
    /// is where the events then ask for the contact force).
    last_xdot: std::cell::Cell<Option<([f64; 8], [f64; 8])>>,
    /// Why the contact force could not be computed, when it is the surface
    /// being out of range (reported instead of the NaN event value).
    fault: std::cell::Cell<Option<crate::models::EvalError>>,
}

impl<'a, M: TopModel + ?Sized> TopProblem<'a, M> {
    fn new(model: &'a M, cfg: &'a SimConfig, band_torque: f64) -> Self {
        TopProblem {
            model,
            cfg,
            cos_fall: cos_fall_limit(cfg.fall_limit_deg),
            band_torque: std::cell::Cell::new(band_torque),
            cache: std::cell::Cell::new(None),
            last_xdot: std::cell::Cell::new(None),
            fault: std::cell::Cell::new(None),
        }
    }

    #[inline]
    fn eval(&self, x: &[f64; 8]) -> Result<[f64; 8], String> {
        let p = &self.cfg.params;
        let nu = self.cfg.powered.map_or(0.0, |w| w.nu);
        let band_torque = self.band_torque.get();
        let xd = match self.cfg.model {
            ModelKind::Full => {
                let tau = band_torque - nu * p.i3 * x[7];
                let xd = self.model.xdot(x, p, tau);
                self.last_xdot.set(Some((*x, xd)));
                xd
            }
            ModelKind::Eq40 => {
                let u5dot = band_torque / p.i3 - nu * x[7];
                eq40::xdot_as_printed(self.model, x, p, u5dot)
            }
            ModelKind::Eq40Corrected => {
                let u5dot = band_torque / p.i3 - nu * x[7];
                eq40::Corrected::shared()?.xdot(self.model, x, p, u5dot)
            }
        };
        // no early exit: a few vector compares on the hot path
        if xd.iter().fold(true, |ok, v| ok & v.is_finite()) {
            Ok(xd)
        } else {
            Err(self.diagnosis(x))
        }
    }

    #[cold]
    #[inline(never)]
    fn diagnosis(&self, x: &[f64; 8]) -> String {
        diagnose(self.model, x, &self.cfg.params).to_string()
    }

    /// Contact force at `x` in the full model (for every model kind: the
    /// force the rolling constraint needs at that state).
    fn contact(&self, x: &[f64; 8]) -> Option<ContactForce> {
        if let Some((cx, c)) = self.cache.get()
            && cx == *x
        {
            return c;
        }
        let c = self.contact_uncached(x);
        self.cache.set(Some((*x, c)));
        c
    }

    fn contact_uncached(&self, x: &[f64; 8]) -> Option<ContactForce> {
        let p = &self.cfg.params;
        let nu = self.cfg.powered.map_or(0.0, |w| w.nu);
        let xd = match self.last_xdot.get() {
            Some((lx, xd)) if lx == *x => xd,
            _ => {
                let tau = self.band_torque.get() - nu * p.i3 * x[7];
                self.model.xdot(x, p, tau)
            }
        };
        if !xd.iter().all(|v| v.is_finite()) {
            return None;
        }
        // checked here, once a step (the contact event asks at every step
        // end and at the start), not in every right-hand side (+7% of the
        // instructions of Case 3)
        let s = self.model.surface(x[0], x[1]);
        if let Some(e) = crate::models::range_error(&s, x) {
            self.fault.set(Some(e));
            return None;
        }
        Some(contact_force(self.model, x, p, [xd[5], xd[6], xd[7]]))
    }

    fn band_edges(&self, inside: bool) -> (f64, Direction, f64, Direction) {
        band_edges(self.cfg.powered, inside)
    }
}

/// Band edges of a segment: (r3 edge, its direction, r4 edge, its
/// direction). A segment inside leaves through r3 - δ downwards or r4 + δ
/// upwards; one outside enters through r4 - δ downwards or r3 + δ upwards
/// (δ = [`BAND_HYSTERESIS_CM`]).
pub fn band_edges(powered: Option<Powered>, inside: bool) -> (f64, Direction, f64, Direction) {
    let (r3, r4) = powered.map_or((f64::NAN, f64::NAN), |pw| (pw.r3, pw.r4));
    let dl = BAND_HYSTERESIS_CM;
    if inside {
        (r3 - dl, Direction::Falling, r4 + dl, Direction::Rising)
    } else {
        (r3 + dl, Direction::Rising, r4 - dl, Direction::Falling)
    }
}

/// Inside the torque band at the start of a run, from r (on an edge, from
/// the direction r moves, `rate` = dr/dt up to a positive factor).
pub fn starts_inside(powered: Option<Powered>, r: f64, rate: f64) -> bool {
    powered.is_some_and(|pw| {
        (r > pw.r3 || (r == pw.r3 && rate > 0.0)) && (r < pw.r4 || (r == pw.r4 && rate < 0.0))
    })
}

/// The fall limit that is none: no fall event (`--fall-limit none`).
pub const NO_FALL_LIMIT: f64 = f64::INFINITY;

/// The cosine the fall event compares cos(tilt) with, for a fall limit in
/// degrees: below −1 (never reached) for [`NO_FALL_LIMIT`]. (A limit of
/// 180° still ends the run where the top is exactly upside down.)
pub fn cos_fall_limit(limit_deg: f64) -> f64 {
    if limit_deg == NO_FALL_LIMIT {
        -2.0
    } else {
        limit_deg.to_radians().cos()
    }
}

/// Checks the settings every top run shares: duration, fall limit, band.
pub fn check_run(x0: &[f64], duration: f64, cfg: &SimConfig) -> Result<(), SimError> {
    if !x0.iter().all(|v| v.is_finite()) {
        return Err(SimError::Invalid("the initial state is not finite".into()));
    }
    if !(duration.is_finite() && duration > 0.0) {
        return Err(SimError::Invalid(format!(
            "the duration must be positive, got {duration}"
        )));
    }
    if !(cfg.fall_limit_deg > 0.0 && cfg.fall_limit_deg <= 180.0
        || cfg.fall_limit_deg == NO_FALL_LIMIT)
    {
        return Err(SimError::Invalid(
            "the fall limit must be in (0, 180] degrees, or none".into(),
        ));
    }
    if let Some(pw) = cfg.powered
        && !(pw.r3 >= 0.0
            && pw.r4 - pw.r3 > 2.0 * BAND_HYSTERESIS_CM
            && pw.r4.is_finite()
            && pw.torque.is_finite()
            && pw.nu.is_finite()
            && pw.nu >= 0.0)
    {
        return Err(SimError::Invalid(
            "the torque band needs 0 <= r3 < r4 (wider than twice the 1e-9 cm edge hysteresis) and finite torque and nu >= 0".into(),
        ));
    }
    Ok(())
}

impl<M: TopModel + ?Sized> Problem<8> for TopProblem<'_, M> {
    type Mode = bool;
    type Event = TopEvent;

    /// Inside the torque band or not, from r at the start (on an edge, from
    /// the direction r moves); afterwards only the band events change it,
    /// each crossing to the other side of the current state.
    fn initial_mode(&self, _t: f64, x: &[f64; 8]) -> bool {
        self.cfg.powered.is_some()
            && starts_inside(
                self.cfg.powered,
                radius(x),
                radial_rate(self.model, self.cfg, x),
            )
    }

    fn begin_segment(&self, inside: bool) {
        self.band_torque.set(match self.cfg.powered {
            Some(pw) if inside => pw.torque,
            _ => 0.0,
        });
        self.cache.set(None);
        self.last_xdot.set(None);
    }

    #[inline]
    fn rhs(&self, _inside: bool, _t: f64, x: &[f64; 8]) -> Result<[f64; 8], String> {
        self.eval(x)
    }

    fn events(&self, inside: bool) -> Vec<EventDef<TopEvent>> {
        let ev = |id, direction, terminal| EventDef {
            id,
            direction,
            terminal,
        };
        let mut v = vec![
            ev(TopEvent::Fell, Direction::Rising, true),
            ev(TopEvent::LostContact, Direction::Falling, true),
            ev(TopEvent::Slip, Direction::Rising, self.cfg.slip_terminal),
        ];
        if self.cfg.powered.is_some() {
            let (_, d3, _, d4) = self.band_edges(inside);
            v.push(ev(TopEvent::BandR3, d3, true));
            v.push(ev(TopEvent::BandR4, d4, true));
        }
        v
    }

    #[inline]
    fn event_value(&self, inside: bool, id: TopEvent, _t: f64, x: &[f64; 8]) -> f64 {
        match id {
            TopEvent::Fell => self.cos_fall - crate::math::cos(x[2]) * crate::math::cos(x[3]),
            TopEvent::LostContact => self.contact(x).map_or(f64::NAN, |c| c.normal),
            TopEvent::Slip => self
                .contact(x)
                .map_or(f64::NAN, |c| c.friction - self.cfg.mu_s * c.normal),
            TopEvent::BandR3 => radius(x) - self.band_edges(inside).0,
            TopEvent::BandR4 => radius(x) - self.band_edges(inside).2,
        }
    }

    fn transition(&self, inside: bool, id: TopEvent, _t: f64, _x: &[f64; 8]) -> Transition<bool> {
        match id {
            TopEvent::Fell | TopEvent::LostContact | TopEvent::Slip => Transition::Stop,
            // a band event crosses to the other side of this segment's state
            TopEvent::BandR3 | TopEvent::BandR4 => Transition::Switch(!inside),
        }
    }
}

/// The event kind a report shows for a located top event in a segment
/// inside (or outside) the band.
fn event_kind(id: TopEvent, inside: bool) -> EventKind {
    match id {
        TopEvent::Fell => EventKind::Fell,
        TopEvent::LostContact => EventKind::LostContact,
        TopEvent::Slip => EventKind::Slip,
        TopEvent::BandR3 | TopEvent::BandR4 if inside => EventKind::BandExit,
        TopEvent::BandR3 | TopEvent::BandR4 => EventKind::BandEnter,
    }
}

/// Simulates from `x0` over `[0, duration]`, collecting the rows.
pub fn simulate<M: TopModel + ?Sized>(
    model: &M,
    x0: [f64; 8],
    duration: f64,
    cfg: &SimConfig,
) -> Result<Trajectory, SimError> {
    let mut rows = Vec::new();
    let mut tr = simulate_into(model, x0, duration, cfg, &mut |r| rows.push(r))?;
    tr.rows = rows;
    Ok(tr)
}

/// Simulates from `x0` over `[0, duration]`, handing each row to `sink` as
/// it is computed (nothing is stored: for sweeps). The returned trajectory
/// has no rows. The run is the generic driver ([`crate::driver::drive`])
/// with the top as its problem.
pub fn simulate_into<M: TopModel + ?Sized>(
    model: &M,
    x0: [f64; 8],
    duration: f64,
    cfg: &SimConfig,
    sink: &mut dyn FnMut(Row),
) -> Result<Trajectory, SimError> {
    check_run(&x0, duration, cfg)?;
    let p = cfg.params;
    let problem = TopProblem::new(model, cfg, 0.0);
    let dcfg = cfg.drive_config();
    let mut events: Vec<Event> = Vec::new();
    let res = drive(&problem, x0, duration, &dcfg, &mut |inside, e| match e {
        Emit::Row { t, x } => {
            // the contact force is cached: the contact and slip events at
            // this step end ask for the same state
            let c = problem.contact(x);
            sink(Row {
                t,
                x: *x,
                fn_: c.map_or(f64::NAN, |c| c.normal),
                ff: c.map_or(f64::NAN, |c| c.friction),
                energy: if cfg.energy {
                    model.energy(x, &p)
                } else {
                    f64::NAN
                },
            });
        }
        Emit::Event { id, t, x } => {
            let kind = event_kind(id, inside);
            let detail = match kind {
                EventKind::Fell => format!(
                    "tilt {:.2} deg > {:.2} deg",
                    tilt(x).to_degrees(),
                    cfg.fall_limit_deg
                ),
                EventKind::LostContact => "normal force fell below zero".to_string(),
                EventKind::Slip => {
                    let c = problem.contact(x);
                    format!(
                        "Ff/Fn = {:.4} > mu_s = {}",
                        c.map_or(f64::NAN, |c| c.ratio()),
                        cfg.mu_s
                    )
                }
                EventKind::BandEnter | EventKind::BandExit => format!("r = {:.6} cm", radius(x)),
                // rolling only: the top's events map to the kinds above
                EventKind::SlideStart | EventKind::Stick => String::new(),
            };
            events.push(Event { t, kind, detail });
        }
    });
    let out = match (res, problem.fault.take()) {
        (Ok(out), _) => out,
        // the contact event's value was NaN because the surface is out of
        // range there: say so
        (Err(DriveError::Integrate(IntegrateError::NonFinite { t, x, .. })), Some(fault)) => {
            return Err(SimError::Integrate(IntegrateError::Model {
                t,
                x,
                cause: fault.to_string(),
            }));
        }
        (Err(e), _) => return Err(e.into()),
    };
    let end = match out.end {
        DriveEnd::Finished => End::Finished,
        DriveEnd::Stopped(id) => End::Stopped(event_kind(id, out.mode)),
    };
    Ok(Trajectory {
        rows: Vec::new(),
        events,
        end,
        t_end: out.t,
        x_end: out.x,
        stats: out.stats,
        segments: out.segments,
    })
}
