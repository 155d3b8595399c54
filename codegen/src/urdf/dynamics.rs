//! The equations of motion of a [`Tree`]: frames, velocities and
//! accelerations from the tree, Kane's generalized forces summed from the
//! leaves up (a composite-rigid-body mass matrix and a recursive
//! Newton–Euler bias), and the [`Model`] with its outputs.

use super::error::{UrdfError, UrdfErrorKind};
use super::tree::{JointKind, Mat3, Tree};
use crate::expr::{Graph, Id, SymId};
use crate::frame::{FrameId, Frames, Vector};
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

/// The frame of a revolute joint's body: `parent` turned by the constant
/// rotation `r` (columns the joint frame's basis on the parent's, entries
/// [`snap`]ped) and then by the joint angle (cosine `c`, sine `s`) about
/// the joint frame's basis vector `axis`, held as the one matrix `r ·
/// rot(axis)`.
#[allow(clippy::too_many_arguments)]
fn joint_frame(
    g: &mut Graph,
    fr: &mut Frames,
    name: &str,
    parent: FrameId,
    r: &Mat3,
    axis: usize,
    c: Id,
    s: Id,
) -> FrameId {
    let r = r.map(|row| row.map(snap));
    let (i, j) = ((axis + 1) % 3, (axis + 2) % 3);
    let zero = g.num(0.0);
    let mut m = [[zero; 3]; 3];
    for (row, k) in m.iter_mut().zip(&r) {
        row[axis] = g.num(k[axis]);
        // parent_i = c child_i − s child_j, parent_j = s child_i + c child_j
        row[i] = g.add_terms(0.0, &[(c, k[i]), (s, k[j])]);
        row[j] = g.add_terms(0.0, &[(s, -k[i]), (c, k[j])]);
    }
    let f = fr.orient_matrix(g, name, parent, m, [zero; 3]);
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

/// The inertia about the body's origin of a mass `m` at `c` with the
/// central inertia `central`: `central + m(|c|² E − c cᵀ)`.
fn origin_inertia(m: f64, c: &[f64; 3], central: &Mat3) -> Mat3 {
    let cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
    let mut j = *central;
    for a in 0..3 {
        for b in 0..3 {
            let e = if a == b { cc } else { 0.0 };
            j[a][b] += m * (e - c[a] * c[b]);
        }
    }
    j
}

/// `a · b` of two triples on one basis.
fn dot3(g: &mut Graph, a: &[Id; 3], b: &[Id; 3]) -> Id {
    let p = [0, 1, 2].map(|k| g.mul(a[k], b[k]));
    g.sum(&p)
}

/// `c · a` of a triple.
fn scale3(g: &mut Graph, c: Id, a: &[Id; 3]) -> [Id; 3] {
    a.map(|x| g.mul(c, x))
}

/// `m a` of a 3×3 matrix of numbers and a triple.
fn matvec(g: &mut Graph, m: &[[Id; 3]; 3], a: &[Id; 3]) -> [Id; 3] {
    m.map(|row| dot3(g, &row, a))
}

/// The inertia about a point `d` away: `J + m(|d|² E − d dᵀ) + 2(d·h) E − d
/// hᵀ − h dᵀ` and `h + m d`, for the mass `m`, the first moment `h` and the
/// inertia `J` about the first point (all on one basis).
fn shift_inertia(
    g: &mut Graph,
    m: f64,
    h: &[Id; 3],
    j: &[[Id; 3]; 3],
    d: &[Id; 3],
) -> ([Id; 3], [[Id; 3]; 3]) {
    let mm = g.num(m);
    let md = scale3(g, mm, d);
    let dd = dot3(g, d, d);
    let mdd = g.mul(mm, dd);
    let dh = dot3(g, d, h);
    let diag = g.add_terms(0.0, &[(mdd, 1.0), (dh, 2.0)]);
    let mut out = *j;
    for a in 0..3 {
        for b in 0..3 {
            let ddt = g.mul(md[a], d[b]);
            let dht = g.mul(d[a], h[b]);
            let hdt = g.mul(h[a], d[b]);
            let mut terms = vec![(j[a][b], 1.0), (ddt, -1.0), (dht, -1.0), (hdt, -1.0)];
            if a == b {
                terms.push((diag, 1.0));
            }
            out[a][b] = g.add_terms(0.0, &terms);
        }
    }
    (add3(g, h, &md), out)
}

/// A body's motion, for its inertia forces: its frame and origin, and on
/// its basis its angular velocity and acceleration, its origin's
/// acceleration (gravity included as an upward acceleration) and
/// velocity.
struct Motion<'a> {
    frame: FrameId,
    position: &'a Vector,
    w: &'a [Id; 3],
    alpha: &'a [Id; 3],
    a: &'a [Id; 3],
    v: &'a [Id; 3],
}

