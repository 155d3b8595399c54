//! Hairer's own drivers for DOPRI5 and DOP853, reproduced to the digits of the Fortran codes' output.

use super::*;

/// Hairer's driver for DOPRI5 on the Arenstorf orbit (rtol = atol = 1e-7,
/// h0 = 1e-4, default controller); reference output of the Fortran code,
/// as run by cpmech/hwode (`examples/dopri5_aren.f`).
#[test]
#[allow(clippy::excessive_precision)]
fn dopri5_reproduces_hairer_arenstorf_run() {
    const MU: f64 = 0.012277471;
    let mut sys = |_t: f64, y: &[f64; 4]| {
        let mup = 1.0 - MU;
        let r1 = (y[0] + MU).powi(2) + y[1] * y[1];
        let r1 = r1 * r1.sqrt();
        let r2 = (y[0] - mup).powi(2) + y[1] * y[1];
        let r2 = r2 * r2.sqrt();
        Ok([
            y[2],
            y[3],
            y[0] + 2.0 * y[3] - mup * (y[0] + MU) / r1 - MU * (y[0] - mup) / r2,
            y[1] - 2.0 * y[2] - mup * y[1] / r1 - MU * y[1] / r2,
        ])
    };
    let x0 = [0.994, 0.0, 0.0, -2.00158510637908252240537862224];
    let t_end = 17.0652165601579625588917206249;
    let mut c = Config::new(Method::Dopri5, Tolerances::scalar(1e-7, 1e-7));
    c.h0 = Some(1e-4);
    c.output = Output::At((1..=17).map(f64::from).chain([t_end]).collect());
    let mut rows = Vec::new();
    let out = integrate(&mut sys, 0.0, x0, t_end, &c, &[], &mut |t, x| {
        rows.push((t, *x))
    })
    .unwrap();
    eprintln!("arenstorf dopri5: {:?}, final {:?}", out.stats, out.x);
    // Fortran: 238 steps, 217 accepted, 21 rejected, 1430 evaluations
    // (it always counts 2 for the start, we count 1 when h0 is given)
    assert_eq!((out.stats.accepted, out.stats.rejected), (217, 21));
    assert_eq!(out.stats.evaluations, 1429);
    let reference = [
        (
            1,
            [
                3.132838429324978E-01,
                3.480091155210374E-01,
                -1.042618215839560E+00,
                6.733839248384575E-01,
            ],
        ),
        (
            5,
            [
                2.268867961342928E-02,
                8.665401519108538E-01,
                -1.177361292733348E-01,
                -4.217863140456828E-01,
            ],
        ),
        (
            12,
            [
                1.314719824382037E-02,
                -8.385751955510712E-01,
                1.752757009860339E-01,
                -4.358668845307599E-01,
            ],
        ),
        (
            17,
            [
                9.413011551544933E-01,
                3.531669084568508E-02,
                6.983649876011137E-01,
                -1.853067154749635E-01,
            ],
        ),
        (
            18,
            [
                9.940021704030663E-01,
                9.040891036151961E-06,
                1.459758305600828E-03,
                -2.001245515834718E+00,
            ],
        ),
    ];
    for (i, want) in reference {
        let (t, got) = rows[i - 1];
        // same steps, so agreement to round-off; the last row is close to
        // a primary, where an ulp in t moves the velocity by ~1e-11
        let bound = if i == 18 { 1e-10 } else { 1e-12 };
        for j in 0..4 {
            assert!(
                (got[j] - want[j]).abs() < bound,
                "t = {t}, component {j}: {} vs {}",
                got[j],
                want[j]
            );
        }
    }
}

/// Hairer's driver for DOP853 on van der Pol, eps = 1e-3 (rtol = atol =
/// 1e-9, h0 = 1e-6); reference output of the Fortran code (cpmech/hwode
/// `examples/dop853_vdp.f`), dense output by `contd8` at 0.1, 0.2, ...
#[test]
#[allow(clippy::excessive_precision)]
fn dop853_reproduces_hairer_van_der_pol_run() {
    let mut sys = |_t: f64, y: &[f64; 2]| Ok([y[1], ((1.0 - y[0] * y[0]) * y[1] - y[0]) / 1e-3]);
    let mut c = Config::new(Method::Dop853, Tolerances::scalar(1e-9, 1e-9));
    c.h0 = Some(1e-6);
    c.output = Output::At((1..=19).map(|k| f64::from(k) * 0.1).chain([2.0]).collect());
    let mut rows = Vec::new();
    let out = integrate(&mut sys, 0.0, [2.0, 0.0], 2.0, &c, &[], &mut |t, x| {
        rows.push((t, *x))
    })
    .unwrap();
    eprintln!("van der Pol dop853: {:?}, final {:?}", out.stats, out.x);
    // Fortran: 1469 steps, 1348 accepted, 121 rejected, 21553 evaluations
    // (2 at the start + 11 per step + 1 + 3 dense stages per accepted
    // step). We book one start-up call fewer, and build the dense output
    // only for the 19 steps that hold an output time strictly inside:
    // the same steps, 3 x (1348 - 19) evaluations fewer.
    assert_eq!((out.stats.accepted, out.stats.rejected), (1348, 121));
    assert_eq!(out.stats.evaluations, 21553 - 1 - 3 * (1348 - 19));
    let reference = [
        (1, [1.931611417501184E+00, -7.070951240604973E-01]),
        (8, [1.102733648413240E+00, -4.482889108091831E+00]),
        (9, [-1.959570969570627E+00, 6.898639929483857E-01]),
        (16, [-1.227570508060995E+00, 2.379082947865465E+00]),
        (19, [1.843292936171062E+00, -7.685214701753735E-01]),
        (20, [1.763234540172087E+00, -8.356886819301910E-01]),
    ];
    for (i, want) in reference {
        let (t, got) = rows[i - 1];
        // same steps; round-off is amplified right after the fast transitions
        for j in 0..2 {
            assert!(
                (got[j] - want[j]).abs() < 1e-10 * want[j].abs().max(1.0),
                "t = {t}, component {j}: {} vs {}",
                got[j],
                want[j]
            );
        }
    }
}
