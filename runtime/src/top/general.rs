//! The top as an ordinary [`System`] on the generic driver, in either
//! orientation: the rolling top in quaternion coordinates
//! (`kanegen_codegen::top::model_on_with(.., Orientation::Quaternion)`, 9
//! states) and the sliding top under the smooth friction law
//! ([`crate::friction::SmoothSliding`], 10 states in the paper's angles or
//! 11 in quaternion coordinates), with the top's own events: falling (the
//! tilt past the fall limit), loss of contact (Fn < 0) and, rolling, the
//! slip check (Ff > μs Fn). What `kanegen simulate --orientation
//! quaternion` and `--friction smooth` run; the paper's runs (in its
//! angles: the torque band, eq. (40), the exact stick-slip law) stay in
//! [`crate::simulate`] and [`crate::coulomb`]. The rolling top takes the
//! paper's torque band here too (`cfg.powered`: the band's modes around
//! the run, the drag on the last speed, w3 = ω·d3 in quaternion
//! coordinates), so that `kanegen simulate --powered --orientation
//! quaternion` runs. The exact stick-slip law in quaternion
//! coordinates ([`crate::coulomb::simulate_coulomb_quaternion`]) writes
//! the same rows through [`simulate_general_exact`], so that every run in
//! quaternion coordinates has one set of columns.
//!
//! Each row is the state followed by [`extra_columns`]: in quaternion
//! coordinates the paper's angles q3, q4, q5 recovered from the body axes
//! ([`crate::orientation::angles_from_axes`]; NaN within 1e-9 of q4 =
//! ±90°, where they are not defined apart; q3 and q5 in (−π, π]), then the
//! tilt (degrees: the angle between the symmetry axis e3 = d3 and the
//! upward vertical c3, `acos(e3·c3)`, 0 upright, 180 upside down, the same
//! angle as the paper's `acos(cos q3 cos q4)`), the symmetry axis d3 on
//! C's basis (`axis_x, axis_y, axis_z`: c1, c2, c3, c3 up), with the exact
//! law `sliding` (1 sliding, 0 rolling), the slip speed |v_P| (sliding
//! contacts), the normal and friction forces, the energy, Jellett's
//! quantity, in quaternion coordinates the unit norm's residual `e·e − 1`
//! and, with the exact law, the work of the drive and of friction (as the
//! paper's Coulomb CSV has them).

use nalgebra::Vector3;

use crate::coulomb::{CoulombRow, Friction};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::driver::Inputs;
use crate::driver::{
    DriveEnd, Emit, EventDef, Problem, SystemRun, Transition, UserEvent, drive, simulate_system,
};
use crate::events::Direction;
use crate::friction::SmoothFriction;
use crate::ode::Stats;
use crate::orientation::{angles_from_axes, tilt_deg};
use crate::simulate::{
    End, Event, EventKind, SimConfig, SimError, band_edges, check_run, cos_fall_limit,
    starts_inside,
};
use crate::system::System;
use crate::top::model::TopParams;

/// The contact of a general run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GeneralContact {
    /// Rolling without slip (the system is the rolling top).
    Rolling,
    /// Sliding under the smooth law (the system is a
    /// [`crate::friction::SmoothSliding`]).
    Smooth(SmoothFriction),
    /// The exact stick-slip law ([`simulate_general_exact`], in quaternion
    /// coordinates).
    Exact(Friction),
}

/// The columns each row has after the state.
pub fn extra_columns(quaternion: bool, contact: GeneralContact) -> Vec<&'static str> {
    let mut v = Vec::new();
    if quaternion {
        v.extend(["q3", "q4", "q5"]);
    }
    v.extend(["tilt", "axis_x", "axis_y", "axis_z"]);
    if matches!(contact, GeneralContact::Exact(_)) {
        v.push("sliding");
    }
    if contact != GeneralContact::Rolling {
        v.push("slip_speed");
    }
    v.extend(["fn", "ff", "energy", "jellett"]);
    if quaternion {
        v.push("norm_residual");
    }
    if matches!(contact, GeneralContact::Exact(_)) {
        v.extend(["work_drive", "work_friction"]);
    }
    v
}

