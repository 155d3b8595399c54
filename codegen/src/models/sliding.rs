//! The sliding top: the paper's top with no rolling constraint, derived by
//! the same Kane's method on the same surface (issue "The top that
//! slides").
//!
//! The configuration is the rolling top's (q1, q2 locate the tip's centre R
//! on the surface h, eq. 4; q3, q4, q5 are the 1-2-3 rotations), but all
//! five speeds are independent: u1 = q̇1, u2 = q̇2, u3, u4, u5 as in eqs.
//! (6)-(7). The point P of the top at the contact, P = R − r1 n, slips with
//! `v_P = v_R + ω × (−r1 n)` (eq. 8 without its right-hand zero).
//!
//! Loads: gravity −mg c3 at M, the torque τ d3, and a friction force F at
//! P given as three inputs `fx, fy, fz` on C's basis. Coulomb's law makes F
//! depend on the normal force, `F = −μk Fn v_P/|v_P|`, and Fn on the
//! accelerations. The derivation exposes Fn with an *auxiliary speed* `un`
//! along the normal (R's velocity gets `+ un n`; [`crate::kane::System::auxiliary_speeds`]):
//! its row of Kane's equations, which the motion does not satisfy,
//! gives `Fn = Σ row[s] u̇ₛ − row[5]` (output `normal_force_row`). The
//! alternative, an augmented linear system for u̇ and Fn together, would
//! have made the mass matrix of the model unsymmetric and the Coulomb law
//! part of the generated code; with the auxiliary speed the model keeps the
//! symmetric mass matrix every other model has (one emitter, one
//! LDLᵀ, the generic Jacobian), and F stays an input, so the same model
//! runs with Coulomb friction, with the friction that rolling demands
//! (which must reproduce the rolling top), or with none. The runtime
//! (`kanegen_runtime::coulomb`) solves the scalar linear equation for Fn:
//! u̇ is affine in F, so with `F = Fn k` (k = −μk v_P/|v_P|) two
//! evaluations of ẋ, at F = 0 and at F = k, give u̇ and Fn exactly.

use crate::expr::{Id, SymId};
use crate::frame::{Dyadic, Vector};
use crate::kane::{self, Body, Load, System};
use crate::model::{Domain, Model, ModelBuilder};
use crate::top::{Geometry, ModelError, Orientation};

/// State names of the sliding top, in order.
pub const STATE_NAMES: [&str; 10] = ["q1", "q2", "q3", "q4", "q5", "u1", "u2", "u3", "u4", "u5"];

/// Names of the inputs, in order: the torque about d3 and the friction
/// force at P on C's basis.
pub const INPUT_NAMES: [&str; 4] = ["tau", "fx", "fy", "fz"];

/// Index of each output of [`model_on`], in order.
pub mod outputs {
    /// `normal_force_row` (6 values).
    pub const NORMAL_FORCE_ROW: usize = 0;
    /// `slip_velocity` (3).
    pub const SLIP_VELOCITY: usize = 1;
    /// `slip_rate` (18).
    pub const SLIP_RATE: usize = 2;
    /// `normal` (3).
    pub const NORMAL: usize = 3;
    /// `spin` (1).
    pub const SPIN: usize = 4;
    /// `energy` (1).
    pub const ENERGY: usize = 5;
    /// `jellett` (1): Jellett's quantity L_M · (r1 n + r2 d3).
    pub const JELLETT: usize = 6;
    /// `axes` (9): the body axes e1, e2, e3 on C's basis.
    pub const AXES: usize = 7;
}

/// The sliding top's parameter domains, in [`crate::top::PARAM_NAMES`]
/// order: today the rolling top's ([`crate::top::PARAM_DOMAINS`]: m, r1,
/// I1, I3 positive, g any, r2 of either sign). Declared here, apart from
/// the rolling top's, so that either model can restrict what it admits
/// without touching the other.
pub const PARAM_DOMAINS: [Domain; 6] = crate::top::PARAM_DOMAINS;

/// The sliding top on a surface (expression text in `x`, `y`, or a built-in
/// name) as a generic [`Model`] named `top_sliding`: state q1..q5, u1..u5;
/// parameters m, g, r1, r2, I1, I3 (Table 1; domains [`PARAM_DOMAINS`]); inputs τ, fx, fy, fz;
/// outputs (see [`outputs`]): `normal_force_row`, `slip_velocity` (v_P on
/// C's basis), `slip_rate` (d v_P/dt with every u̇ = 0 (3), then ∂v_P/∂uᵣ
/// for r = 1..5 (5 × 3): the slip's rate is their sum with u̇), `normal`
/// (n on C's basis), `spin` (ω·d3, whose product with τ is the torque's
/// power), `energy`, `jellett` (L_M · (r1 n + r2 d3)) and `axes` (the body
/// axes e1, e2, e3 on C's basis).
pub fn model_on(surface: &str) -> Result<Model, ModelError> {
    model_on_with(surface, Orientation::Euler123)
}

