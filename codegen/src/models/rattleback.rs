//! The rattleback (Kane and Levinson, "Realistic mathematical modeling of
//! the rattleback", Int. J. Non-Linear Mechanics 17, 1982): a rigid body
//! whose surface near the contact is an ellipsoid in body axes, rolling
//! without slip on a horizontal plane, its principal axes of inertia
//! twisted against the ellipsoid's (the product of inertia `D`), oriented
//! by Euler parameters ([`Frames::orient_quaternion`]) so that no
//! orientation is singular.
//!
//! Frames and conventions (Kane and Levinson's): the Newtonian frame N has
//! n3 pointing **down** (gravity `g n3`), n1 and n2 horizontal. The body B
//! has its axes b1, b2, b3 along the ellipsoid's semi-axes `a`, `b`, `c`;
//! at rest b3 points down (`e = (1, 0, 0, 0)` is the body resting on its
//! lowest point). The ellipsoid's centre O is the origin of body
//! coordinates; the mass centre G is at `h b3` from O (towards the lowest
//! point: with the defaults, `c − h = 0.01 m` above it).
//!
//! The contact point P is the ellipsoid's lowest point, in closed form
//! ([`ellipsoid_lowest_point`]): with `μ` the downward vertical n3 on B's
//! basis and `Λ = diag(a², b², c²)`, `r_OP = Λ μ / √(μ·Λ μ)` (the point
//! whose outward normal is `μ`). Rolling without slip makes the body's
//! point at P still, so `v_G = ω × r_PG`: the mass centre's velocity is
//! written in the independent speeds directly (no dependent speeds), and
//! Kane's partial velocities are its derivatives. The contact force does no
//! work and does not appear; gravity `M g n3` acts at G.
//!
//! State: `e0..e3` (Euler parameters), `x`, `y` (G's horizontal position on
//! n1, n2), `w1, w2, w3` (ω on B's basis). Outputs: `energy` (kinetic plus
//! `M g` times G's height above the plane), `spin` (the vertical, upward
//! component of ω: positive anticlockwise seen from above), `contact` (the
//! contact point from O on B's axes: it moves over the body), and
//! `configuration_residual` (`e·e − 1`).

use crate::expr::{Graph, Id, SymId};
use crate::frame::{Dyadic, Frames, Vector, quaternion_kinematics};
use crate::kane::{self, Body, Load, System};
use crate::model::{Domain, Model};
use crate::systems::SystemError;

/// Kane and Levinson's initial tilts α = β = 0.5 degree.
pub const TILT_DEGREES: f64 = 0.5;
/// Kane and Levinson's initial ω on b3, rad/s (b3 points down: this is an
/// anticlockwise spin seen from above).
pub const SPIN_W3: f64 = -5.0;

/// The lowest point of the ellipsoid `x²/a² + y²/b² + z²/c² = 1` when the
/// downward vertical has components `mu` on its axes:
/// `Λ μ / √(μ·Λ μ)`, `Λ = diag(a², b², c²)`. (The point of a convex
/// surface farthest along `μ` is the one whose outward normal is `μ`; a
/// sphere is `a = b = c`.)
pub fn ellipsoid_lowest_point(g: &mut Graph, semi_axes: [Id; 3], mu: [Id; 3]) -> [Id; 3] {
    let lm: Vec<Id> = (0..3)
        .map(|k| {
            let a2 = g.mul(semi_axes[k], semi_axes[k]);
            g.mul(a2, mu[k])
        })
        .collect();
    let dots: Vec<Id> = (0..3).map(|k| g.mul(mu[k], lm[k])).collect();
    let q = g.sum(&dots);
    let inv = g.pow(q, -0.5);
    [g.mul(lm[0], inv), g.mul(lm[1], inv), g.mul(lm[2], inv)]
}