/// What a run with the exact law adds to [`GeneralTrajectory`] (the
/// paper's Coulomb run's summary).
#[derive(Clone, Debug, PartialEq)]
pub struct ExactSummary {
    /// Total time spent sliding, s.
    pub time_sliding: f64,
    /// The (start, end) of each sliding interval.
    pub sliding_intervals: Vec<(f64, f64)>,
    /// The work of the motor torque and its drag, erg.
    pub work_drive: f64,
    /// The work sliding friction dissipated, erg.
    pub work_friction: f64,
    /// Segments of the driver.
    pub segments: usize,
}

/// The result of [`simulate_general`].
#[derive(Clone, Debug)]
pub struct GeneralTrajectory {
    /// Events in time order.
    pub events: Vec<Event>,
    /// How it ended.
    pub end: End,
    /// Final time.
    pub t_end: f64,
    /// Work.
    pub stats: Stats,
    /// With the exact law: its summary.
    pub exact: Option<ExactSummary>,
}

/// What the top's events and columns read at a state.
#[derive(Clone, Copy, Debug)]
struct Probe {
    axes: [f64; 9],
    energy: f64,
    jellett: f64,
    fn_: f64,
    ff: f64,
    slip_speed: f64,
}

/// Which outputs the probe reads (their indices in the system's outputs).
struct Layout {
    axes: usize,
    energy: usize,
    jellett: usize,
    /// Rolling: the `contact` output (15 values).
    contact: Option<usize>,
    /// Sliding: `slip_velocity` (3) and `normal_force` (1).
    slip: Option<(usize, usize)>,
    /// The number of inputs (all zero: no applied torque).
    inputs: usize,
}

impl Layout {
    fn of(info: &crate::system::SystemInfo, contact: GeneralContact) -> Result<Layout, SimError> {
        let at = |name: &str, len: usize| {
            info.output_index(name)
                .filter(|&k| info.outputs[k].len == len)
                .ok_or_else(|| {
                    SimError::Invalid(format!(
                        "`{}` is not the top's model: it has no output `{name}` of {len} values",
                        info.name
                    ))
                })
        };
        Ok(Layout {
            axes: at("axes", 9)?,
            energy: at("energy", 1)?,
            jellett: at("jellett", 1)?,
            contact: match contact {
                GeneralContact::Rolling => Some(at("contact", 15)?),
                GeneralContact::Smooth(_) | GeneralContact::Exact(_) => None,
            },
            slip: match contact {
                GeneralContact::Rolling | GeneralContact::Exact(_) => None,
                GeneralContact::Smooth(_) => {
                    Some((at("slip_velocity", 3)?, at("normal_force", 1)?))
                }
            },
            inputs: info.inputs.len(),
        })
    }
}

/// The probe at `x`, and for the rolling top the contact force from ẋ (the
/// last three states are the independent speeds): `Z = m (a₀ + Σ v_r u̇_r +
/// g c₃)`, `Fn = Z·n`, `Ff = |Z − Fn n|`, as
/// [`crate::contact::contact_force`] forms it in the paper's angles.
fn probe<const N: usize, S: System<N> + ?Sized>(
    system: &S,
    lay: &Layout,
    contact: GeneralContact,
    p: &TopParams,
    x: &[f64; N],
    tau: f64,
) -> Probe {
    let pa = p.as_array();
    let inp = [0.0; 4];
    let inp = &inp[..lay.inputs.min(4)];
    let one = |k: usize| {
        let mut o = [f64::NAN];
        system.output(k, x, &pa, inp, &mut o);
        o[0]
    };
    let axes = axes_at(system, lay, p, x);
    let (fn_, ff, slip_speed) = forces_at(system, lay, contact, p, x, tau);
    Probe {
        axes,
        energy: one(lay.energy),
        jellett: one(lay.jellett),
        fn_,
        ff,
        slip_speed,
    }
}

