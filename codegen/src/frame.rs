//! Reference frames, vectors and dyadics.
//!
//! A frame is either the root (the inertial, Newtonian frame) or defined from
//! a parent by a simple rotation through an angle about one of the parent's
//! basis vectors, with a given angular rate ([`Frames::rotate`]), or by four
//! Euler parameters (a unit quaternion) with the angular velocity's three
//! components on its own basis as the rates ([`Frames::orient_quaternion`],
//! with [`quaternion_kinematics`]). Direction cosines are applied along the
//! chain of rotations (never expanded into a composed matrix), and each
//! frame's angular velocity in the root is the sum of the rates along its
//! chain.
//!
//! A [`Vector`] is a sum of component triples, each on some frame's basis,
//! so `u₃ c₁ + u₄ c'₂ + u₅ d₃` is stored as written; [`Frames::express`]
//! brings it onto one basis when an operation needs it.

use crate::expr::{Graph, Id, SymId};

/// Index of a frame in [`Frames`].
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Debug)]
pub struct FrameId(pub usize);

/// How a frame is oriented in its parent.
#[derive(Clone, Debug)]
enum Orientation {
    /// A simple rotation about the parent's axis `axis` (0..3), by its
    /// cosine and sine.
    Simple { axis: usize, cos: Id, sin: Id },
    /// A direction cosine matrix `C` with `parent = C · child` (component
    /// triples): the columns are the child's basis vectors on the parent's.
    Matrix([[Id; 3]; 3]),
}

#[derive(Clone, Debug)]
struct FrameData {
    name: String,
    /// The parent and the orientation in it.
    parent: Option<(FrameId, Orientation)>,
    /// Chain of ancestors from the root down to this frame, inclusive.
    chain: Vec<FrameId>,
    /// Angular velocity in the root frame.
    omega: Vector,
}

/// A vector: a sum of component triples on frame bases.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Vector {
    /// `(frame, [x, y, z])` components; frames appear at most once.
    pub terms: Vec<(FrameId, [Id; 3])>,
}

impl Vector {
    /// The zero vector.
    pub fn zero() -> Vector {
        Vector::default()
    }
    /// A vector with components on one frame's basis.
    pub fn new(f: FrameId, c: [Id; 3]) -> Vector {
        Vector {
            terms: vec![(f, c)],
        }
    }
}

/// A dyadic given by its 3×3 matrix on one frame's basis (e.g. a central
/// inertia dyadic on the body's principal axes).
#[derive(Clone, Debug)]
pub struct Dyadic {
    /// The basis.
    pub frame: FrameId,
    /// Row-major matrix.
    pub m: [[Id; 3]; 3],
}

/// The tree of reference frames.
#[derive(Clone, Debug)]
pub struct Frames {
    frames: Vec<FrameData>,
}

impl Frames {
    /// A tree with just the root frame (id 0), at rest.
    pub fn new(root: &str) -> Frames {
        Frames {
            frames: vec![FrameData {
                name: root.to_string(),
                parent: None,
                chain: vec![FrameId(0)],
                omega: Vector::zero(),
            }],
        }
    }

    /// The root frame.
    pub fn root(&self) -> FrameId {
        FrameId(0)
    }

    /// A frame's name.
    pub fn name(&self, f: FrameId) -> &str {
        &self.frames[f.0].name
    }

    /// Defines a frame from `parent` by a simple rotation through `angle`
    /// about the parent's basis vector `axis` (1, 2 or 3), turning at `rate`.
    ///
    /// # Panics
    /// If `axis` is not 1, 2 or 3 (a programming error, not user input).
    pub fn rotate(
        &mut self,
        g: &mut Graph,
        name: &str,
        parent: FrameId,
        axis: usize,
        angle: Id,
        rate: Id,
    ) -> FrameId {
        assert!((1..=3).contains(&axis), "rotation axis must be 1, 2 or 3");
        let c = g.cos(angle);
        let s = g.sin(angle);
        self.rotate_cos_sin(g, name, parent, axis, c, s, rate)
    }

