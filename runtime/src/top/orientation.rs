//! The top's orientation in either description
//! (`kanegen_codegen::top::Orientation`): the paper's body-fixed 1-2-3
//! angles q3, q4, q5 with their rates u3, u4, u5, or the Euler parameters
//! e0..e3 of E in C with ω on E's basis (w1, w2, w3); conversions both
//! ways and the tilt.

/// The Euler parameters of the 1-2-3 rotations q3 (about c1), q4 (about the
/// new 2-axis), q5 (about the new 3-axis): the Hamilton product of the three
/// simple rotations' quaternions, in that order.
pub fn quaternion_from_angles(q3: f64, q4: f64, q5: f64) -> [f64; 4] {
    let (c1, s1) = ((q3 / 2.0).cos(), (q3 / 2.0).sin());
    let (c2, s2) = ((q4 / 2.0).cos(), (q4 / 2.0).sin());
    let (c3, s3) = ((q5 / 2.0).cos(), (q5 / 2.0).sin());
    // (c1 + s1 i)(c2 + s2 j) = (c1c2, s1c2, c1s2, s1s2), then (c3 + s3 k)
    let a = [c1 * c2, s1 * c2, c1 * s2, s1 * s2];
    [
        a[0] * c3 - a[3] * s3,
        a[1] * c3 + a[2] * s3,
        a[2] * c3 - a[1] * s3,
        a[3] * c3 + a[0] * s3,
    ]
}

/// ω on E's basis (w1, w2, w3) from the angles q4, q5 and their rates u3,
/// u4, u5: ω = u3 c′1 + u4 d2 + u5 e3.
pub fn omega_from_rates(q4: f64, q5: f64, u: [f64; 3]) -> [f64; 3] {
    let (c4, s4) = (q4.cos(), q4.sin());
    let (c5, s5) = (q5.cos(), q5.sin());
    // on D: (c4 u3, u4, s4 u3); then about d3 by q5
    let (dx, dy, dz) = (c4 * u[0], u[1], s4 * u[0]);
    [c5 * dx + s5 * dy, -s5 * dx + c5 * dy, dz + u[2]]
}

/// The state of the rolling top in quaternion coordinates (q1, q2, e0..e3,
/// w1, w2, w3) from its state in the paper's angles (q1..q5, u3, u4, u5).
pub fn rolling_to_quaternion(x: &[f64; 8]) -> [f64; 9] {
    let e = quaternion_from_angles(x[2], x[3], x[4]);
    let w = omega_from_rates(x[3], x[4], [x[5], x[6], x[7]]);
    [x[0], x[1], e[0], e[1], e[2], e[3], w[0], w[1], w[2]]
}

/// The state of the sliding top in quaternion coordinates (q1, q2, e0..e3,
/// u1, u2, w1, w2, w3) from its state in the paper's angles (q1..q5,
/// u1..u5).
pub fn sliding_to_quaternion(x: &[f64; 10]) -> [f64; 11] {
    let e = quaternion_from_angles(x[2], x[3], x[4]);
    let w = omega_from_rates(x[3], x[4], [x[7], x[8], x[9]]);
    [
        x[0], x[1], e[0], e[1], e[2], e[3], x[5], x[6], w[0], w[1], w[2],
    ]
}

/// The paper's angles (q3, q4, q5) from the body axes e1, e2, e3 on C's
/// basis (the models' `axes` output): `q4 = asin(e3·c1)` in [−90°, 90°],
/// `q3 = atan2(−e3·c2, e3·c3)`, `q5 = atan2(−e2·c1, e1·c1)`. `None` within
/// 1e-9 of q4 = ±90°, where q3 and q5 are not defined apart.
pub fn angles_from_axes(axes: &[f64; 9]) -> Option<[f64; 3]> {
    let s4 = axes[6].clamp(-1.0, 1.0);
    if 1.0 - s4.abs() < 1e-9 {
        return None;
    }
    Some([
        (-axes[7]).atan2(axes[8]),
        s4.asin(),
        (-axes[3]).atan2(axes[0]),
    ])
}

