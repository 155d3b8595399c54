//! A URDF robot as a kinematic tree of moving bodies, in numbers.
//!
//! Each moving body is the child side of one revolute, continuous or
//! prismatic joint, with every link hung from it by fixed joints merged in
//! (their masses, mass centres and inertias combined about the body's
//! origin). A body's frame `B` is the joint's frame `K` turned (revolute)
//! or carried (prismatic) by the joint coordinate along one of `K`'s basis
//! vectors: `K` is the URDF joint frame (origin xyz, rpy) turned once more
//! by a constant rotation that takes its basis vector 3 onto the joint
//! axis, unless the axis already is a basis vector (±x, ±y, ±z, the usual
//! case). Everything a body carries (mass centre, inertia, the next joints'
//! origins, leaf links) is given on `B`'s basis.

use super::error::{UrdfError, UrdfErrorKind, line_of};

/// A 3×3 matrix, row-major.
pub type Mat3 = [[f64; 3]; 3];
/// A triple.
pub type Vec3 = [f64; 3];

/// The joint types a body hangs by.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Revolute or continuous: the coordinate is an angle about the axis.
    Revolute,
    /// Prismatic: the coordinate is a displacement along the axis.
    Prismatic,
}

/// One moving body and the joint it hangs by.
#[derive(Clone, Debug)]
pub struct TreeBody {
    /// The joint's name (as in the file).
    pub joint: String,
    /// The URDF name of the link this joint moves (the body's first link).
    pub link: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// The parent body (an index into [`Tree::bodies`], always smaller), or
    /// `None` for the fixed base.
    pub parent: Option<usize>,
    /// The columns are `K`'s basis vectors on the parent body's basis.
    pub rotation: Mat3,
    /// `K`'s origin from the parent body's origin, on the parent's basis.
    pub offset: Vec3,
    /// The basis vector of `K` (0, 1, 2) the joint moves along.
    pub axis: usize,
    /// +1 or −1: the joint axis is `sign · K_axis`.
    pub sign: f64,
    /// The merged mass.
    pub mass: f64,
    /// The merged mass centre from the body's origin, on `B`'s basis.
    pub com: Vec3,
    /// The merged central inertia on `B`'s basis.
    pub inertia: Mat3,
    /// The joint's viscous damping coefficient from `<dynamics damping>`.
    pub damping: f64,
    /// The joint's `<dynamics friction>` (not used: documented as ignored).
    pub friction: f64,
}

/// A link with no child joint: its origin is an end effector.
#[derive(Clone, Debug)]
pub struct Leaf {
    /// The link's name.
    pub link: String,
    /// The body it is fixed to (`None`: the fixed base).
    pub body: Option<usize>,
    /// Its origin from the body's origin, on the body's basis.
    pub offset: Vec3,
    /// The columns are its basis vectors on the body's basis.
    pub rotation: Mat3,
}

/// A robot as a tree of moving bodies.
#[derive(Clone, Debug)]
pub struct Tree {
    /// The robot's name.
    pub name: String,
    /// Bodies, parents before children (depth first, joints in file order).
    pub bodies: Vec<TreeBody>,
    /// Leaf links, in depth-first order.
    pub leaves: Vec<Leaf>,
    /// The floating base, when the file joins its root link (the world)
    /// to the robot by a `<joint type="floating">`; `None`: the root link
    /// is fixed to the world.
    pub floating: Option<FloatingBase>,
}

/// A free-flying base (Pinocchio's `JointModelFreeFlyer`): the base body
/// (the floating joint's child link with everything fixed to it) moves
/// with six degrees of freedom in the world.
#[derive(Clone, Debug)]
pub struct FloatingBase {
    /// The floating joint's name.
    pub joint: String,
    /// The base link (the floating joint's child).
    pub link: String,
    /// Mass of the base body.
    pub mass: f64,
    /// Its mass centre, on its basis.
    pub com: Vec3,
    /// Its central inertia, on its basis.
    pub inertia: Mat3,
}

pub(crate) fn mat_mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut c = [[0.0; 3]; 3];
    for (i, row) in c.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

pub(crate) fn transpose(a: &Mat3) -> Mat3 {
    let mut t = [[0.0; 3]; 3];
    for (i, row) in a.iter().enumerate() {
        for (j, x) in row.iter().enumerate() {
            t[j][i] = *x;
        }
    }
    t
}