    /// Like [`Frames::rotate`], with the angle given by its cosine and sine
    /// (`c² + s² = 1`): for an angle that has no elementary function of its
    /// own, such as `atan(z)` with `c = 1/√(1+z²)`, `s = z/√(1+z²)`.
    ///
    /// # Panics
    /// If `axis` is not 1, 2 or 3 (a programming error, not user input).
    #[allow(clippy::too_many_arguments)]
    pub fn rotate_cos_sin(
        &mut self,
        g: &mut Graph,
        name: &str,
        parent: FrameId,
        axis: usize,
        cos: Id,
        sin: Id,
        rate: Id,
    ) -> FrameId {
        assert!((1..=3).contains(&axis), "rotation axis must be 1, 2 or 3");
        let id = FrameId(self.frames.len());
        let mut chain = self.frames[parent.0].chain.clone();
        chain.push(id);
        let zero = g.num(0.0);
        let mut comps = [zero; 3];
        comps[axis - 1] = rate;
        let mut omega = self.frames[parent.0].omega.clone();
        omega.terms.push((id, comps));
        self.frames.push(FrameData {
            name: name.to_string(),
            parent: Some((
                parent,
                Orientation::Simple {
                    axis: axis - 1,
                    cos,
                    sin,
                },
            )),
            chain,
            omega: Vector::zero(),
        });
        let omega = self.simplify(g, &omega);
        self.frames[id.0].omega = omega;
        id
    }

    /// Defines a frame from `parent` by the Euler parameters
    /// `e = (e0, e1, e2, e3)` (`e0` the scalar part: a rotation through θ
    /// about the unit axis λ has `e0 = cos θ/2`, `(e1, e2, e3) = λ sin θ/2`),
    /// turning relative to the parent with angular velocity
    /// `w1 b1 + w2 b2 + w3 b3` on its own basis `b`. Pair it with
    /// [`quaternion_kinematics`] for the coordinates' rates.
    ///
    /// The direction cosines are those of `e/|e|` ([`quaternion_dcm`]):
    /// every entry is a quadratic form divided by `e·e`, so the matrix is
    /// orthonormal for any `e ≠ 0` and the motion does not depend on the
    /// norm at all. Together with kinematic equations that keep `e·e`
    /// constant exactly, the unit norm is an invariant the physics never
    /// reads; its drift under a numerical integrator is reported as a
    /// configuration residual ([`crate::kane::System::unit_quaternions`]).
    pub fn orient_quaternion(
        &mut self,
        g: &mut Graph,
        name: &str,
        parent: FrameId,
        e: [Id; 4],
        w: [Id; 3],
    ) -> FrameId {
        let c = quaternion_dcm(g, e);
        self.orient_matrix(g, name, parent, c, w)
    }

    /// Defines a frame from `parent` by its direction cosine matrix `c`
    /// (`c[i][j]` = pᵢ·bⱼ: parent components are `c` times the new frame's
    /// components), turning relative to the parent with angular velocity
    /// `w1 b1 + w2 b2 + w3 b3` on its own basis. The matrix is taken as
    /// given: it should be orthonormal (a rotation), which is not checked.
    pub fn orient_matrix(
        &mut self,
        g: &mut Graph,
        name: &str,
        parent: FrameId,
        c: [[Id; 3]; 3],
        w: [Id; 3],
    ) -> FrameId {
        let id = FrameId(self.frames.len());
        let mut chain = self.frames[parent.0].chain.clone();
        chain.push(id);
        let mut omega = self.frames[parent.0].omega.clone();
        omega.terms.push((id, w));
        self.frames.push(FrameData {
            name: name.to_string(),
            parent: Some((parent, Orientation::Matrix(c))),
            chain,
            omega: Vector::zero(),
        });
        let omega = self.simplify(g, &omega);
        self.frames[id.0].omega = omega;
        id
    }

    /// Replaces the angular velocity of `f` in the root frame (a frame's
    /// angular velocity defined otherwise than by its rotation's rate, as
    /// an Autolev file may: `W_A_N> = U1*N3>`). Time derivatives in and
    /// of `f` ([`Frames::dt`]) use it from then on.
    pub fn set_omega(&mut self, f: FrameId, omega: Vector) {
        self.frames[f.0].omega = omega;
    }

    /// The parent of `f` (None for the root).
    pub fn parent(&self, f: FrameId) -> Option<FrameId> {
        self.frames[f.0].parent.as_ref().map(|p| p.0)
    }

    /// Number of frames (the root included).
    pub fn len(&self) -> usize {
        self.frames.len()
    }

