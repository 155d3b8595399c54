//! The powered top (the paper's torque band and drag, eqs. (48)-(49)) in
//! quaternion coordinates on the generic rolling path
//! (`general::simulate_general` with `cfg.powered`), against the paper's
//! angles (issue 27).
//!
//! The two runs differ in one term on purpose: the drag acts on the last
//! speed, u5 = q̇5 in the paper's angles (eq. (48) as the paper's run has
//! it), w3 = ω·d3 in quaternion coordinates (as
//! `coulomb::simulate_coulomb_quaternion` has it: the spin, which has a
//! meaning in any orientation), and ω·d3 = q̇5 + sin q4 q̇3. So the
//! check that the quaternion path runs the same physics is against the
//! paper's angles with the drag moved onto ω·d3 ([`DragOnSpin`]): the
//! same motion to the integration's accuracy. Against the paper's own run
//! the difference that term makes is measured (and bounded).
//!
//! `cargo test -p kanegen-runtime --test powered_quaternion -- --nocapture`
//! prints the numbers.

use kanegen_codegen::top::{self, Orientation};
use kanegen_runtime::general::{GeneralContact, simulate_general};
use kanegen_runtime::integrate::Output;
use kanegen_runtime::models::{ContactKinematics, SurfacePoint, TopModel};
use kanegen_runtime::orientation;
use kanegen_runtime::simulate::{self, Event, EventKind, Powered, SimConfig};
use kanegen_runtime::{TapeSystem, Top, TopParams};

/// The paper's top with the drag of the powered run on ω·d3 = u5 + sin q4
/// u3 instead of on u5: the scenario passes τ = T − ν I3 u5, this adds
/// −ν I3 sin q4 u3.
struct DragOnSpin<'a> {
    inner: &'a Top,
    nu: f64,
}

impl DragOnSpin<'_> {
    fn tau(&self, x: &[f64; 8], p: &TopParams, tau: f64) -> f64 {
        tau - self.nu * p.i3 * x[3].sin() * x[5]
    }
}

impl TopModel for DragOnSpin<'_> {
    fn surface_source(&self) -> &str {
        self.inner.surface_source()
    }
    fn xdot(&self, x: &[f64; 8], p: &TopParams, tau: f64) -> [f64; 8] {
        self.inner.xdot(x, p, self.tau(x, p, tau))
    }
    fn mass_matrix(&self, x: &[f64; 8], p: &TopParams) -> [[f64; 3]; 3] {
        self.inner.mass_matrix(x, p)
    }
    fn forcing(&self, x: &[f64; 8], p: &TopParams, tau: f64) -> [f64; 3] {
        self.inner.forcing(x, p, self.tau(x, p, tau))
    }
    fn dependent_speeds(&self, x: &[f64; 8], p: &TopParams) -> [f64; 2] {
        self.inner.dependent_speeds(x, p)
    }
    fn surface(&self, x: f64, y: f64) -> SurfacePoint {
        self.inner.surface(x, y)
    }
    fn contact(&self, x: &[f64; 8], p: &TopParams) -> ContactKinematics {
        self.inner.contact(x, p)
    }
    fn energy(&self, x: &[f64; 8], p: &TopParams) -> f64 {
        self.inner.energy(x, p)
    }
}

/// A general run's rows: (t, values after t).
fn general_rows(
    roll_q: &TapeSystem<9>,
    x0: [f64; 8],
    duration: f64,
    cfg: &SimConfig,
) -> (Vec<(f64, Vec<f64>)>, Vec<Event>) {
    let mut rows = Vec::new();
    let tr = simulate_general(
        roll_q,
        GeneralContact::Rolling,
        true,
        orientation::rolling_to_quaternion(&x0),
        duration,
        cfg,
        &mut |t, v| rows.push((t, v.to_vec())),
    )
    .unwrap();
    (rows, tr.events)
}

/// The largest difference of the event times (kinds equal, in order) over
/// the first `n` events.
fn event_dt(a: &[Event], b: &[Event], n: usize) -> f64 {
    assert!(
        a.len() >= n && b.len() >= n,
        "{} / {} events",
        a.len(),
        b.len()
    );
    a.iter()
        .zip(b)
        .take(n)
        .map(|(x, y)| {
            assert_eq!(x.kind, y.kind, "{x:?} vs {y:?}");
            (x.t - y.t).abs()
        })
        .fold(0.0, f64::max)
}