/// [`model_on`] with the orientation described by `orientation`: named
/// `top_sliding` (state q1..q5, u1..u5) or `top_sliding_quaternion` (state
/// q1, q2, e0..e3, u1, u2, w1, w2, w3; w the angular velocity on E's basis).
pub fn model_on_with(surface: &str, orientation: Orientation) -> Result<Model, ModelError> {
    let Geometry {
        graph: mut g,
        sym,
        fr,
        c,
        d,
        e: ef,
        omega,
        kin,
        v_r,
        n: _,
        n_vec,
    } = Geometry::with_orientation(orientation);
    let coordinates = sym.coordinates();
    let src = crate::surface::builtin(surface).unwrap_or(surface);
    let h =
        crate::surface::parse_str(&mut g, src).map_err(|e| ModelError::Surface(e.to_string()))?;
    let [m, grav, r1, r2, i1, i3] = std::array::from_fn(|i| g.sym(sym.params[i]));
    let taue = g.sym(sym.tau);
    let he = g.sym(sym.surface[0]);
    let zero = g.num(0.0);
    let un: SymId = g.symbol("un");
    let une = g.sym(un);
    let fsym: [SymId; 3] = std::array::from_fn(|i| g.symbol(INPUT_NAMES[1 + i]));
    let fe: [Id; 3] = fsym.map(|s| g.sym(s));

    // R's velocity with the auxiliary speed along the normal
    let along = fr.scale(&mut g, &n_vec, une);
    let v_r_aux = fr.add(&mut g, &v_r, &along);
    // P, the top's point at the contact, and M
    let minus_r1 = g.neg(r1);
    let r_rp = fr.scale(&mut g, &n_vec, minus_r1);
    let w_x_rp = fr.cross_in(&mut g, &omega, &r_rp, c);
    let v_p = fr.add(&mut g, &v_r_aux, &w_x_rp);
    let r_rm = Vector::new(d, [zero, zero, r2]);
    let w_x_rm = fr.cross_in(&mut g, &omega, &r_rm, c);
    let v_m = fr.add(&mut g, &v_r_aux, &w_x_rm);
    let inertia = Dyadic {
        frame: d,
        m: [[i1, zero, zero], [zero, i1, zero], [zero, zero, i3]],
    };
    let gravity = Vector::new(c, [zero, zero, g.mul(m, grav)].map(|x| g.neg(x)));
    let torque = Vector::new(d, [zero, zero, taue]);
    let friction = Vector::new(c, fe);
    let system = System {
        coordinates: coordinates.clone(),
        speeds: sym.u.to_vec(),
        kinematics: kin.clone(),
        bodies: vec![Body {
            name: "top".into(),
            mass: m,
            velocity: v_m.clone(),
            angular_velocity: omega.clone(),
            inertia: Some(inertia),
        }],
        loads: vec![
            Load::Force {
                velocity: v_m,
                force: gravity,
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
    let eq = kane::derive(&mut g, &fr, &system)?;

    // outputs, with the surface still abstract
    let zero_un = [(un, zero)];
    let v_p0 = fr.substitute(&mut g, &v_p, &zero_un);
    let slip = fr.express(&mut g, &v_p0, c);
    let slip_vec = Vector::new(c, slip);
    let rate0 = fr.dt(&mut g, &slip_vec, c, &kin);
    let mut slip_rate = fr.express(&mut g, &rate0, c).to_vec();
    for &s in &sym.u {
        let p = fr.partial(&mut g, &slip_vec, s);
        slip_rate.extend(fr.express(&mut g, &p, c));
    }
    let mut row = eq.auxiliary_mass[0].clone();
    row.push(eq.auxiliary_forcing[0]);
    let d3 = fr.unit(&mut g, d, 3);
    let spin = fr.dot(&mut g, &omega, &d3);
    let ke = kane::kinetic_energy(&mut g, &fr, &system, &eq);
    let z_m = {
        let d3c = fr.express(&mut g, &d3, c);
        let t = g.mul(r2, d3c[2]);
        g.add(he, t)
    };
    let pe = g.product(&[m, grav, z_m]);
    let energy = g.add(ke, pe);
    let normal = n_vec.terms[0].1;
    let l_m = {
        let inertia = system.bodies[0]
            .inertia
            .clone()
            .expect("the top has inertia");
        fr.dyadic_dot(&mut g, &inertia, &omega)
    };
    let rho = {
        let r_pr = fr.scale(&mut g, &n_vec, r1);
        fr.add(&mut g, &r_pr, &r_rm)
    };
    let jellett = fr.dot_in(&mut g, &l_m, &rho, c);
    let mut axes = Vec::new();
    for k in 1..=3 {
        let ek = fr.unit(&mut g, ef, k);
        axes.extend(fr.express(&mut g, &ek, c));
    }

    // bind the surface everywhere
    let (map, _) = Geometry::surface_map(&mut g, &sym, h);
    let n_sp = eq.speeds.len();
    let mut flat: Vec<Id> = Vec::new();
    for q in &coordinates {
        let rate = eq.kinematics.iter().find(|(k, _)| k == q).map(|(_, r)| *r);
        flat.push(rate.ok_or_else(|| ModelError::Surface("missing kinematics".into()))?);
    }
    for r in &eq.mass {
        flat.extend(r);
    }
    flat.extend(&eq.forcing);
    let outs: [&[Id]; 8] = [
        &row,
        &slip,
        &slip_rate,
        &normal,
        &[spin],
        &[energy],
        &[jellett],
        &axes,
    ];
    for o in outs {
        flat.extend(o);
    }
    let b = g.substitute(&flat, &map);
    let mut at = 0;
    let mut take = |k: usize| {
        let v = b[at..at + k].to_vec();
        at += k;
        v
    };
    let kinematics = take(coordinates.len());
    let mass: Vec<Vec<Id>> = (0..n_sp).map(|_| take(n_sp)).collect();
    let forcing = take(n_sp);
    let row = take(6);
    let slip = take(3);
    let slip_rate = take(18);
    let normal = take(3);
    let spin = take(1);
    let energy = take(1);
    let jellett = take(1);
    let axes = take(9);
    let mut state = coordinates.clone();
    state.extend(sym.u);
    let name = match orientation {
        Orientation::Euler123 => "top_sliding",
        Orientation::Quaternion => "top_sliding_quaternion",
    };
    let n_coords = coordinates.len();
    let mut mb = ModelBuilder::from_parts(name, g, state, n_coords, kinematics, mass, forcing).doc(
        "the paper's top with a spherical tip sliding on a surface h(x, y), friction at the contact an input (g, cm, s)",
    );
    mb = crate::top::declare_params_in(mb, PARAM_DOMAINS);
    mb.input("tau", 0.0, "dyne cm", "applied torque about the symmetry axis d3")
        .input("fx", 0.0, "dyne", "friction force at the contact point, c1 component")
        .input("fy", 0.0, "dyne", "friction force at the contact point, c2 component")
        .input("fz", 0.0, "dyne", "friction force at the contact point, c3 component")
        .output(
            "normal_force_row",
            "the normal force Fn = sum_s row[s] u̇s - row[5] (Kane's row of the auxiliary speed along the normal)",
            &row,
        )
        .output("slip_velocity", "velocity v_P of the top's point at the contact, on C's basis", &slip)
        .output(
            "slip_rate",
            "d v_P/dt with every u̇ = 0 (3), then the partial derivatives of v_P by u1..u5 (5 x 3), on C's basis",
            &slip_rate,
        )
        .output("normal", "unit surface normal n on C's basis", &normal)
        .output("spin", "ω·d3, the rate the torque tau does work at", &spin)
        .output("energy", "total energy: kinetic plus gravitational potential (datum z = 0)", &energy)
        .output("jellett", crate::top::JELLETT_DOC, &jellett)
        .output("axes", crate::top::AXES_DOC, &axes)
        .build()
        .map_err(|e| ModelError::Surface(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On the flat surface, the top standing upright and at rest presses
    /// with its weight (Fn = m g), whatever the surface code does.
    #[test]
    fn upright_at_rest_the_normal_force_is_the_weight() {
        let model = model_on("flat").unwrap();
        let t = model.tapes().unwrap();
        let p = model.defaults();
        let x = [0.0; 10];
        let inp = [0.0; 4];
        let xd = t.xdot(&x, &p, &inp).unwrap();
        let row = t.outputs[outputs::NORMAL_FORCE_ROW].eval(&t.pack(&x, &p, &inp).unwrap());
        let fnorm: f64 = (0..5).map(|s| row[s] * xd[5 + s]).sum::<f64>() - row[5];
        assert!((fnorm - p[0] * p[1]).abs() < 1e-9 * p[0] * p[1], "{fnorm}");
        assert_eq!(model.state_names(), STATE_NAMES);
    }
}
