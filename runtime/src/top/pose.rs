//! Where the top's points are at a state: the tip centre R, the contact
//! point P, the mass centre M, the body's orientation and its tilt: the
//! kinematics the 3D view draws (`kanegen view`, `simulate --view`).
//!
//! The surface h(x, y) is the height of the tip centre (eq. 4: R = (q1,
//! q2, h(q1, q2))); the tip of radius r1 touches the surface at P = R − r1
//! n with n the unit normal (eqs. 2-3, 8); the body's frame is C_E = R1(q3)
//! R2(q4) R3(q5) (the paper's 1-2-3 rotations) and the mass centre is r2
//! along its symmetry axis e3 from R (eq. 12).

use crate::models::{TopModel, TopParams};

/// The tip centre's unit normal n (eq. 3) from ∂h/∂x, ∂h/∂y; straight up
/// where they are not finite.
pub fn normal(hx: f64, hy: f64) -> [f64; 3] {
    if !(hx.is_finite() && hy.is_finite()) {
        return [0.0, 0.0, 1.0];
    }
    let s = (1.0 + hx * hx + hy * hy).sqrt();
    [-hx / s, -hy / s, 1.0 / s]
}

/// The contact point P = R − r1 n below the tip centre at (x, y).
pub fn contact_point<M: TopModel + ?Sized>(model: &M, r1: f64, x: f64, y: f64) -> [f64; 3] {
    let s = model.surface(x, y);
    let n = normal(s.hx, s.hy);
    [x - r1 * n[0], y - r1 * n[1], s.h - r1 * n[2]]
}

/// C_E = R1(q3) R2(q4) R3(q5), row-major: column k is e_k on C's basis.
pub fn orientation(q3: f64, q4: f64, q5: f64) -> [[f64; 3]; 3] {
    let (s3, c3) = q3.sin_cos();
    let (s4, c4) = q4.sin_cos();
    let (s5, c5) = q5.sin_cos();
    [
        [c4 * c5, -c4 * s5, s4],
        [c3 * s5 + s3 * s4 * c5, c3 * c5 - s3 * s4 * s5, -s3 * c4],
        [s3 * s5 - c3 * s4 * c5, s3 * c5 + c3 * s4 * s5, c3 * c4],
    ]
}

/// The tilt of the symmetry axis from the vertical, acos(cos q3 cos q4),
/// radians (the quantity the fall limit bounds).
pub fn tilt(q3: f64, q4: f64) -> f64 {
    (q3.cos() * q4.cos()).clamp(-1.0, 1.0).acos()
}

/// The top's points and frame at one state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// The tip centre R = (q1, q2, h(q1, q2)).
    pub tip: [f64; 3],
    /// The contact point P = R − r1 n.
    pub contact: [f64; 3],
    /// The mass centre M = R + r2 e3.
    pub mass_centre: [f64; 3],
    /// C_E (see [`orientation`]).
    pub orientation: [[f64; 3]; 3],
    /// acos(cos q3 cos q4), radians.
    pub tilt: f64,
}

/// The pose of the top `model` with parameters `p` at the state `x`.
pub fn pose<M: TopModel + ?Sized>(model: &M, p: &TopParams, x: &[f64; 8]) -> Pose {
    let h = model.surface(x[0], x[1]).h;
    let tip = [x[0], x[1], h];
    let c = orientation(x[2], x[3], x[4]);
    let e3 = [c[0][2], c[1][2], c[2][2]];
    Pose {
        tip,
        contact: contact_point(model, p.r1, x[0], x[1]),
        mass_centre: std::array::from_fn(|k| tip[k] + p.r2 * e3[k]),
        orientation: c,
        tilt: tilt(x[2], x[3]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    }

    /// The points against the model's own equations: at rest its energy
    /// is all potential, m g z_M, with z_M from the symbolic frames; P is
    /// r1 from R along the normal of the surface's finite-difference
    /// slope; C_E is a rotation whose e3 makes the tilt with the vertical.
    #[test]
    fn the_pose_agrees_with_the_models_energy_and_the_surface() {
        let top =
            crate::Top::on_tape("0.05 * (x * x + y * y) + 0.01 * x * x * x").expect("derives");
        let p = TopParams::paper();
        for (k, x) in [
            [1.2, -0.4, 0.3, -0.2, 1.1, 0.0, 0.0, 0.0],
            [-0.7, 0.9, -0.5, 0.4, -2.0, 0.0, 0.0, 0.0],
            [0.0, 0.3, 1.0, 0.0, 0.5, 0.0, 0.0, 0.0],
        ]
        .iter()
        .enumerate()
        {
            let q = pose(&top, &p, x);
            let e = top.energy(x, &p);
            let pe = p.m * p.g * q.mass_centre[2];
            assert!((e - pe).abs() <= 1e-12 * e.abs(), "state {k}: {e} vs {pe}");
            let d = 1e-6;
            let h = |x: f64, y: f64| top.surface(x, y).h;
            let hx = (h(x[0] + d, x[1]) - h(x[0] - d, x[1])) / (2.0 * d);
            let hy = (h(x[0], x[1] + d) - h(x[0], x[1] - d)) / (2.0 * d);
            let n = normal(hx, hy);
            let rp: [f64; 3] = std::array::from_fn(|i| q.tip[i] - q.contact[i]);
            assert!((dot(rp, rp).sqrt() - p.r1).abs() < 1e-12);
            assert!((dot(rp, n) - p.r1).abs() < 1e-8, "state {k}: P not below R");
            let c = q.orientation;
            for i in 0..3 {
                for j in 0..3 {
                    let cij = dot([c[0][i], c[1][i], c[2][i]], [c[0][j], c[1][j], c[2][j]]);
                    assert!((cij - f64::from(u8::from(i == j))).abs() < 1e-14);
                }
            }
            assert!((q.tilt.cos() - c[2][2]).abs() < 1e-14);
        }
    }
}
