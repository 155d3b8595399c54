#![allow(clippy::excessive_precision)]
//! The generic path (`codegen::model`, `codegen::systems`, `TapeSystem`,
//! `simulate_system`) checked against results obtained independently of it:
//!
//! * the one-link pendulum on a cart against its closed-form equations;
//! * the two- and three-link pendulums against an independent SymPy
//!   derivation (`peers/sympy/pendulum_sympy.py`, KanesMethod);
//! * energy conservation of the pendulums and the rolling disk with the
//!   runtime's integrators;
//! * the rolling disk's published upright-stability condition;
//! * the emitted LDLᵀ, looped and unrolled;
//! * typed errors for bad model declarations.

use kanegen_codegen::emit::{EmitOptions, emit_model, file_text};
use kanegen_codegen::expr::Graph;
use kanegen_codegen::frame::{Frames, Vector};
use kanegen_codegen::kane::{self, Body, Load};
use kanegen_codegen::linalg;
use kanegen_codegen::model::{BuildError, Model, ModelBuilder};
use kanegen_codegen::sample::Rng;
use kanegen_codegen::systems;
use kanegen_runtime::driver::{DriveConfig, Inputs, SystemRun, simulate_system};
use kanegen_runtime::integrate::{Method, Output};
use kanegen_runtime::system::TapeSystemError;
use kanegen_runtime::{System, TapeSystem};

// ---------------------------------------------------------------------------
// helpers
// ---------------------------------------------------------------------------

/// Norm-wise relative difference max|a − b| / max|b|.
fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let num = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    let den = b.iter().map(|y| y.abs()).fold(0.0, f64::max);
    if den == 0.0 { num } else { num / den }
}

fn tape<const N: usize>(model: &Model) -> TapeSystem<N> {
    TapeSystem::<N>::new(model).expect("the model lowers to a tape")
}

fn param_index(info: &kanegen_runtime::SystemInfo, name: &str) -> usize {
    info.param_index(name)
        .unwrap_or_else(|| panic!("no parameter {name}"))
}

// ---------------------------------------------------------------------------
// pendulum, N = 1: closed form
// ---------------------------------------------------------------------------

/// The cart pendulum by hand (q from the downward vertical, cart mass M, bob
/// mass m, length l):
///   (M + m) x'' + m l cos q q'' − m l sin q q'² = F
///   m l cos q x'' + m l² q'' + m g l sin q = 0
/// solved by Cramer's rule for (x'', q'').
fn cart_pendulum(x: &[f64; 4], (big_m, m, l, g): (f64, f64, f64, f64), f: f64) -> [f64; 4] {
    let (q, xd, qd) = (x[1], x[2], x[3]);
    let (s, c) = q.sin_cos();
    let (a11, a12, a21, a22) = (big_m + m, m * l * c, m * l * c, m * l * l);
    let (b1, b2) = (f + m * l * s * qd * qd, -m * g * l * s);
    let det = a11 * a22 - a12 * a21;
    let xdd = (b1 * a22 - a12 * b2) / det;
    let qdd = (a11 * b2 - a21 * b1) / det;
    [xd, qd, xdd, qdd]
}

#[test]
fn pendulum_1_matches_the_closed_form_cart_pendulum() {
    let model = systems::pendulum(1).unwrap();
    let sys = tape::<4>(&model);
    let info = sys.info();
    assert_eq!(info.state, ["q0", "q1", "u0", "u1"]);
    assert_eq!(info.inputs.len(), 1);
    let (im0, im1, il1, ig) = (
        param_index(&info, "m0"),
        param_index(&info, "m1"),
        param_index(&info, "l1"),
        param_index(&info, "g"),
    );
    let mut rng = Rng(0x5EED_0001);
    let mut worst = 0.0f64;
    for _ in 0..20 {
        let x = [
            rng.uniform(-2.0, 2.0),
            rng.uniform(-std::f64::consts::PI, std::f64::consts::PI),
            rng.uniform(-3.0, 3.0),
            rng.uniform(-3.0, 3.0),
        ];
        let (big_m, m, l, g) = (
            rng.uniform(0.2, 5.0),
            rng.uniform(0.2, 5.0),
            rng.uniform(0.3, 3.0),
            rng.uniform(1.0, 20.0),
        );
        let f = rng.uniform(-10.0, 10.0);
        assert!(f.abs() > 1e-3);
        let mut p = vec![0.0; info.params.len()];
        p[im0] = big_m;
        p[im1] = m;
        p[il1] = l;
        p[ig] = g;
        let got = sys.xdot(&x, &p, &[f]);
        let want = cart_pendulum(&x, (big_m, m, l, g), f);
        let e = rel_err(&got, &want);
        worst = worst.max(e);
        assert!(
            e < 1e-12,
            "x = {x:?}, p = {p:?}, F = {f}: got {got:?}, want {want:?} (rel {e:e})"
        );
    }
    eprintln!("pendulum 1 vs closed form, 20 states: worst relative error {worst:e}");
}

