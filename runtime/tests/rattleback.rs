//! Kane and Levinson's rattleback (`kanegen_codegen::rattleback`) on the
//! tape, through `driver::simulate_system`: nothing dissipates, so its
//! energy is conserved (to 1e-9 relative over 50 s at rtol 1e-12), the norm
//! of its Euler parameters stays put, and its spin, started the "wrong"
//! way, reverses (Kane and Levinson's Fig. 2: from +5 rad/s anticlockwise
//! to clockwise within a few seconds, then back, again and again).

use kanegen_codegen::rattleback::{self, BodySurface};
use kanegen_runtime::driver::{DriveConfig, SystemRun, simulate_system};
use kanegen_runtime::integrate::{Method, Output};
use kanegen_runtime::{System, TapeSystem};

/// (time, energy, spin, |e·e − 1|) rows of a `duration` run at `rtol`.
fn run(duration: f64, rtol: f64) -> Vec<[f64; 4]> {
    run_of(&rattleback::model().expect("builds"), duration, rtol)
}

/// [`run`] of the rattleback `model` (either body surface).
fn run_of(model: &kanegen_codegen::model::Model, duration: f64, rtol: f64) -> Vec<[f64; 4]> {
    let sys = TapeSystem::<9>::new(model).expect("tape");
    let info = sys.info();
    let col = |name: &str| info.output_offset(name).expect(name);
    let (ie, is, ir) = (col("energy"), col("spin"), col("configuration_residual"));
    let cfg = DriveConfig {
        method: Method::Dop853,
        rtol,
        atol: rtol,
        max_steps: 5_000_000,
        output: Output::Steps,
    };
    let run = SystemRun::new(&sys);
    let mut rows = Vec::new();
    let traj = simulate_system(
        &run,
        rattleback::initial_state(),
        duration,
        &cfg,
        &mut |r| rows.push([r.t, r.outputs[ie], r.outputs[is], r.outputs[ir].abs()]),
    )
    .expect("the run completes");
    assert_eq!(traj.outcome.t, duration);
    rows
}

/// Times at which the spin changes sign (linear interpolation between rows).
fn reversals(rows: &[[f64; 4]]) -> Vec<f64> {
    rows.windows(2)
        .filter(|w| w[0][2].signum() != w[1][2].signum() && w[0][2] != 0.0)
        .map(|w| w[0][0] + (w[1][0] - w[0][0]) * w[0][2] / (w[0][2] - w[1][2]))
        .collect()
}

/// What a run's rows say: E0, the energy's largest relative drift, the
/// largest |e·e − 1|, the spin's least and greatest values, the times the
/// spin changes sign and the distinct reversals among them (sign changes
/// closer than a second apart are the rocking about one reversal).
struct Summary {
    e0: f64,
    drift: f64,
    residual: f64,
    lo: f64,
    hi: f64,
    rev: Vec<f64>,
    distinct: Vec<f64>,
}

impl Summary {
    fn of(rows: &[[f64; 4]]) -> Summary {
        let e0 = rows[0][1];
        let drift = rows
            .iter()
            .map(|r| ((r[1] - e0) / e0).abs())
            .fold(0.0, f64::max);
        let residual = rows.iter().map(|r| r[3]).fold(0.0, f64::max);
        let rev = reversals(rows);
        let (lo, hi) = rows
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), r| {
                (l.min(r[2]), h.max(r[2]))
            });
        let mut distinct: Vec<f64> = Vec::new();
        for &t in &rev {
            if distinct.last().is_none_or(|&l| t - l > 1.0) {
                distinct.push(t);
            }
        }
        Summary {
            e0,
            drift,
            residual,
            lo,
            hi,
            rev,
            distinct,
        }
    }
}