/// The `axes` output at `x`.
fn axes_at<const N: usize, S: System<N> + ?Sized>(
    system: &S,
    lay: &Layout,
    p: &TopParams,
    x: &[f64; N],
) -> [f64; 9] {
    let inp = [0.0; 4];
    let mut axes = [f64::NAN; 9];
    system.output(
        lay.axes,
        x,
        &p.as_array(),
        &inp[..lay.inputs.min(4)],
        &mut axes,
    );
    axes
}

/// (Fn, Ff, |v_P|) at `x` with the torque `tau` about the symmetry axis
/// (the first input; 0 unpowered; see [`probe`]).
fn forces_at<const N: usize, S: System<N> + ?Sized>(
    system: &S,
    lay: &Layout,
    contact: GeneralContact,
    p: &TopParams,
    x: &[f64; N],
    tau: f64,
) -> (f64, f64, f64) {
    let pa = p.as_array();
    let inp = [tau, 0.0, 0.0, 0.0];
    let inp = &inp[..lay.inputs.min(4)];
    match (contact, lay.contact, lay.slip) {
        (GeneralContact::Rolling, Some(c), _) => {
            let mut o = [f64::NAN; 15];
            system.output(c, x, &pa, inp, &mut o);
            let xd = system.xdot(x, &pa, inp);
            let ud = [xd[N - 3], xd[N - 2], xd[N - 1]];
            let a = |i: usize| o[i] + o[3 + i] * ud[0] + o[6 + i] * ud[1] + o[9 + i] * ud[2];
            let z = Vector3::new(p.m * a(0), p.m * a(1), p.m * a(2) + p.m * p.g);
            let n = Vector3::new(o[12], o[13], o[14]);
            let fnorm = z.dot(&n);
            (fnorm, (z - n * fnorm).norm(), 0.0)
        }
        (GeneralContact::Smooth(law), _, Some((v, f))) => {
            let mut vp = [f64::NAN; 3];
            system.output(v, x, &pa, inp, &mut vp);
            let speed = Vector3::from(vp).norm();
            let mut o = [f64::NAN];
            system.output(f, x, &pa, inp, &mut o);
            let fnorm = o[0];
            let ff = law.mu * fnorm.abs() * speed / (speed * speed + law.v_eps * law.v_eps).sqrt();
            (fnorm, ff, speed)
        }
        _ => (f64::NAN, f64::NAN, f64::NAN),
    }
}