// ---------------------------------------------------------------------------
// pendulum, N = 2 and 3: SymPy
// ---------------------------------------------------------------------------

/// Checks `xdot` of the N-link pendulum on the tape at `x` against SymPy.
fn check_sympy<const S: usize>(
    n: usize,
    x: [f64; S],
    params: &[(&str, f64)],
    force: f64,
    want: [f64; S],
) -> f64 {
    let model = systems::pendulum(n).unwrap();
    let sys = tape::<S>(&model);
    let info = sys.info();
    let mut p = info.defaults();
    for &(name, v) in params {
        p[param_index(&info, name)] = v;
    }
    let got = sys.xdot(&x, &p, &[force]);
    let e = rel_err(&got, &want);
    assert!(
        e < 1e-12,
        "pendulum {n} at x = {x:?}, p = {p:?}, F = {force}: got {got:?}, SymPy {want:?} (rel {e:e})"
    );
    e
}

#[test]
fn pendulum_2_matches_sympy() {
    // echo "0.1 0.2 -0.3 0.4 -0.5 0.6" | python3 peers/sympy/pendulum_sympy.py xdot --n 2
    // (SymPy 1.14 KanesMethod, lambdified mass matrix and forcing,
    // numpy.linalg.solve; default parameters, F = 0)
    let e = check_sympy::<6>(
        2,
        [0.1, 0.2, -0.3, 0.4, -0.5, 0.6],
        &[],
        0.0,
        [
            0.40000000000000002,
            -0.5,
            0.59999999999999998,
            3.0427346499504129,
            -8.23922785346873,
            7.3426768618199398,
        ],
    );
    eprintln!("pendulum 2 vs SymPy: relative error {e:e}");
}

#[test]
fn pendulum_3_matches_sympy() {
    // printf '0.1 0.2 -0.3 0.4 0.5 -0.6 0.7 -0.8\n-0.7 1.1 2.0 -0.4 0.3 0.9 -1.2 0.25\n' \
    //   | python3 peers/sympy/pendulum_sympy.py xdot --n 3
    let e1 = check_sympy::<8>(
        3,
        [0.1, 0.2, -0.3, 0.4, 0.5, -0.6, 0.7, -0.8],
        &[],
        0.0,
        [
            0.5,
            -0.59999999999999998,
            0.69999999999999996,
            -0.80000000000000004,
            3.4951242402822489,
            -9.9155904024161483,
            10.974107091522944,
            -6.1021254892016676,
        ],
    );
    let e2 = check_sympy::<8>(
        3,
        [-0.7, 1.1, 2.0, -0.4, 0.3, 0.9, -1.2, 0.25],
        &[],
        0.0,
        [
            0.29999999999999999,
            0.90000000000000002,
            -1.2,
            0.25,
            3.2736539858112486,
            -8.5503823422789296,
            -2.365234165850679,
            1.4463181733980059,
        ],
    );
    // printf -- '-0.7 1.1 2.0 -0.4 0.3 0.9 -1.2 0.25\n' | python3 peers/sympy/pendulum_sympy.py \
    //   xdot --n 3 --param m0=2.5 --param m2=0.7 --param l3=1.3 --param g=9.5 --F 1.5
    let e3 = check_sympy::<8>(
        3,
        [-0.7, 1.1, 2.0, -0.4, 0.3, 0.9, -1.2, 0.25],
        &[("m0", 2.5), ("m2", 0.7), ("l3", 1.3), ("g", 9.5)],
        1.5,
        [
            0.29999999999999999,
            0.90000000000000002,
            -1.2,
            0.25,
            2.197682805243681,
            -7.7983827466820372,
            -2.6533577156748622,
            1.5776759464513781,
        ],
    );
    eprintln!("pendulum 3 vs SymPy: relative errors {e1:e}, {e2:e}, {e3:e}");
}