#[test]
fn the_rattleback_conserves_energy_and_reverses_its_spin() {
    let rows = run(50.0, 1e-12);
    let Summary {
        e0,
        drift,
        residual,
        lo,
        hi,
        rev,
        distinct,
    } = Summary::of(&rows);
    eprintln!(
        "rattleback 50 s, DOP853 rtol = atol = 1e-12: {} rows, E0 = {e0:.9} J, relative energy drift {drift:e}, largest |e.e - 1| {residual:e}, spin in [{lo:.4}, {hi:.4}] rad/s, sign changes at t = {rev:.3?}",
        rows.len()
    );
    assert!(drift < 1e-9, "energy drift {drift:e}");
    assert!(residual < 1e-9, "norm residual {residual:e}");
    assert!(rows[0][2] > 4.9, "starts anticlockwise at about 5 rad/s");
    // the reversals are seconds apart
    eprintln!("distinct reversals at t = {distinct:.2?} s");
    assert!(
        distinct.len() >= 3,
        "the spin reverses, and again: {distinct:?}"
    );
    assert!(
        distinct[0] < 5.0,
        "the first reversal within seconds: {distinct:?}"
    );
    assert!(lo < -1.0, "clockwise spin after the reversal: {lo}");
}

/// Kane and Levinson's own equations of motion (their eqs. 16-70, in their
/// angles α, β, γ and ω on B), written out by hand independently of
/// kanegen's derivation. `printed_zeta1` uses the `v2` that pydy's C++
/// reproduction has in ζ1 where ζ = ω × (v − ẋ) gives `v3`.
fn kane_levinson_rhs(x: &[f64; 6], printed_zeta1: bool) -> ([f64; 6], f64, f64) {
    let (a, b, c, h, m, ia, ib, ic, d, g) = (
        0.2, 0.03, 0.02, 0.01, 1.0, 2e-4, 1.6e-3, 1.7e-3, -2e-5, 9.81,
    );
    let [al, be, _ga, w1, w2, w3] = *x;
    let (sa, ca, sb, cb) = (al.sin(), al.cos(), be.sin(), be.cos());
    let al_dot = w3 * sb + w1 * cb;
    let be_dot = (-w3 * cb + w1 * sb) * sa / ca + w2;
    let ga_dot = (w3 * cb - w1 * sb) / ca;
    // the downward vertical on B and its rate (n3 fixed in N)
    let mu = [-ca * sb, sa, ca * cb];
    let mud = [
        w3 * mu[1] - w2 * mu[2],
        w1 * mu[2] - w3 * mu[0],
        w2 * mu[0] - w1 * mu[1],
    ];
    let l = [a * a, b * b, c * c];
    let eps = (0..3).map(|k| l[k] * mu[k] * mu[k]).sum::<f64>().sqrt();
    let epsd = (0..3).map(|k| l[k] * mu[k] * mud[k]).sum::<f64>() / eps;
    let p: [f64; 3] = std::array::from_fn(|k| l[k] * mu[k] / eps);
    let pd: [f64; 3] = std::array::from_fn(|k| l[k] * (eps * mud[k] - epsd * mu[k]) / (eps * eps));
    // v = ω × (G − P), G = h b3
    let v = [
        w2 * (h - p[2]) + w3 * p[1],
        -w3 * p[0] - w1 * (h - p[2]),
        -w1 * p[1] + w2 * p[0],
    ];
    // ζ = ω × (v − ṗ)
    let r = [v[0] - pd[0], v[1] - pd[1], v[2] - pd[2]];
    let z1 = if printed_zeta1 {
        w2 * (v[1] - pd[2]) - w3 * r[1]
    } else {
        w2 * r[2] - w3 * r[1]
    };
    let z = [z1, w3 * r[0] - w1 * r[2], w1 * r[1] - w2 * r[0]];
    let f = [
        m * g * ((p[2] - h) * mu[1] - p[1] * mu[2]),
        m * g * ((h - p[2]) * mu[0] + p[0] * mu[2]),
        m * g * (p[1] * mu[0] - p[0] * mu[1]),
    ];
    let rr = [
        (d * w1 + (ib - ic) * w2) * w3,
        ((ic - ia) * w1 - d * w2) * w3,
        d * (w2 * w2 - w1 * w1) + (ia - ib) * w1 * w2,
    ];
    let s = [
        m * ((h - p[2]) * z[1] + p[1] * z[2]),
        m * ((p[2] - h) * z[0] - p[0] * z[2]),
        m * (p[0] * z[1] - p[1] * z[0]),
    ];
    let q: [f64; 3] = std::array::from_fn(|k| f[k] + rr[k] + s[k]);
    let hz = h - p[2];
    let i = nalgebra::Matrix3::new(
        ia + m * (p[1] * p[1] + hz * hz),
        d - m * p[0] * p[1],
        m * hz * p[0],
        d - m * p[0] * p[1],
        ib + m * (p[0] * p[0] + hz * hz),
        m * hz * p[1],
        m * hz * p[0],
        m * hz * p[1],
        ic + m * (p[0] * p[0] + p[1] * p[1]),
    );
    let wd = i
        .lu()
        .solve(&nalgebra::Vector3::new(q[0], q[1], q[2]))
        .expect("nonsingular");
    let ke = 0.5 * m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        + 0.5 * (ia * w1 * w1 + ib * w2 * w2 + ic * w3 * w3 + 2.0 * d * w1 * w2);
    let height = -(-p[0] * mu[0] - p[1] * mu[1] + hz * mu[2]);
    let spin = -(w1 * mu[0] + w2 * mu[1] + w3 * mu[2]);
    (
        [al_dot, be_dot, ga_dot, wd[0], wd[1], wd[2]],
        ke + m * g * height,
        spin,
    )
}