/// The lowest point of the paraboloid `z = c − x²/(2ρ1) − y²/(2ρ2)` (body
/// axes; b3 points down, so the vertex `(0, 0, c)` is the lowest point at
/// rest) with the ellipsoid's radii of curvature at that point, `ρ1 =
/// a²/c`, `ρ2 = b²/c`: the paraboloid that osculates the ellipsoid of the
/// same `a, b, c` at its lowest point. Its outward normal `(x/ρ1, y/ρ2, 1)`
/// is along the downward vertical `mu` where `x = ρ1 μ1/μ3`, `y = ρ2
/// μ2/μ3`, `z = c − (ρ1 μ1² + ρ2 μ2²)/(2 μ3²)`: closed form while `μ3 > 0`
/// (b3 less than 90 degrees from the vertical; a paraboloid has no point
/// whose normal is horizontal).
pub fn paraboloid_lowest_point(g: &mut Graph, semi_axes: [Id; 3], mu: [Id; 3]) -> [Id; 3] {
    let [a, b, c] = semi_axes;
    let inv_c = g.pow(c, -1.0);
    let rho = [a, b].map(|s| {
        let s2 = g.mul(s, s);
        g.mul(s2, inv_c)
    });
    let inv_mu3 = g.pow(mu[2], -1.0);
    let x = {
        let t = g.mul(rho[0], mu[0]);
        g.mul(t, inv_mu3)
    };
    let y = {
        let t = g.mul(rho[1], mu[1]);
        g.mul(t, inv_mu3)
    };
    // z = c − (x μ1 + y μ2) / (2 μ3)
    let xm = g.mul(x, mu[0]);
    let ym = g.mul(y, mu[1]);
    let s = g.add(xm, ym);
    let half = g.num(0.5);
    let d = g.mul(s, inv_mu3);
    let d = g.mul(half, d);
    [x, y, g.sub(c, d)]
}

/// The closed-form surface of the body near its contact, in body axes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BodySurface {
    /// The ellipsoid of semi-axes `a, b, c` ([`ellipsoid_lowest_point`];
    /// a sphere when `a = b = c`): Kane and Levinson's rattleback.
    Ellipsoid,
    /// The paraboloid with the ellipsoid's vertex and curvatures there
    /// ([`paraboloid_lowest_point`]).
    Paraboloid,
}

impl BodySurface {
    /// The point of this surface whose outward normal is the downward
    /// vertical `mu` (components on the body's axes), from the centre O.
    pub fn lowest_point(self, g: &mut Graph, semi_axes: [Id; 3], mu: [Id; 3]) -> [Id; 3] {
        match self {
            BodySurface::Ellipsoid => ellipsoid_lowest_point(g, semi_axes, mu),
            BodySurface::Paraboloid => paraboloid_lowest_point(g, semi_axes, mu),
        }
    }
}

/// Kane and Levinson's initial state: body-fixed tilts α about n1 then β
/// about the new 2-axis (so the downward vertical on B is
/// `(−cos α sin β, sin α, cos α cos β)`, their eq. 37), yaw zero, G at the
/// origin, `ω = (0, 0, −5) rad/s` on B.
pub fn initial_state() -> [f64; 9] {
    let t = TILT_DEGREES.to_radians() / 2.0;
    let (c, s) = (t.cos(), t.sin());
    // the 1-rotation then the 2-rotation, composed: (c1 c2, s1 c2, c1 s2, s1 s2)
    [c * c, s * c, c * s, s * s, 0.0, 0.0, 0.0, 0.0, SPIN_W3]
}

/// The rattleback as a [`Model`]; see the module documentation. Parameters
/// (Kane and Levinson's, as pydy's reproduction has them): the semi-axes
/// `a = 0.2`, `b = 0.03`, `c = 0.02` m, `h = 0.01` m, `M = 1` kg, the
/// central inertia `A = 2e-4`, `B = 1.6e-3`, `C = 1.7e-3` and the product
/// `D = −2e-5` kg m² (the kinetic energy is `½(A w1² + B w2² + C w3²) +
/// D w1 w2` plus the mass centre's), `g = 9.81` m/s².
pub fn model() -> Result<Model, SystemError> {
    model_of(BodySurface::Ellipsoid)
}