// ---------------------------------------------------------------------------
// energy conservation
// ---------------------------------------------------------------------------

fn tight() -> DriveConfig {
    DriveConfig {
        method: Method::Dop853,
        rtol: 1e-13,
        atol: 1e-13,
        max_steps: 1_000_000,
        output: Output::Steps,
    }
}

/// Runs `sys` from `x0` for `duration` with `cfg` (default parameters, F =
/// 0); returns the worst relative drift of output 0 (the energy), E(0), and
/// the range (max − min) of every state component.
fn energy_run<const N: usize, S: System<N>>(
    sys: &S,
    x0: [f64; N],
    duration: f64,
    cfg: &DriveConfig,
) -> (f64, f64, [f64; N], usize) {
    let info = sys.info();
    assert_eq!(info.outputs[0].name, "energy");
    let mut run = SystemRun::new(sys);
    run.inputs = Inputs::Constant(vec![0.0; info.inputs.len()]);
    let mut e0 = None;
    let mut worst = 0.0f64;
    let mut lo = [f64::INFINITY; N];
    let mut hi = [f64::NEG_INFINITY; N];
    let mut rows = 0usize;
    let traj = simulate_system(&run, x0, duration, cfg, &mut |row| {
        let e = row.outputs[0];
        let e0 = *e0.get_or_insert(e);
        worst = worst.max(((e - e0) / e0).abs());
        for k in 0..N {
            lo[k] = lo[k].min(row.x[k]);
            hi[k] = hi[k].max(row.x[k]);
        }
        rows += 1;
    })
    .expect("the run completes");
    assert_eq!(traj.outcome.t, duration);
    let range = std::array::from_fn(|k| hi[k] - lo[k]);
    (worst, e0.unwrap(), range, rows)
}

/// A pendulum start well away from equilibrium: every link swinging.
fn pendulum_start<const S: usize>() -> [f64; S] {
    let n = S / 2 - 1;
    std::array::from_fn(|k| match k {
        0 => 0.0,
        k if k <= n => 0.9 * (if k % 2 == 0 { -1.0 } else { 1.0 }) + 0.1 * k as f64,
        k if k == n + 1 => 0.3,
        k => 0.5 - 0.2 * (k - n - 1) as f64,
    })
}

fn pendulum_energy<const S: usize>() {
    let n = S / 2 - 1;
    let model = systems::pendulum(n).unwrap();
    let sys = tape::<S>(&model);
    let x0 = pendulum_start::<S>();
    let (drift, e0, range, rows) = energy_run(&sys, x0, 3.0, &tight());
    eprintln!(
        "pendulum {n}, 3 s DOP853 rtol = atol = 1e-13: {rows} rows, E0 = {e0:.6}, relative energy drift {drift:e}, state ranges {range:.3?}"
    );
    assert!(e0.abs() > 1.0, "a start with a sizeable energy");
    assert!(drift < 1e-9, "pendulum {n}: energy drift {drift:e}");
    // the motion is not trivial: the cart moves and every link swings
    assert!(range[0] > 0.05, "the cart moved: {range:?}");
    for (k, r) in range.iter().enumerate().take(n + 1).skip(1) {
        assert!(*r > 0.3, "link {k} swings: {range:?}");
    }
}

#[test]
fn pendulum_3_conserves_energy_with_dop853() {
    pendulum_energy::<8>();
}

#[test]
fn pendulum_5_on_the_tape_conserves_energy_with_dop853() {
    pendulum_energy::<12>();
}

