//! In-tree mechanical systems, each defined once through the public API
//! ([`crate::frame`], [`crate::kane`], [`crate::model`]) and usable both
//! emitted (a build script) and on the tape: the rolling disk and PyDy's
//! n-link pendulum on a sliding cart. (The paper's top is in
//! [`crate::top`]; its surface is an argument.)

use crate::expr::{Graph, Id, SymId};
use crate::frame::{Dyadic, Frames, Vector};
use crate::kane::{self, Body, KaneError, Load, System};
use crate::model::{BuildError, Domain, Model};

/// Why a built-in system could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SystemError {
    /// Kane's method failed.
    #[error(transparent)]
    Kane(#[from] KaneError),
    /// The model is inconsistent.
    #[error(transparent)]
    Build(#[from] BuildError),
    /// A size that the system does not take.
    #[error("{0}")]
    Size(String),
}

/// Largest n of [`pendulum`].
pub const PENDULUM_MAX: usize = 64;

/// PyDy's n-link pendulum on a sliding cart: a cart of mass m0 at x = q0 on
/// a horizontal line; massless links i = 1..n of length l_i at absolute
/// angles q_i from the downward vertical (counter-clockwise; x to the right,
/// y up); point masses m_i at the link ends; gravity g down; a horizontal
/// force F on the cart (an input). State (q0..qn, u0..un), u = q̇.
/// Defaults m = 1 kg, l = 1 m, g = 9.81 m/s². Domains: the masses m0..mn
/// and the lengths l1..ln positive, g any sign (or zero). Outputs: `energy`.
pub fn pendulum(n: usize) -> Result<Model, SystemError> {
    if !(1..=PENDULUM_MAX).contains(&n) {
        return Err(SystemError::Size(format!(
            "the pendulum takes 1 to {PENDULUM_MAX} links, got {n}"
        )));
    }
    let mut g = Graph::new();
    let q: Vec<SymId> = (0..=n).map(|i| g.symbol(&format!("q{i}"))).collect();
    let u: Vec<SymId> = (0..=n).map(|i| g.symbol(&format!("u{i}"))).collect();
    let m: Vec<Id> = (0..=n).map(|i| g.var(&format!("m{i}"))).collect();
    let l: Vec<Id> = (1..=n).map(|i| g.var(&format!("l{i}"))).collect();
    let grav = g.var("g");
    let force = g.var("F");
    let qe: Vec<Id> = q.iter().map(|&s| g.sym(s)).collect();
    let ue: Vec<Id> = u.iter().map(|&s| g.sym(s)).collect();
    let zero = g.num(0.0);
    let fr = Frames::new("N");
    let nf = fr.root();
    let kin: Vec<(SymId, Id)> = q.iter().copied().zip(ue.iter().copied()).collect();
    let mut bodies = Vec::new();
    let mut loads = Vec::new();
    let mut heights = Vec::new();
    // the cart
    let cart_v = Vector::new(nf, [ue[0], zero, zero]);
    bodies.push(Body {
        name: "cart".into(),
        mass: m[0],
        velocity: cart_v.clone(),
        angular_velocity: Vector::zero(),
        inertia: None,
    });
    loads.push(Load::Force {
        velocity: cart_v,
        force: Vector::new(nf, [force, zero, zero]),
    });
    // the bobs, each at the previous end plus l_i (sin q_i, -cos q_i)
    let mut pos = Vector::new(nf, [qe[0], zero, zero]);
    for i in 1..=n {
        let s = g.sin(qe[i]);
        let c = g.cos(qe[i]);
        let dx = g.mul(l[i - 1], s);
        let lc = g.mul(l[i - 1], c);
        let dy = g.neg(lc);
        let link = Vector::new(nf, [dx, dy, zero]);
        pos = fr.add(&mut g, &pos, &link);
        let v = fr.dt(&mut g, &pos, nf, &kin);
        bodies.push(Body {
            name: format!("bob{i}"),
            mass: m[i],
            velocity: v.clone(),
            angular_velocity: Vector::zero(),
            inertia: None,
        });
        let w = g.mul(m[i], grav);
        let weight = Vector::new(nf, [zero, g.neg(w), zero]);
        loads.push(Load::Force {
            velocity: v,
            force: weight,
        });
        heights.push((m[i], fr.express(&mut g, &pos, nf)[1]));
    }
    let sys = System {
        coordinates: q.clone(),
        speeds: u.clone(),
        kinematics: kin,
        bodies,
        loads,
        ..Default::default()
    };
    let eq = kane::derive(&mut g, &fr, &sys)?;
    let ke = kane::kinetic_energy(&mut g, &fr, &sys, &eq);
    let mut terms = vec![(ke, 1.0)];
    for (mi, y) in heights {
        terms.push((g.product(&[mi, grav, y]), 1.0));
    }
    let energy = g.add_terms(0.0, &terms);
    let mut b = Model::builder(&format!("pendulum_{n}"), g, &sys, &eq).doc(&format!(
        "{n}-link pendulum on a sliding cart (PyDy's example; SI units)"
    ));
    b = b.param_in("m0", 1.0, "kg", "mass of the cart", Domain::Positive);
    for i in 1..=n {
        b = b.param_in(
            &format!("m{i}"),
            1.0,
            "kg",
            &format!("mass at the end of link {i}"),
            Domain::Positive,
        );
    }
    for i in 1..=n {
        b = b.param_in(
            &format!("l{i}"),
            1.0,
            "m",
            &format!("length of link {i}"),
            Domain::Positive,
        );
    }
    Ok(b.param("g", 9.81, "m/s^2", "gravitational acceleration")
        .input("F", 0.0, "N", "horizontal force on the cart")
        .output(
            "energy",
            "kinetic plus gravitational potential energy (datum y = 0)",
            &[energy],
        )
        .build()?)
}

/// A thin uniform disk rolling without slipping on a horizontal plane
/// (Kane and Levinson's classic nonholonomic example): yaw q1 about n3,
/// lean q2 about a1, spin q3 about b2 (the disk's axis), contact point at
/// (q4, q5); speeds u_i = q̇_i with u4, u5 dependent (rolling). Parameters m,
/// g, r (0.5 kg, 9.81 m/s², 0.1 m); m and r positive, g any sign (or
/// zero). Outputs: `energy` and
/// `contact_velocity` (u4, u5).
pub fn rolling_disk() -> Result<Model, SystemError> {
    let mut g = Graph::new();
    let q: Vec<SymId> = (1..=5).map(|i| g.symbol(&format!("q{i}"))).collect();
    let u: Vec<SymId> = (1..=5).map(|i| g.symbol(&format!("u{i}"))).collect();
    let [m, grav, r] = ["m", "g", "r"].map(|n| g.var(n));
    let qe: Vec<Id> = q.iter().map(|&s| g.sym(s)).collect();
    let ue: Vec<Id> = u.iter().map(|&s| g.sym(s)).collect();
    let zero = g.num(0.0);
    let mut fr = Frames::new("N");
    let n = fr.root();
    let a = fr.rotate(&mut g, "A", n, 3, qe[0], ue[0]);
    let b = fr.rotate(&mut g, "B", a, 1, qe[1], ue[1]);
    let c = fr.rotate(&mut g, "C", b, 2, qe[2], ue[2]);
    let omega = fr.omega(c).clone();
    let kin: Vec<(SymId, Id)> = (0..5).map(|i| (q[i], ue[i])).collect();
    // centre D* = contact + r b3; its velocity by differentiation
    let p_contact = Vector::new(n, [qe[3], qe[4], zero]);
    let r_b3 = Vector::new(b, [zero, zero, r]);
    let p_centre = fr.add(&mut g, &p_contact, &r_b3);
    let v_centre = fr.dt(&mut g, &p_centre, n, &kin);
    // rolling: the disk's material point at the contact has zero velocity
    let minus_one = g.num(-1.0);
    let r_to_contact = fr.scale(&mut g, &r_b3, minus_one);
    let v_contact = fr.two_point(&mut g, &v_centre, &omega, &r_to_contact, n);
    let vc = fr.express(&mut g, &v_contact, n);
    let (half, quarter) = (g.num(0.5), g.num(0.25));
    let r2 = g.pow(r, 2.0);
    let mr2 = g.mul(m, r2);
    let (i_axis, i_diam) = (g.mul(half, mr2), g.mul(quarter, mr2));
    let inertia = Dyadic {
        frame: b,
        m: [
            [i_diam, zero, zero],
            [zero, i_axis, zero],
            [zero, zero, i_diam],
        ],
    };
    let mg = g.mul(m, grav);
    let weight = Vector::new(n, [zero, zero, g.neg(mg)]);
    let sys = System {
        coordinates: q.clone(),
        speeds: vec![u[0], u[1], u[2]],
        dependent: vec![u[3], u[4]],
        kinematics: kin,
        constraints: vec![vc[0], vc[1]],
        bodies: vec![Body {
            name: "disk".into(),
            mass: m,
            velocity: v_centre.clone(),
            angular_velocity: omega,
            inertia: Some(inertia),
        }],
        loads: vec![Load::Force {
            velocity: v_centre,
            force: weight,
        }],
        ..Default::default()
    };
    let eq = kane::derive(&mut g, &fr, &sys)?;
    let ke = kane::kinetic_energy(&mut g, &fr, &sys, &eq);
    let z = fr.express(&mut g, &p_centre, n)[2];
    let pe = g.product(&[m, grav, z]);
    let energy = g.add(ke, pe);
    let dependent: Vec<Id> = eq.dependent.iter().map(|(_, e)| *e).collect();
    Ok(Model::builder("rolling_disk", g, &sys, &eq)
        .doc("a thin uniform disk rolling without slipping on a horizontal plane (SI units)")
        .param_in("m", 0.5, "kg", "mass", Domain::Positive)
        .param("g", 9.81, "m/s^2", "gravitational acceleration")
        .param_in("r", 0.1, "m", "radius", Domain::Positive)
        .output(
            "energy",
            "kinetic plus gravitational potential energy",
            &[energy],
        )
        .output(
            "contact_velocity",
            "u4 = q̇4 and u5 = q̇5, the contact point's velocity, from rolling",
            &dependent,
        )
        .build()?)
}

/// The benchmark parameters of Meijaard, Papadopoulos, Ruina and Schwab
/// (2007), Table 1, as `(name, value, unit, doc)`, in the order of
/// [`bicycle`]'s parameters. Exact values (the paper's Table 1 gives no
/// round-off); `lambda` is π/10.
pub const BICYCLE_PARAMS: [(&str, f64, &str, &str); 26] = [
    ("w", 1.02, "m", "wheel base"),
    ("c", 0.08, "m", "trail"),
    (
        "lambda",
        std::f64::consts::PI / 10.0,
        "rad",
        "steer axis tilt (pi/2 - head angle)",
    ),
    ("g", 9.81, "m/s^2", "gravitational acceleration"),
    ("rR", 0.3, "m", "rear wheel radius"),
    ("mR", 2.0, "kg", "rear wheel mass"),
    (
        "IRxx",
        0.0603,
        "kg m^2",
        "rear wheel diametral moment of inertia",
    ),
    ("IRyy", 0.12, "kg m^2", "rear wheel axial moment of inertia"),
    ("xB", 0.3, "m", "rear body mass centre, x"),
    ("zB", -0.9, "m", "rear body mass centre, z"),
    ("mB", 85.0, "kg", "rear body and frame mass"),
    ("IBxx", 9.2, "kg m^2", "rear body inertia xx"),
    ("IByy", 11.0, "kg m^2", "rear body inertia yy"),
    ("IBzz", 2.8, "kg m^2", "rear body inertia zz"),
    ("IBxz", 2.4, "kg m^2", "rear body inertia xz"),
    ("xH", 0.9, "m", "front handlebar and fork mass centre, x"),
    ("zH", -0.7, "m", "front handlebar and fork mass centre, z"),
    ("mH", 4.0, "kg", "front handlebar and fork mass"),
    ("IHxx", 0.05892, "kg m^2", "front assembly inertia xx"),
    ("IHyy", 0.06, "kg m^2", "front assembly inertia yy"),
    ("IHzz", 0.00708, "kg m^2", "front assembly inertia zz"),
    ("IHxz", -0.00756, "kg m^2", "front assembly inertia xz"),
    ("rF", 0.35, "m", "front wheel radius"),
    ("mF", 3.0, "kg", "front wheel mass"),
    (
        "IFxx",
        0.1405,
        "kg m^2",
        "front wheel diametral moment of inertia",
    ),
    (
        "IFyy",
        0.28,
        "kg m^2",
        "front wheel axial moment of inertia",
    ),
];

/// The domains of [`bicycle`]'s parameters, in [`BICYCLE_PARAMS`] order:
/// the wheel base `w`, the wheel radii, the masses and the moments of
/// inertia positive; the steer axis tilt `lambda` within (−π/2, π/2) (at
/// ±π/2 the steer axis is horizontal and the constraint elimination divides
/// by zero); the trail `c`, gravity `g`, the mass centres' `x` and `z`
/// coordinates and the products of inertia `IBxz`, `IHxz` any sign.
pub const BICYCLE_DOMAINS: [Domain; 26] = {
    use Domain::{Any, Open, Positive};
    let half_pi = std::f64::consts::FRAC_PI_2;
    [
        Positive,                // w
        Any,                     // c
        Open(-half_pi, half_pi), // lambda
        Any,                     // g
        Positive,                // rR
        Positive,                // mR
        Positive,                // IRxx
        Positive,                // IRyy
        Any,                     // xB
        Any,                     // zB
        Positive,                // mB
        Positive,                // IBxx
        Positive,                // IByy
        Positive,                // IBzz
        Any,                     // IBxz
        Any,                     // xH
        Any,                     // zH
        Positive,                // mH
        Positive,                // IHxx
        Positive,                // IHyy
        Positive,                // IHzz
        Any,                     // IHxz
        Positive,                // rF
        Positive,                // mF
        Positive,                // IFxx
        Positive,                // IFyy
    ]
};

/// The Whipple bicycle of the benchmark (Meijaard, Papadopoulos, Ruina and
/// Schwab, Proc. R. Soc. A 463 (2007) 1955): a rear wheel R, a rear frame
/// with rider B, a front handlebar and fork assembly H and a front wheel F,
/// knife-edge wheels rolling without slip on flat level ground, hinged at
/// the steer axis; the benchmark's axes (x forward, y right, z down, origin
/// at the rear contact in the reference configuration), angles and Table 1
/// parameters ([`BICYCLE_PARAMS`], the defaults; inertias about the mass
/// centres on the global axes in the upright reference configuration;
/// domains [`BICYCLE_DOMAINS`]).
///
/// Coordinates: the rear contact point `x`, `y`; the rear frame's `yaw` ψ
/// about z, `lean` φ about the yawed x, `pitch` θ about the leaned y (0 in
/// the reference configuration); `steer` δ of H relative to B about the
/// steer axis (pointing down, tilted back by λ from the vertical); the
/// wheels' rotations `rear_spin` (relative to the leaned frame) and
/// `front_spin` (relative to H). The pitch is dependent: the front wheel
/// touches the ground (a configuration constraint). Independent speeds:
/// `lean_rate` φ̇, `steer_rate` δ̇ and `v`, the rear contact's forward speed
/// (so the rear wheel's rolling gives `ẋ = v cos ψ`, `ẏ = v sin ψ`,
/// rear_spin rate `−v/rR` directly); the yaw, pitch and front-wheel rates
/// are dependent, from the front wheel's rolling (two nonholonomic
/// constraints) and the velocity form of the configuration constraint.
/// Inputs: a lean torque `T_phi` on the rear frame about the yawed x axis
/// (reaction on the ground) and a steer torque `T_delta` between the rear
/// frame and the front assembly, as in the benchmark's eq. (A 1). Outputs:
/// `energy` (kinetic plus gravitational potential, level z = 0), the
/// `contact_slip` (the velocities of the wheels' material points at the
/// contacts, x and y on the yawed axes, rear then front: zero by
/// construction) and `configuration_residual` (the front contact's height).
pub fn bicycle() -> Result<Model, SystemError> {
    let mut g = Graph::new();
    let qn = [
        "x",
        "y",
        "yaw",
        "lean",
        "pitch",
        "steer",
        "rear_spin",
        "front_spin",
    ];
    let q: Vec<SymId> = qn.iter().map(|n| g.symbol(n)).collect();
    let [u_lean, u_steer, v] = ["lean_rate", "steer_rate", "v"].map(|n| g.symbol(n));
    let [u_yaw, u_pitch, u_front] = ["yaw_rate", "pitch_rate", "front_rate"].map(|n| g.symbol(n));
    let p: Vec<Id> = BICYCLE_PARAMS.iter().map(|(n, ..)| g.var(n)).collect();
    let [w, c, lambda, grav, r_r, m_r, ir_xx, ir_yy] = std::array::from_fn(|i| p[i]);
    let [x_b, z_b, m_b, ib_xx, ib_yy, ib_zz, ib_xz] = std::array::from_fn(|i| p[8 + i]);
    let [x_h, z_h, m_h, ih_xx, ih_yy, ih_zz, ih_xz] = std::array::from_fn(|i| p[15 + i]);
    let [r_f, m_f, if_xx, if_yy] = std::array::from_fn(|i| p[22 + i]);
    let (t_phi, t_delta) = (g.var("T_phi"), g.var("T_delta"));
    let qe: Vec<Id> = q.iter().map(|&s| g.sym(s)).collect();
    let [le, se, ve] = [u_lean, u_steer, v].map(|s| g.sym(s));
    let [ye, pe, fe] = [u_yaw, u_pitch, u_front].map(|s| g.sym(s));
    let (zero, one) = (g.num(0.0), g.num(1.0));
    let minus = |g: &mut Graph, a: Id| g.neg(a);

    // kinematics: the rear wheel's rolling solved by hand
    let (cy, sy) = (g.cos(qe[2]), g.sin(qe[2]));
    let rear_rate = {
        let t = g.div(ve, r_r);
        g.neg(t)
    };
    let kin: Vec<(SymId, Id)> = vec![
        (q[0], g.mul(ve, cy)),
        (q[1], g.mul(ve, sy)),
        (q[2], ye),
        (q[3], le),
        (q[4], pe),
        (q[5], se),
        (q[6], rear_rate),
        (q[7], fe),
    ];

    // frames: yaw Y, lean A (the rear wheel's plane), pitch B (rear frame),
    // B' with z along the steer axis, steer H, H' aligned with B at δ = 0
    let mut fr = Frames::new("N");
    let n = fr.root();
    let yf = fr.rotate(&mut g, "Y", n, 3, qe[2], ye);
    let a = fr.rotate(&mut g, "A", yf, 1, qe[3], le);
    let b = fr.rotate(&mut g, "B", a, 2, qe[4], pe);
    let bs = fr.rotate(&mut g, "Bs", b, 2, lambda, zero);
    let h = fr.rotate(&mut g, "H", bs, 3, qe[5], se);
    let neg_lambda = minus(&mut g, lambda);
    let hp = fr.rotate(&mut g, "Hp", h, 2, neg_lambda, zero);
    let rw = fr.rotate(&mut g, "R", a, 2, qe[6], rear_rate);
    let fw = fr.rotate(&mut g, "F", h, 2, qe[7], fe);

    // geometry in the reference configuration: the steer axis meets the
    // ground at (w + c, 0, 0); S is the foot of the perpendicular from the
    // front wheel centre (w, 0, -rF) onto it, at S = A + t e with
    // e = (sin λ, 0, cos λ) and t = -(c sin λ + rF cos λ)
    let (sl, cl) = (g.sin(lambda), g.cos(lambda));
    let t = {
        let a1 = g.mul(c, sl);
        let a2 = g.mul(r_f, cl);
        let s = g.add(a1, a2);
        g.neg(s)
    };
    let ts = g.mul(t, sl);
    let tc = g.mul(t, cl);
    let s_x = g.sum(&[w, c, ts]); // S's x in the reference configuration
    let s_from_rear = [s_x, zero, g.add(tc, r_r)];
    let front_from_s = [
        {
            let k = g.add(c, ts);
            g.neg(k)
        },
        zero,
        {
            let k = g.add(r_f, tc);
            g.neg(k)
        },
    ];
    let h_from_s = [g.sub(x_h, s_x), zero, g.sub(z_h, tc)];
    let b_from_rear = [x_b, zero, g.add(z_b, r_r)];

    // positions
    let p_rear_contact = Vector::new(n, [qe[0], qe[1], zero]);
    let neg_rr = minus(&mut g, r_r);
    let rear_centre = {
        let up = Vector::new(a, [zero, zero, neg_rr]);
        fr.add(&mut g, &p_rear_contact, &up)
    };
    let b_star = fr.add(&mut g, &rear_centre, &Vector::new(b, b_from_rear));
    let s_point = fr.add(&mut g, &rear_centre, &Vector::new(b, s_from_rear));
    let h_star = fr.add(&mut g, &s_point, &Vector::new(hp, h_from_s));
    let front_centre = fr.add(&mut g, &s_point, &Vector::new(hp, front_from_s));
    // from the front centre to its contact: rF times the unit vector of the
    // wheel plane nearest to down, z - (z·h2) h2 normalised
    let h2z = {
        let h2 = fr.unit(&mut g, h, 2);
        fr.express(&mut g, &h2, yf)[2]
    };
    let down = {
        let nz = Vector::new(n, [zero, zero, one]);
        let k = g.neg(h2z);
        let along = Vector::new(h, [zero, k, zero]);
        fr.add(&mut g, &nz, &along)
    };
    let norm = {
        let h2z2 = g.pow(h2z, 2.0);
        let s = g.add_terms(1.0, &[(h2z2, -1.0)]);
        g.sqrt(s)
    };
    let scale = g.div(r_f, norm);
    let to_front_contact = fr.scale(&mut g, &down, scale);
    let front_contact = fr.add(&mut g, &front_centre, &to_front_contact);

    // the configuration constraint: the front contact is on the ground
    let height = fr.express(&mut g, &front_contact, yf)[2];

    // velocities by differentiation in N
    let vel = |g: &mut Graph, p: &Vector| fr.dt(g, p, n, &kin);
    let v_rear = vel(&mut g, &rear_centre);
    let v_b = vel(&mut g, &b_star);
    let v_h = vel(&mut g, &h_star);
    let v_front = vel(&mut g, &front_centre);
    let (w_b, w_h) = (fr.omega(b).clone(), fr.omega(h).clone());
    let (w_r, w_f) = (fr.omega(rw).clone(), fr.omega(fw).clone());
    // material points of the wheels at the contacts
    let rr_a3 = Vector::new(a, [zero, zero, r_r]);
    let slip_rear = fr.two_point(&mut g, &v_rear, &w_r, &rr_a3, yf);
    let slip_front = fr.two_point(&mut g, &v_front, &w_f, &to_front_contact, yf);
    let sr = fr.express(&mut g, &slip_rear, yf);
    let sf = fr.express(&mut g, &slip_front, yf);

    let dyadic = |frame, xx, yy, zz, xz| Dyadic {
        frame,
        m: [[xx, zero, xz], [zero, yy, zero], [xz, zero, zz]],
    };
    let bodies = vec![
        Body {
            name: "rear wheel".into(),
            mass: m_r,
            velocity: v_rear.clone(),
            angular_velocity: w_r.clone(),
            inertia: Some(dyadic(a, ir_xx, ir_yy, ir_xx, zero)),
        },
        Body {
            name: "rear frame".into(),
            mass: m_b,
            velocity: v_b.clone(),
            angular_velocity: w_b.clone(),
            inertia: Some(dyadic(b, ib_xx, ib_yy, ib_zz, ib_xz)),
        },
        Body {
            name: "front assembly".into(),
            mass: m_h,
            velocity: v_h.clone(),
            angular_velocity: w_h.clone(),
            inertia: Some(dyadic(hp, ih_xx, ih_yy, ih_zz, ih_xz)),
        },
        Body {
            name: "front wheel".into(),
            mass: m_f,
            velocity: v_front.clone(),
            angular_velocity: w_f.clone(),
            inertia: Some(dyadic(h, if_xx, if_yy, if_xx, zero)),
        },
    ];
    let weight = |g: &mut Graph, m: Id| {
        let mg = g.mul(m, grav);
        Vector::new(n, [zero, zero, mg])
    };
    let mut loads = Vec::new();
    for (m, v) in [(m_r, &v_rear), (m_b, &v_b), (m_h, &v_h), (m_f, &v_front)] {
        loads.push(Load::Force {
            velocity: v.clone(),
            force: weight(&mut g, m),
        });
    }
    // lean torque on B about the yawed x axis, reaction on the ground
    loads.push(Load::Torque {
        angular_velocity: w_b.clone(),
        torque: Vector::new(yf, [t_phi, zero, zero]),
    });
    // steer torque: +T on H, -T on B, along the steer axis (Bs z = H z)
    let neg_td = minus(&mut g, t_delta);
    loads.push(Load::Torque {
        angular_velocity: w_h,
        torque: Vector::new(h, [zero, zero, t_delta]),
    });
    loads.push(Load::Torque {
        angular_velocity: w_b,
        torque: Vector::new(h, [zero, zero, neg_td]),
    });

    let sys = System {
        coordinates: q.clone(),
        speeds: vec![u_lean, u_steer, v],
        // eliminated in this order, against the front wheel's lateral
        // rolling, its longitudinal rolling and then the velocity form of
        // the configuration constraint (appended by kane::derive): pivots
        // that stay away from zero (the yaw rate's lateral lever is about
        // the wheel base; the pitch rate moves the front contact vertically)
        dependent: vec![u_yaw, u_front, u_pitch],
        kinematics: kin,
        constraints: vec![sf[1], sf[0]],
        dependent_coordinates: vec![q[4]],
        configuration_constraints: vec![height],
        bodies,
        loads,
        ..Default::default()
    };
    let eq = kane::derive(&mut g, &fr, &sys)?;
    let ke = kane::kinetic_energy(&mut g, &fr, &sys, &eq);
    let mut pe_terms = vec![(ke, 1.0)];
    for (m, pos) in [
        (m_r, &rear_centre),
        (m_b, &b_star),
        (m_h, &h_star),
        (m_f, &front_centre),
    ] {
        let z = fr.express(&mut g, pos, yf)[2];
        pe_terms.push((g.product(&[m, grav, z]), -1.0));
    }
    let energy = g.add_terms(0.0, &pe_terms);
    let slip = [sr[0], sr[1], sf[0], sf[1]];
    let slip = g.substitute(&slip, &eq.dependent);
    let mut bld = Model::builder("bicycle", g, &sys, &eq).doc(
        "the Whipple bicycle of the Meijaard et al. (2007) benchmark (x forward, y right, z down; SI units)",
    );
    for ((name, value, unit, doc), domain) in BICYCLE_PARAMS.into_iter().zip(BICYCLE_DOMAINS) {
        bld = bld.param_in(name, value, unit, doc, domain);
    }
    Ok(bld
        .input("T_phi", 0.0, "N m", "lean torque on the rear frame about the yawed x axis")
        .input("T_delta", 0.0, "N m", "steer torque on the front assembly (reaction on the rear frame)")
        .output(
            "energy",
            "kinetic plus gravitational potential energy (z = 0 at the ground, z down)",
            &[energy],
        )
        .output(
            "contact_slip",
            "velocities of the wheels' material points at the contacts, yawed x and y: rear, then front (zero by the rolling constraints)",
            &slip,
        )
        .build()?)
}