/// (time, energy, spin) of Kane and Levinson's equations on `times`.
fn kane_levinson_run(times: &[f64], printed_zeta1: bool) -> Vec<[f64; 3]> {
    use kanegen_runtime::integrate::{Config, Tolerances, integrate};
    let tilt = rattleback::TILT_DEGREES.to_radians();
    let x0 = [tilt, tilt, 0.0, 0.0, 0.0, rattleback::SPIN_W3];
    let mut cfg = Config::new(Method::Dop853, Tolerances::scalar(1e-12, 1e-12));
    cfg.max_steps = 5_000_000;
    cfg.output = Output::At(times.to_vec());
    let mut rows = Vec::new();
    let mut rhs = |_t: f64, x: &[f64; 6]| Ok(kane_levinson_rhs(x, printed_zeta1).0);
    integrate(
        &mut rhs,
        0.0,
        x0,
        *times.last().unwrap(),
        &cfg,
        &[],
        &mut |t, x| {
            let (_, e, s) = kane_levinson_rhs(x, printed_zeta1);
            rows.push([t, e, s]);
        },
    )
    .expect("integrates");
    rows
}

#[test]
fn kanegens_rattleback_equals_kane_and_levinsons_equations() {
    let times: Vec<f64> = (0..=200).map(|i| i as f64 * 0.1).collect();
    let model = rattleback::model().expect("builds");
    let sys = TapeSystem::<9>::new(&model).expect("tape");
    let info = sys.info();
    let col = |name: &str| info.output_offset(name).expect(name);
    let (ie, is) = (col("energy"), col("spin"));
    let cfg = DriveConfig {
        method: Method::Dop853,
        rtol: 1e-12,
        atol: 1e-12,
        max_steps: 5_000_000,
        output: Output::At(times.clone()),
    };
    let run = SystemRun::new(&sys);
    let mut ours = Vec::new();
    simulate_system(&run, rattleback::initial_state(), 20.0, &cfg, &mut |r| {
        ours.push([r.t, r.outputs[ie], r.outputs[is]])
    })
    .expect("runs");
    let theirs = kane_levinson_run(&times, false);
    assert_eq!(ours.len(), theirs.len());
    let mut worst = 0.0f64;
    for (o, t) in ours.iter().zip(&theirs) {
        assert_eq!(o[0], t[0]);
        assert!(
            (o[1] - t[1]).abs() < 1e-12,
            "energy at t = {}: {} vs {}",
            o[0],
            o[1],
            t[1]
        );
        worst = worst.max((o[2] - t[2]).abs());
    }
    // the printed ζ1 does not conserve energy
    let printed = kane_levinson_run(&times, true);
    let e0 = printed[0][1];
    let drift = printed
        .iter()
        .map(|r| ((r[1] - e0) / e0).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "rattleback vs Kane and Levinson's equations (ζ1 with v3), 20 s, DOP853 1e-12: largest spin difference {worst:e} rad/s; with the printed ζ1 (v2) the energy drifts by {drift:e} (relative)"
    );
    assert!(worst < 1e-7, "spin differs by {worst:e}");
    assert!(
        drift > 1e-6,
        "the printed ζ1 breaks energy conservation: {drift:e}"
    );
}