#[test]
fn rolling_disk_conserves_energy_with_the_runtime_integrators() {
    let model = systems::rolling_disk().unwrap();
    let sys = tape::<8>(&model);
    let info = sys.info();
    assert_eq!(info.state, ["q1", "q2", "q3", "q4", "q5", "u1", "u2", "u3"]);
    // leaning, yawing and spinning: the disk wobbles and its contact point
    // wanders
    let x0 = [0.0, 0.2, 0.0, 0.0, 0.0, 0.5, -0.3, 12.0];
    let cases = [
        (tight(), 1e-9),
        (
            DriveConfig {
                method: Method::Dopri5,
                rtol: 1e-12,
                atol: 1e-12,
                ..tight()
            },
            1e-9,
        ),
        (
            DriveConfig {
                method: Method::Rk4 { step: 1e-4 },
                ..tight()
            },
            1e-10,
        ),
    ];
    for (cfg, bound) in cases {
        let (drift, e0, range, rows) = energy_run(&sys, x0, 2.0, &cfg);
        eprintln!(
            "rolling disk, 2 s {:?}: {rows} rows, E0 = {e0:.6}, relative energy drift {drift:e}, state ranges {range:.3?}",
            cfg.method
        );
        assert!(drift < bound, "{:?}: energy drift {drift:e}", cfg.method);
        assert!(range[1] > 1e-3, "the disk's lean changes: {range:?}");
        assert!(
            range[3] > 0.05 && range[4] > 0.05,
            "the contact point moves: {range:?}"
        );
    }
    // the output contact_velocity is the kinematics of q4 and q5
    let k = info.output_index("contact_velocity").unwrap();
    let p = info.defaults();
    let mut rng = Rng(0x5EED_0D15);
    for _ in 0..20 {
        let x: [f64; 8] = std::array::from_fn(|i| match i {
            1 => rng.uniform(-1.0, 1.0),
            0..=4 => rng.uniform(-3.0, 3.0),
            _ => rng.uniform(-10.0, 10.0),
        });
        let xd = sys.xdot(&x, &p, &[]);
        let mut cv = [f64::NAN; 2];
        sys.output(k, &x, &p, &[], &mut cv);
        assert!(rel_err(&cv, &xd[3..5]) < 1e-15, "{cv:?} vs {:?}", &xd[3..5]);
    }
}

// ---------------------------------------------------------------------------
// the rolling disk's published upright stability
// ---------------------------------------------------------------------------

/// c of θ̈ = −c θ from the disk's equations on the tape: the lean subsystem
/// z = (θ, θ̇, ψ̇) linearized by central differences at upright rolling with
/// spin Ω; with ż = A z, det(λ − A) = λ³ − tr(A) λ² + c λ − det(A).
/// Returns (c, tr A, det A).
fn lean_stiffness(sys: &TapeSystem<8>, p: &[f64], spin: f64) -> (f64, f64, f64) {
    let base = [0.3, 0.0, 0.7, 1.0, -2.0, 0.0, 0.0, spin];
    // state indices of θ = q2, θ̇ = u2, ψ̇ = u1 and their derivatives in xdot
    let idx = [1usize, 6, 5];
    let h = 1e-6;
    let mut a = nalgebra::Matrix3::<f64>::zeros();
    for (j, &sj) in idx.iter().enumerate() {
        let (mut xp, mut xm) = (base, base);
        xp[sj] += h;
        xm[sj] -= h;
        let (fp, fm) = (sys.xdot(&xp, p, &[]), sys.xdot(&xm, p, &[]));
        for (i, &si) in idx.iter().enumerate() {
            a[(i, j)] = (fp[si] - fm[si]) / (2.0 * h);
        }
    }
    // the sum of the principal 2×2 minors: (tr(A)² − tr(A²)) / 2
    let trace = a.trace();
    let minors = 0.5 * (trace * trace - (a * a).trace());
    (minors, trace, a.determinant())
}

