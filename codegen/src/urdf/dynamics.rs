//! Kane's method on a [`Tree`]: frames, velocities, bodies and loads from
//! the tree, [`kane::derive`], and the [`Model`] with its outputs.

use super::error::{UrdfError, UrdfErrorKind};
use super::tree::{JointKind, Mat3, Tree};
use crate::expr::{Graph, Id, SymId};
use crate::frame::{Dyadic, FrameId, Frames, Vector};
use crate::kane::{self, Body, Load, System};
use crate::model::{Domain, Model};

/// `x`, made exactly 0 or ±1 when within 1e-15 of it (the quarter turns
/// of URDF files: `cos(π/2)` is 6e-17 in floating point), so that such
/// rotations cost nothing in the equations.
fn snap(x: f64) -> f64 {
    if x.abs() < 1e-15 {
        0.0
    } else if (x.abs() - 1.0).abs() < 1e-15 {
        x.signum()
    } else {
        x
    }
}

/// A frame turned from `parent` by the constant rotation `r` (its columns
/// the new basis on the parent's), held as one numeric direction cosine
/// matrix: converting a triple through it costs at most 9 multiplications
/// and 6 additions, nothing where an entry is 0 or ±1 (entries [`snap`]ped).
/// The identity is no frame at
/// all (`parent` is returned). The frame turns with its parent: its angular
/// velocity is set to the parent's.
fn constant_frame(
    g: &mut Graph,
    fr: &mut Frames,
    name: &str,
    parent: FrameId,
    r: &Mat3,
) -> FrameId {
    let r = r.map(|row| row.map(snap));
    let identity = (0..3).all(|i| (0..3).all(|j| r[i][j] == if i == j { 1.0 } else { 0.0 }));
    if identity {
        return parent;
    }
    let zero = g.num(0.0);
    let c = r.map(|row| row.map(|x| g.num(x)));
    let f = fr.orient_matrix(g, name, parent, c, [zero; 3]);
    let omega = fr.omega(parent).clone();
    fr.set_omega(f, omega);
    f
}

/// A joint or link name as a snake-case identifier.
pub fn identifier(name: &str) -> String {
    crate::model::snake_identifier(name, "j")
}

fn unique(what: &'static str, names: &[&str]) -> Result<Vec<String>, UrdfError> {
    let ids: Vec<String> = names.iter().map(|n| identifier(n)).collect();
    for i in 0..ids.len() {
        if let Some(j) = (0..i).find(|&j| ids[j] == ids[i]) {
            return Err(UrdfError::new(UrdfErrorKind::NameClash {
                what,
                a: names[j].to_string(),
                b: names[i].to_string(),
                ident: ids[i].clone(),
            }));
        }
    }
    Ok(ids)
}

fn num3(g: &mut Graph, v: &[f64; 3]) -> [Id; 3] {
    [g.num(v[0]), g.num(v[1]), g.num(v[2])]
}

/// `a × b` of two triples on one basis.
fn cross3(g: &mut Graph, a: &[Id; 3], b: &[Id; 3]) -> [Id; 3] {
    [(1, 2), (2, 0), (0, 1)].map(|(i, j)| {
        let p = g.mul(a[i], b[j]);
        let q = g.mul(a[j], b[i]);
        g.sub(p, q)
    })
}

/// `a + b` of two triples on one basis.
fn add3(g: &mut Graph, a: &[Id; 3], b: &[Id; 3]) -> [Id; 3] {
    [0, 1, 2].map(|k| g.add(a[k], b[k]))
}

/// The rotation matrix (row-major: `R[i][k]` is the base's axis `i`
/// component of the leaf's axis `k`) of a leaf fixed to `body` (`None`: the
/// base) with its axes `rot` (columns) on the body's basis.
fn leaf_rotation(g: &mut Graph, fr: &Frames, body: Option<FrameId>, rot: &Mat3) -> Vec<Id> {
    let world = fr.root();
    let columns: Vec<[Id; 3]> = (0..3)
        .map(|k| {
            let c = num3(g, &[rot[0][k], rot[1][k], rot[2][k]]);
            match body {
                None => c,
                Some(b) => fr.convert(g, b, world, c),
            }
        })
        .collect();
    (0..3)
        .flat_map(|i| columns.iter().map(move |c| c[i]))
        .collect()
}