    /// Always false: the root is always there.
    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }

    /// Unit basis vector `k` (1, 2 or 3) of frame `f`.
    pub fn unit(&self, g: &mut Graph, f: FrameId, k: usize) -> Vector {
        let zero = g.num(0.0);
        let one = g.num(1.0);
        let mut c = [zero; 3];
        c[k - 1] = one;
        Vector::new(f, c)
    }

    /// Angular velocity of `f` in the root frame.
    pub fn omega(&self, f: FrameId) -> &Vector {
        &self.frames[f.0].omega
    }

    /// Components on the parent's basis of a triple given on `f`'s basis.
    fn to_parent(&self, g: &mut Graph, f: FrameId, v: [Id; 3]) -> [Id; 3] {
        let (axis, c, s) = match &self.frames[f.0].parent {
            Some((_, Orientation::Simple { axis, cos, sin })) => (*axis, *cos, *sin),
            Some((_, Orientation::Matrix(m))) => return mat_vec(g, m, v, false),
            None => unreachable!("root has no parent"),
        };
        let (i, j) = ((axis + 1) % 3, (axis + 2) % 3);
        let mut out = v;
        // child_i = c·parent_i + s·parent_j ; child_j = −s·parent_i + c·parent_j
        let (ci, sj, si, cj) = (
            g.mul(c, v[i]),
            g.mul(s, v[j]),
            g.mul(s, v[i]),
            g.mul(c, v[j]),
        );
        out[i] = g.sub(ci, sj);
        out[j] = g.add(si, cj);
        out
    }

    /// Components on `f`'s basis of a triple given on its parent's basis.
    fn onto_child(&self, g: &mut Graph, f: FrameId, v: [Id; 3]) -> [Id; 3] {
        let (axis, c, s) = match &self.frames[f.0].parent {
            Some((_, Orientation::Simple { axis, cos, sin })) => (*axis, *cos, *sin),
            Some((_, Orientation::Matrix(m))) => return mat_vec(g, m, v, true),
            None => unreachable!("root has no parent"),
        };
        let (i, j) = ((axis + 1) % 3, (axis + 2) % 3);
        let mut out = v;
        let (ci, sj, si, cj) = (
            g.mul(c, v[i]),
            g.mul(s, v[j]),
            g.mul(s, v[i]),
            g.mul(c, v[j]),
        );
        out[i] = g.add(ci, sj);
        out[j] = g.sub(cj, si);
        out
    }

    /// Converts a component triple from `from`'s basis to `to`'s basis.
    pub fn convert(&self, g: &mut Graph, from: FrameId, to: FrameId, v: [Id; 3]) -> [Id; 3] {
        let a = &self.frames[from.0].chain;
        let b = &self.frames[to.0].chain;
        let common = a.iter().zip(b).take_while(|(x, y)| x == y).count();
        let mut v = v;
        for &f in a[common..].iter().rev() {
            v = self.to_parent(g, f, v);
        }
        for &f in &b[common..] {
            v = self.onto_child(g, f, v);
        }
        v
    }

    /// The vector on one frame's basis.
    pub fn express(&self, g: &mut Graph, v: &Vector, f: FrameId) -> [Id; 3] {
        let mut acc: [Vec<Id>; 3] = Default::default();
        for (from, c) in &v.terms {
            let c = self.convert(g, *from, f, *c);
            for k in 0..3 {
                acc[k].push(c[k]);
            }
        }
        [g.sum(&acc[0]), g.sum(&acc[1]), g.sum(&acc[2])]
    }

    /// The shallowest ancestor of `f` (or `f` itself) whose basis holds the
    /// triple `c` unchanged: a triple on a frame's rotation axis alone (such
    /// as `u₅ e₃ = u₅ d₃`) is the same triple on the parent's basis.
    fn lift(&self, g: &Graph, f: FrameId, c: &[Id; 3]) -> FrameId {
        let mut f = f;
        while let Some((p, Orientation::Simple { axis, .. })) = &self.frames[f.0].parent {
            if (0..3).all(|k| k == *axis || g.is_num(c[k], 0.0)) {
                f = *p;
            } else {
                break;
            }
        }
        f
    }

    /// Merges terms on the same frame and drops zero triples. A triple along
    /// its frame's rotation axis moves to the parent's basis first (it has
    /// the same components there), so that no frame appears needlessly.
    pub fn simplify(&self, g: &mut Graph, v: &Vector) -> Vector {
        let lifted: Vec<(FrameId, [Id; 3])> = v
            .terms
            .iter()
            .map(|(f, c)| (self.lift(g, *f, c), *c))
            .collect();
        let mut frames: Vec<FrameId> = lifted.iter().map(|(f, _)| *f).collect();
        frames.sort();
        frames.dedup();
        let mut out = Vector::zero();
        for f in frames {
            let mut acc: [Vec<Id>; 3] = Default::default();
            for (ff, c) in &lifted {
                if *ff == f {
                    for k in 0..3 {
                        acc[k].push(c[k]);
                    }
                }
            }
            let c = [g.sum(&acc[0]), g.sum(&acc[1]), g.sum(&acc[2])];
            if !c.iter().all(|&x| g.is_num(x, 0.0)) {
                out.terms.push((f, c));
            }
        }
        out
    }

    /// `a + b`.
    pub fn add(&self, g: &mut Graph, a: &Vector, b: &Vector) -> Vector {
        let mut v = a.clone();
        v.terms.extend(b.terms.iter().cloned());
        self.simplify(g, &v)
    }

    /// `a - b`.
    pub fn sub(&self, g: &mut Graph, a: &Vector, b: &Vector) -> Vector {
        let m1 = g.num(-1.0);
        let nb = self.scale(g, b, m1);
        self.add(g, a, &nb)
    }

    /// `k · a` for a scalar expression `k`.
    pub fn scale(&self, g: &mut Graph, a: &Vector, k: Id) -> Vector {
        let terms = a
            .terms
            .iter()
            .map(|(f, c)| (*f, [g.mul(k, c[0]), g.mul(k, c[1]), g.mul(k, c[2])]))
            .collect();
        self.simplify(g, &Vector { terms })
    }

    /// `a · b`, computed on the basis of `f`.
    pub fn dot_in(&self, g: &mut Graph, a: &Vector, b: &Vector, f: FrameId) -> Id {
        let x = self.express(g, a, f);
        let y = self.express(g, b, f);
        let p: Vec<Id> = (0..3).map(|k| g.mul(x[k], y[k])).collect();
        g.sum(&p)
    }

    /// `a · b`, term by term: each pair of terms on the basis of the deeper
    /// of their two frames (the one further down the tree of rotations), so
    /// that a vector on the root such as `n₃` meets a vector on a leaned
    /// frame without going through the rotations above it (no `cos² + sin²`
    /// of an angle the result does not depend on). The same value as
    /// [`Frames::dot`]; its expression depends only on the angles between
    /// the two frames of each pair.
    pub fn dot_by_terms(&self, g: &mut Graph, a: &Vector, b: &Vector) -> Id {
        let mut p = Vec::with_capacity(3 * a.terms.len() * b.terms.len());
        for (fa, ca) in &a.terms {
            for (fb, cb) in &b.terms {
                let deeper_a = self.frames[fa.0].chain.len() >= self.frames[fb.0].chain.len();
                let (x, y) = if deeper_a {
                    (*ca, self.convert(g, *fb, *fa, *cb))
                } else {
                    (self.convert(g, *fa, *fb, *ca), *cb)
                };
                p.extend((0..3).map(|k| g.mul(x[k], y[k])));
            }
        }
        g.sum(&p)
    }

    /// `a · b`, on the basis of `b`'s first term (or the root).
    pub fn dot(&self, g: &mut Graph, a: &Vector, b: &Vector) -> Id {
        let f = b.terms.first().map_or(self.root(), |t| t.0);
        self.dot_in(g, a, b, f)
    }

    /// `a × b`, computed and returned on the basis of `f`.
    pub fn cross_in(&self, g: &mut Graph, a: &Vector, b: &Vector, f: FrameId) -> Vector {
        let x = self.express(g, a, f);
        let y = self.express(g, b, f);
        let c = |g: &mut Graph, i: usize, j: usize| {
            let p = g.mul(x[i], y[j]);
            let q = g.mul(x[j], y[i]);
            g.sub(p, q)
        };
        let comps = [c(g, 1, 2), c(g, 2, 0), c(g, 0, 1)];
        self.simplify(g, &Vector::new(f, comps))
    }

    /// The two-point theorem: the velocity of a point P fixed in a body
    /// turning at `omega`, from the velocity `v_o` of another point O of the
    /// body and the position `r_op` of P from O: `v_P = v_O + ω × r_OP`
    /// (the cross product computed on the basis of `f`).
    pub fn two_point(
        &self,
        g: &mut Graph,
        v_o: &Vector,
        omega: &Vector,
        r_op: &Vector,
        f: FrameId,
    ) -> Vector {
        let w_x_r = self.cross_in(g, omega, r_op, f);
        self.add(g, v_o, &w_x_r)
    }

    /// `a × b` on the basis of `a`'s first term (or the root).
    pub fn cross(&self, g: &mut Graph, a: &Vector, b: &Vector) -> Vector {
        let f = a.terms.first().map_or(self.root(), |t| t.0);
        self.cross_in(g, a, b, f)
    }

    /// `D · v` for a dyadic `D`: a vector on `D`'s basis.
    pub fn dyadic_dot(&self, g: &mut Graph, d: &Dyadic, v: &Vector) -> Vector {
        let x = self.express(g, v, d.frame);
        let row = |g: &mut Graph, i: usize| {
            let p: Vec<Id> = (0..3).map(|k| g.mul(d.m[i][k], x[k])).collect();
            g.sum(&p)
        };
        let comps = [row(g, 0), row(g, 1), row(g, 2)];
        Vector::new(d.frame, comps)
    }

    /// Time derivative of `v` in frame `f`, given the rates of the symbols
    /// that vary in time: each triple on frame `b` contributes
    /// `d/dt(components) + ω^{b/f} × (triple)`.
    pub fn dt(&self, g: &mut Graph, v: &Vector, f: FrameId, rates: &[(SymId, Id)]) -> Vector {
        let mut out = Vector::zero();
        for (b, c) in &v.terms {
            let dc = [
                g.time_derivative(c[0], rates),
                g.time_derivative(c[1], rates),
                g.time_derivative(c[2], rates),
            ];
            out.terms.push((*b, dc));
            if *b != f {
                let w = self.sub(g, self.omega(*b), self.omega(f));
                let w = self.simplify(g, &w);
                if !w.terms.is_empty() {
                    let cx = self.cross_in(g, &w, &Vector::new(*b, *c), *b);
                    out.terms.extend(cx.terms);
                }
            }
        }
        self.simplify(g, &out)
    }

    /// Partial derivative of every component with respect to `s` (a partial
    /// velocity when `v` is a velocity and `s` a generalized speed).
    pub fn partial(&self, g: &mut Graph, v: &Vector, s: SymId) -> Vector {
        let terms = v
            .terms
            .iter()
            .map(|(f, c)| (*f, [g.diff(c[0], s), g.diff(c[1], s), g.diff(c[2], s)]))
            .collect();
        self.simplify(g, &Vector { terms })
    }

    /// Substitutes symbols in every component.
    pub fn substitute(&self, g: &mut Graph, v: &Vector, map: &[(SymId, Id)]) -> Vector {
        let flat: Vec<Id> = v
            .terms
            .iter()
            .flat_map(|(_, c)| c.iter().copied())
            .collect();
        let new = g.substitute(&flat, map);
        let terms = v
            .terms
            .iter()
            .enumerate()
            .map(|(i, (f, _))| (*f, [new[3 * i], new[3 * i + 1], new[3 * i + 2]]))
            .collect();
        self.simplify(g, &Vector { terms })
    }
}

