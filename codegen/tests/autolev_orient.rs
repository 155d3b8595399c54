//! Orientation by a direction cosine matrix in a model file (`N_A =
//! [...]`): a double pendulum whose second link is oriented by its DCM
//! moves as the same file with `SIMPROT` (xdot at seeded random states),
//! and matrices that are no rotation, or a frame oriented twice, are
//! errors with line:column.

use kanegen_codegen::autolev;

const SIMPROT: &str = "\
NEWTONIAN N
FRAMES A, B
MOTIONVARIABLES' Q1', Q2', U1', U2'
CONSTANTS L, M, G
SIMPROT(N, A, 3, Q1)
SIMPROT(A, B, 3, Q2)
POINT O
PARTICLES P, R
P_O_P> = L*A1>
P_P_R> = L*B1>
V_O_N> = 0>
V2PTS(N, A, O, P)
V2PTS(N, B, P, R)
MASS P = M, R = M
Q1' = U1
Q2' = U2
GRAVITY(G*N1>)
ZERO = FR() + FRSTAR()
KANE()
INPUT M = 1, L = 1.5, G = 9.81
";

fn dcm_file() -> String {
    SIMPROT.replace(
        "SIMPROT(A, B, 3, Q2)",
        "A_B = [COS(Q2), -SIN(Q2), 0; SIN(Q2), COS(Q2), 0; 0, 0, 1]",
    )
}

#[test]
fn a_frame_oriented_by_its_dcm_moves_as_by_simprot() {
    let a = autolev::read(SIMPROT).unwrap_or_else(|e| panic!("{e}"));
    let b = autolev::read(&dcm_file()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(a.model.state_names(), b.model.state_names());
    let (ta, tb) = (a.model.tapes().unwrap(), b.model.tapes().unwrap());
    let mut seed = 12345u64;
    let mut rnd = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 6.0 - 3.0
    };
    let mut worst = 0.0f64;
    for _ in 0..20 {
        let x: Vec<f64> = (0..4).map(|_| rnd()).collect();
        let xa = ta.xdot(&x, &a.model.defaults(), &[]).unwrap();
        let xb = tb.xdot(&x, &b.model.defaults(), &[]).unwrap();
        for (p, q) in xa.iter().zip(&xb) {
            worst = worst.max((p - q).abs() / p.abs().max(1.0));
        }
    }
    eprintln!("DCM vs SIMPROT, xdot at 20 random states: {worst:e}");
    assert!(worst < 1e-12, "{worst:e}");
}

#[test]
fn a_matrix_that_is_no_rotation_is_an_error() {
    let bad = dcm_file().replace(
        "SIN(Q2), COS(Q2), 0; 0, 0, 1]",
        "SIN(Q2), COS(Q2), 0; 0, 0, 2]",
    );
    let e = autolev::read(&bad).expect_err("not a rotation");
    let t = e.to_string();
    assert!(
        t.starts_with("6:7: `A_B` is not a rotation matrix (its columns are not orthonormal"),
        "{t}"
    );
    let refl = dcm_file().replace("0, 0, 1]", "0, 0, -1]");
    let t = autolev::read(&refl).expect_err("a reflection").to_string();
    assert!(t.contains("a reflection"), "{t}");
    let small = dcm_file().replace("; 0, 0, 1]", "]");
    let t = autolev::read(&small).expect_err("2×3").to_string();
    assert!(
        t.starts_with("6:7: a direction cosine matrix is 3×3"),
        "{t}"
    );
    assert!(t.contains("got 2×3"), "{t}");
    let twice = SIMPROT.replace(
        "SIMPROT(A, B, 3, Q2)",
        "SIMPROT(A, B, 3, Q2)\nA_B = [1, 0, 0; 0, 1, 0; 0, 0, 1]",
    );
    let t = autolev::read(&twice)
        .expect_err("oriented twice")
        .to_string();
    assert!(t.contains("`B` is already oriented"), "{t}");
}