/// The model of `tree`, named `name`: state `q_<joint>` then `u_<joint>`
/// (u = q̇), inputs `tau_<joint>` (the joint's effort: a torque about a
/// revolute axis, a force along a prismatic one), parameters `g` (gravity,
/// along −z of the base) and `damping_<joint>` (viscous, from the URDF's
/// `<dynamics damping>`). Outputs: `bias` (h with M u̇ + h = τ),
/// `energy`, and `<leaf>_position` and `<leaf>_rotation` for each leaf
/// link.
pub fn model(tree: &Tree, name: &str) -> Result<Model, UrdfError> {
    let joints: Vec<&str> = tree.bodies.iter().map(|b| b.joint.as_str()).collect();
    let jid = unique("joint", &joints)?;
    let leaves: Vec<&str> = tree.leaves.iter().map(|l| l.link.as_str()).collect();
    let lid = unique("link", &leaves)?;
    let mut g = Graph::new();
    let q: Vec<SymId> = jid.iter().map(|j| g.symbol(&format!("q_{j}"))).collect();
    let u: Vec<SymId> = jid.iter().map(|j| g.symbol(&format!("u_{j}"))).collect();
    let tau: Vec<Id> = jid.iter().map(|j| g.var(&format!("tau_{j}"))).collect();
    let damping: Vec<Id> = jid.iter().map(|j| g.var(&format!("damping_{j}"))).collect();
    let grav = g.var("g");
    let zero = g.num(0.0);
    let mut fr = Frames::new("world");
    let world = fr.root();
    let kin: Vec<(SymId, Id)> = q.iter().zip(&u).map(|(&q, &u)| (q, g.sym(u))).collect();
    // per body: its frame and origin position, and on its own basis the
    // velocity of its origin, its angular velocity and the base's upward
    // unit vector, each from its parent's by one joint's rotation (so that
    // no expression carries the product of all the rotations above it)
    let mut frames: Vec<FrameId> = Vec::new();
    let mut pos: Vec<Vector> = Vec::new();
    let mut vel: Vec<[Id; 3]> = Vec::new();
    let mut omg: Vec<[Id; 3]> = Vec::new();
    let mut up: Vec<[Id; 3]> = Vec::new();
    let mut bodies = Vec::new();
    let mut loads = Vec::new();
    let mut potential = Vec::new();
    let one = g.num(1.0);
    for (i, b) in tree.bodies.iter().enumerate() {
        let (pf, p_pos, p_vel, p_omega, p_up) = match b.parent {
            None => (
                world,
                Vector::zero(),
                [zero; 3],
                [zero; 3],
                [zero, zero, one],
            ),
            Some(p) => (frames[p], pos[p].clone(), vel[p], omg[p], up[p]),
        };
        let k = constant_frame(&mut g, &mut fr, &format!("{}_k", jid[i]), pf, &b.rotation);
        let (qe, ue) = (g.sym(q[i]), g.sym(u[i]));
        let (sq, su) = if b.sign < 0.0 {
            (g.neg(qe), g.neg(ue))
        } else {
            (qe, ue)
        };
        let along = |f: FrameId, x: Id| {
            let mut c = [zero; 3];
            c[b.axis] = x;
            Vector::new(f, c)
        };
        // K's origin from the parent's, and its velocity, on the parent's basis
        let offset = num3(&mut g, &b.offset);
        let w_x_o = cross3(&mut g, &p_omega, &offset);
        let v_k = add3(&mut g, &p_vel, &w_x_o);
        let offset = Vector::new(pf, offset);
        // r: the body's origin from the parent's; v, w: the body's origin
        // velocity and angular velocity on its own basis
        let (bf, r, v, w) = match b.kind {
            JointKind::Revolute => {
                let (c, s) = (g.cos(sq), g.sin(sq));
                let bf = fr.rotate_cos_sin(&mut g, &jid[i], k, b.axis + 1, c, s, su);
                let v = fr.convert(&mut g, pf, bf, v_k);
                let mut w = fr.convert(&mut g, pf, bf, p_omega);
                w[b.axis] = g.add(w[b.axis], su);
                (bf, offset, v, w)
            }
            JointKind::Prismatic => {
                let slide = along(k, sq);
                let r = fr.add(&mut g, &offset, &slide);
                let w = fr.convert(&mut g, pf, k, p_omega);
                let v = fr.convert(&mut g, pf, k, v_k);
                // + ω × (s k_axis) + ṡ k_axis
                let mut d = [zero; 3];
                d[b.axis] = sq;
                let w_x_d = cross3(&mut g, &w, &d);
                let mut v = add3(&mut g, &v, &w_x_d);
                v[b.axis] = g.add(v[b.axis], su);
                (k, r, v, w)
            }
        };
        let omega = fr.simplify(&mut g, &Vector::new(bf, w));
        fr.set_omega(bf, omega.clone());
        let up_b = fr.convert(&mut g, pf, bf, p_up);
        let position = fr.add(&mut g, &p_pos, &r);
        // the joint's effort and damping act on the relative motion
        let rel_rate = along(bf, su);
        let du = g.mul(damping[i], ue);
        let effort = g.sub(tau[i], du);
        let sign = g.num(b.sign);
        let effort = g.mul(sign, effort);
        let effort = along(bf, effort);
        loads.push(match b.kind {
            JointKind::Revolute => Load::Torque {
                angular_velocity: rel_rate,
                torque: effort,
            },
            JointKind::Prismatic => Load::Force {
                velocity: rel_rate,
                force: effort,
            },
        });
        if b.mass != 0.0 || b.inertia.iter().flatten().any(|&x| x != 0.0) {
            let com = num3(&mut g, &b.com);
            let w_x_c = cross3(&mut g, &w, &com);
            let v_com = add3(&mut g, &v, &w_x_c);
            let v_com = fr.simplify(&mut g, &Vector::new(bf, v_com));
            let com = Vector::new(bf, com);
            let m = g.num(b.mass);
            let rows = b.inertia.map(|r| num3(&mut g, &r));
            bodies.push(Body {
                name: b.link.clone(),
                mass: m,
                velocity: v_com.clone(),
                angular_velocity: omega,
                inertia: Some(Dyadic { frame: bf, m: rows }),
            });
            let mg = g.mul(m, grav);
            let down = g.neg(mg);
            let weight = up_b.map(|x| g.mul(down, x));
            loads.push(Load::Force {
                velocity: v_com,
                force: Vector::new(bf, weight),
            });
            let p_com = fr.add(&mut g, &position, &com);
            let z = fr.express(&mut g, &p_com, world)[2];
            potential.push(g.product(&[m, grav, z]));
        }
        frames.push(bf);
        pos.push(position);
        vel.push(v);
        omg.push(w);
        up.push(up_b);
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
    let mut e = vec![ke];
    e.extend(potential);
    let energy = g.sum(&e);
    // h = τ − f (f is linear in τ with unit coefficients)
    let zero_tau: Vec<(SymId, Id)> = jid
        .iter()
        .map(|j| (g.find_symbol(&format!("tau_{j}")).expect("declared"), zero))
        .collect();
    let f0 = g.substitute(&eq.forcing, &zero_tau);
    let bias: Vec<Id> = f0.iter().map(|&f| g.neg(f)).collect();
    let mut leaf_pos = Vec::new();
    for l in &tree.leaves {
        let p = match l.body {
            None => Vector::new(world, num3(&mut g, &l.offset)),
            Some(b) => {
                let off = Vector::new(frames[b], num3(&mut g, &l.offset));
                fr.add(&mut g, &pos[b], &off)
            }
        };
        leaf_pos.push(fr.express(&mut g, &p, world));
    }
    let leaf_rot: Vec<Vec<Id>> = tree
        .leaves
        .iter()
        .map(|l| leaf_rotation(&mut g, &fr, l.body.map(|b| frames[b]), &l.rotation))
        .collect();
    let mut mb = Model::builder(name, g, &sys, &eq).doc(&format!(
        "the robot `{}` from URDF ({} joints; SI units)",
        tree.name,
        tree.bodies.len()
    ));
    mb = mb.param(
        "g",
        9.81,
        "m/s^2",
        "gravitational acceleration, along -z of the base",
    );
    for (b, j) in tree.bodies.iter().zip(&jid) {
        let unit = match b.kind {
            JointKind::Revolute => ("N m s/rad", "N m"),
            JointKind::Prismatic => ("N s/m", "N"),
        };
        mb = mb.param_in(
            &format!("damping_{j}"),
            b.damping,
            unit.0,
            &format!(
                "viscous damping of joint `{}` (URDF <dynamics damping>)",
                b.joint
            ),
            Domain::NonNegative,
        );
    }
    for (b, j) in tree.bodies.iter().zip(&jid) {
        let unit = match b.kind {
            JointKind::Revolute => "N m",
            JointKind::Prismatic => "N",
        };
        mb = mb.input(
            &format!("tau_{j}"),
            0.0,
            unit,
            &format!("effort of joint `{}`", b.joint),
        );
    }
    mb = mb
        .output(
            "bias",
            "bias forces h(q, u) with M(q) u' + h = tau (gravity, Coriolis, centrifugal, damping): Pinocchio's rnea(q, v, 0) with zero damping",
            &bias,
        )
        .output(
            "energy",
            "kinetic plus gravitational potential energy (datum z = 0 of the base)",
            &[energy],
        );
    for (l, (id, p)) in tree.leaves.iter().zip(lid.iter().zip(&leaf_pos)) {
        mb = mb.output(
            &format!("{id}_position"),
            &format!("origin of leaf link `{}` in the base frame", l.link),
            p,
        );
    }
    for (l, (id, r)) in tree.leaves.iter().zip(lid.iter().zip(&leaf_rot)) {
        mb = mb.output(
            &format!("{id}_rotation"),
            &format!(
                "orientation of leaf link `{}`: the rotation matrix, row-major, whose columns are its axes in the base frame (Pinocchio's oMf rotation)",
                l.link
            ),
            r,
        );
    }
    Ok(mb.build()?)
}