/// Published result: straight, upright rolling at spin Ω is stable when
/// Ω² > m g r I / (J (J + m r²)), with J the axial and I the diametral central
/// moment of inertia; for a uniform thin disk (J = m r²/2, I = m r²/4) that is
/// Ω² > g / (3 r) (e.g. Neimark and Fufaev, *Dynamics of Nonholonomic
/// Systems*; O'Reilly, Nonlinear Dynamics 10 (1996)). Linearized about that
/// motion, the lean θ obeys θ̈ = −c θ with
/// c = (J (J + m r²) Ω² / I − m g r) / (I + m r²).
#[test]
fn rolling_disk_upright_stability_matches_the_published_condition() {
    let model = systems::rolling_disk().unwrap();
    let sys = tape::<8>(&model);
    let info = sys.info();
    let p = info.defaults();
    let (m, g, r) = (
        p[param_index(&info, "m")],
        p[param_index(&info, "g")],
        p[param_index(&info, "r")],
    );
    assert_eq!((m, g, r), (0.5, 9.81, 0.1));
    let (j, i) = (m * r * r / 2.0, m * r * r / 4.0);
    let critical = (g / (3.0 * r)).sqrt();
    // the general formula reduces to g / (3 r) for the uniform disk
    assert!(((m * g * r * i / (j * (j + m * r * r))).sqrt() - critical).abs() < 1e-12);
    for factor in [0.5, 0.9, 1.1, 2.0, 5.0] {
        let spin = factor * critical;
        let (c, trace, det) = lean_stiffness(&sys, &p, spin);
        let want = (j * (j + m * r * r) * spin * spin / i - m * g * r) / (i + m * r * r);
        eprintln!(
            "spin {factor} x critical: c = {c:.9}, published {want:.9}, trace {trace:.1e}, det {det:.1e}"
        );
        assert!(
            (c - want).abs() < 1e-6 * want.abs().max(1.0),
            "spin {spin}: c = {c}, published {want}"
        );
        assert!(
            trace.abs() < 1e-6 && det.abs() < 1e-6,
            "tr {trace}, det {det}"
        );
        assert_eq!(
            c > 0.0,
            factor > 1.0,
            "stable exactly above the critical spin"
        );
    }
}

// ---------------------------------------------------------------------------
// the emitted LDLᵀ: looped and unrolled
// ---------------------------------------------------------------------------

/// Random state of `model`: coordinates in [−π, π], speeds in [−3, 3].
fn random_state<const N: usize>(rng: &mut Rng, nq: usize) -> [f64; N] {
    std::array::from_fn(|k| {
        if k < nq {
            rng.uniform(-std::f64::consts::PI, std::f64::consts::PI)
        } else {
            rng.uniform(-3.0, 3.0)
        }
    })
}

/// The tape's ẋ against linalg's solve of its own mass matrix and forcing,
/// and the residual M u̇ − f; returns the worst residual.
fn check_solve<const N: usize>(model: &Model, seed: u64) -> f64 {
    let sys = tape::<N>(model);
    let info = sys.info();
    let (nq, nu) = (info.n_coordinates, info.n_speeds());
    let p = info.defaults();
    let inp: Vec<f64> = info.inputs.iter().map(|_| 1.7).collect();
    let mut rng = Rng(seed);
    let mut worst = 0.0f64;
    for _ in 0..50 {
        let x = random_state::<N>(&mut rng, nq);
        let xd = sys.xdot(&x, &p, &inp);
        let mut mm = vec![f64::NAN; nu * nu];
        let mut f = vec![f64::NAN; nu];
        sys.mass_matrix(&x, &p, &inp, &mut mm);
        sys.forcing(&x, &p, &inp, &mut f);
        for r in 0..nu {
            for c in 0..nu {
                assert_eq!(mm[r * nu + c], mm[c * nu + r], "M symmetric");
            }
        }
        let upper: Vec<f64> = (0..nu)
            .flat_map(|r| (r..nu).map(move |c| (r, c)))
            .map(|(r, c)| mm[r * nu + c])
            .collect();
        let mut ud = vec![f64::NAN; nu];
        assert!(linalg::solve_spd_upper(nu, &upper, &f, &mut ud));
        assert!(rel_err(&xd[nq..], &ud) < 1e-15);
        // M u̇ = f, measured against the size of the terms
        let mut scale = f.iter().map(|v| v.abs()).fold(0.0, f64::max);
        let mut res = 0.0f64;
        for r in 0..nu {
            let mut s = -f[r];
            for c in 0..nu {
                s += mm[r * nu + c] * xd[nq + c];
                scale = scale.max((mm[r * nu + c] * xd[nq + c]).abs());
            }
            res = res.max(s.abs());
        }
        let rel = res / scale;
        worst = worst.max(rel);
        assert!(rel < 1e-13, "{}: residual {rel:e} at {x:?}", info.name);
    }
    worst
}