/// `m · v`, or `mᵀ · v` when `transpose`.
fn mat_vec(g: &mut Graph, m: &[[Id; 3]; 3], v: [Id; 3], transpose: bool) -> [Id; 3] {
    let row = |g: &mut Graph, i: usize| {
        let p: Vec<Id> = (0..3)
            .map(|k| {
                let a = if transpose { m[k][i] } else { m[i][k] };
                g.mul(a, v[k])
            })
            .collect();
        g.sum(&p)
    };
    [row(g, 0), row(g, 1), row(g, 2)]
}

/// The direction cosine matrix of the Euler parameters `e = (e0, e1, e2,
/// e3)` (`e0` scalar), normalised: `C = R(e)/(e·e)` with `R` the usual
/// quadratic form (Kane, Likins and Levinson, *Spacecraft Dynamics*, eq.
/// 1.3.6, in Hamilton's order), so that parent components are `C` times
/// child components and `C` is a rotation for any `e ≠ 0`.
pub fn quaternion_dcm(g: &mut Graph, e: [Id; 4]) -> [[Id; 3]; 3] {
    let [e0, e1, e2, e3] = e;
    let sq: Vec<Id> = e.iter().map(|&x| g.mul(x, x)).collect();
    let norm = g.sum(&sq);
    let inv = g.pow(norm, -1.0);
    let mut p = |a: Id, b: Id| g.mul(a, b);
    let (e1e2, e0e3, e1e3, e0e2, e2e3, e0e1) = (
        p(e1, e2),
        p(e0, e3),
        p(e1, e3),
        p(e0, e2),
        p(e2, e3),
        p(e0, e1),
    );
    let diag = |g: &mut Graph, plus: [usize; 2]| {
        let terms: Vec<(Id, f64)> = (0..4)
            .map(|k| (sq[k], if plus.contains(&k) { 1.0 } else { -1.0 }))
            .collect();
        g.add_terms(0.0, &terms)
    };
    let off =
        |g: &mut Graph, a: Id, b: Id, sign: f64| g.add_terms(0.0, &[(a, 2.0), (b, 2.0 * sign)]);
    let r = [
        [
            diag(g, [0, 1]),
            off(g, e1e2, e0e3, -1.0),
            off(g, e1e3, e0e2, 1.0),
        ],
        [
            off(g, e1e2, e0e3, 1.0),
            diag(g, [0, 2]),
            off(g, e2e3, e0e1, -1.0),
        ],
        [
            off(g, e1e3, e0e2, -1.0),
            off(g, e2e3, e0e1, 1.0),
            diag(g, [0, 3]),
        ],
    ];
    r.map(|row| row.map(|x| g.mul(x, inv)))
}