/// The inertia force and its moment about the origin (on the body's
/// basis) of a body of mass `m`, mass centre `c` and central inertia
/// `central` (on its basis) in the motion `mo`; its kinetic and potential
/// energy pushed onto `energy`. Nothing for a body with no mass.
fn inertia_forces(
    g: &mut Graph,
    fr: &Frames,
    (mass, c, inertia): (f64, &[f64; 3], &Mat3),
    mo: &Motion,
    grav: Id,
    (kinetic, potential): (&mut Vec<Id>, &mut Vec<Id>),
) -> ([Id; 3], [Id; 3]) {
    let zero = g.num(0.0);
    let (w, alpha, a, v) = (mo.w, mo.alpha, mo.a, mo.v);
    let (mut f, mut nm) = ([zero; 3], [zero; 3]);
    if mass != 0.0 || inertia.iter().flatten().any(|&x| x != 0.0) {
        let com = num3(g, c);
        let m = g.num(mass);
        let central = inertia.map(|r| num3(g, &r));
        // F = m (a + α × c + ω × (ω × c)); N = J α + ω × (J ω) + c × m a,
        // J the inertia about the origin
        let w_x_c = cross3(g, w, &com);
        let a_x_c = cross3(g, alpha, &com);
        let w_x_w_x_c = cross3(g, w, &w_x_c);
        let a_c = add3(g, a, &a_x_c);
        let a_c = add3(g, &a_c, &w_x_w_x_c);
        f = scale3(g, m, &a_c);
        let jo = origin_inertia(mass, c, inertia).map(|r| num3(g, &r));
        let j_a = matvec(g, &jo, alpha);
        let j_w = matvec(g, &jo, w);
        let w_x_jw = cross3(g, w, &j_w);
        let ma = scale3(g, m, a);
        let c_x_ma = cross3(g, &com, &ma);
        nm = add3(g, &j_a, &w_x_jw);
        nm = add3(g, &nm, &c_x_ma);
        // ½ m |v_c|² + ½ ω · I ω
        let v_com = add3(g, v, &w_x_c);
        let vv = dot3(g, &v_com, &v_com);
        let i_w = matvec(g, &central, w);
        let wiw = dot3(g, w, &i_w);
        let mvv = g.mul(m, vv);
        let t = g.add(mvv, wiw);
        let half = g.num(0.5);
        kinetic.push(g.mul(half, t));
        let p_com = fr.add(g, mo.position, &Vector::new(mo.frame, com));
        let z = fr.express(g, &p_com, fr.root())[2];
        potential.push(g.product(&[m, grav, z]));
    }
    (f, nm)
}

/// The floating base's symbols, frame and motion.
struct Base {
    /// Coordinates: the origin's position in the world (x, y, z), then
    /// the unit quaternion e0..e3 of the base's orientation.
    q: Vec<SymId>,
    /// Speeds: the origin's velocity, then the angular velocity, both on
    /// the base's basis (Pinocchio's free-flyer velocity).
    u: Vec<SymId>,
    frame: FrameId,
    pos: Vector,
    v: [Id; 3],
    w: [Id; 3],
    /// The origin's acceleration at zero speed rates, gravity included as
    /// an upward acceleration: `ω × v + g z_world`, on the base's basis.
    a: [Id; 3],
}