/// The tilt: the angle between e3 = d3 and the upward vertical c3, degrees
/// (0 upright, 180 upside down), from the `axes` output.
pub fn tilt_deg(axes: &[f64; 9]) -> f64 {
    axes[8].clamp(-1.0, 1.0).acos().to_degrees()
}

/// The direction cosines of the rotation the Euler parameters `e = (e0,
/// e1, e2, e3)` (e0 the scalar part, Hamilton's order) describe, at any
/// norm (divided by `e·e`, as the models' `quaternion_dcm`): the columns
/// are the body's axes on the parent's basis, so parent components = C ·
/// body components. `None` for `e = 0` or a non-finite `e`.
pub fn direction_cosines(e: &[f64; 4]) -> Option<[[f64; 3]; 3]> {
    let [e0, e1, e2, e3] = *e;
    let n = e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3;
    if !(n.is_finite() && n > 0.0) {
        return None;
    }
    let k = 1.0 / n;
    Some([
        [
            k * (e0 * e0 + e1 * e1 - e2 * e2 - e3 * e3),
            k * 2.0 * (e1 * e2 - e0 * e3),
            k * 2.0 * (e1 * e3 + e0 * e2),
        ],
        [
            k * 2.0 * (e1 * e2 + e0 * e3),
            k * (e0 * e0 - e1 * e1 + e2 * e2 - e3 * e3),
            k * 2.0 * (e2 * e3 - e0 * e1),
        ],
        [
            k * 2.0 * (e1 * e3 - e0 * e2),
            k * 2.0 * (e2 * e3 + e0 * e1),
            k * (e0 * e0 - e1 * e1 - e2 * e2 + e3 * e3),
        ],
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The conversions invert each other away from q4 = ±90°, checked
    /// through the direction cosines of the quaternion.
    #[test]
    fn angles_round_trip_through_the_quaternion() {
        for &(q3, q4, q5) in &[(0.3, -0.7, 2.0), (-2.5, 1.2, -0.4), (0.0, 0.0, 3.0)] {
            let e = quaternion_from_angles(q3, q4, q5);
            let n: f64 = e.iter().map(|v| v * v).sum();
            assert!((n - 1.0).abs() < 1e-15);
            // the columns of the direction cosine matrix: d1, d2, d3 on C
            let c = direction_cosines(&e).unwrap();
            let axes: [f64; 9] = std::array::from_fn(|k| c[k % 3][k / 3]);
            let a = angles_from_axes(&axes).unwrap();
            for (got, want) in a.iter().zip([q3, q4, q5]) {
                assert!((got - want).abs() < 1e-14, "{a:?} vs {q3} {q4} {q5}");
            }
            // C = R1(q3) R2(q4) R3(q5), the paper's rotations, at any norm
            let (s3, c3, s4, c4, s5, c5) =
                (q3.sin(), q3.cos(), q4.sin(), q4.cos(), q5.sin(), q5.cos());
            let want = [
                [c4 * c5, -c4 * s5, s4],
                [c3 * s5 + s3 * s4 * c5, c3 * c5 - s3 * s4 * s5, -s3 * c4],
                [s3 * s5 - c3 * s4 * c5, s3 * c5 + c3 * s4 * s5, c3 * c4],
            ];
            let scaled = direction_cosines(&e.map(|v| 2.5 * v)).unwrap();
            for i in 0..3 {
                for j in 0..3 {
                    assert!((c[i][j] - want[i][j]).abs() < 1e-15, "{c:?} vs {want:?}");
                    assert!((scaled[i][j] - want[i][j]).abs() < 1e-15);
                }
            }
            assert!(direction_cosines(&[0.0; 4]).is_none());
            assert!((tilt_deg(&axes) - (q3.cos() * q4.cos()).acos().to_degrees()).abs() < 1e-12);
        }
    }
}