#[test]
fn looped_and_unrolled_ldlt_emit_valid_rust_and_the_tape_solve_agrees_with_linalg() {
    let models = [
        systems::pendulum(1).unwrap(),
        systems::pendulum(3).unwrap(),
        systems::pendulum(4).unwrap(),
        systems::rolling_disk().unwrap(),
    ];
    for model in &models {
        let tapes = model.tapes().unwrap();
        let nu = model.n_speeds();
        let emit = |unroll_max| {
            let opts = EmitOptions {
                unroll_max,
                ..EmitOptions::runtime()
            };
            emit_model(model, &tapes, &opts)
        };
        let unrolled = emit(None);
        let small = emit(Some(2));
        let looped = emit(Some(0));
        let text = |c: &kanegen_codegen::emit::ModelCode| file_text(&c.items, &model.name);
        let (tu, ts, tl) = (text(&unrolled), text(&small), text(&looped));
        for t in [&tu, &ts, &tl] {
            assert_eq!(kanegen_codegen::emit::parse_check(t), Ok(()), "{t}");
            assert!(t.contains("pub fn xdot("));
            assert!(t.contains("pub fn mass_matrix("));
        }
        let is_looped = |t: &str| t.contains("let mut a: [[f64;") && t.contains("for j in 0..");
        assert!(!is_looped(&tu), "{}: default unrolls {nu}x{nu}", model.name);
        assert!(is_looped(&tl), "{}: unroll_max 0 loops", model.name);
        assert_eq!(is_looped(&ts), nu > 2, "{}: unroll_max 2", model.name);
        assert!(tl.contains(&format!("let mut b: [f64; {nu}]")));
        // only xdot's solve differs
        assert_eq!(
            unrolled.xdot_unrolled.to_string(),
            looped.xdot_unrolled.to_string()
        );
        let strip_xdot = |t: &str| {
            let start = t.find("pub fn xdot(").unwrap();
            let end = t.find("pub fn mass_matrix(").unwrap();
            format!("{}{}", &t[..start], &t[end..])
        };
        assert_eq!(strip_xdot(&tu), strip_xdot(&tl), "{}", model.name);
    }
    let r1 = check_solve::<4>(&models[0], 11);
    let r3 = check_solve::<8>(&models[1], 13);
    let r4 = check_solve::<10>(&models[2], 17);
    let rd = check_solve::<8>(&models[3], 19);
    eprintln!(
        "tape solve residual |M u̇ − f| / scale: pendulum 1 {r1:e}, 3 {r3:e}, 4 {r4:e}, rolling disk {rd:e}"
    );
}

#[test]
fn tape_xdot_is_nan_when_the_mass_matrix_is_not_positive_definite() {
    let model = systems::pendulum(2).unwrap();
    let sys = tape::<6>(&model);
    let info = sys.info();
    let x = [0.1, 0.2, -0.3, 0.4, -0.5, 0.6];
    for (name, v) in [("m2", 0.0), ("m1", -1.0), ("m0", -5.0)] {
        let mut p = info.defaults();
        p[param_index(&info, name)] = v;
        let xd = sys.xdot(&x, &p, &[0.0]);
        assert!(xd.iter().all(|v| v.is_nan()), "{name} = {v}: {xd:?}");
    }
    // wrong lengths give NaN, not a panic
    assert!(sys.xdot(&x, &[1.0], &[0.0]).iter().all(|v| v.is_nan()));
    assert!(
        sys.xdot(&x, &info.defaults(), &[])
            .iter()
            .all(|v| v.is_nan())
    );
}

// ---------------------------------------------------------------------------
// typed errors for bad declarations
// ---------------------------------------------------------------------------