/// The linearization at rest (`e = (1, 0, 0, 0)`, e0 eliminated through the
/// unit norm) with `D = 0`: rocking about b1 and b2 at the closed-form
/// frequencies of a rolling body, `ω² = M g (ρ − l)/(I + M l²)` with ρ the
/// radius of curvature at the lowest point (b²/c across b1, a²/c across b2)
/// and l = c − h the mass centre's height. The paraboloid body has the same
/// curvatures at its vertex, so the same frequencies: a check of its
/// contact point's second-order geometry.
#[test]
fn the_rattleback_at_rest_rocks_at_the_closed_form_frequencies() {
    for surface in [BodySurface::Ellipsoid, BodySurface::Paraboloid] {
        rocks_at_the_closed_form_frequencies(&rattleback::model_of(surface).expect("builds"));
    }
}

fn rocks_at_the_closed_form_frequencies(model: &kanegen_codegen::model::Model) {
    use kanegen_codegen::linear::Linearizer;
    let lin = Linearizer::new(model).expect("lowers");
    let mut p = model.defaults();
    let k = model.params.iter().position(|q| q.name == "D").unwrap();
    p[k] = 0.0;
    let x = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let l = lin.at(&x, &p, &[]).expect("linearizes");
    assert_eq!(l.states, ["e1", "e2", "e3", "x", "y", "w1", "w2", "w3"]);
    let ev = kanegen_runtime::linear::eigenvalues(8, &l.a).expect("eigenvalues");
    let (a, b, c, h, m, ia, ib, g) = (0.2, 0.03, 0.02, 0.01, 1.0, 2e-4, 1.6e-3, 9.81);
    let lg: f64 = c - h;
    let roll = (m * g * (b * b / c - lg) / (ia + m * lg * lg)).sqrt();
    let pitch = (m * g * (a * a / c - lg) / (ib + m * lg * lg)).sqrt();
    eprintln!(
        "{} at rest, D = 0: eigenvalues {ev:?}; closed form roll {roll}, pitch {pitch} rad/s",
        model.name
    );
    assert!(ev.iter().all(|z| z.re.abs() < 1e-8 * pitch), "{ev:?}");
    for f in [roll, pitch] {
        assert!(
            ev.iter().any(|z| (z.im.abs() - f).abs() < 1e-9 * f),
            "{f} among {ev:?}"
        );
    }
}

