//! The tippe top (issue 27): the top in quaternion coordinates against the
//! paper's angles, Jellett's integral under every friction law, and the
//! inversion inside and outside the condition 1 − α < I1/I3 < 1 + α.
//! `cargo test -p kanegen-runtime --test tippe_top -- --nocapture`.

use kanegen_codegen::sliding::{self, outputs as so};
use kanegen_codegen::top::{self, Orientation};
use kanegen_runtime::coulomb::{self, Friction};
use kanegen_runtime::driver::{DriveConfig, SystemRow, SystemRun, simulate_system};
use kanegen_runtime::friction::{SmoothFriction, SmoothSliding};
use kanegen_runtime::integrate::{Method, Output};
use kanegen_runtime::orientation::{self, tilt_deg};
use kanegen_runtime::simulate::{NO_FALL_LIMIT, SimConfig};
use kanegen_runtime::{System, TapeSystem, Top, TopParams};

/// The column of output `name` in a row's outputs.
fn col<const N: usize, S: System<N>>(s: &S, name: &str) -> usize {
    let info = s.info();
    let k = info
        .outputs
        .iter()
        .position(|o| o.name == name)
        .expect(name);
    info.outputs[..k].iter().map(|o| o.len).sum()
}

fn run<const N: usize, S: System<N>>(
    s: &S,
    p: &TopParams,
    x0: [f64; N],
    duration: f64,
    rtol: f64,
    output: Output,
) -> Vec<SystemRow<N>> {
    let mut run = SystemRun::new(s);
    run.params = p.as_array().to_vec();
    let cfg = DriveConfig {
        method: Method::Dop853,
        rtol,
        atol: rtol,
        max_steps: 5_000_000,
        output,
    };
    let mut rows = Vec::new();
    simulate_system(&run, x0, duration, &cfg, &mut |r| rows.push(r)).expect("runs");
    rows
}

/// A tippe top: a sphere of radius 1.5 cm, the mass centre a = 0.3 cm below
/// its centre (α = 0.2, r2 = −a), m = 15 g, I3 = 13.5 g cm², I1 = ratio ×
/// I3 (the numbers of a toy; the condition depends on α and I1/I3 only).
fn tippe(ratio: f64) -> TopParams {
    TopParams {
        m: 15.0,
        g: 981.0,
        r1: 1.5,
        r2: -0.3,
        i1: ratio * 13.5,
        i3: 13.5,
    }
}

/// Both orientations give the same motion where both are valid: the
/// rolling top on the bowl from Table 2's Case 1 start, and the sliding
/// top on the flat surface under the smooth friction law, 1 s at rtol =
/// atol = 1e-12, compared at every 0.01 s: the tip centre, the body axes
/// (the direction cosines), the energy and Jellett's quantity agree to 1e-9.
#[test]
fn both_orientations_give_the_same_motion() {
    let grid: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
    let p = TopParams::paper();
    // rolling
    let e = TapeSystem::<8>::new(&top::model_on("bowl").unwrap()).unwrap();
    let q = TapeSystem::<9>::new(&top::model_on_with("bowl", Orientation::Quaternion).unwrap())
        .unwrap();
    assert_eq!(
        q.info().state,
        ["q1", "q2", "e0", "e1", "e2", "e3", "w1", "w2", "w3"]
    );
    let x0 = kanegen_runtime::cases::case(1).unwrap().x0;
    let re = run(&e, &p, x0, 1.0, 1e-12, Output::At(grid.clone()));
    let rq = run(
        &q,
        &p,
        orientation::rolling_to_quaternion(&x0),
        1.0,
        1e-12,
        Output::At(grid.clone()),
    );
    let worst = compare(&e, &re, &q, &rq, |r| [r.x[0], r.x[1]], |r| [r.x[0], r.x[1]]);
    println!("rolling, bowl, Case 1, 1 s: largest difference {worst:.2e}");
    assert!(worst < 1e-9, "{worst}");
    // sliding, smooth friction
    let law = SmoothFriction {
        mu: 0.3,
        v_eps: 1.0,
    };
    let se = SmoothSliding::new(
        TapeSystem::<10>::new(&sliding::model_on("flat").unwrap()).unwrap(),
        law,
    )
    .unwrap();
    let sq = SmoothSliding::new(
        TapeSystem::<11>::new(&sliding::model_on_with("flat", Orientation::Quaternion).unwrap())
            .unwrap(),
        law,
    )
    .unwrap();
    let pt = tippe(0.9);
    let x0 = [0.0, 0.0, 0.2, -0.1, 0.0, 5.0, -3.0, 1.0, 2.0, 150.0];
    let re = run(&se, &pt, x0, 1.0, 1e-12, Output::At(grid.clone()));
    let rq = run(
        &sq,
        &pt,
        orientation::sliding_to_quaternion(&x0),
        1.0,
        1e-12,
        Output::At(grid),
    );
    let worst = compare(
        &se,
        &re,
        &sq,
        &rq,
        |r| [r.x[0], r.x[1]],
        |r| [r.x[0], r.x[1]],
    );
    println!("sliding, flat, tippe top, 1 s: largest difference {worst:.2e}");
    assert!(worst < 1e-9, "{worst}");
}