/// The mass on a spring of the model module's example, as a builder with
/// nothing declared yet: x'' = (F − k x) / m, symbols x, v, m, k, F.
fn spring() -> ModelBuilder {
    let mut g = Graph::new();
    let (q, u) = (g.symbol("x"), g.symbol("v"));
    let (m, k, force) = (g.var("m"), g.var("k"), g.var("F"));
    let (qe, ue, zero) = (g.sym(q), g.sym(u), g.num(0.0));
    let fr = Frames::new("N");
    let n = fr.root();
    let vel = Vector::new(n, [ue, zero, zero]);
    let kx = g.mul(k, qe);
    let spring = g.sub(force, kx);
    let sys = kane::System {
        coordinates: vec![q],
        speeds: vec![u],
        kinematics: vec![(q, ue)],
        bodies: vec![Body {
            name: "mass".into(),
            mass: m,
            velocity: vel.clone(),
            angular_velocity: Vector::zero(),
            inertia: None,
        }],
        loads: vec![Load::Force {
            velocity: vel,
            force: Vector::new(n, [spring, zero, zero]),
        }],
        ..Default::default()
    };
    let eq = kane::derive(&mut g, &fr, &sys).unwrap();
    Model::builder("spring", g, &sys, &eq)
}

#[test]
fn bad_declarations_give_typed_errors() {
    // the complete declaration builds
    let ok = spring()
        .param("m", 2.0, "kg", "mass")
        .param("k", 8.0, "N/m", "stiffness")
        .input("F", 0.0, "N", "force")
        .build()
        .unwrap();
    assert_eq!(ok.state_names(), ["x", "v"]);

    // an expression uses a symbol that is not declared
    let e = spring()
        .param("m", 2.0, "kg", "mass")
        .input("F", 0.0, "N", "force")
        .build()
        .unwrap_err();
    assert_eq!(
        e,
        BuildError::Unbound {
            place: "the forcing vector".into(),
            symbol: "k".into()
        }
    );
    let e = spring()
        .param("k", 8.0, "N/m", "stiffness")
        .input("F", 0.0, "N", "force")
        .build()
        .unwrap_err();
    assert_eq!(
        e,
        BuildError::Unbound {
            place: "the mass matrix".into(),
            symbol: "m".into()
        }
    );
    // ... in an output
    let mut b = spring()
        .param("m", 2.0, "kg", "mass")
        .param("k", 8.0, "N/m", "stiffness")
        .input("F", 0.0, "N", "force");
    let c = b.graph().var("c");
    let e = b.output("damping", "c", &[c]).build().unwrap_err();
    assert_eq!(
        e,
        BuildError::Unbound {
            place: "output `damping`".into(),
            symbol: "c".into()
        }
    );
    assert!(e.to_string().contains("declare it with .param or .input"));

    // a declaration names a symbol the graph does not have
    let e = spring()
        .param("mass", 2.0, "kg", "mass")
        .build()
        .unwrap_err();
    assert_eq!(e, BuildError::UnknownSymbol("mass".into()));

    // the same name twice, a parameter that is also an input, a state as a
    // parameter, an output twice
    let e = spring()
        .param("m", 2.0, "kg", "mass")
        .param("m", 3.0, "kg", "mass")
        .build()
        .unwrap_err();
    assert_eq!(e, BuildError::Duplicate("m".into()));
    let e = spring()
        .param("F", 2.0, "N", "force")
        .input("F", 0.0, "N", "force")
        .build()
        .unwrap_err();
    assert_eq!(e, BuildError::Duplicate("F".into()));
    let e = spring()
        .param("x", 2.0, "m", "position")
        .build()
        .unwrap_err();
    assert_eq!(e, BuildError::Duplicate("x".into()));
    let mut b = spring()
        .param("m", 2.0, "kg", "mass")
        .param("k", 8.0, "N/m", "stiffness")
        .input("F", 0.0, "N", "force");
    let x = b.graph().var("x");
    let e = b
        .output("position", "x", &[x])
        .output("position", "x again", &[x])
        .build()
        .unwrap_err();
    assert_eq!(e, BuildError::Duplicate("position".into()));

    // outputs need snake-case identifiers the emitted module does not use
    for (name, why) in [
        ("xdot", "the emitted module uses it"),
        ("mass_matrix", "the emitted module uses it"),
        ("Energy", "expected a snake-case Rust identifier"),
        ("two words", "expected a snake-case Rust identifier"),
        ("fn", "expected a snake-case Rust identifier"),
    ] {
        let mut b = spring()
            .param("m", 2.0, "kg", "mass")
            .param("k", 8.0, "N/m", "stiffness")
            .input("F", 0.0, "N", "force");
        let x = b.graph().var("x");
        let e = b.output(name, "", &[x]).build().unwrap_err();
        assert_eq!(
            e,
            BuildError::BadName {
                name: name.into(),
                what: "an output",
                why
            }
        );
    }

    // a non-finite default
    let e = spring()
        .param("m", f64::NAN, "kg", "mass")
        .build()
        .unwrap_err();
    assert_eq!(e, BuildError::NonFiniteDefault("m".into()));

    // a tape system of the wrong size
    let e = TapeSystem::<3>::new(&ok).unwrap_err();
    assert_eq!(
        e,
        TapeSystemError::StateSize {
            got: 2,
            expected: 3
        }
    );
}