/// Powered Table 2 Case 3 on the bowl, 30 s (rtol = atol = 1e-12, rows
/// every 0.1 s): the quaternion path against the paper's angles with the
/// drag on ω·d3 gives the same band and slip events at the same times and
/// the same rows (q1, q2, the symmetry axis, the energy and Fn relative to
/// their largest); against the paper's own drag on u5 the events are the
/// same kinds over the first 20, their times within 1e-3 s.
#[test]
fn the_powered_top_in_quaternion_coordinates_is_the_papers() {
    let top_e = Top::on_tape("bowl").unwrap();
    let roll_q =
        TapeSystem::<9>::new(&top::model_on_with("bowl", Orientation::Quaternion).unwrap())
            .unwrap();
    let case3 = kanegen_runtime::cases::case(3).unwrap();
    let pw = Powered::paper();
    let grid: Vec<f64> = (0..=300).map(|k| k as f64 * 0.1).collect();
    let cfg = SimConfig {
        powered: Some(pw),
        rtol: 1e-12,
        atol: 1e-12,
        output: Output::At(grid),
        ..SimConfig::default()
    };
    let dur = case3.duration;
    let (rq, eq) = general_rows(&roll_q, case3.x0, dur, &cfg);
    let spin = simulate::simulate(
        &DragOnSpin {
            inner: &top_e,
            nu: pw.nu,
        },
        case3.x0,
        dur,
        &cfg,
    )
    .unwrap();
    let paper = simulate::simulate(&top_e, case3.x0, dur, &cfg).unwrap();
    assert_eq!(rq.len(), spin.rows.len());
    let emax = spin.rows.iter().map(|r| r.energy.abs()).fold(0.0, f64::max);
    let fmax = spin.rows.iter().map(|r| r.fn_.abs()).fold(0.0, f64::max);
    // the quaternion row's columns: t, then q1 q2 e0..e3 w1 w2 w3 (0..9),
    // q3 q4 q5 tilt axis_x axis_y axis_z (9..16), fn ff energy jellett
    // norm_residual (16..21)
    let diff = |rows: &[simulate::Row]| {
        let mut worst = [0.0f64; 4];
        for (a, (t, b)) in rows.iter().zip(&rq) {
            assert_eq!(a.t, *t);
            let x = &a.x;
            let axis = [
                x[3].sin(),
                -x[2].sin() * x[3].cos(),
                x[2].cos() * x[3].cos(),
            ];
            worst[0] = worst[0].max((a.x[0] - b[0]).abs().max((a.x[1] - b[1]).abs()));
            for k in 0..3 {
                worst[1] = worst[1].max((axis[k] - b[13 + k]).abs());
            }
            worst[2] = worst[2].max((a.energy - b[18]).abs() / emax);
            worst[3] = worst[3].max((a.fn_ - b[16]).abs() / fmax);
        }
        worst
    };
    let d_spin = diff(&spin.rows);
    let d_paper = diff(&paper.rows);
    let n = spin.events.len().min(eq.len());
    let dt_spin = event_dt(&spin.events, &eq, n);
    let dt_paper = event_dt(&paper.events, &eq, 20);
    let res = rq.iter().map(|(_, v)| v[20].abs()).fold(0.0, f64::max);
    let bands = eq
        .iter()
        .filter(|e| matches!(e.kind, EventKind::BandEnter | EventKind::BandExit))
        .count();
    println!(
        "powered Case 3, 30 s at 1e-12: quaternion {} events ({bands} band), drag on w·d3 in the angles {} events, paper's {} events; \
         against the angles with the drag on w·d3: q1/q2 {:.1e} cm, axis {:.1e}, energy {:.1e}, Fn {:.1e} (relative), \
         event times {dt_spin:.1e} s over all {n}; against the paper's drag on u5: q1/q2 {:.1e} cm, axis {:.1e}, energy {:.1e}, Fn {:.1e}, \
         the first 20 events' times {dt_paper:.1e} s; max |e·e - 1| {res:.1e}",
        eq.len(),
        spin.events.len(),
        paper.events.len(),
        d_spin[0],
        d_spin[1],
        d_spin[2],
        d_spin[3],
        d_paper[0],
        d_paper[1],
        d_paper[2],
        d_paper[3],
    );
    assert!(bands >= 10, "{eq:?}");
    assert_eq!(spin.events.len(), eq.len());
    assert!(d_spin.iter().all(|d| *d < 1e-7), "{d_spin:?}");
    assert!(dt_spin < 1e-7, "{dt_spin}");
    assert!(dt_paper < 1e-3, "{dt_paper}");
    assert!(res < 1e-9, "{res}");
}