/// The kinematic equations of Euler parameters: `ė = ½ E(e) ω` with `ω`'s
/// components `w` on the oriented frame's own basis
/// (`ė0 = −½(e1 w1 + e2 w2 + e3 w3)`, `ė1 = ½(e0 w1 − e3 w2 + e2 w3)`,
/// `ė2 = ½(e3 w1 + e0 w2 − e1 w3)`, `ė3 = ½(−e2 w1 + e1 w2 + e0 w3)`).
/// `E(e)ᵀ e = 0` identically, so `d(e·e)/dt = 0`: the norm is an exact
/// invariant of these equations (not of a Runge-Kutta step).
pub fn quaternion_kinematics(g: &mut Graph, e: [Id; 4], w: [Id; 3]) -> [Id; 4] {
    let [e0, e1, e2, e3] = e;
    let [w1, w2, w3] = w;
    let mut half = |pairs: [(Id, Id, f64); 3]| {
        let terms: Vec<(Id, f64)> = pairs
            .iter()
            .map(|&(a, b, s)| (g.mul(a, b), 0.5 * s))
            .collect();
        g.add_terms(0.0, &terms)
    };
    [
        half([(e1, w1, -1.0), (e2, w2, -1.0), (e3, w3, -1.0)]),
        half([(e0, w1, 1.0), (e3, w2, -1.0), (e2, w3, 1.0)]),
        half([(e3, w1, 1.0), (e0, w2, 1.0), (e1, w3, -1.0)]),
        half([(e2, w1, -1.0), (e1, w2, 1.0), (e0, w3, 1.0)]),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Numeric values of a vector's root-frame components.
    fn root_values(fr: &Frames, g: &mut Graph, v: &Vector, env: &[f64]) -> Vec<f64> {
        let c = fr.express(g, v, fr.root());
        g.eval(&c, env)
    }

    #[test]
    fn rotations_follow_the_right_hand_rule() {
        let mut g = Graph::new();
        let q = g.symbol("q");
        let qe = g.sym(q);
        let u = g.var("u");
        let mut fr = Frames::new("C");
        let a = fr.rotate(&mut g, "A", fr.root(), 1, qe, u);
        // a2 = cos q c2 + sin q c3
        let a2 = fr.unit(&mut g, a, 2);
        let v = root_values(&fr, &mut g, &a2, &[0.3, 0.0]);
        assert!((v[1] - 0.3f64.cos()).abs() < 1e-15 && (v[2] - 0.3f64.sin()).abs() < 1e-15);
        let b = fr.rotate(&mut g, "B", a, 2, qe, u);
        let b3 = fr.unit(&mut g, b, 3);
        // b3 = sin q a1 + cos q a3
        let v = fr.express(&mut g, &b3, a);
        let v = g.eval(&v, &[0.3, 0.0]);
        assert!((v[0] - 0.3f64.sin()).abs() < 1e-15 && (v[2] - 0.3f64.cos()).abs() < 1e-15);
    }

    #[test]
    fn derivative_of_a_body_fixed_unit_vector_is_omega_cross() {
        let mut g = Graph::new();
        let q = g.symbol("q");
        let u = g.symbol("u");
        let (qe, ue) = (g.sym(q), g.sym(u));
        let mut fr = Frames::new("C");
        let a = fr.rotate(&mut g, "A", fr.root(), 3, qe, ue);
        let a1 = fr.unit(&mut g, a, 1);
        // differentiate the root-frame components directly
        let comps = fr.express(&mut g, &a1, fr.root());
        let direct = Vector::new(fr.root(), comps);
        let rates = [(q, ue)];
        let d1 = fr.dt(&mut g, &direct, fr.root(), &rates);
        let d2 = fr.dt(&mut g, &a1, fr.root(), &rates);
        let x = root_values(&fr, &mut g, &d1, &[0.4, 1.7]);
        let y = root_values(&fr, &mut g, &d2, &[0.4, 1.7]);
        for k in 0..3 {
            assert!((x[k] - y[k]).abs() < 1e-14);
        }
        assert!((y[1] - 1.7 * 0.4f64.cos()).abs() < 1e-14);
    }

    /// Euler parameters of a rotation through θ about n1 give the same
    /// basis as the simple rotation, at any norm of `e`; and the time
    /// derivative of a body-fixed vector's root components through
    /// [`quaternion_kinematics`] is `ω × b` with the frame's `ω`.
    #[test]
    fn quaternion_frames_match_rotations_and_their_angular_velocity() {
        let mut g = Graph::new();
        let e: Vec<SymId> = (0..4).map(|i| g.symbol(&format!("e{i}"))).collect();
        let w: Vec<SymId> = (1..=3).map(|i| g.symbol(&format!("w{i}"))).collect();
        let ee = [g.sym(e[0]), g.sym(e[1]), g.sym(e[2]), g.sym(e[3])];
        let we = [g.sym(w[0]), g.sym(w[1]), g.sym(w[2])];
        let mut fr = Frames::new("N");
        let b = fr.orient_quaternion(&mut g, "B", fr.root(), ee, we);
        let th = 0.7f64;
        let q = g.num(th);
        let zero = g.num(0.0);
        let a = fr.rotate(&mut g, "A", fr.root(), 1, q, zero);
        for scale in [1.0, 1.3] {
            let env = [
                scale * (th / 2.0).cos(),
                scale * (th / 2.0).sin(),
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
            ];
            for k in 1..=3 {
                let bk = fr.unit(&mut g, b, k);
                let ak = fr.unit(&mut g, a, k);
                let x = root_values(&fr, &mut g, &bk, &env);
                let y = root_values(&fr, &mut g, &ak, &[]);
                for i in 0..3 {
                    assert!((x[i] - y[i]).abs() < 1e-15, "b{k}: {x:?} vs {y:?}");
                }
            }
        }
        let rates: Vec<(SymId, Id)> = e
            .iter()
            .copied()
            .zip(quaternion_kinematics(&mut g, ee, we))
            .collect();
        // a non-unit, generic e: the identity holds at any norm
        let env = [0.9, -0.3, 0.5, 0.2, 1.1, -0.7, 2.3];
        for k in 1..=3 {
            let bk = fr.unit(&mut g, b, k);
            let comps = fr.express(&mut g, &bk, fr.root());
            let direct = Vector::new(fr.root(), comps);
            let d1 = fr.dt(&mut g, &direct, fr.root(), &rates);
            let d2 = fr.dt(&mut g, &bk, fr.root(), &rates);
            let x = root_values(&fr, &mut g, &d1, &env);
            let y = root_values(&fr, &mut g, &d2, &env);
            for i in 0..3 {
                assert!((x[i] - y[i]).abs() < 1e-14, "b{k}: {x:?} vs {y:?}");
            }
        }
        // the norm is an invariant of the kinematic equations
        let sq: Vec<Id> = ee.iter().map(|&x| g.mul(x, x)).collect();
        let n2 = g.sum(&sq);
        let dn = g.time_derivative(n2, &rates);
        assert!(g.eval(&[dn], &env)[0].abs() < 1e-15);
    }
}