/// The domains declared with the model reach the runtime's one check:
/// `SystemInfo::check_params` on the tape and compiled systems, the sweep
/// ranges (`check_range`), the top (`TopParams::check`) and the friction
/// coefficients, all with the same message.
#[test]
fn declared_domains_are_checked_with_one_message() {
    use kanegen_codegen::model::Domain;
    use kanegen_runtime::system::{check_range, check_value};
    let m = spring()
        .param_in("m", 2.0, "kg", "mass", Domain::Positive)
        .param("k", 8.0, "N/m", "stiffness")
        .input("F", 0.0, "N", "force")
        .build()
        .unwrap();
    let info = TapeSystem::<2>::new(&m).unwrap().info();
    assert_eq!(info.param_domain("m"), Some(Domain::Positive));
    assert_eq!(info.param_domain("k"), Some(Domain::Any));
    assert_eq!(info.inputs[0].domain, Domain::Any);
    assert!(info.check_params(&[1.0, -8.0]).is_ok());
    let e = info.check_params(&[0.0, 8.0]).unwrap_err();
    assert_eq!(e.to_string(), "m = 0 is outside its domain (positive)");

    // ranges: a grid's ends, a sampled range [lo, hi)
    let half_pi = std::f64::consts::FRAC_PI_2;
    let tilt = Domain::Open(-half_pi, half_pi);
    assert!(check_range("lambda", tilt, 0.0, half_pi, true).is_ok());
    assert_eq!(
        check_range("lambda", tilt, 0.0, half_pi, false)
            .unwrap_err()
            .value,
        half_pi
    );
    assert_eq!(
        check_range("I1", Domain::Positive, -1.0, 1.0, true)
            .unwrap_err()
            .to_string(),
        "I1 = -1 is outside its domain (positive)"
    );
    assert!(check_value("g", Domain::Any, -981.0).is_ok());

    // a built-in model's declaration (its compiled info equals the tape's:
    // tests/systems.rs compares them)
    let disk = systems::rolling_disk().unwrap();
    let on_tape = TapeSystem::<8>::new(&disk).unwrap().info();
    assert_eq!(
        on_tape
            .check_params(&[0.5, 9.81, -0.1])
            .unwrap_err()
            .to_string(),
        "r = -0.1 is outside its domain (positive)"
    );

    // the top and the friction coefficients
    let mut p = kanegen_runtime::TopParams::paper();
    assert!(p.check().is_ok());
    p.r2 = 0.0;
    assert!(
        p.check().is_ok(),
        "r2 = 0: the mass centre at the tip's centre"
    );
    // r2 of either sign (a tippe top has its mass centre below the tip's
    // centre); the other lengths and the moments stay positive
    p.r2 = -1.0;
    assert!(p.check().is_ok(), "r2 = -1: the mass centre below R");
    p.i1 = -1.0;
    assert_eq!(
        p.check().unwrap_err().to_string(),
        "I1 = -1 is outside its domain (positive)"
    );
    use kanegen_runtime::coulomb::Friction;
    assert!(
        Friction {
            mu_s: 0.3,
            mu_k: 0.3
        }
        .check()
        .is_ok()
    );
    assert_eq!(
        Friction {
            mu_s: -1.0,
            mu_k: 0.0
        }
        .check()
        .unwrap_err()
        .to_string(),
        "mu_s = -1 is outside its domain (positive)"
    );
    assert_eq!(
        Friction {
            mu_s: 0.3,
            mu_k: 0.5
        }
        .check()
        .unwrap_err()
        .to_string(),
        "mu_k = 0.5 is outside its domain (within [0, 0.3])"
    );
}
