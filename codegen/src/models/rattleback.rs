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

/// What the rolling and the sliding rattleback share: N (n3 down), the
/// body B oriented from it by the Euler parameters `ee` with ω = `we` on
/// B, the downward vertical n3, the contact point P (from the centre O, on
/// B's basis: the lowest point of `surface`) and r_PG (G at `h b3` from O).
struct Geometry {
    fr: Frames,
    n: crate::frame::FrameId,
    body: crate::frame::FrameId,
    omega: Vector,
    n3: Vector,
    p: [Id; 3],
    r_pg: Vector,
}

fn geometry(
    g: &mut Graph,
    surface: BodySurface,
    (ee, we): ([Id; 4], [Id; 3]),
    [a, b, c, h]: [Id; 4],
) -> Geometry {
    let mut fr = Frames::new("N");
    let n = fr.root();
    let body = fr.orient_quaternion(g, "B", n, ee, we);
    let omega = fr.omega(body).clone();
    let n3 = fr.unit(g, n, 3);
    let mu = fr.express(g, &n3, body);
    let p = surface.lowest_point(g, [a, b, c], mu);
    let r_pg = {
        let (mx, my) = (g.neg(p[0]), g.neg(p[1]));
        Vector::new(body, [mx, my, g.sub(h, p[2])])
    };
    Geometry {
        fr,
        n,
        body,
        omega,
        n3,
        p,
        r_pg,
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
    let Geometry {
        fr,
        n,
        body,
        omega,
        n3,
        p,
        r_pg,
    } = geometry(&mut g, surface, (ee, we), [a, b, c, h]);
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
    let (name, doc, docs) = match surface {
        BodySurface::Ellipsoid => (
            "rattleback",
            "Kane and Levinson's rattleback: an ellipsoid rolling without slip on a plane, Euler parameters (SI units)",
            ELLIPSOID_DOCS,
        ),
        BodySurface::Paraboloid => (
            "rattleback_paraboloid",
            "Kane and Levinson's rattleback with a paraboloid for its ellipsoid (the same vertex and curvatures there), rolling without slip on a plane, Euler parameters (SI units)",
            PARABOLOID_DOCS,
        ),
    };
    let b = Model::builder(name, g, &sys, &eq).doc(doc);
    Ok(declare_params(b, docs)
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

/// What `a, b, c` are on the paraboloid.
const PARABOLOID_DOCS: [&str; 3] = [
    "a^2/c is the paraboloid's radius of curvature at its vertex in the b1-b3 plane",
    "b^2/c is the paraboloid's radius of curvature at its vertex in the b2-b3 plane",
    "the paraboloid's vertex from the centre O along b3",
];

/// What `a, b, c` are on the ellipsoid.
const ELLIPSOID_DOCS: [&str; 3] = [
    "semi-axis of the ellipsoid along b1",
    "semi-axis of the ellipsoid along b2",
    "semi-axis of the ellipsoid along b3",
];

/// The rattleback's parameters, declared in the order the graph's
/// variables were made (`a, b, c, h, M, A, B, C, D, g`): one list for the
/// rolling models (either body surface: `docs` say what `a, b, c` are on
/// it) and the sliding model.
fn declare_params(
    b: crate::model::ModelBuilder,
    [doc_a, doc_b, doc_c]: [&str; 3],
) -> crate::model::ModelBuilder {
    let positive = Domain::Positive;
    b.param_in("a", 0.2, "m", doc_a, positive)
        .param_in("b", 0.03, "m", doc_b, positive)
        .param_in("c", 0.02, "m", doc_c, positive)
        .param(
            "h",
            0.01,
            "m",
            "mass centre's offset from the ellipsoid's centre along b3 (towards the lowest point)",
        )
        .param_in("M", 1.0, "kg", "mass", positive)
        .param_in(
            "A",
            2e-4,
            "kg m^2",
            "central moment of inertia about b1",
            positive,
        )
        .param_in(
            "B",
            1.6e-3,
            "kg m^2",
            "central moment of inertia about b2",
            positive,
        )
        .param_in(
            "C",
            1.7e-3,
            "kg m^2",
            "central moment of inertia about b3",
            positive,
        )
        .param(
            "D",
            -2e-5,
            "kg m^2",
            "central product of inertia in the b1-b2 plane (the twist of the principal axes)",
        )
        .param("g", 9.81, "m/s^2", "gravitational acceleration")
}

/// State names of the sliding rattleback ([`sliding_model`]), in order.
pub const SLIDING_STATE_NAMES: [&str; 11] = [
    "e0", "e1", "e2", "e3", "x", "y", "vx", "vy", "w1", "w2", "w3",
];

/// Inputs of the sliding rattleback, in order: a torque about the upward
/// vertical and the friction force at P in the plane (on n1, n2).
pub const SLIDING_INPUT_NAMES: [&str; 3] = ["tau", "fx", "fy"];

/// The outputs of [`sliding_model`] by name, in order, with their sizes:
/// the sliding top's first six (`kanegen_codegen::sliding::outputs`, the
/// ones a Coulomb run reads) on N's basis, then the rolling rattleback's
/// `contact`; the model builder puts `configuration_residual` (`e·e − 1`)
/// before them all.
pub const SLIDING_OUTPUTS: [(&str, usize); 8] = [
    ("configuration_residual", 1),
    ("normal_force_row", 6),
    ("slip_velocity", 3),
    ("slip_rate", 18),
    ("normal", 3),
    ("spin", 1),
    ("energy", 1),
    ("contact", 3),
];

/// The rattleback with no rolling constraint (Kane and Levinson's body and
/// parameters, the conventions of [`model`]): G's horizontal velocity
/// `vx n1 + vy n2` is two independent speeds, so the body's point at the
/// contact P slips with `v_P = v_G + ω × r_GP`. G's vertical velocity is
/// what keeps the lowest point on the plane, `(ω × r_PG)·n3` (P moves over
/// the surface along a tangent, so `d/dt (r_PG·n3) = (ω × r_PG)·n3`, the
/// rolling model's vertical velocity too), and with it v_P has no vertical
/// component: `slip_velocity` is `(v_P·n1, v_P·n2, 0)`.
///
/// Loads: gravity `M g n3` at G, a torque `tau` about the upward vertical
/// (whose power is `tau` times `spin`), and the friction force
/// `fx n1 + fy n2` at P (inputs). The normal force comes, as in the sliding
/// top (`crate::sliding`), from an auxiliary speed `un` along the upward
/// normal −n3 added to G's velocity: `Fn = Σ row[s] u̇ₛ − row[5]` from the
/// output `normal_force_row` (positive: pressing; `M g` at rest).
///
/// State [`SLIDING_STATE_NAMES`], inputs [`SLIDING_INPUT_NAMES`], outputs
/// [`SLIDING_OUTPUTS`]: `normal_force_row`, `slip_velocity` (v_P on N's
/// basis), `slip_rate` (d v_P/dt with every u̇ = 0 (3), then ∂v_P/∂uᵣ for
/// the speeds vx, vy, w1, w2, w3 (5 × 3), on N's basis), `normal` (the
/// upward normal −n3 on N's basis), `spin`, `energy` and `contact` as in
/// [`model`].
pub fn sliding_model() -> Result<Model, SystemError> {
    sliding_model_of(BodySurface::Ellipsoid)
}

/// [`sliding_model`] with the body surface `surface` near the contact (the
/// paraboloid's is `rattleback_paraboloid_sliding`, the rolling
/// [`model_of`]'s sliding form).
pub fn sliding_model_of(surface: BodySurface) -> Result<Model, SystemError> {
    let mut g = Graph::new();
    let e: Vec<SymId> = (0..4).map(|i| g.symbol(&format!("e{i}"))).collect();
    let pos: Vec<SymId> = ["x", "y"].iter().map(|n| g.symbol(n)).collect();
    let vel: Vec<SymId> = ["vx", "vy"].iter().map(|n| g.symbol(n)).collect();
    let w: Vec<SymId> = (1..=3).map(|i| g.symbol(&format!("w{i}"))).collect();
    let [a, b, c, h, mass, ia, ib, ic, id, grav] =
        ["a", "b", "c", "h", "M", "A", "B", "C", "D", "g"].map(|n| g.var(n));
    let un: SymId = g.symbol("un");
    let une = g.sym(un);
    let taue = g.var("tau");
    let fx = g.var("fx");
    let fy = g.var("fy");
    let ee = [g.sym(e[0]), g.sym(e[1]), g.sym(e[2]), g.sym(e[3])];
    let we = [g.sym(w[0]), g.sym(w[1]), g.sym(w[2])];
    let ve = [g.sym(vel[0]), g.sym(vel[1])];
    let zero = g.num(0.0);
    let Geometry {
        fr,
        n,
        body,
        omega,
        n3,
        p,
        r_pg,
    } = geometry(&mut g, surface, (ee, we), [a, b, c, h]);
    // G's velocity: the two speeds in the plane, the vertical rate that
    // keeps P on it, and the auxiliary speed along the upward normal
    let w_x_rpg = fr.cross_in(&mut g, &omega, &r_pg, body);
    let vz = fr.dot_in(&mut g, &w_x_rpg, &n3, body);
    let minus_une = g.neg(une);
    let v_g = Vector::new(n, [ve[0], ve[1], g.add(vz, minus_une)]);
    // the body's point at P: v_G + ω × r_GP = v_G − ω × r_PG
    let minus_one = g.num(-1.0);
    let w_x_rgp = fr.scale(&mut g, &w_x_rpg, minus_one);
    let v_p = fr.add(&mut g, &v_g, &w_x_rgp);
    let mut kinematics: Vec<(SymId, Id)> = e
        .iter()
        .copied()
        .zip(quaternion_kinematics(&mut g, ee, we))
        .collect();
    kinematics.push((pos[0], ve[0]));
    kinematics.push((pos[1], ve[1]));
    let inertia = Dyadic {
        frame: body,
        m: [[ia, id, zero], [id, ib, zero], [zero, zero, ic]],
    };
    let mg = g.mul(mass, grav);
    let weight = Vector::new(n, [zero, zero, mg]);
    let minus_tau = g.neg(taue);
    let torque = Vector::new(n, [zero, zero, minus_tau]);
    let friction = Vector::new(n, [fx, fy, zero]);
    let mut coordinates = e.clone();
    coordinates.extend(&pos);
    let mut speeds = vel.clone();
    speeds.extend(&w);
    let sys = System {
        coordinates,
        speeds: speeds.clone(),
        kinematics: kinematics.clone(),
        unit_quaternions: vec![[e[0], e[1], e[2], e[3]]],
        bodies: vec![Body {
            name: "rattleback".into(),
            mass,
            velocity: v_g.clone(),
            angular_velocity: omega.clone(),
            inertia: Some(inertia),
        }],
        loads: vec![
            Load::Force {
                velocity: v_g,
                force: weight,
            },
            Load::Torque {
                angular_velocity: omega.clone(),
                torque,
            },
            Load::Force {
                velocity: v_p.clone(),
                force: friction,
            },
        ],
        auxiliary_speeds: vec![un],
        ..Default::default()
    };
    let eq = kane::derive(&mut g, &fr, &sys)?;
    // the slip velocity (un = 0): its vertical component is zero
    let v_p0 = fr.substitute(&mut g, &v_p, &[(un, zero)]);
    let v_p0 = fr.express(&mut g, &v_p0, n);
    let slip = [v_p0[0], v_p0[1], zero];
    let slip_vec = Vector::new(n, slip);
    let rate0 = fr.dt(&mut g, &slip_vec, n, &kinematics);
    let mut slip_rate = fr.express(&mut g, &rate0, n).to_vec();
    for &s in &speeds {
        let d = fr.partial(&mut g, &slip_vec, s);
        slip_rate.extend(fr.express(&mut g, &d, n));
    }
    let mut row = eq.auxiliary_mass[0].clone();
    row.push(eq.auxiliary_forcing[0]);
    let ke = kane::kinetic_energy(&mut g, &fr, &sys, &eq);
    let height = fr.dot_in(&mut g, &r_pg, &n3, body);
    let pe = g.mul(mg, height);
    let energy = g.sub(ke, pe);
    let w_n = fr.express(&mut g, &omega, n);
    let spin = g.neg(w_n[2]);
    let normal = [zero, zero, minus_one];
    let (name, docs) = match surface {
        BodySurface::Ellipsoid => ("rattleback_sliding", ELLIPSOID_DOCS),
        BodySurface::Paraboloid => ("rattleback_paraboloid_sliding", PARABOLOID_DOCS),
    };
    let b = Model::builder(name, g, &sys, &eq).doc(
        "Kane and Levinson's rattleback sliding on a plane: G's horizontal velocity two speeds, friction at the contact an input, Euler parameters (SI units)",
    );
    Ok(declare_params(b, docs)
        .input("tau", 0.0, "N m", "applied torque about the upward vertical")
        .input("fx", 0.0, "N", "friction force at the contact point, n1 component")
        .input("fy", 0.0, "N", "friction force at the contact point, n2 component")
        .output(
            "normal_force_row",
            "the normal force Fn = sum_s row[s] u̇s - row[5] (Kane's row of the auxiliary speed along the upward normal)",
            &row,
        )
        .output(
            "slip_velocity",
            "velocity v_P of the body's point at the contact, on N's basis (m/s; no vertical component)",
            &slip,
        )
        .output(
            "slip_rate",
            "d v_P/dt with every u̇ = 0 (3), then the partial derivatives of v_P by vx, vy, w1, w2, w3 (5 x 3), on N's basis",
            &slip_rate,
        )
        .output("normal", "the upward unit normal of the plane, -n3, on N's basis", &normal)
        .output(
            "spin",
            "vertical (upward) component of the angular velocity, rad/s: the rate the torque tau does work at",
            &[spin],
        )
        .output(
            "energy",
            "kinetic plus gravitational potential energy (datum: the plane)",
            &[energy],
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

#[cfg(test)]
mod sliding_tests {
    use super::*;

    /// Evaluations of a model's tapes by output name.
    struct Eval {
        model: Model,
        tapes: crate::model::ModelTapes,
        p: Vec<f64>,
    }

    impl Eval {
        fn new(model: Model) -> Eval {
            let tapes = model.tapes().expect("lowers");
            let p = model.defaults();
            Eval { model, tapes, p }
        }
        fn xdot(&self, x: &[f64], inp: &[f64]) -> Vec<f64> {
            self.tapes.xdot(x, &self.p, inp).expect("evaluates")
        }
        fn out(&self, name: &str, x: &[f64], inp: &[f64]) -> Vec<f64> {
            let k = self
                .model
                .outputs
                .iter()
                .position(|o| o.name == name)
                .expect(name);
            self.tapes.outputs[k].eval(&self.tapes.pack(x, &self.p, inp).unwrap())
        }
    }

    /// A rolling state off the default start (both tilts, all three rates).
    fn rolling_state() -> [f64; 9] {
        let mut x = initial_state();
        let (t1, t2) = (0.2f64, -0.15f64);
        let q = [
            (t1 / 2.0).cos() * (t2 / 2.0).cos(),
            (t1 / 2.0).sin() * (t2 / 2.0).cos(),
            (t1 / 2.0).cos() * (t2 / 2.0).sin(),
            0.1,
        ];
        let nq = q.iter().map(|v| v * v).sum::<f64>().sqrt();
        for k in 0..4 {
            x[k] = q[k] / nq;
        }
        x[6] = 0.7;
        x[7] = -1.3;
        x[8] = -4.0;
        x
    }

    fn sliding_of(x: &[f64; 9], vx: f64, vy: f64) -> [f64; 11] {
        [x[0], x[1], x[2], x[3], x[4], x[5], vx, vy, x[6], x[7], x[8]]
    }

    /// d v_P/dt of the sliding model at `x` with rates `xd`, from its
    /// `slip_rate` output.
    fn slip_accel(s: &Eval, x: &[f64], xd: &[f64]) -> [f64; 3] {
        let sr = s.out("slip_rate", x, &[0.0; 3]);
        std::array::from_fn(|c| sr[c] + (0..5).map(|r| sr[3 + 3 * r + c] * xd[6 + r]).sum::<f64>())
    }

    /// At zero slip, with the friction input the one that keeps the slip
    /// from accelerating (found from the sliding model alone: ẋ is affine
    /// in F), the sliding model's accelerations are the rolling model's;
    /// its energy and contact point are the rolling model's; Newton's law
    /// in the plane holds (M v̇ = F) and the normal force is near the
    /// weight.
    #[test]
    fn at_zero_slip_under_the_rolling_friction_the_sliding_model_rolls() {
        let r = Eval::new(model().unwrap());
        let s = Eval::new(sliding_model().unwrap());
        assert_eq!(s.model.state_names(), SLIDING_STATE_NAMES);
        let outs: Vec<(&str, usize)> = s
            .model
            .outputs
            .iter()
            .map(|o| (o.name.as_str(), o.values.len()))
            .collect();
        assert_eq!(outs, SLIDING_OUTPUTS);
        let names: Vec<&str> = s.model.inputs.iter().map(|i| i.name.as_str()).collect();
        assert_eq!(names, SLIDING_INPUT_NAMES);
        assert_eq!(s.p, r.p);
        let xr = rolling_state();
        let xrd = r.xdot(&xr, &[]);
        let xs = sliding_of(&xr, xrd[4], xrd[5]);
        let vp = s.out("slip_velocity", &xs, &[0.0; 3]);
        assert!(vp.iter().all(|v| v.abs() < 1e-15), "{vp:?}");
        let (er, es) = (
            r.out("energy", &xr, &[])[0],
            s.out("energy", &xs, &[0.0; 3])[0],
        );
        assert!((er - es).abs() < 1e-15 * er.abs(), "{er} vs {es}");
        assert_eq!(r.out("contact", &xr, &[]), s.out("contact", &xs, &[0.0; 3]));
        assert_eq!(r.out("spin", &xr, &[]), s.out("spin", &xs, &[0.0; 3]));
        // the slip's acceleration at F = 0, e1, e2 (N), and F solving a = 0
        let acc = |f: [f64; 2]| {
            let xd = s.xdot(&xs, &[0.0, f[0], f[1]]);
            slip_accel(&s, &xs, &xd)
        };
        let (a0, a1, a2) = (acc([0.0, 0.0]), acc([1.0, 0.0]), acc([0.0, 1.0]));
        assert!(a0[2].abs() < 1e-12 && a1[2] == a0[2] && a2[2] == a0[2]);
        // Cramer's rule on the 2 × 2 system (a1 − a0, a2 − a0) F = −a0
        let (m11, m12, m21, m22) = (a1[0] - a0[0], a2[0] - a0[0], a1[1] - a0[1], a2[1] - a0[1]);
        let det = m11 * m22 - m12 * m21;
        let f = [
            (-a0[0] * m22 + m12 * a0[1]) / det,
            (-m11 * a0[1] + a0[0] * m21) / det,
        ];
        let xd = s.xdot(&xs, &[0.0, f[0], f[1]]);
        for k in 0..3 {
            let (a, b) = (xd[8 + k], xrd[6 + k]);
            assert!(
                (a - b).abs() < 1e-10 * b.abs().max(1.0),
                "w{}': {a} vs {b}",
                k + 1
            );
        }
        for k in 0..6 {
            assert_eq!(xd[k], xrd[k], "coordinate {k}'s rate");
        }
        // Newton in the plane: M v̇ = F (M = 1 kg)
        assert!((xd[6] - f[0]).abs() < 1e-12 && (xd[7] - f[1]).abs() < 1e-12);
        let row = s.out("normal_force_row", &xs, &[0.0, f[0], f[1]]);
        let fnorm: f64 = (0..5).map(|k| row[k] * xd[6 + k]).sum::<f64>() - row[5];
        // Newton along the vertical: M a_G·n3 = M g − Fn, a_G·n3 the second
        // difference of G's depth r_PG·n3 along the motion (RK4 steps of
        // ±dt under the same F); the depth from the contact point alone,
        // n3 on B being the normal there, Λ⁻¹ p / |Λ⁻¹ p|
        let depth = |x: &[f64]| {
            let c = s.out("contact", x, &[0.0; 3]);
            let lam = [0.04, 0.0009, 0.0004];
            let q: Vec<f64> = (0..3).map(|k| c[k] / lam[k]).collect();
            let l = q.iter().map(|v| v * v).sum::<f64>().sqrt();
            let mu: Vec<f64> = q.iter().map(|v| v / l).collect();
            0.01 * mu[2] - (0..3).map(|k| c[k] * mu[k]).sum::<f64>()
        };
        let step = |x: &[f64], dt: f64| -> Vec<f64> {
            let inp = [0.0, f[0], f[1]];
            let k1 = s.xdot(x, &inp);
            let y = |k: &[f64], c: f64| -> Vec<f64> {
                x.iter().zip(k).map(|(a, b)| a + c * dt * b).collect()
            };
            let k2 = s.xdot(&y(&k1, 0.5), &inp);
            let k3 = s.xdot(&y(&k2, 0.5), &inp);
            let k4 = s.xdot(&y(&k3, 1.0), &inp);
            (0..x.len())
                .map(|i| x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
                .collect()
        };
        let dt = 1e-4;
        let az = (depth(&step(&xs, dt)) - 2.0 * depth(&xs) + depth(&step(&xs, -dt))) / (dt * dt);
        assert!(fnorm > 0.0, "Fn = {fnorm} N");
        assert!(
            ((9.81 - fnorm) - az).abs() < 1e-5 * 9.81,
            "M g - Fn = {} vs M a_G.n3 = {az}",
            9.81 - fnorm
        );
        eprintln!("rolling friction F = {f:?} N, Fn = {fnorm} N");
    }

    /// At rest on its lowest point the normal force is the weight.
    #[test]
    fn at_rest_the_normal_force_is_the_weight() {
        let s = Eval::new(sliding_model().unwrap());
        let x = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let xd = s.xdot(&x, &[0.0; 3]);
        assert!(xd.iter().all(|v| v.abs() < 1e-15), "{xd:?}");
        let row = s.out("normal_force_row", &x, &[0.0; 3]);
        let fnorm: f64 = (0..5).map(|k| row[k] * xd[6 + k]).sum::<f64>() - row[5];
        assert!((fnorm - 9.81).abs() < 1e-12, "{fnorm}");
    }

    /// Finite differences along a sliding motion: `slip_rate` is the rate of
    /// `slip_velocity` and the energy's rate is the power of the friction
    /// at P plus the torque's (F·v_P + τ spin).
    #[test]
    fn the_sliding_models_rates_are_its_outputs_derivatives() {
        let r = Eval::new(model().unwrap());
        let s = Eval::new(sliding_model().unwrap());
        let xr = rolling_state();
        let xrd = r.xdot(&xr, &[]);
        let xs = sliding_of(&xr, xrd[4] + 0.05, xrd[5] - 0.03);
        let inp = [0.01, 0.3, -0.2];
        let xd = s.xdot(&xs, &inp);
        let at = |t: f64| -> Vec<f64> { xs.iter().zip(&xd).map(|(x, d)| x + t * d).collect() };
        let h = 1e-6;
        let d = |name: &str, k: usize| {
            (s.out(name, &at(h), &inp)[k] - s.out(name, &at(-h), &inp)[k]) / (2.0 * h)
        };
        let a = slip_accel(&s, &xs, &xd);
        for (k, ak) in a.iter().enumerate().take(2) {
            let fd = d("slip_velocity", k);
            assert!(
                (fd - ak).abs() < 1e-6 * ak.abs().max(1.0),
                "{k}: {fd} vs {ak}"
            );
        }
        let vp = s.out("slip_velocity", &xs, &inp);
        assert!(vp[0].abs() > 0.01);
        let spin = s.out("spin", &xs, &inp)[0];
        let power = inp[1] * vp[0] + inp[2] * vp[1] + inp[0] * spin;
        let de = d("energy", 0);
        assert!((de - power).abs() < 1e-7, "dE/dt {de} vs power {power}");
        // the contact point is on the ellipsoid
        let c = s.out("contact", &xs, &inp);
        let lam = [0.04, 0.0009, 0.0004];
        let eps = (0..3).map(|k| c[k] * c[k] / lam[k]).sum::<f64>();
        assert!(
            (eps - 1.0).abs() < 1e-12,
            "the contact is on the ellipsoid: {eps}"
        );
    }
}