/// The rattleback with the body surface `surface` near the contact: the
/// ellipsoid is [`model`] (named `rattleback`); the paraboloid
/// (`rattleback_paraboloid`) has the same parameters, `a, b, c` giving its
/// vertex `c` below O and its curvatures `c/a²`, `c/b²` there, so at rest
/// and to second order in the tilt the two bodies are the same.
pub fn model_of(surface: BodySurface) -> Result<Model, SystemError> {
    let mut g = Graph::new();
    let e: Vec<SymId> = (0..4).map(|i| g.symbol(&format!("e{i}"))).collect();
    let pos: Vec<SymId> = ["x", "y"].iter().map(|n| g.symbol(n)).collect();
    let w: Vec<SymId> = (1..=3).map(|i| g.symbol(&format!("w{i}"))).collect();
    let [a, b, c, h, mass, ia, ib, ic, id, grav] =
        ["a", "b", "c", "h", "M", "A", "B", "C", "D", "g"].map(|n| g.var(n));
    let ee = [g.sym(e[0]), g.sym(e[1]), g.sym(e[2]), g.sym(e[3])];
    let we = [g.sym(w[0]), g.sym(w[1]), g.sym(w[2])];
    let zero = g.num(0.0);
    let mut fr = Frames::new("N");
    let n = fr.root();
    let body = fr.orient_quaternion(&mut g, "B", n, ee, we);
    let omega = fr.omega(body).clone();
    // the contact point from O, on B's basis
    let n3 = fr.unit(&mut g, n, 3);
    let mu = fr.express(&mut g, &n3, body);
    let p = surface.lowest_point(&mut g, [a, b, c], mu);
    let r_pg = {
        let (mx, my) = (g.neg(p[0]), g.neg(p[1]));
        Vector::new(body, [mx, my, g.sub(h, p[2])])
    };
    // rolling: the body's point at P is still
    let v_g = fr.cross_in(&mut g, &omega, &r_pg, body);
    let v_n = fr.express(&mut g, &v_g, n);
    let mut kinematics: Vec<(SymId, Id)> = e
        .iter()
        .copied()
        .zip(quaternion_kinematics(&mut g, ee, we))
        .collect();
    kinematics.push((pos[0], v_n[0]));
    kinematics.push((pos[1], v_n[1]));
    let inertia = Dyadic {
        frame: body,
        m: [[ia, id, zero], [id, ib, zero], [zero, zero, ic]],
    };
    let mg = g.mul(mass, grav);
    let weight = Vector::new(n, [zero, zero, mg]);
    let mut coordinates = e.clone();
    coordinates.extend(&pos);
    let sys = System {
        coordinates,
        speeds: w.clone(),
        kinematics,
        unit_quaternions: vec![[e[0], e[1], e[2], e[3]]],
        bodies: vec![Body {
            name: "rattleback".into(),
            mass,
            velocity: v_g.clone(),
            angular_velocity: omega.clone(),
            inertia: Some(inertia),
        }],
        loads: vec![Load::Force {
            velocity: v_g,
            force: weight,
        }],
        ..Default::default()
    };
    let eq = kane::derive(&mut g, &fr, &sys)?;
    let ke = kane::kinetic_energy(&mut g, &fr, &sys, &eq);
    // G's height above the plane: −r_PG · n3 (n3 down)
    let height = fr.dot_in(&mut g, &r_pg, &n3, body);
    let pe = g.mul(mg, height);
    let energy = g.sub(ke, pe);
    let w_n = fr.express(&mut g, &omega, n);
    let spin = g.neg(w_n[2]);
    let positive = Domain::Positive;
    let (name, doc, [doc_a, doc_b, doc_c]) = match surface {
        BodySurface::Ellipsoid => (
            "rattleback",
            "Kane and Levinson's rattleback: an ellipsoid rolling without slip on a plane, Euler parameters (SI units)",
            [
                "semi-axis of the ellipsoid along b1",
                "semi-axis of the ellipsoid along b2",
                "semi-axis of the ellipsoid along b3",
            ],
        ),
        BodySurface::Paraboloid => (
            "rattleback_paraboloid",
            "Kane and Levinson's rattleback with a paraboloid for its ellipsoid (the same vertex and curvatures there), rolling without slip on a plane, Euler parameters (SI units)",
            [
                "a^2/c is the paraboloid's radius of curvature at its vertex in the b1-b3 plane",
                "b^2/c is the paraboloid's radius of curvature at its vertex in the b2-b3 plane",
                "the paraboloid's vertex from the centre O along b3",
            ],
        ),
    };
    Ok(Model::builder(name, g, &sys, &eq)
        .doc(doc)
        .param_in("a", 0.2, "m", doc_a, positive)
        .param_in("b", 0.03, "m", doc_b, positive)
        .param_in("c", 0.02, "m", doc_c, positive)
        .param(
            "h",
            0.01,
            "m",
            "mass centre's offset from the ellipsoid's centre along b3 (towards the lowest point)",
        )
        .param_in("M", 1.0, "kg", "mass", positive)
        .param_in("A", 2e-4, "kg m^2", "central moment of inertia about b1", positive)
        .param_in("B", 1.6e-3, "kg m^2", "central moment of inertia about b2", positive)
        .param_in("C", 1.7e-3, "kg m^2", "central moment of inertia about b3", positive)
        .param(
            "D",
            -2e-5,
            "kg m^2",
            "central product of inertia in the b1-b2 plane (the twist of the principal axes)",
        )
        .param("g", 9.81, "m/s^2", "gravitational acceleration")
        .output(
            "energy",
            "kinetic plus gravitational potential energy (datum: the plane)",
            &[energy],
        )
        .output(
            "spin",
            "vertical (upward) component of the angular velocity, rad/s: positive anticlockwise seen from above",
            &[spin],
        )
        .output(
            "contact",
            "the contact point from the ellipsoid's centre on the body's axes b1, b2, b3, m",
            &p,
        )
        .build()?)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The initial orientation has Kane and Levinson's downward vertical
    /// (their eq. 37) and the contact point is on the ellipsoid with the
    /// vertical as its normal.
    #[test]
    fn the_initial_state_and_the_contact_point_are_kane_and_levinsons() {
        let m = model().expect("builds");
        assert_eq!(
            m.state_names(),
            ["e0", "e1", "e2", "e3", "x", "y", "w1", "w2", "w3"]
        );
        let tapes = m.tapes().expect("lowers");
        let x0 = initial_state();
        let p = m.defaults();
        let xdot = tapes.xdot(&x0, &p, &[]).expect("evaluates");
        assert!(xdot.iter().all(|v| v.is_finite()));
        // the numbers independently: K&L's eqs. 37, 16-18, 26
        let al = TILT_DEGREES.to_radians();
        let be = al;
        let mu = [-al.cos() * be.sin(), al.sin(), al.cos() * be.cos()];
        let (a, b, c, h) = (0.2f64, 0.03, 0.02, 0.01);
        let eps = ((a * mu[0]).powi(2) + (b * mu[1]).powi(2) + (c * mu[2]).powi(2)).sqrt();
        let xp = [
            a * a * mu[0] / eps,
            b * b * mu[1] / eps,
            c * c * mu[2] / eps,
        ];
        let (w1, w2, w3) = (0.0, 0.0, SPIN_W3);
        let v = [
            w2 * (h - xp[2]) + w3 * xp[1],
            -w3 * xp[0] - w1 * (h - xp[2]),
            -w1 * xp[1] + w2 * xp[0],
        ];
        let ke = 0.5 * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
            + 0.5 * (2e-4 * w1 * w1 + 1.6e-3 * w2 * w2 + 1.7e-3 * w3 * w3 - 2.0 * 2e-5 * w1 * w2);
        let height = -((0.0 - xp[0]) * mu[0] + (0.0 - xp[1]) * mu[1] + (h - xp[2]) * mu[2]);
        let energy = ke + 9.81 * height;
        let k = m.outputs.iter().position(|o| o.name == "energy").unwrap();
        let got = tapes.outputs[k].eval(&tapes.pack(&x0, &p, &[]).unwrap())[0];
        assert!(
            (got - energy).abs() < 1e-15 * energy.abs().max(1.0),
            "{got} vs {energy}"
        );
        let ks = m.outputs.iter().position(|o| o.name == "spin").unwrap();
        let spin = tapes.outputs[ks].eval(&tapes.pack(&x0, &p, &[]).unwrap())[0];
        assert!((spin - 5.0 * al.cos() * be.cos()).abs() < 1e-12, "{spin}");
    }
}