/// The largest difference between two runs in position, axes, energy and
/// Jellett's quantity, each relative to its scale.
fn compare<const A: usize, const B: usize, SA: System<A>, SB: System<B>>(
    sa: &SA,
    ra: &[SystemRow<A>],
    sb: &SB,
    rb: &[SystemRow<B>],
    pa: impl Fn(&SystemRow<A>) -> [f64; 2],
    pb: impl Fn(&SystemRow<B>) -> [f64; 2],
) -> f64 {
    assert_eq!(ra.len(), rb.len());
    let (aa, ab) = (col(sa, "axes"), col(sb, "axes"));
    let (ea, eb) = (col(sa, "energy"), col(sb, "energy"));
    let (ja, jb) = (col(sa, "jellett"), col(sb, "jellett"));
    let (e0, j0) = (ra[0].outputs[ea].abs(), ra[0].outputs[ja].abs().max(1.0));
    let mut worst = 0.0f64;
    for (x, y) in ra.iter().zip(rb) {
        assert_eq!(x.t, y.t);
        let d = |u: f64, v: f64| (u - v).abs();
        for k in 0..2 {
            worst = worst.max(d(pa(x)[k], pb(y)[k]));
        }
        for k in 0..9 {
            worst = worst.max(d(x.outputs[aa + k], y.outputs[ab + k]));
        }
        worst = worst.max(d(x.outputs[ea], y.outputs[eb]) / e0);
        worst = worst.max(d(x.outputs[ja], y.outputs[jb]) / j0);
    }
    worst
}

/// Jellett's quantity on the flat surface is constant under any friction
/// at the contact (the torque of the contact force about M is along M − P),
/// with r2 of either sign: rolling (no slip), sliding (the smooth law) and
/// stick-slip (Coulomb with exact switches); the energy never rises with
/// friction. rtol = atol = 1e-11.
#[test]
fn jellett_is_conserved_by_every_friction_law() {
    let pt = tippe(0.9);
    let paper = TopParams::paper();
    // rolling, the paper's top (r2 > 0) and the tippe top (r2 < 0)
    let roll = TapeSystem::<8>::new(&top::model_on("flat").unwrap()).unwrap();
    let (ij, ie) = (col(&roll, "jellett"), col(&roll, "energy"));
    for (p, x0) in [
        (paper, [0.0, 0.0, 0.1, 0.05, 0.0, 0.0, 0.0, 200.0]),
        (pt, [0.0, 0.0, 0.3, 0.0, 0.0, 1.0, 0.0, 120.0]),
    ] {
        let rows = run(&roll, &p, x0, 2.0, 1e-11, Output::Steps);
        let j0 = rows[0].outputs[ij];
        let dj = rows
            .iter()
            .map(|r| (r.outputs[ij] - j0).abs())
            .fold(0.0, f64::max);
        let e0 = rows[0].outputs[ie];
        let de = rows
            .iter()
            .map(|r| (r.outputs[ie] - e0).abs())
            .fold(0.0, f64::max);
        println!(
            "rolling, r2 = {}: J0 = {j0:.6}, |dJ/J0| = {:.2e}, |dE/E0| = {:.2e}",
            p.r2,
            dj / j0.abs(),
            de / e0
        );
        assert!(dj < 1e-8 * j0.abs() && de < 1e-8 * e0);
    }
    // sliding under the smooth law (never switching to rolling)
    let law = SmoothFriction {
        mu: 0.3,
        v_eps: 0.01,
    };
    let slide = SmoothSliding::new(
        TapeSystem::<10>::new(&sliding::model_on("flat").unwrap()).unwrap(),
        law,
    )
    .unwrap();
    let (ij, ie) = (col(&slide, "jellett"), col(&slide, "energy"));
    let x0 = [0.0, 0.0, 0.3, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 120.0];
    let rows = run(&slide, &pt, x0, 2.0, 1e-11, Output::Steps);
    let j0 = rows[0].outputs[ij];
    let dj = rows
        .iter()
        .map(|r| (r.outputs[ij] - j0).abs())
        .fold(0.0, f64::max);
    let rise = rows
        .windows(2)
        .map(|w| w[1].outputs[ie] - w[0].outputs[ie])
        .fold(f64::MIN, f64::max);
    let e0 = rows[0].outputs[ie];
    let lost = e0 - rows.last().unwrap().outputs[ie];
    println!(
        "sliding (smooth): J0 = {j0:.6}, |dJ/J0| = {:.2e}, energy lost {lost:.1} erg of {e0:.1}, largest rise between rows {rise:.2e} erg",
        dj / j0.abs()
    );
    assert!(dj < 1e-8 * j0.abs(), "{dj}");
    assert!(lost > 1e-3 * e0, "friction dissipates: {lost}");
    assert!(rise < 1e-9 * e0, "{rise}");
    // stick-slip: Coulomb, exact switches, the paper's angles
    let rolling = Top::on_tape("flat").unwrap();
    let sliding10 = TapeSystem::<10>::new(&sliding::model_on("flat").unwrap()).unwrap();
    let cfg = SimConfig {
        params: pt,
        fall_limit_deg: NO_FALL_LIMIT,
        rtol: 1e-11,
        atol: 1e-11,
        ..SimConfig::default()
    };
    let fr = Friction {
        mu_s: 0.3,
        mu_k: 0.2,
    };
    let x0 = [0.0, 0.0, 0.3, 0.0, 0.0, 0.0, 30.0, 1.0, 0.0, 120.0];
    let tr = coulomb::simulate_coulomb_rows(&rolling, &sliding10, x0, 2.0, &cfg, fr).unwrap();
    let switches = tr.events.len();
    let jel = |x: &[f64; 10]| {
        let mut o = [0.0];
        sliding10.output(so::JELLETT, x, &pt.as_array(), &[0.0; 4], &mut o);
        o[0]
    };
    let j0 = jel(&tr.rows[0].x);
    let dj = tr
        .rows
        .iter()
        .map(|r| (jel(&r.x) - j0).abs())
        .fold(0.0, f64::max);
    let slid = tr.rows.iter().any(|r| r.sliding) && tr.rows.iter().any(|r| !r.sliding);
    let rise = tr
        .rows
        .windows(2)
        .map(|w| w[1].energy - w[0].energy)
        .fold(f64::MIN, f64::max);
    println!(
        "stick-slip (Coulomb): {switches} events, slid and rolled: {slid}, |dJ/J0| = {:.2e}, largest energy rise {rise:.2e} erg",
        dj / j0.abs()
    );
    assert!(slid, "{:?}", tr.events);
    let last = tr.rows.last().unwrap();
    let tilt_end = (last.x[2].cos() * last.x[3].cos()).acos().to_degrees();
    println!(
        "  events {:?}; at the end rolling: {}, tilt {tilt_end:.2} deg",
        tr.events.iter().map(|e| (e.kind, e.t)).collect::<Vec<_>>(),
        !last.sliding
    );
    assert!(dj < 1e-8 * j0.abs(), "{dj}");
    assert!(rise < 1e-9 * tr.energy0, "{rise}");
}