pub(crate) fn mat_vec(a: &Mat3, v: &Vec3) -> Vec3 {
    [0, 1, 2].map(|i| (0..3).map(|k| a[i][k] * v[k]).sum())
}

fn add(a: &Vec3, b: &Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

const IDENTITY: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// The simple rotation through `angle` about basis vector `axis` (0..3):
/// its columns are the turned frame's basis on the original's.
pub(crate) fn simple(axis: usize, angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    let (i, j) = ((axis + 1) % 3, (axis + 2) % 3);
    let mut r = IDENTITY;
    r[i][i] = c;
    r[j][j] = c;
    r[j][i] = s;
    r[i][j] = -s;
    r
}

/// URDF's roll, pitch, yaw: `Rz(yaw) Ry(pitch) Rx(roll)`.
pub fn rpy(r: &Vec3) -> Mat3 {
    mat_mul(
        &mat_mul(&simple(2, r[2]), &simple(1, r[1])),
        &simple(0, r[0]),
    )
}

/// `m·(|c|² E − c cᵀ)`: what a point mass `m` at `c` adds to an inertia.
fn steiner(m: f64, c: &Vec3) -> Mat3 {
    let c2: f64 = c.iter().map(|x| x * x).sum();
    let mut r = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = m * (if i == j { c2 } else { 0.0 } - c[i] * c[j]);
        }
    }
    r
}

/// Mass, first moment and inertia about the body's origin, accumulated.
#[derive(Clone, Copy, Default)]
struct Accumulated {
    mass: f64,
    moment: Vec3,
    inertia_origin: Mat3,
}

impl Accumulated {
    fn add(&mut self, m: f64, com: &Vec3, central: &Mat3) {
        self.mass += m;
        let st = steiner(m, com);
        for i in 0..3 {
            self.moment[i] += m * com[i];
            for j in 0..3 {
                self.inertia_origin[i][j] += central[i][j] + st[i][j];
            }
        }
    }
    /// Mass, mass centre, central inertia.
    fn finish(&self) -> (f64, Vec3, Mat3) {
        if self.mass == 0.0 {
            return (0.0, [0.0; 3], self.inertia_origin);
        }
        let c = self.moment.map(|x| x / self.mass);
        let st = steiner(self.mass, &c);
        let mut i = self.inertia_origin;
        for (r, s) in i.iter_mut().zip(&st) {
            for (x, y) in r.iter_mut().zip(s) {
                *x -= y;
            }
        }
        (self.mass, c, i)
    }
}

/// Checks a link's mass and inertia: finite, mass ≥ 0, the tensor
/// positive semi-definite (every principal minor ≥ 0, up to rounding);
/// zero moments are allowed (a point mass, a thin rod).
fn check_inertia(link: &urdf_rs::Link) -> Result<(f64, Mat3), UrdfErrorKind> {
    let i = &link.inertial.inertia;
    let m = link.inertial.mass.value;
    let t = [
        [i.ixx, i.ixy, i.ixz],
        [i.ixy, i.iyy, i.iyz],
        [i.ixz, i.iyz, i.izz],
    ];
    let bad = |why: String| UrdfErrorKind::Inertia {
        link: link.name.clone(),
        why,
    };
    if !m.is_finite() || t.iter().flatten().any(|x| !x.is_finite()) {
        return Err(bad("has a number that is not finite".into()));
    }
    if m < 0.0 {
        return Err(bad(format!("has a negative mass ({m})")));
    }
    let scale = t.iter().flatten().map(|x| x.abs()).fold(0.0, f64::max);
    let tol = 1e-12 * scale.max(f64::MIN_POSITIVE);
    let minors = [
        t[0][0],
        t[1][1],
        t[2][2],
        t[0][0] * t[1][1] - t[0][1] * t[0][1],
        t[0][0] * t[2][2] - t[0][2] * t[0][2],
        t[1][1] * t[2][2] - t[1][2] * t[1][2],
    ];
    let det = t[0][0] * (t[1][1] * t[2][2] - t[1][2] * t[1][2])
        - t[0][1] * (t[0][1] * t[2][2] - t[1][2] * t[0][2])
        + t[0][2] * (t[0][1] * t[1][2] - t[1][1] * t[0][2]);
    if minors[..3].iter().any(|&x| x < -tol)
        || minors[3..].iter().any(|&x| x < -tol * scale)
        || det < -tol * scale * scale
    {
        return Err(bad(format!(
            "is not positive definite (ixx={}, ixy={}, ixz={}, iyy={}, iyz={}, izz={})",
            i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz
        )));
    }
    Ok((m, t))
}