/// The floating base's symbols (its joint named `j`), its frame turned
/// from the world by the quaternion, and its motion.
fn floating_base(g: &mut Graph, fr: &mut Frames, j: &str, grav: Id) -> Base {
    let q: Vec<SymId> = ["x", "y", "z", "e0", "e1", "e2", "e3"]
        .iter()
        .map(|c| g.symbol(&format!("q_{j}_{c}")))
        .collect();
    let u: Vec<SymId> = ["vx", "vy", "vz", "wx", "wy", "wz"]
        .iter()
        .map(|c| g.symbol(&format!("u_{j}_{c}")))
        .collect();
    let qe: Vec<Id> = q.iter().map(|&s| g.sym(s)).collect();
    let ue: Vec<Id> = u.iter().map(|&s| g.sym(s)).collect();
    let world = fr.root();
    let w = [ue[3], ue[4], ue[5]];
    let v = [ue[0], ue[1], ue[2]];
    let frame = fr.orient_quaternion(g, j, world, [qe[3], qe[4], qe[5], qe[6]], w);
    let pos = Vector::new(world, [qe[0], qe[1], qe[2]]);
    let zero = g.num(0.0);
    let up = fr.convert(g, world, frame, [zero, zero, grav]);
    let w_x_v = cross3(g, &w, &v);
    let a = add3(g, &w_x_v, &up);
    Base {
        q,
        u,
        frame,
        pos,
        v,
        w,
        a,
    }
}

/// How a body hangs from its parent, for carrying vectors and inertias up:
/// its frame, its parent's, `K`'s origin from the parent's origin (on the
/// parent's basis), and the body's origin from `K`'s (the slide of a
/// prismatic joint; zero for a revolute one), on the body's basis.
struct Link {
    frame: FrameId,
    parent_frame: FrameId,
    offset: [Id; 3],
    slide: [Id; 3],
}

impl Link {
    /// A force `f` and its moment `n` about the body's origin, on the
    /// body's basis, as the same force and its moment about the parent's
    /// origin, on the parent's basis.
    fn force_up(&self, g: &mut Graph, fr: &Frames, n: &[Id; 3], f: &[Id; 3]) -> ([Id; 3], [Id; 3]) {
        let d_x_f = cross3(g, &self.slide, f);
        let n = add3(g, n, &d_x_f);
        let f = fr.convert(g, self.frame, self.parent_frame, *f);
        let n = fr.convert(g, self.frame, self.parent_frame, n);
        let o_x_f = cross3(g, &self.offset, &f);
        (add3(g, &n, &o_x_f), f)
    }

    /// A first moment `h` and inertia `j` of mass `m` about the body's
    /// origin, on the body's basis, about the parent's origin on the
    /// parent's basis.
    fn inertia_up(
        &self,
        g: &mut Graph,
        fr: &Frames,
        m: f64,
        h: &[Id; 3],
        j: &[[Id; 3]; 3],
    ) -> ([Id; 3], [[Id; 3]; 3]) {
        let (h, j) = shift_inertia(g, m, h, j, &self.slide);
        let h = fr.convert(g, self.frame, self.parent_frame, h);
        // R J Rᵀ: the columns of R J, then R times each row of that
        // (J symmetric)
        let rj: Vec<[Id; 3]> = (0..3)
            .map(|k| {
                fr.convert(
                    g,
                    self.frame,
                    self.parent_frame,
                    [j[0][k], j[1][k], j[2][k]],
                )
            })
            .collect();
        let zero = g.num(0.0);
        let mut rjr = [[zero; 3]; 3];
        for a in 0..3 {
            let col = fr.convert(
                g,
                self.frame,
                self.parent_frame,
                [rj[0][a], rj[1][a], rj[2][a]],
            );
            for b in a..3 {
                rjr[a][b] = col[b];
                rjr[b][a] = col[b];
            }
        }
        shift_inertia(g, m, &h, &rjr, &self.offset)
    }
}