/// The paraboloid body (`rattleback::model_of(BodySurface::Paraboloid)`):
/// its `contact` output is on the paraboloid `z = c − x²/(2ρ1) −
/// y²/(2ρ2)` (ρ1 = a²/c, ρ2 = b²/c) with the downward vertical as its
/// outward normal, at seeded random orientations up to about 60 degrees
/// from upright; from Kane and Levinson's start it conserves energy and its
/// norm over 50 s and reverses its spin like the ellipsoid.
#[test]
fn the_paraboloid_rattleback_touches_at_its_normal_and_reverses() {
    let model = rattleback::model_of(BodySurface::Paraboloid).expect("builds");
    assert_eq!(model.name, "rattleback_paraboloid");
    let tapes = model.tapes().expect("lowers");
    let p = model.defaults();
    let (a, b, c) = (p[0], p[1], p[2]);
    let (r1, r2) = (a * a / c, b * b / c);
    let k = model
        .outputs
        .iter()
        .position(|o| o.name == "contact")
        .unwrap();
    let mut rng = kanegen_codegen::sample::Rng(0x5eed_0029);
    let mut worst = 0.0f64;
    for _ in 0..50 {
        // a random unit quaternion near upright: an axis in the plane and
        // a tilt up to 60 degrees, then any yaw
        let (phi, tilt, yaw) = (
            rng.uniform(0.0, std::f64::consts::TAU),
            rng.uniform(0.0, 60f64.to_radians()),
            rng.uniform(0.0, std::f64::consts::TAU),
        );
        let (ct, st) = ((tilt / 2.0).cos(), (tilt / 2.0).sin());
        let (cy, sy) = ((yaw / 2.0).cos(), (yaw / 2.0).sin());
        // q = q_tilt * q_yaw (yaw about b3)
        let qt = [ct, st * phi.cos(), st * phi.sin(), 0.0];
        let e = [
            qt[0] * cy - qt[3] * sy,
            qt[1] * cy + qt[2] * sy,
            qt[2] * cy - qt[1] * sy,
            qt[3] * cy + qt[0] * sy,
        ];
        let x = [e[0], e[1], e[2], e[3], 0.0, 0.0, 0.0, 0.0, 0.0];
        let packed = tapes.pack(&x, &p, &[]).unwrap();
        let cp = tapes.outputs[k].eval(&packed);
        // the downward vertical n3 on B: the third row of C (N = C B)
        let (e0, e1, e2, e3) = (e[0], e[1], e[2], e[3]);
        let mu = [
            2.0 * (e1 * e3 - e0 * e2),
            2.0 * (e2 * e3 + e0 * e1),
            e0 * e0 - e1 * e1 - e2 * e2 + e3 * e3,
        ];
        let on = cp[2] - (c - cp[0] * cp[0] / (2.0 * r1) - cp[1] * cp[1] / (2.0 * r2));
        // the outward normal (x/ρ1, y/ρ2, 1), normalised, against mu
        let nrm = [cp[0] / r1, cp[1] / r2, 1.0];
        let len = (nrm[0] * nrm[0] + nrm[1] * nrm[1] + 1.0).sqrt();
        let off = (0..3)
            .map(|i| (nrm[i] / len - mu[i]).abs())
            .fold(0.0, f64::max);
        worst = worst.max(on.abs()).max(off);
        assert!(
            on.abs() < 1e-14 && off < 1e-12,
            "on {on:e}, normal off {off:e} at {e:?}"
        );
    }
    eprintln!("paraboloid contact: on the surface and along its normal to {worst:e}");
    let rows = run_of(&model, 50.0, 1e-12);
    let Summary {
        e0,
        drift,
        residual,
        lo,
        hi,
        distinct,
        ..
    } = Summary::of(&rows);
    eprintln!(
        "paraboloid rattleback 50 s, 1e-12: E0 = {e0:.9} J, relative energy drift {drift:e}, largest |e.e - 1| {residual:e}, spin in [{lo:.4}, {hi:.4}] rad/s, distinct reversals at t = {distinct:.2?} s"
    );
    assert!(drift < 1e-9, "energy drift {drift:e}");
    assert!(residual < 1e-9, "norm residual {residual:e}");
    assert!(
        distinct.len() >= 2 && lo < -1.0,
        "reverses: {distinct:?}, least spin {lo}"
    );
}