/// Runs `system` (the rolling top, or a sliding top under the smooth law,
/// as `contact` says; in quaternion coordinates if `quaternion`, with
/// e0..e3 the states 2..6) from `x0` over `[0, duration]` with `cfg`'s
/// parameters, integrator, fall limit, μs and slip setting (`cfg.model`
/// the full one: eq. (40) runs in [`crate::simulate`]), and with
/// `cfg.powered` the torque band (rolling only: the system's first input
/// is the torque about the symmetry axis, τ = T − ν I3 x_last inside the
/// band, −ν I3 x_last outside, the band's edges as in the paper's run,
/// events `band_enter`/`band_exit`). Each row goes to `sink` as (t, the
/// state followed by [`extra_columns`]; Fn and Ff with τ in force).
#[allow(clippy::too_many_arguments)]
pub fn simulate_general<const N: usize, S: System<N> + Sync + ?Sized>(
    system: &S,
    contact: GeneralContact,
    quaternion: bool,
    x0: [f64; N],
    duration: f64,
    cfg: &SimConfig,
    sink: &mut dyn FnMut(f64, &[f64]),
) -> Result<GeneralTrajectory, SimError> {
    check_run(&x0, duration, cfg)?;
    if matches!(contact, GeneralContact::Exact(_)) {
        return Err(SimError::Invalid(
            "the exact stick-slip law runs in simulate_general_exact".into(),
        ));
    }
    if cfg.model != crate::simulate::ModelKind::Full {
        return Err(SimError::Invalid(
            "the general top runs the full model".into(),
        ));
    }
    let powered = cfg.powered;
    let p = cfg.params;
    let info = system.info();
    let lay = Layout::of(&info, contact)?;
    if quaternion && N < 6 {
        return Err(SimError::Invalid(
            "a quaternion top has e0..e3 as states 2..6".into(),
        ));
    }
    if powered.is_some() && info.inputs.is_empty() {
        return Err(SimError::Invalid(format!(
            "`{}` has no input for the torque band's torque",
            info.name
        )));
    }
    // the torque of the band in the current segment (f64 bits: the input
    // and event functions are Sync)
    let band = AtomicU64::new(0f64.to_bits());
    let nu = powered.map_or(0.0, |w| w.nu);
    // the torque about the symmetry axis at x: the band's less the drag on
    // the last speed (w3 = ω·d3 in quaternion coordinates, as in
    // crate::coulomb; u5 in the paper's angles, eq. (48)); 0 unpowered
    let tau_at = |x: &[f64; N]| {
        if powered.is_some() {
            f64::from_bits(band.load(Ordering::Relaxed)) - nu * p.i3 * x[N - 1]
        } else {
            0.0
        }
    };
    let tau_ref = &tau_at;
    let mut base = SystemRun::new(system);
    base.params = p.as_array().to_vec();
    base.inputs = if powered.is_some() {
        Inputs::Function(Box::new(move |_t: f64, x: &[f64; N], inp: &mut [f64]| {
            inp.fill(0.0);
            inp[0] = tau_ref(x);
        }))
    } else {
        Inputs::Constant(vec![0.0; info.inputs.len()])
    };
    let cos_fall = cos_fall_limit(cfg.fall_limit_deg);
    let lay_ref = &lay;
    base.events.push(UserEvent {
        name: "fell".into(),
        direction: Direction::Rising,
        terminal: true,
        f: Box::new(move |_t: f64, x: &[f64; N]| cos_fall - axes_at(system, lay_ref, &p, x)[8]),
    });
    base.events.push(UserEvent {
        name: "lost_contact".into(),
        direction: Direction::Falling,
        terminal: true,
        f: Box::new(move |_t: f64, x: &[f64; N]| {
            forces_at(system, lay_ref, contact, &p, x, tau_ref(x)).0
        }),
    });
    let mu_s = cfg.mu_s;
    if contact == GeneralContact::Rolling {
        base.events.push(UserEvent {
            name: "slip".into(),
            direction: Direction::Rising,
            terminal: cfg.slip_terminal,
            f: Box::new(move |_t: f64, x: &[f64; N]| {
                let (fnorm, ff, _) = forces_at(system, lay_ref, contact, &p, x, tau_ref(x));
                ff - mu_s * fnorm
            }),
        });
    }
    let dcfg = cfg.drive_config();
    let mut row: Vec<f64> = Vec::with_capacity(N + 12);
    let sliding = matches!(contact, GeneralContact::Smooth(_));
    let mut emit_row = |t: f64, x: &[f64; N]| {
        let pr = probe(system, &lay, contact, &p, x, tau_ref(x));
        row.clear();
        row.extend_from_slice(x);
        if quaternion {
            row.extend(angles_from_axes(&pr.axes).unwrap_or([f64::NAN; 3]));
        }
        row.push(tilt_deg(&pr.axes));
        row.extend_from_slice(&pr.axes[6..9]);
        if sliding {
            row.push(pr.slip_speed);
        }
        row.extend([pr.fn_, pr.ff, pr.energy, pr.jellett]);
        if quaternion {
            row.push(x[2..6].iter().map(|e| e * e).sum::<f64>() - 1.0);
        }
        sink(t, &row);
    };
    let kinds = [EventKind::Fell, EventKind::LostContact, EventKind::Slip];
    let n_top = base.events.len();
    // (event index, kind, t, x): the band's events after the top's
    let mut located: Vec<(usize, EventKind, f64, [f64; N])> = Vec::new();
    let outcome = match powered {
        None => {
            let tr = simulate_system(&base, x0, duration, &dcfg, &mut |r| emit_row(r.t, &r.x))?;
            located.extend(
                tr.events
                    .iter()
                    .map(|e| (e.index, kinds[e.index], e.t, e.x)),
            );
            let end = match tr.outcome.end {
                DriveEnd::Finished => End::Finished,
                DriveEnd::Stopped(k) => End::Stopped(kinds[k]),
            };
            (end, tr.outcome.t, tr.outcome.stats)
        }
        Some(_) => {
            let banded = Banded {
                run: &base,
                powered,
                band: &band,
                n_top,
            };
            let out = drive(&banded, x0, duration, &dcfg, &mut |inside, e| match e {
                Emit::Row { t, x } => emit_row(t, x),
                Emit::Event { id, t, x } => {
                    let kind = match id {
                        k if k < n_top => kinds[k],
                        _ if inside => EventKind::BandExit,
                        _ => EventKind::BandEnter,
                    };
                    located.push((id, kind, t, *x));
                }
            })?;
            let end = match out.end {
                DriveEnd::Finished => End::Finished,
                DriveEnd::Stopped(k) => End::Stopped(kinds[k.min(n_top - 1)]),
            };
            (end, out.t, out.stats)
        }
    };
    let events = located
        .iter()
        .map(|&(_, kind, t, x)| {
            let pr = probe(system, &lay, contact, &p, &x, tau_ref(&x));
            let detail = match kind {
                EventKind::Fell => format!(
                    "tilt {:.2} deg > {:.2} deg",
                    tilt_deg(&pr.axes),
                    cfg.fall_limit_deg
                ),
                EventKind::LostContact => "normal force fell below zero".to_string(),
                EventKind::BandEnter | EventKind::BandExit => {
                    format!("r = {:.6} cm", x[0].hypot(x[1]))
                }
                _ => format!(
                    "Ff/Fn = {:.4} > mu_s = {}",
                    if pr.fn_ > 0.0 {
                        pr.ff / pr.fn_
                    } else {
                        f64::INFINITY
                    },
                    mu_s
                ),
            };
            Event { t, kind, detail }
        })
        .collect();
    let (end, t_end, stats) = outcome;
    Ok(GeneralTrajectory {
        events,
        end,
        t_end,
        stats,
        exact: None,
    })
}