/// The model of `tree`, named `name`: state `q_<joint>` then `u_<joint>`
/// (u = q̇), inputs `tau_<joint>` (the joint's effort: a torque about a
/// revolute axis, a force along a prismatic one), parameters `g` (gravity,
/// along −z of the base) and `damping_<joint>` (viscous, from the URDF's
/// `<dynamics damping>`). Outputs: `bias` (h with M u̇ + h = τ),
/// `energy`, and `<leaf>_position` and `<leaf>_rotation` for each leaf
/// link.
///
/// The equations are Kane's, `M u̇ = τ − d u − h`, each generalized force
/// the sum over the bodies below the joint of the partial velocities' dot
/// products with the bodies' inertia forces, but summed recursively, from
/// the leaves up (Featherstone): the mass matrix by composite rigid
/// bodies (each entry the composite inertia of the subtree below the
/// later joint, carried up to the earlier joint's axis), the bias `h` by
/// recursive Newton–Euler at zero acceleration (`rnea(q, u, 0)`, gravity as
/// an upward acceleration of the base), every vector on its own body's
/// basis; so the size is linear in the number of bodies but for the mass
/// matrix's entries, one per pair of a joint and a joint above it.
///
/// With a floating base ([`Tree::floating`]) the state starts with the
/// base's position and unit quaternion `q_<j>_x … q_<j>_e3` and its
/// velocity and angular velocity on its own basis `u_<j>_vx … u_<j>_wz`
/// (Pinocchio's free-flyer); the base is one more body of the recursion
/// (slot `n`), its 6 × 6 block of the mass matrix the composite inertia of
/// the whole robot about its origin.
pub fn model(tree: &Tree, name: &str) -> Result<Model, UrdfError> {
    let mut joints: Vec<&str> = tree.bodies.iter().map(|b| b.joint.as_str()).collect();
    if let Some(f) = &tree.floating {
        joints.push(&f.joint);
    }
    let mut jid = unique("joint", &joints)?;
    let fid = tree.floating.as_ref().map(|_| jid.pop().expect("pushed"));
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
    let n = tree.bodies.len();
    let fb = fid
        .as_ref()
        .map(|j| floating_base(&mut g, &mut fr, j, grav));
    // per body: its frame and origin position, and on its own basis the
    // velocity and acceleration (at zero joint accelerations, gravity
    // included as the base's upward acceleration) of its origin, its
    // angular velocity and angular acceleration, each from its parent's by
    // one joint's rotation (so that no expression carries the product of
    // all the rotations above it)
    let mut frames: Vec<FrameId> = Vec::new();
    let mut links: Vec<Link> = Vec::new();
    let mut pos: Vec<Vector> = Vec::new();
    let mut vel: Vec<[Id; 3]> = Vec::new();
    let mut omg: Vec<[Id; 3]> = Vec::new();
    let mut alp: Vec<[Id; 3]> = Vec::new();
    let mut acc: Vec<[Id; 3]> = Vec::new();
    // the inertia forces of each body: the force and its moment about the
    // body's origin, on its basis (Newton–Euler at zero joint accelerations)
    let mut force: Vec<[Id; 3]> = Vec::new();
    let mut moment: Vec<[Id; 3]> = Vec::new();
    let mut kinetic = Vec::new();
    let mut potential = Vec::new();
    // interned here, as before the floating base, so that no node moves
    let _half = g.num(0.5);
    for (i, b) in tree.bodies.iter().enumerate() {
        let (pf, p_pos, p_vel, p_omega, p_alpha, p_acc) = match b.parent {
            None => match &fb {
                None => (
                    world,
                    Vector::zero(),
                    [zero; 3],
                    [zero; 3],
                    [zero; 3],
                    [zero, zero, grav],
                ),
                Some(fb) => (fb.frame, fb.pos.clone(), fb.v, fb.w, [zero; 3], fb.a),
            },
            Some(p) => (frames[p], pos[p].clone(), vel[p], omg[p], alp[p], acc[p]),
        };
        let k = constant_frame(&mut g, &mut fr, &format!("{}_k", jid[i]), pf, &b.rotation);
        let (qe, ue) = (g.sym(q[i]), g.sym(u[i]));
        let (sq, su) = if b.sign < 0.0 {
            (g.neg(qe), g.neg(ue))
        } else {
            (qe, ue)
        };
        let along = |x: Id| {
            let mut c = [zero; 3];
            c[b.axis] = x;
            c
        };
        // K's origin from the parent's, its velocity and acceleration, on
        // the parent's basis
        let offset = num3(&mut g, &b.offset);
        let w_x_o = cross3(&mut g, &p_omega, &offset);
        let v_k = add3(&mut g, &p_vel, &w_x_o);
        let a_x_o = cross3(&mut g, &p_alpha, &offset);
        let w_x_w_x_o = cross3(&mut g, &p_omega, &w_x_o);
        let a_k = add3(&mut g, &p_acc, &a_x_o);
        let a_k = add3(&mut g, &a_k, &w_x_w_x_o);
        let r_pos = Vector::new(pf, offset);
        // on the body's basis: v, w, alpha, a as above; slide: the body's
        // origin from K's
        let (bf, r, v, w, alpha, a, slide) = match b.kind {
            JointKind::Revolute => {
                let (c, s) = (g.cos(sq), g.sin(sq));
                let bf = if k == pf {
                    fr.rotate_cos_sin(&mut g, &jid[i], k, b.axis + 1, c, s, su)
                } else {
                    // K's constant rotation and the joint's as one matrix
                    // (its entries numbers or `K c ± K s`), so that
                    // carrying a vector across the joint is one product
                    joint_frame(&mut g, &mut fr, &jid[i], pf, &b.rotation, b.axis, c, s)
                };
                let v = fr.convert(&mut g, pf, bf, v_k);
                let w_p = fr.convert(&mut g, pf, bf, p_omega);
                let mut w = w_p;
                w[b.axis] = g.add(w[b.axis], su);
                let alpha_p = fr.convert(&mut g, pf, bf, p_alpha);
                let w_x_s = cross3(&mut g, &w_p, &along(su));
                let alpha = add3(&mut g, &alpha_p, &w_x_s);
                let a = fr.convert(&mut g, pf, bf, a_k);
                (bf, r_pos, v, w, alpha, a, [zero; 3])
            }
            JointKind::Prismatic => {
                let d = along(sq);
                let r = fr.add(&mut g, &r_pos, &Vector::new(k, d));
                let w = fr.convert(&mut g, pf, k, p_omega);
                let alpha = fr.convert(&mut g, pf, k, p_alpha);
                let v = fr.convert(&mut g, pf, k, v_k);
                // + ω × (s k_axis) + ṡ k_axis
                let w_x_d = cross3(&mut g, &w, &d);
                let mut v = add3(&mut g, &v, &w_x_d);
                v[b.axis] = g.add(v[b.axis], su);
                // + α × d + ω × (ω × d) + 2 ω × ṡ k_axis
                let a = fr.convert(&mut g, pf, k, a_k);
                let a_x_d = cross3(&mut g, &alpha, &d);
                let w_x_w_x_d = cross3(&mut g, &w, &w_x_d);
                let two_su = g.scale(2.0, su);
                let coriolis = cross3(&mut g, &w, &along(two_su));
                let a = add3(&mut g, &a, &a_x_d);
                let a = add3(&mut g, &a, &w_x_w_x_d);
                let a = add3(&mut g, &a, &coriolis);
                (k, r, v, w, alpha, a, d)
            }
        };
        let omega = fr.simplify(&mut g, &Vector::new(bf, w));
        fr.set_omega(bf, omega);
        let position = fr.add(&mut g, &p_pos, &r);
        let (f, nm) = inertia_forces(
            &mut g,
            &fr,
            (b.mass, &b.com, &b.inertia),
            &Motion {
                frame: bf,
                position: &position,
                w: &w,
                alpha: &alpha,
                a: &a,
                v: &v,
            },
            grav,
            (&mut kinetic, &mut potential),
        );
        frames.push(bf);
        links.push(Link {
            frame: bf,
            parent_frame: pf,
            offset,
            slide,
        });
        pos.push(position);
        vel.push(v);
        omg.push(w);
        alp.push(alpha);
        acc.push(a);
        force.push(f);
        moment.push(nm);
    }
    // the floating base's own inertia forces, in slot n
    if let (Some(fb), Some(fl)) = (&fb, &tree.floating) {
        let (f, nm) = inertia_forces(
            &mut g,
            &fr,
            (fl.mass, &fl.com, &fl.inertia),
            &Motion {
                frame: fb.frame,
                position: &fb.pos,
                w: &fb.w,
                alpha: &[zero; 3],
                a: &fb.a,
                v: &fb.v,
            },
            grav,
            (&mut kinetic, &mut potential),
        );
        force.push(f);
        moment.push(nm);
    }
    // from the leaves up: each body's force and moment become those of its
    // subtree, and its mass, first moment and inertia (about its origin,
    // on its basis) those of the composite body below its joint
    let mut mass: Vec<f64> = tree.bodies.iter().map(|b| b.mass).collect();
    let mut first: Vec<[Id; 3]> = Vec::with_capacity(n);
    let mut inertia: Vec<[[Id; 3]; 3]> = Vec::with_capacity(n);
    for b in &tree.bodies {
        let mc: [f64; 3] = b.com.map(|c| b.mass * c);
        first.push(num3(&mut g, &mc));
        let jo = origin_inertia(b.mass, &b.com, &b.inertia);
        inertia.push(jo.map(|r| num3(&mut g, &r)));
    }
    if let Some(fl) = &tree.floating {
        mass.push(fl.mass);
        let mc: [f64; 3] = fl.com.map(|c| fl.mass * c);
        first.push(num3(&mut g, &mc));
        let jo = origin_inertia(fl.mass, &fl.com, &fl.inertia);
        inertia.push(jo.map(|r| num3(&mut g, &r)));
    }
    // a body's parent slot: the floating base (slot n) for the bodies on it
    let parent_of = |i: usize| tree.bodies[i].parent.or(fb.as_ref().map(|_| n));
    let mut h = vec![zero; n];
    for i in (0..n).rev() {
        let b = &tree.bodies[i];
        let along = match b.kind {
            JointKind::Revolute => moment[i][b.axis],
            JointKind::Prismatic => force[i][b.axis],
        };
        h[i] = g.scale(b.sign, along);
        if let Some(p) = parent_of(i) {
            let (nm, f) = links[i].force_up(&mut g, &fr, &moment[i], &force[i]);
            moment[p] = add3(&mut g, &moment[p], &nm);
            force[p] = add3(&mut g, &force[p], &f);
            let (hh, jj) = links[i].inertia_up(&mut g, &fr, mass[i], &first[i], &inertia[i]);
            first[p] = add3(&mut g, &first[p], &hh);
            for (row, add) in inertia[p].iter_mut().zip(&jj) {
                for (x, &y) in row.iter_mut().zip(add) {
                    *x = g.add(*x, y);
                }
            }
            mass[p] += mass[i];
        }
    }
    // the mass matrix: the force (and moment) a unit rate of joint i's
    // acceleration asks of the composite body below it, carried up the
    // joints above, each taking its component along its axis
    let mut mm = vec![vec![zero; n]; n];
    // the floating base's rows of each joint's column: force, then moment
    let mut base_col: Vec<[Id; 6]> = Vec::new();
    for (i, b) in tree.bodies.iter().enumerate() {
        let e = {
            let mut e = [zero; 3];
            e[b.axis] = g.num(1.0);
            e
        };
        let (mut nm, mut f) = match b.kind {
            JointKind::Revolute => {
                let jcol = [0, 1, 2].map(|r| inertia[i][r][b.axis]);
                (jcol, cross3(&mut g, &e, &first[i]))
            }
            JointKind::Prismatic => {
                let m = g.num(mass[i]);
                (cross3(&mut g, &first[i], &e), scale3(&mut g, m, &e))
            }
        };
        let component = |nm: &[Id; 3], f: &[Id; 3], j: usize| match tree.bodies[j].kind {
            JointKind::Revolute => nm[tree.bodies[j].axis],
            JointKind::Prismatic => f[tree.bodies[j].axis],
        };
        mm[i][i] = component(&nm, &f, i);
        let mut at = i;
        while let Some(p) = tree.bodies[at].parent {
            (nm, f) = links[at].force_up(&mut g, &fr, &nm, &f);
            let x = component(&nm, &f, p);
            let x = g.scale(b.sign * tree.bodies[p].sign, x);
            mm[i][p] = x;
            mm[p][i] = x;
            at = p;
        }
        if fb.is_some() {
            let (nm, f) = links[at].force_up(&mut g, &fr, &nm, &f);
            let col = [f[0], f[1], f[2], nm[0], nm[1], nm[2]];
            base_col.push(col.map(|x| g.scale(b.sign, x)));
        }
    }
    // with a floating base: its 6 × 6 block, the composite inertia of the
    // whole robot about the base's origin on its basis (linear, then
    // angular), and its bias, the robot's inertia forces carried to it
    let mut h_base = Vec::new();
    if fb.is_some() {
        let m = g.num(mass[n]);
        let mut big = vec![vec![zero; n + 6]; n + 6];
        for k in 0..3 {
            let mut e = [zero; 3];
            e[k] = g.num(1.0);
            // a unit linear acceleration along e: F = m e, N = h × e
            let n_lin = cross3(&mut g, &first[n], &e);
            // a unit angular one: F = e × h, N = J e
            let f_ang = cross3(&mut g, &e, &first[n]);
            for r in 0..3 {
                big[r][k] = if r == k { m } else { zero };
                big[3 + r][k] = n_lin[r];
                big[r][3 + k] = f_ang[r];
                big[3 + r][3 + k] = inertia[n][r][k];
            }
        }
        for (i, col) in base_col.iter().enumerate() {
            for (r, &x) in col.iter().enumerate() {
                big[r][6 + i] = x;
                big[6 + i][r] = x;
            }
            for j in 0..n {
                big[6 + i][6 + j] = mm[i][j];
            }
        }
        mm = big;
        h_base = [force[n], moment[n]].concat();
    }
    // M u̇ = τ − d u − h
    let mut forcing: Vec<Id> = h_base.iter().map(|&x| g.neg(x)).collect();
    forcing.extend((0..n).map(|i| {
        let ui = g.sym(u[i]);
        let du = g.mul(damping[i], ui);
        g.add_terms(0.0, &[(tau[i], 1.0), (du, -1.0), (h[i], -1.0)])
    }));
    let mut bias: Vec<Id> = h_base.clone();
    bias.extend((0..n).map(|i| {
        let ui = g.sym(u[i]);
        let du = g.mul(damping[i], ui);
        g.add(h[i], du)
    }));
    let mut e = kinetic;
    e.extend(potential);
    let energy = g.sum(&e);
    let mut leaf_pos = Vec::new();
    for l in &tree.leaves {
        let p = match l.body {
            None => match &fb {
                None => Vector::new(world, num3(&mut g, &l.offset)),
                Some(fb) => {
                    let off = Vector::new(fb.frame, num3(&mut g, &l.offset));
                    fr.add(&mut g, &fb.pos, &off)
                }
            },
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
        .map(|l| {
            let body = l.body.map(|b| frames[b]).or(fb.as_ref().map(|fb| fb.frame));
            leaf_rotation(&mut g, &fr, body, &l.rotation)
        })
        .collect();
    let mut state = Vec::new();
    let mut kinematics: Vec<Id> = Vec::new();
    let mut residual = None;
    if let Some(fb) = &fb {
        // ṗ = R v (world components), ė = ½ E(e)ᵀ ω
        state.extend(&fb.q);
        let e = [3, 4, 5, 6].map(|k| g.sym(fb.q[k]));
        let pdot = fr.convert(&mut g, fb.frame, world, fb.v);
        kinematics.extend(pdot);
        kinematics.extend(crate::frame::quaternion_kinematics(&mut g, e, fb.w));
        let sq: Vec<(Id, f64)> = e.iter().map(|&x| (g.mul(x, x), 1.0)).collect();
        residual = Some(g.add_terms(-1.0, &sq));
    }
    state.extend(&q);
    let n_coordinates = state.len();
    if let Some(fb) = &fb {
        state.extend(&fb.u);
    }
    state.extend(&u);
    kinematics.extend(u.iter().map(|&s| g.sym(s)));
    let mut mb = crate::model::ModelBuilder::from_parts(
        name,
        g,
        state,
        n_coordinates,
        kinematics,
        mm,
        forcing,
    )
    .doc(&format!(
        "the robot `{}` from URDF ({} joints; SI units)",
        tree.name,
        tree.bodies.len()
    ));
    let down = if fb.is_some() {
        "gravitational acceleration, along -z of the world"
    } else {
        "gravitational acceleration, along -z of the base"
    };
    mb = mb.param("g", 9.81, "m/s^2", down);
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
            if fb.is_some() {
                "kinetic plus gravitational potential energy (datum z = 0 of the world)"
            } else {
                "kinetic plus gravitational potential energy (datum z = 0 of the base)"
            },
            &[energy],
        );
    let in_frame = if fb.is_some() {
        "world frame"
    } else {
        "base frame"
    };
    for (l, (id, p)) in tree.leaves.iter().zip(lid.iter().zip(&leaf_pos)) {
        mb = mb.output(
            &format!("{id}_position"),
            &format!("origin of leaf link `{}` in the {in_frame}", l.link),
            p,
        );
    }
    for (l, (id, r)) in tree.leaves.iter().zip(lid.iter().zip(&leaf_rot)) {
        mb = mb.output(
            &format!("{id}_rotation"),
            &format!(
                "orientation of leaf link `{}`: the rotation matrix, row-major, whose columns are its axes in the {in_frame} (Pinocchio's oMf rotation)",
                l.link
            ),
            r,
        );
    }
    if let Some(r) = residual {
        mb = mb.output(
            crate::model::CONFIGURATION_RESIDUAL,
            "e·e − 1 of the floating base's unit quaternion: zero on a consistent state",
            &[r],
        );
    }
    let mut model = mb.build()?;
    if let Some(r) = residual {
        // e0 the dependent coordinate, as for the top's quaternion
        model.configuration = vec![r];
        model.dependent_coordinates = vec![3];
    }
    Ok(model)
}
