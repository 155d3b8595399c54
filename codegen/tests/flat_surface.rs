//! The generated equations for h = 0 against the paper's printed flat-surface
//! equations (24)-(28), at 100 random states.

use kanegen_codegen::top::{PAPER_PARAMS, model_on};

use kanegen_codegen::sample::Rng;

/// Eqs. (26), (27), (28) as printed: each returns (value, scale), where scale
/// is the sum of the magnitudes of the printed top-level terms.
fn paper_flat(p: &[f64; 6], x: &[f64; 8], ud: &[f64; 3]) -> [(f64, f64); 3] {
    let [m, g, r1, r2, i1, i3] = *p;
    let (q3, q4, u3, u4, u5) = (x[2], x[3], x[5], x[6], x[7]);
    let (d3, d4, d5) = (ud[0], ud[1], ud[2]);
    let (s3, c3, s4, c4) = (q3.sin(), q3.cos(), q4.sin(), q4.cos());
    // recurring groups of the printed equations
    let a = u3 * u3 * c3 * c4 + u4 * u4 * c3 * c4 + c4 * d3 * s3 + c3 * d4 * s4
        - 2.0 * u3 * u4 * s3 * s4;
    let b = -(r1 * (u4 * u5 * c4 + d3 + d5 * s4))
        + r2 * (-(c3 * c4 * d3)
            + u3 * u3 * c4 * s3
            + u4 * u4 * c4 * s3
            + 2.0 * u3 * u4 * c3 * s4
            + d4 * s3 * s4);
    let c = r2 * c4 * d4 - r2 * u4 * u4 * s4
        + r1 * (-(u3 * u5 * c3 * c4) + c3 * d4 - u3 * u4 * s3 - c4 * d5 * s3 + u4 * u5 * s3 * s4);
    let sum = |t: &[f64]| {
        (
            t.iter().sum::<f64>(),
            t.iter().map(|v| v.abs()).sum::<f64>(),
        )
    };
    let e26 = sum(&[
        g * m * r2 * c4 * s3,
        -c4 * (i3 * u4 * u5 + i1 * c4 * d3 - 2.0 * i1 * u3 * u4 * s4 + i3 * u3 * u4 * s4),
        -i3 * s4 * (u3 * u4 * c4 + d5 + d3 * s4),
        -m * r2 * r2 * c4 * s3 * a,
        -m * (-r1 - r2 * c3 * c4) * b,
    ]);
    let e27 = sum(&[
        i1 * u3 * u5 * c4,
        -i1 * u3 * u5 * c4.powi(3),
        i3 * u3 * u5 * c4.powi(3),
        -i1 * d4,
        g * m * r2 * c3 * s4,
        (-i1 + i3) * u3 * u5 * c4 * s4 * s4,
        -m * r2 * r2 * c3 * s4 * a,
        -m * (r1 * c3 + r2 * c4) * c,
        -m * r2 * s3 * s4 * b,
        ((-i1 + i3) * u3 * u3 * (2.0 * q4).sin()) / 2.0,
    ]);
    let e28 = sum(&[
        -(i3 * (u3 * u4 * c4 + d5 + d3 * s4)),
        m * r1 * c4 * s3 * c,
        m * r1 * s4 * b,
    ]);
    [e26, e27, e28]
}

#[test]
fn flat_surface_matches_eqs_24_to_28() {
    let model = model_on("flat").unwrap().tapes().unwrap();
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let p = PAPER_PARAMS;
    let mut worst = [0.0f64; 5];
    for _ in 0..100 {
        let x = [
            rng.uniform(-3.0, 3.0),
            rng.uniform(-3.0, 3.0),
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
            rng.uniform(-3.0, 3.0),
            rng.uniform(-20.0, 20.0),
            rng.uniform(-20.0, 20.0),
            rng.uniform(-300.0, 300.0),
        ];
        let xd = model.xdot(&x, &p, &[0.0]).unwrap();
        // (24), (25)
        let (r1, q3, q4, u3, u4, u5) = (p[2], x[2], x[3], x[5], x[6], x[7]);
        let q1d = r1 * u4 * q3.cos() - r1 * u5 * q4.cos() * q3.sin();
        let q2d = -(r1 * u3) - r1 * u5 * q4.sin();
        let scale = r1 * (u3.abs() + u4.abs() + u5.abs());
        worst[0] = worst[0].max((xd[0] - q1d).abs() / scale);
        worst[1] = worst[1].max((xd[1] - q2d).abs() / scale);
        for (k, (v, s)) in paper_flat(&p, &x, &[xd[5], xd[6], xd[7]])
            .iter()
            .enumerate()
        {
            worst[2 + k] = worst[2 + k].max(v.abs() / s);
        }
    }
    eprintln!("worst relative residuals (24) (25) (26) (27) (28): {worst:?}");
    for (k, w) in worst.iter().enumerate() {
        assert!(*w < 1e-10, "eq. ({}) residual {w}", 24 + k);
    }
}