/// A [`SystemRun`] of the top (its events: fall, loss of contact, slip)
/// with the torque band as modes: inside or not, the band's torque in
/// `band` for the input function to read, and the band's two edge events
/// (indices `n_top` and `n_top + 1`) with the edges' hysteresis of the
/// paper's run ([`band_edges`], [`starts_inside`]).
struct Banded<'r, 'a, const N: usize, S: System<N> + ?Sized> {
    run: &'r SystemRun<'a, N, S>,
    powered: Option<crate::simulate::Powered>,
    band: &'r AtomicU64,
    n_top: usize,
}

impl<const N: usize, S: System<N> + ?Sized> Problem<N> for Banded<'_, '_, N, S> {
    type Mode = bool;
    type Event = usize;

    fn initial_mode(&self, t: f64, x: &[f64; N]) -> bool {
        // dr/dt outside the band (as the paper's run takes it)
        self.band.store(0f64.to_bits(), Ordering::Relaxed);
        let xd = self.run.xdot(t, x);
        starts_inside(self.powered, x[0].hypot(x[1]), x[0] * xd[0] + x[1] * xd[1])
    }

    fn begin_segment(&self, inside: bool) {
        let torque = match self.powered {
            Some(pw) if inside => pw.torque,
            _ => 0.0,
        };
        self.band.store(torque.to_bits(), Ordering::Relaxed);
    }

    fn rhs(&self, _inside: bool, t: f64, x: &[f64; N]) -> Result<[f64; N], String> {
        self.run.rhs((), t, x)
    }