fn finite(what: impl Fn() -> String, v: &[f64]) -> Result<(), UrdfErrorKind> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(UrdfErrorKind::NonFinite(what()))
    }
}

/// The constant rotation `Q` taking basis vector `axis` (times `sign`) to
/// the unit vector `a`: `(Q, axis, sign)`; `Q = I` when `a` is ±x, ±y or ±z.
fn align(a: &Vec3) -> (Mat3, usize, f64) {
    for k in 0..3 {
        let others_zero = (0..3).all(|j| j == k || a[j] == 0.0);
        if others_zero {
            return (IDENTITY, k, a[k].signum());
        }
    }
    // Q = Rz(φ) Ry(θ): Q e3 = (sin θ cos φ, sin θ sin φ, cos θ)
    let theta = a[2].clamp(-1.0, 1.0).acos();
    let phi = a[1].atan2(a[0]);
    (mat_mul(&simple(2, phi), &simple(1, theta)), 2, 1.0)
}

/// Where a link sits: its body, its basis on the body's and its origin.
#[derive(Clone, Copy)]
struct Placement {
    body: Option<usize>,
    rotation: Mat3,
    origin: Vec3,
}

/// Builds the tree of `robot`, whose text is `text` (for the lines of
/// errors).
pub fn build(robot: &urdf_rs::Robot, text: &str) -> Result<Tree, UrdfError> {
    let link_line = |l: &str| line_of(text, "link", l);
    let joint_line = |j: &str| line_of(text, "joint", j);
    // names
    let mut link_names: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
    link_names.sort_unstable();
    if let Some(w) = link_names.windows(2).find(|w| w[0] == w[1]) {
        let name = w[0].to_string();
        return Err(UrdfError::at(
            link_line(&name),
            UrdfErrorKind::Duplicate { what: "link", name },
        ));
    }
    let mut joint_names: Vec<&str> = robot.joints.iter().map(|j| j.name.as_str()).collect();
    joint_names.sort_unstable();
    if let Some(w) = joint_names.windows(2).find(|w| w[0] == w[1]) {
        let name = w[0].to_string();
        return Err(UrdfError::at(
            joint_line(&name),
            UrdfErrorKind::Duplicate {
                what: "joint",
                name,
            },
        ));
    }
    let link_index = |name: &str| robot.links.iter().position(|l| l.name == name);
    // each joint's links; each link's parent joint
    let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
    let mut ends = Vec::with_capacity(robot.joints.len());
    for (ji, j) in robot.joints.iter().enumerate() {
        let missing = |role: &'static str, link: &str| {
            UrdfError::at(
                joint_line(&j.name),
                UrdfErrorKind::MissingLink {
                    joint: j.name.clone(),
                    role,
                    link: link.to_string(),
                },
            )
        };
        let p = link_index(&j.parent.link).ok_or_else(|| missing("parent", &j.parent.link))?;
        let c = link_index(&j.child.link).ok_or_else(|| missing("child", &j.child.link))?;
        if let Some(first) = parent_joint[c] {
            return Err(UrdfError::at(
                joint_line(&j.name),
                UrdfErrorKind::TwoParents {
                    link: j.child.link.clone(),
                    first: robot.joints[first].name.clone(),
                    second: j.name.clone(),
                },
            ));
        }
        parent_joint[c] = Some(ji);
        ends.push((p, c));
    }
    let roots: Vec<usize> = (0..robot.links.len())
        .filter(|&l| parent_joint[l].is_none())
        .collect();
    let root = match roots.as_slice() {
        [r] => *r,
        [] => {
            let j = &robot.joints[0].name;
            return Err(UrdfError::at(
                joint_line(j),
                UrdfErrorKind::Cycle(j.clone()),
            ));
        }
        [a, b, ..] => {
            return Err(UrdfError::at(
                link_line(&robot.links[*b].name),
                UrdfErrorKind::Root(format!(
                    "links `{}` and `{}` both have no parent joint (the robot must be one tree with one root link)",
                    robot.links[*a].name, robot.links[*b].name
                )),
            ));
        }
    };
    // a floating joint: the root link is the world, and the joint's child
    // the base, moving freely
    let mut root = root;
    let mut floating = None;
    {
        let out: Vec<usize> = (0..robot.joints.len())
            .filter(|&ji| ends[ji].0 == root)
            .collect();
        if let Some(&ji) = out
            .iter()
            .find(|&&ji| robot.joints[ji].joint_type == urdf_rs::JointType::Floating)
        {
            let j = &robot.joints[ji];
            let at = |why: &str| {
                UrdfError::at(
                    joint_line(&j.name),
                    UrdfErrorKind::Unsupported {
                        joint: j.name.clone(),
                        why: why.into(),
                    },
                )
            };
            if out.len() != 1 {
                return Err(at(
                    "a floating joint must be the only joint of the root link (the world link that holds the floating base)",
                ));
            }
            if j.origin
                .xyz
                .0
                .iter()
                .chain(&j.origin.rpy.0)
                .any(|&x| x != 0.0)
            {
                return Err(at(
                    "a floating joint's <origin> must be zero (the base's pose in the world is its coordinates)",
                ));
            }
            root = ends[ji].1;
            floating = Some(FloatingBase {
                joint: j.name.clone(),
                link: robot.links[root].name.clone(),
                mass: 0.0,
                com: [0.0; 3],
                inertia: [[0.0; 3]; 3],
            });
        }
    }
    let mut base_acc = Accumulated::default();
    // depth first from the root, joints in file order
    let mut place: Vec<Option<Placement>> = vec![None; robot.links.len()];
    place[root] = Some(Placement {
        body: None,
        rotation: IDENTITY,
        origin: [0.0; 3],
    });
    let mut bodies: Vec<TreeBody> = Vec::new();
    let mut acc: Vec<Accumulated> = Vec::new();
    let mut leaves = Vec::new();
    let mut stack = vec![root];
    while let Some(l) = stack.pop() {
        let here = place[l].expect("placed before pushed");
        // the link's own inertia into its body
        let link = &robot.links[l];
        let (m, central) =
            check_inertia(link).map_err(|k| UrdfError::at(link_line(&link.name), k))?;
        if here.body.is_some() || floating.is_some() {
            let io = &link.inertial.origin;
            finite(
                || format!("the inertial origin of link `{}`", link.name),
                &[io.xyz.0, io.rpy.0].concat(),
            )
            .map_err(|k| UrdfError::at(link_line(&link.name), k))?;
            let r = mat_mul(&here.rotation, &rpy(&io.rpy.0));
            let com = add(&here.origin, &mat_vec(&here.rotation, &io.xyz.0));
            let c = mat_mul(&mat_mul(&r, &central), &transpose(&r));
            match here.body {
                Some(b) => acc[b].add(m, &com, &c),
                None => base_acc.add(m, &com, &c),
            }
        }
        let children: Vec<usize> = (0..robot.joints.len())
            .filter(|&ji| ends[ji].0 == l)
            .collect();
        if children.is_empty() {
            leaves.push(Leaf {
                link: link.name.clone(),
                body: here.body,
                offset: here.origin,
                rotation: here.rotation,
            });
        }
        // pushed in reverse so that the first joint is visited first
        for &ji in children.iter().rev() {
            let j = &robot.joints[ji];
            let at = |k| UrdfError::at(joint_line(&j.name), k);
            let c = ends[ji].1;
            if place[c].is_some() {
                return Err(at(UrdfErrorKind::Cycle(j.name.clone())));
            }
            finite(
                || format!("the origin of joint `{}`", j.name),
                &[j.origin.xyz.0, j.origin.rpy.0].concat(),
            )
            .map_err(at)?;
            let r_j = mat_mul(&here.rotation, &rpy(&j.origin.rpy.0));
            let p_j = add(&here.origin, &mat_vec(&here.rotation, &j.origin.xyz.0));
            use urdf_rs::JointType as T;
            let kind = match j.joint_type {
                T::Fixed => {
                    place[c] = Some(Placement {
                        body: here.body,
                        rotation: r_j,
                        origin: p_j,
                    });
                    stack.push(c);
                    continue;
                }
                T::Revolute | T::Continuous => JointKind::Revolute,
                T::Prismatic => JointKind::Prismatic,
                T::Floating => {
                    return Err(at(UrdfErrorKind::Unsupported {
                        joint: j.name.clone(),
                        why: "a floating joint must join the root link (the world) to the robot's base: it is a floating base, not a joint within the robot".into(),
                    }));
                }
                T::Planar => {
                    return Err(at(UrdfErrorKind::Unsupported {
                        joint: j.name.clone(),
                        why: "planar joints are not supported (revolute, continuous, prismatic and fixed only)".into(),
                    }));
                }
                T::Spherical => {
                    return Err(at(UrdfErrorKind::Unsupported {
                        joint: j.name.clone(),
                        why: "spherical joints are not supported (revolute, continuous, prismatic and fixed only)".into(),
                    }));
                }
            };
            if j.mimic.is_some() {
                return Err(at(UrdfErrorKind::Unsupported {
                    joint: j.name.clone(),
                    why: "mimic joints are not supported (make it fixed, or drop the <mimic> to move it on its own)".into(),
                }));
            }
            let a = j.axis.xyz.0;
            let norm = a.iter().map(|x| x * x).sum::<f64>().sqrt();
            if !norm.is_finite() || norm == 0.0 {
                return Err(at(UrdfErrorKind::Axis(j.name.clone())));
            }
            let (q, axis, sign) = align(&a.map(|x| x / norm));
            let (damping, friction) = j
                .dynamics
                .as_ref()
                .map_or((0.0, 0.0), |d| (d.damping, d.friction));
            finite(
                || format!("the dynamics of joint `{}`", j.name),
                &[damping, friction],
            )
            .map_err(at)?;
            let b = bodies.len();
            bodies.push(TreeBody {
                joint: j.name.clone(),
                link: robot.links[c].name.clone(),
                kind,
                parent: here.body,
                rotation: mat_mul(&r_j, &q),
                offset: p_j,
                axis,
                sign,
                mass: 0.0,
                com: [0.0; 3],
                inertia: [[0.0; 3]; 3],
                damping,
                friction,
            });
            acc.push(Accumulated::default());
            // the child link's basis on B's: v_B = Qᵀ v_C
            place[c] = Some(Placement {
                body: Some(b),
                rotation: transpose(&q),
                origin: [0.0; 3],
            });
            stack.push(c);
        }
    }
    if let Some(ji) = (0..robot.joints.len()).find(|&ji| place[ends[ji].1].is_none()) {
        let j = &robot.joints[ji].name;
        return Err(UrdfError::at(
            joint_line(j),
            UrdfErrorKind::Cycle(j.clone()),
        ));
    }
    for (b, a) in bodies.iter_mut().zip(&acc) {
        let (m, c, i) = a.finish();
        b.mass = m;
        b.com = c;
        b.inertia = i;
    }
    if let Some(f) = floating.as_mut() {
        let (m, c, i) = base_acc.finish();
        f.mass = m;
        f.com = c;
        f.inertia = i;
    }
    if bodies.is_empty() && floating.is_none() {
        return Err(UrdfError::new(UrdfErrorKind::NoJoints));
    }
    Ok(Tree {
        name: robot.name.clone(),
        bodies,
        leaves,
        floating,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rpy_is_fixed_axis_roll_pitch_yaw() {
        // a yaw of 90° takes x to y
        let r = rpy(&[0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        let v = mat_vec(&r, &[1.0, 0.0, 0.0]);
        assert!((v[1] - 1.0).abs() < 1e-15 && v[0].abs() < 1e-15);
        // roll first: a roll of 90° then a yaw of 90° takes z to x
        let r = rpy(&[
            std::f64::consts::FRAC_PI_2,
            0.0,
            std::f64::consts::FRAC_PI_2,
        ]);
        let v = mat_vec(&r, &[0.0, 0.0, 1.0]);
        assert!((v[0] - 1.0).abs() < 1e-15, "{v:?}");
    }

    #[test]
    fn align_takes_a_basis_vector_to_the_axis() {
        for a in [[0.0, 0.0, -1.0], [0.6, 0.0, 0.8], [0.48, 0.6, 0.64]] {
            let (q, k, s) = align(&a);
            let mut e = [0.0; 3];
            e[k] = s;
            let v = mat_vec(&q, &e);
            for i in 0..3 {
                assert!((v[i] - a[i]).abs() < 1e-15, "{a:?} {v:?}");
            }
        }
    }
}