/// The tippe top inverts inside the condition 1 − α < I1/I3 < 1 + α
/// (α = a/R = 0.2) and does not outside it: from a tilt of 0.1 rad (5.7°),
/// spin 150 rad/s, μ = 0.2 (smooth law, v_ε = 1 cm/s), 10 s, the top in
/// quaternion coordinates. I1/I3 = 0.9 and 1.1 end upside down (tilt >
/// 150°); 0.7 (below 1 − α) stays near upright; 1.4 (above 1 + α) rises
/// but not over (a tilted end state, short of 150°). Jellett's quantity
/// holds to 1e-9 throughout.
#[test]
fn the_tippe_top_inverts_inside_the_condition_and_not_outside() {
    let law = SmoothFriction {
        mu: 0.2,
        v_eps: 1.0,
    };
    let s = SmoothSliding::new(
        TapeSystem::<11>::new(&sliding::model_on_with("flat", Orientation::Quaternion).unwrap())
            .unwrap(),
        law,
    )
    .unwrap();
    let (ia, ij, ifn) = (col(&s, "axes"), col(&s, "jellett"), col(&s, "normal_force"));
    for (ratio, inverts) in [(0.9, true), (1.1, true), (0.7, false), (1.4, false)] {
        let p = tippe(ratio);
        let x0 = orientation::sliding_to_quaternion(&[
            0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 150.0,
        ]);
        let rows = run(&s, &p, x0, 10.0, 1e-10, Output::Steps);
        let tilt = |r: &SystemRow<11>| tilt_deg(&std::array::from_fn(|k| r.outputs[ia + k]));
        let last = rows.last().unwrap();
        let j0 = rows[0].outputs[ij];
        let dj = rows
            .iter()
            .map(|r| (r.outputs[ij] - j0).abs())
            .fold(0.0, f64::max);
        let max_tilt = rows.iter().map(tilt).fold(0.0, f64::max);
        let min_fn = rows.iter().map(|r| r.outputs[ifn]).fold(f64::MAX, f64::min);
        println!(
            "I1/I3 = {ratio}: tilt {:.2} -> {:.2} deg (max {max_tilt:.2}), |dJ/J0| = {:.2e}, min Fn = {min_fn:.1} dyne, {} rows",
            tilt(&rows[0]),
            tilt(last),
            dj / j0.abs(),
            rows.len()
        );
        assert!(min_fn > 0.0, "the top stays on the surface");
        assert!(dj < 1e-9 * j0.abs(), "{dj}");
        if inverts {
            assert!(tilt(last) > 150.0, "{}", tilt(last));
        } else if ratio < 1.0 {
            assert!(max_tilt < 10.0, "{max_tilt}");
        } else {
            assert!(tilt(last) < 150.0 && tilt(last) > 30.0, "{}", tilt(last));
        }
    }
}