    fn events(&self, inside: bool) -> Vec<EventDef<usize>> {
        let mut v = self.run.events(());
        let (_, d3, _, d4) = band_edges(self.powered, inside);
        v.push(EventDef {
            id: self.n_top,
            direction: d3,
            terminal: true,
        });
        v.push(EventDef {
            id: self.n_top + 1,
            direction: d4,
            terminal: true,
        });
        v
    }

    fn event_value(&self, inside: bool, id: usize, t: f64, x: &[f64; N]) -> f64 {
        let (r3, _, r4, _) = band_edges(self.powered, inside);
        match id {
            k if k < self.n_top => self.run.event_value((), k, t, x),
            k if k == self.n_top => x[0].hypot(x[1]) - r3,
            _ => x[0].hypot(x[1]) - r4,
        }
    }

    fn transition(&self, inside: bool, id: usize, _t: f64, _x: &[f64; N]) -> Transition<bool> {
        if id < self.n_top {
            Transition::Stop
        } else {
            Transition::Switch(!inside)
        }
    }
}

/// The exact stick-slip law in quaternion coordinates
/// ([`crate::coulomb::simulate_coulomb_quaternion`]: `rolling` the rolling
/// top, `sliding` the sliding top in quaternion coordinates, `x0` the
/// sliding top's state) with its rows as [`extra_columns`] of
/// `GeneralContact::Exact` gives them: the state (q1, q2, e0..e3, u1, u2,
/// w1, w2, w3; while rolling u1, u2 from the constraint), q3, q4, q5,
/// tilt, the axis, `sliding`, the slip speed, Fn, Ff, the energy (of the
/// Coulomb run's rows), Jellett's quantity and the axes (read from the
/// sliding top's outputs at the row's state), `e·e − 1`, the works. The
/// events are the Coulomb run's (slide, stick, fell, lost_contact).
#[allow(clippy::too_many_arguments)]
pub fn simulate_general_exact<R: System<9> + ?Sized, S: System<11> + ?Sized>(
    rolling: &R,
    sliding: &S,
    x0: [f64; 11],
    duration: f64,
    cfg: &SimConfig,
    friction: Friction,
    sink: &mut dyn FnMut(f64, &[f64]),
) -> Result<GeneralTrajectory, SimError> {
    let lay = Layout::of(&sliding.info(), GeneralContact::Exact(friction))?;
    let p = cfg.params;
    let mut row: Vec<f64> = Vec::with_capacity(32);
    let tr = crate::coulomb::simulate_coulomb_quaternion(
        rolling,
        sliding,
        x0,
        duration,
        cfg,
        friction,
        &mut |r: CoulombRow<11>| {
            let axes = axes_at(sliding, &lay, &p, &r.x);
            let mut j = [f64::NAN];
            let inp = [0.0; 4];
            sliding.output(
                lay.jellett,
                &r.x,
                &p.as_array(),
                &inp[..lay.inputs.min(4)],
                &mut j,
            );
            row.clear();
            row.extend_from_slice(&r.x);
            row.extend(angles_from_axes(&axes).unwrap_or([f64::NAN; 3]));
            row.push(tilt_deg(&axes));
            row.extend_from_slice(&axes[6..9]);
            row.push(if r.sliding { 1.0 } else { 0.0 });
            row.extend([r.slip_speed, r.fn_, r.ff, r.energy, j[0]]);
            row.push(r.x[2..6].iter().map(|e| e * e).sum::<f64>() - 1.0);
            row.extend([r.work_drive, r.work_friction]);
            sink(r.t, &row);
        },
    )?;
    Ok(GeneralTrajectory {
        exact: Some(ExactSummary {
            time_sliding: tr.time_sliding,
            sliding_intervals: tr.sliding_intervals.clone(),
            work_drive: tr.work_drive(),
            work_friction: tr.work_friction(),
            segments: tr.segments,
        }),
        events: tr.events,
        end: tr.end,
        t_end: tr.t_end,
        stats: tr.stats,
    })
}
