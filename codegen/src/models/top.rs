//! The paper's top, eqs. (1)-(23), built with the generic [`crate::kane`] API.
//!
//! Frames C (fixed, c₃ up), C′, D, E by 1-2-3 rotations q₃, q₄, q₅; the tip
//! sphere's centre R at (q₁, q₂, h(q₁, q₂)); the mass centre M at r₂ along
//! e₃ = d₃; rolling of the tip of radius r₁ at P = R − r₁n; speeds u₃, u₄, u₅
//! independent, u₁ = q̇₁ and u₂ = q̇₂ dependent; gravity −mg c₃ at M (the fixed
//! vertical) and an applied torque τ d₃ on the top.
//!
//! The surface enters only through abstract symbols: `h` with ∂h/∂q₁ = `hx`,
//! ∂h/∂q₂ = `hy`, and so on to second order (`hxx`, `hxy`, `hyy`), so the
//! equations are derived once for any surface; [`TopDerivation::bind_surface`]
//! replaces the symbols by the engine's derivatives of a concrete h(x, y).
//! Third derivatives have symbols too, so that a test can prove they never
//! appear. The parameters m, g, r₁, r₂, I₁, I₃ and τ stay symbols.

use crate::expr::{Graph, Id, SymId};
use crate::frame::{Dyadic, Frames, Vector, quaternion_kinematics};
use crate::kane::{self, Body, Equations, KaneError, Load, System};
use crate::model::{BuildError, Domain, Model, ModelBuilder};

/// Names of the state components, in state order.
pub const STATE_NAMES: [&str; 8] = ["q1", "q2", "q3", "q4", "q5", "u3", "u4", "u5"];
/// Names of the parameters, in parameter order.
pub const PARAM_NAMES: [&str; 6] = ["m", "g", "r1", "r2", "I1", "I3"];
/// Names of the surface quantities, in order.
pub const SURFACE_NAMES: [&str; 6] = ["h", "hx", "hy", "hxx", "hxy", "hyy"];

/// How the top's orientation (frame E in C) is described.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Orientation {
    /// The paper's body-fixed 1-2-3 rotations q3, q4, q5 (frames C′, D, E),
    /// speeds u3, u4, u5 their rates; singular at q4 = ±90°.
    #[default]
    Euler123,
    /// Euler parameters e0..e3 of E in C ([`Frames::orient_quaternion`]),
    /// speeds w1, w2, w3 the angular velocity on E's basis: no singular
    /// orientation (the tippe top turns over through q4 = 90°).
    Quaternion,
}

impl Orientation {
    /// `euler123` or `quaternion`.
    pub fn parse(s: &str) -> Option<Orientation> {
        match s {
            "euler123" => Some(Orientation::Euler123),
            "quaternion" => Some(Orientation::Quaternion),
            _ => None,
        }
    }
}

/// The symbols of the top model.
#[derive(Clone, Debug)]
pub struct TopSymbols {
    /// q1..q5.
    pub q: [SymId; 5],
    /// u1..u5 (u1, u2 dependent).
    pub u: [SymId; 5],
    /// m, g, r1, r2, I1, I3.
    pub params: [SymId; 6],
    /// Applied torque about the symmetry axis.
    pub tau: SymId,
    /// h, hx, hy, hxx, hxy, hyy.
    pub surface: [SymId; 6],
    /// hxxx, hxxy, hxyy, hyyy (must never appear in the equations).
    pub third: [SymId; 4],
    /// With [`Orientation::Quaternion`]: e0..e3, which replace q3, q4, q5
    /// (those symbols then never appear), and u3, u4, u5 are named w1, w2,
    /// w3 (ω on E's basis).
    pub quaternion: Option<[SymId; 4]>,
}

impl TopSymbols {
    /// The state symbols in state order (q1..q5, u3, u4, u5).
    pub fn state(&self) -> [SymId; 8] {
        [
            self.q[0], self.q[1], self.q[2], self.q[3], self.q[4], self.u[2], self.u[3], self.u[4],
        ]
    }

    /// The coordinates: q1..q5, or q1, q2, e0..e3 in quaternion coordinates.
    pub fn coordinates(&self) -> Vec<SymId> {
        match self.quaternion {
            None => self.q.to_vec(),
            Some(e) => {
                let mut v = vec![self.q[0], self.q[1]];
                v.extend(e);
                v
            }
        }
    }

    /// The rolling top's state: the coordinates, then u3, u4, u5 (w1, w2,
    /// w3 in quaternion coordinates).
    pub fn rolling_state(&self) -> Vec<SymId> {
        let mut v = self.coordinates();
        v.extend(&self.u[2..]);
        v
    }
}

/// The derived top: graph, frames, symbols and Kane equations.
#[derive(Clone, Debug)]
pub struct TopDerivation {
    /// The expression arena.
    pub graph: Graph,
    /// The frames C, C′, D, E.
    pub frames: Frames,
    /// Symbols.
    pub sym: TopSymbols,
    /// The system given to Kane's method.
    pub system: System,
    /// Kane's equations for u3, u4, u5.
    pub eq: Equations,
    /// Unit surface normal n on C's basis.
    pub normal: [Id; 3],
    /// Total energy (kinetic + gravitational potential, datum z = 0).
    pub energy: Id,
    /// Jellett's quantity `L_M · (r1 n + r2 d3)`: the angular momentum about
    /// the mass centre M along the vector from the contact P to M.
    pub jellett: Id,
    /// The body axes e1, e2, e3 (e3 = d3) on C's basis (9 values, e_k's
    /// three components in turn).
    pub axes: [Id; 9],
    /// Frame D.
    pub d: crate::frame::FrameId,
}

/// The outputs that define the model's dynamics, as expressions in the state,
/// parameters and τ (after a surface is bound) or the surface symbols.
#[derive(Clone, Debug)]
pub struct ModelOutputs {
    /// u1, u2 (= q̇1, q̇2).
    pub dependent: [Id; 2],
    /// Mass matrix upper triangle: m00, m01, m02, m11, m12, m22.
    pub mass_upper: [Id; 6],
    /// Forcing vector.
    pub forcing: [Id; 3],
    /// h, hx, hy, hxx, hxy, hyy at (q1, q2).
    pub surface: [Id; 6],
    /// Remainder acceleration of M (all u̇ = 0), on C's basis.
    pub accel0: [Id; 3],
    /// Partial velocities of M for u3, u4, u5, on C's basis (row per speed).
    pub partial_velocity: [[Id; 3]; 3],
    /// Unit normal on C's basis.
    pub normal: [Id; 3],
    /// Total energy.
    pub energy: Id,
    /// Jellett's quantity (see [`TopDerivation::jellett`]).
    pub jellett: Id,
    /// e1, e2, e3 on C's basis.
    pub axes: [Id; 9],
}

impl ModelOutputs {
    /// The dynamics outputs in emission order: dependent speeds, mass upper
    /// triangle, forcing.
    pub fn dynamics(&self) -> Vec<Id> {
        let mut v = self.dependent.to_vec();
        v.extend(self.mass_upper);
        v.extend(self.forcing);
        v
    }
    /// Contact-force outputs: accel0, partial velocities, normal.
    pub fn contact(&self) -> Vec<Id> {
        let mut v = self.accel0.to_vec();
        for r in &self.partial_velocity {
            v.extend(r);
        }
        v.extend(self.normal);
        v
    }
}

/// What the rolling and the sliding top share: the symbols, the surface
/// symbols with their partial derivatives declared, the frames C, C′, D, E
/// by 1-2-3 rotations, the velocity of R on the surface h (eqs. 4-5,
/// without any rolling constraint) and the unit normal n (eq. 3). Built
/// in one order, so both models' graphs begin with the same nodes.
#[derive(Clone, Debug)]
pub struct Geometry {
    /// The expression arena.
    pub graph: Graph,
    /// Symbols.
    pub sym: TopSymbols,
    /// The frames.
    pub fr: Frames,
    /// Frame C (fixed, c3 up).
    pub c: crate::frame::FrameId,
    /// Frame D (d3 along the symmetry axis).
    pub d: crate::frame::FrameId,
    /// Frame E, fixed in the top (E = D in quaternion coordinates).
    pub e: crate::frame::FrameId,
    /// The top's angular velocity (of E in C).
    pub omega: Vector,
    /// q̇ᵢ = uᵢ for i = 1..5.
    pub kin: Vec<(SymId, Id)>,
    /// The velocity of R = (q1, q2, h) in C.
    pub v_r: Vector,
    /// The unit normal on C's basis.
    pub n: [Id; 3],
    /// The unit normal as a vector.
    pub n_vec: Vector,
}

impl Geometry {
    /// Builds the shared geometry in the paper's 1-2-3 angles.
    pub fn new() -> Geometry {
        Geometry::with_orientation(Orientation::Euler123)
    }

    /// Builds the shared geometry with the orientation described by
    /// `orientation`: frames C′, D, E by the paper's 1-2-3 rotations, or E
    /// directly by Euler parameters (then D = E: the top is symmetric, so
    /// its inertia is the same on either basis).
    pub fn with_orientation(orientation: Orientation) -> Geometry {
        let quat = orientation == Orientation::Quaternion;
        let mut g = Graph::new();
        let q: [SymId; 5] = std::array::from_fn(|i| g.symbol(&format!("q{}", i + 1)));
        let u: [SymId; 5] = std::array::from_fn(|i| {
            if quat && i >= 2 {
                g.symbol(&format!("w{}", i - 1))
            } else {
                g.symbol(&format!("u{}", i + 1))
            }
        });
        let params: [SymId; 6] = std::array::from_fn(|i| g.symbol(PARAM_NAMES[i]));
        let tau = g.symbol("tau");
        let surface: [SymId; 6] = std::array::from_fn(|i| g.symbol(SURFACE_NAMES[i]));
        let third: [SymId; 4] =
            std::array::from_fn(|i| g.symbol(["hxxx", "hxxy", "hxyy", "hyyy"][i]));
        let [h, hx, hy, hxx, hxy, hyy] = surface;
        let e = |g: &mut Graph, s: SymId| g.sym(s);
        let partials = [
            (h, [hx, hy]),
            (hx, [hxx, hxy]),
            (hy, [hxy, hyy]),
            (hxx, [third[0], third[1]]),
            (hxy, [third[1], third[2]]),
            (hyy, [third[2], third[3]]),
        ];
        for (s, [dx, dy]) in partials {
            let (ex, ey) = (e(&mut g, dx), e(&mut g, dy));
            g.set_partial(s, q[0], ex);
            g.set_partial(s, q[1], ey);
        }
        let qe: [Id; 5] = std::array::from_fn(|i| g.sym(q[i]));
        let ue: [Id; 5] = std::array::from_fn(|i| g.sym(u[i]));
        for &p in &params {
            g.sym(p);
        }
        g.sym(tau);
        let (he, hxe, hye) = (g.sym(h), g.sym(hx), g.sym(hy));
        g.num(0.0);
        let one = g.num(1.0);

        let mut fr = Frames::new("C");
        let c = fr.root();
        let (d, ef, omega, kin, quaternion) = if quat {
            let es: [SymId; 4] = std::array::from_fn(|i| g.symbol(&format!("e{i}")));
            let ee = es.map(|s| g.sym(s));
            let we = [ue[2], ue[3], ue[4]];
            let ef = fr.orient_quaternion(&mut g, "E", c, ee, we);
            let mut kin: Vec<(SymId, Id)> = vec![(q[0], ue[0]), (q[1], ue[1])];
            kin.extend(es.into_iter().zip(quaternion_kinematics(&mut g, ee, we)));
            (ef, ef, fr.omega(ef).clone(), kin, Some(es))
        } else {
            let cp = fr.rotate(&mut g, "C'", c, 1, qe[2], ue[2]);
            let d = fr.rotate(&mut g, "D", cp, 2, qe[3], ue[3]);
            let ef = fr.rotate(&mut g, "E", d, 3, qe[4], ue[4]);
            let omega = fr.omega(ef).clone();
            let kin: Vec<(SymId, Id)> = (0..5).map(|i| (q[i], ue[i])).collect();
            (d, ef, omega, kin, None)
        };

        // R on the surface h, its velocity by differentiation (eqs. 4-5)
        let p_r = Vector::new(c, [qe[0], qe[1], he]);
        let v_r = fr.dt(&mut g, &p_r, c, &kin);
        // unit normal (eq. 3)
        let hx2 = g.pow(hxe, 2.0);
        let hy2 = g.pow(hye, 2.0);
        let s2 = g.add_terms(1.0, &[(hx2, 1.0), (hy2, 1.0)]);
        let inv_s = g.pow(s2, -0.5);
        let n = [g.neg(hxe), g.neg(hye), one].map(|x| g.mul(x, inv_s));
        let n_vec = Vector::new(c, n);
        Geometry {
            graph: g,
            sym: TopSymbols {
                q,
                u,
                params,
                tau,
                surface,
                third,
                quaternion,
            },
            fr,
            c,
            d,
            e: ef,
            omega,
            kin,
            v_r,
            n,
            n_vec,
        }
    }

    /// h and its derivatives at (q1, q2) for a concrete surface `h`, an
    /// expression in the symbols `x` and `y` of `g`: the substitution of
    /// the abstract surface symbols, and the six values.
    pub fn surface_map(g: &mut Graph, sym: &TopSymbols, h: Id) -> (Vec<(SymId, Id)>, [Id; 6]) {
        let xs = g.symbol("x");
        let ys = g.symbol("y");
        let hx = g.diff(h, xs);
        let hy = g.diff(h, ys);
        let hxx = g.diff(hx, xs);
        let hxy = g.diff(hx, ys);
        let hyy = g.diff(hy, ys);
        let q1 = g.sym(sym.q[0]);
        let q2 = g.sym(sym.q[1]);
        let at_q = g.substitute(&[h, hx, hy, hxx, hxy, hyy], &[(xs, q1), (ys, q2)]);
        let map = sym
            .surface
            .iter()
            .copied()
            .zip(at_q.iter().copied())
            .collect();
        (map, std::array::from_fn(|i| at_q[i]))
    }
}

impl Default for Geometry {
    fn default() -> Self {
        Geometry::new()
    }
}

impl TopDerivation {
    /// Builds the top (the paper's 1-2-3 angles) and derives its equations.
    pub fn derive() -> Result<TopDerivation, KaneError> {
        TopDerivation::derive_with(Orientation::Euler123)
    }

    /// Builds the top with its orientation described by `orientation` and
    /// derives its equations: one derivation, the frames differ.
    pub fn derive_with(orientation: Orientation) -> Result<TopDerivation, KaneError> {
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
            n,
            n_vec,
        } = Geometry::with_orientation(orientation);
        let coordinates = sym.coordinates();
        let TopSymbols {
            q,
            u,
            params,
            tau,
            surface,
            third,
            quaternion,
        } = sym;
        let [m, grav, r1, r2, i1, i3] = std::array::from_fn(|i| g.sym(params[i]));
        let taue = g.sym(tau);
        let he = g.sym(surface[0]);
        let zero = g.num(0.0);
        // rolling (eqs. 8-9): v_P = v_R + ω × (−r1 n) = 0 (two-point theorem)
        let minus_r1 = g.neg(r1);
        let r_rp = fr.scale(&mut g, &n_vec, minus_r1);
        let w_x_rp = fr.cross_in(&mut g, &omega, &r_rp, c);
        let v_p = fr.add(&mut g, &v_r, &w_x_rp);
        let v_p_c = fr.express(&mut g, &v_p, c);
        // mass centre (eq. 12): v_M = v_R + ω × r2 d3, and rolling makes
        // v_R = ω × r1 n, so v_M = ω × ρ with ρ = r1 n + r2 d3 (from P to M),
        // on C's basis: the same function of the state once u1, u2 are
        // eliminated, and far smaller to differentiate than v_R's form
        let r_rm = Vector::new(d, [zero, zero, r2]);
        let r_pr = fr.scale(&mut g, &n_vec, r1);
        let rho = fr.add(&mut g, &r_pr, &r_rm);
        let v_m = fr.cross_in(&mut g, &omega, &rho, c);
        let inertia = Dyadic {
            frame: d,
            m: [[i1, zero, zero], [zero, i1, zero], [zero, zero, i3]],
        };
        let gravity = Vector::new(c, [zero, zero, g.mul(m, grav)].map(|x| g.neg(x)));
        let torque = Vector::new(d, [zero, zero, taue]);
        let system = System {
            coordinates,
            speeds: vec![u[2], u[3], u[4]],
            dependent: vec![u[0], u[1]],
            kinematics: kin,
            constraints: vec![v_p_c[0], v_p_c[1]],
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
                    angular_velocity: omega,
                    torque,
                },
            ],
            ..Default::default()
        };
        let eq = kane::derive(&mut g, &fr, &system)?;
        let ke = kane::kinetic_energy(&mut g, &fr, &system, &eq);
        let d3 = fr.unit(&mut g, d, 3);
        let z_m = {
            let d3c = fr.express(&mut g, &d3, c);
            let t = g.mul(r2, d3c[2]);
            g.add(he, t)
        };
        let pe = g.product(&[m, grav, z_m]);
        let energy = g.add(ke, pe);
        let inertia = &system.bodies[0]
            .inertia
            .clone()
            .expect("the top has inertia");
        let l_m = fr.dyadic_dot(&mut g, inertia, &system.bodies[0].angular_velocity);
        let jellett = fr.dot_in(&mut g, &l_m, &rho, c);
        let axes_v: Vec<[Id; 3]> = (1..=3)
            .map(|k| {
                let ek = fr.unit(&mut g, ef, k);
                fr.express(&mut g, &ek, c)
            })
            .collect();
        let axes = std::array::from_fn(|i| axes_v[i / 3][i % 3]);
        Ok(TopDerivation {
            graph: g,
            frames: fr,
            sym: TopSymbols {
                q,
                u,
                params,
                tau,
                surface,
                third,
                quaternion,
            },
            system,
            eq,
            normal: n,
            energy,
            jellett,
            axes,
            d,
        })
    }

    /// The outputs with the surface left abstract (symbols h, hx, ...).
    pub fn abstract_outputs(&mut self) -> ModelOutputs {
        let g = &mut self.graph;
        let fr = &self.frames;
        let c = fr.root();
        let a0 = fr.express(g, &self.eq.remainder_accelerations[0], c);
        let pv: [[Id; 3]; 3] =
            std::array::from_fn(|r| fr.express(g, &self.eq.partial_velocities[0][r], c));
        let mm = &self.eq.mass;
        ModelOutputs {
            dependent: [self.eq.dependent[0].1, self.eq.dependent[1].1],
            mass_upper: [mm[0][0], mm[0][1], mm[0][2], mm[1][1], mm[1][2], mm[2][2]],
            forcing: [self.eq.forcing[0], self.eq.forcing[1], self.eq.forcing[2]],
            surface: self.sym.surface.map(|s| g.sym(s)),
            accel0: a0,
            partial_velocity: pv,
            normal: self.normal,
            energy: self.energy,
            jellett: self.jellett,
            axes: self.axes,
        }
    }

    /// The outputs for a concrete surface `h`, an expression in the symbols
    /// `x` and `y` of this model's graph (see [`crate::surface`]): its
    /// derivatives come from [`Graph::diff`] and replace the abstract symbols.
    pub fn bind_surface(&mut self, h: Id) -> ModelOutputs {
        let abs = self.abstract_outputs();
        let g = &mut self.graph;
        let (map, at_q) = Geometry::surface_map(g, &self.sym, h);
        let mut flat = abs.dynamics();
        flat.extend(abs.contact());
        flat.push(abs.energy);
        flat.push(abs.jellett);
        let b = g.substitute(&flat, &map);
        ModelOutputs {
            dependent: [b[0], b[1]],
            mass_upper: std::array::from_fn(|i| b[2 + i]),
            forcing: std::array::from_fn(|i| b[8 + i]),
            surface: std::array::from_fn(|i| at_q[i]),
            accel0: std::array::from_fn(|i| b[11 + i]),
            partial_velocity: std::array::from_fn(|r| std::array::from_fn(|k| b[14 + 3 * r + k])),
            normal: std::array::from_fn(|i| b[23 + i]),
            energy: b[26],
            jellett: b[27],
            axes: abs.axes,
        }
    }

    /// The top on a bound surface as a generic [`Model`] named `name`: state
    /// q1..q5, u3, u4, u5; parameters m, g, r1, r2, I1, I3 (Table 1's values
    /// as defaults); input τ; outputs `dependent_speeds` (u1, u2),
    /// `contact` (remainder acceleration of M, partial velocities of M,
    /// normal, on C's basis: 15 values), `energy` and `surface` (h and its
    /// derivatives at (q1, q2): 6 values), in that order
    /// ([`OUTPUT_NAMES`]). Takes the graph.
    pub fn into_model(&mut self, name: &str, out: &ModelOutputs) -> Result<Model, BuildError> {
        let graph = std::mem::take(&mut self.graph);
        let [u3, u4, u5] = [self.sym.u[2], self.sym.u[3], self.sym.u[4]];
        let mut g = graph;
        let mut kinematics = vec![out.dependent[0], out.dependent[1]];
        match self.sym.quaternion {
            None => kinematics.extend([g.sym(u3), g.sym(u4), g.sym(u5)]),
            Some(e) => {
                for s in e {
                    let rate = self.system.kinematics.iter().find(|(k, _)| *k == s);
                    kinematics.push(rate.expect("every Euler parameter has a rate").1);
                }
            }
        }
        let n_coords = kinematics.len();
        let mu = out.mass_upper;
        let mass = vec![
            vec![mu[0], mu[1], mu[2]],
            vec![mu[1], mu[3], mu[4]],
            vec![mu[2], mu[4], mu[5]],
        ];
        let mut b = ModelBuilder::from_parts(
            name,
            g,
            self.sym.rolling_state(),
            n_coords,
            kinematics,
            mass,
            out.forcing.to_vec(),
        )
        .doc("the paper's top with a spherical tip rolling on a surface h(x, y) (g, cm, s)");
        b = declare_params(b);
        b.input("tau", 0.0, "dyne cm", "applied torque about the symmetry axis d3")
            .output("dependent_speeds", "u1 = q̇1 and u2 = q̇2 from the rolling constraints", &out.dependent)
            .output(
                "contact",
                "contact kinematics on C's basis: the remainder acceleration of M (all u̇ = 0, 3), the partial velocities of M for u3, u4, u5 (3 × 3), the unit surface normal n (3)",
                &out.contact(),
            )
            .output("energy", "total energy: kinetic plus gravitational potential (datum z = 0)", &[out.energy])
            .output(
                "surface",
                "the surface under the tip's centre: h, ∂h/∂x, ∂h/∂y, ∂²h/∂x², ∂²h/∂x∂y, ∂²h/∂y² at (x, y) = (q1, q2)",
                &out.surface,
            )
            .output("jellett", JELLETT_DOC, &[out.jellett])
            .output("axes", AXES_DOC, &out.axes)
            .build()
    }

    /// Tape input symbols: state (8), parameters (6), τ.
    pub fn inputs(&self) -> Vec<SymId> {
        let mut v = self.sym.rolling_state();
        v.extend(self.sym.params);
        v.push(self.sym.tau);
        v
    }

    /// Tape input symbols with the surface abstract: state, parameters, τ,
    /// then h, hx, hy, hxx, hxy, hyy.
    pub fn abstract_inputs(&self) -> Vec<SymId> {
        let mut v = self.inputs();
        v.extend(self.sym.surface);
        v
    }
}

/// The rolling top's parameter domains, in [`PARAM_NAMES`] order: the mass
/// m, the tip radius r1 and the moments of inertia I1, I3 positive; gravity
/// g any sign (or zero: no gravity); r2, the signed distance from the tip
/// centre R along d3 to the mass centre M, of either sign: positive puts M
/// above R when the top stands upright (the paper's top), zero at R (a
/// ball), negative below R (the tippe top, whose body is the tip sphere:
/// nothing in the kinematics, the contact or the mass matrix assumes a
/// sign). Every path that runs the top checks these
/// (`kanegen_runtime::TopParams::check`).
pub const PARAM_DOMAINS: [Domain; 6] = [
    Domain::Positive,
    Domain::Any,
    Domain::Positive,
    Domain::Any,
    Domain::Positive,
    Domain::Positive,
];

/// Declares the top's parameters m, g, r1, r2, I1, I3 on `b`, Table 1's
/// values as defaults, with units, docs and the rolling top's domains
/// ([`PARAM_DOMAINS`]).
pub fn declare_params(b: ModelBuilder) -> ModelBuilder {
    declare_params_in(b, PARAM_DOMAINS)
}

/// [`declare_params`] with the given domains (in [`PARAM_NAMES`] order):
/// each model of the top declares its own (the sliding top's are
/// `crate::sliding::PARAM_DOMAINS`).
pub fn declare_params_in(mut b: ModelBuilder, domains: [Domain; 6]) -> ModelBuilder {
    let docs = [
        ("g", "mass"),
        ("cm/s^2", "gravitational acceleration"),
        ("cm", "tip radius"),
        (
            "cm",
            "signed distance from the tip centre R along d3 to the mass centre M",
        ),
        ("g cm^2", "transverse central moment of inertia"),
        ("g cm^2", "axial moment of inertia"),
    ];
    for (((name, v), (unit, doc)), d) in PARAM_NAMES.iter().zip(PAPER_PARAMS).zip(docs).zip(domains)
    {
        b = b.param_in(name, v, unit, doc, d);
    }
    b
}

/// Solves `M x = f` for a symmetric positive definite 3×3 `M` given by its
/// upper triangle (m00, m01, m02, m11, m12, m22), by Cholesky. Returns `None`
/// when `M` is not positive definite (or not finite).
pub fn solve_spd3(mu: &[f64; 6], f: &[f64; 3]) -> Option<[f64; 3]> {
    let [a00, a01, a02, a11, a12, a22] = *mu;
    let l00 = a00.sqrt();
    let i00 = 1.0 / l00;
    let l10 = a01 * i00;
    let l20 = a02 * i00;
    let d1 = a11 - l10 * l10;
    let l11 = d1.sqrt();
    let i11 = 1.0 / l11;
    let l21 = (a12 - l20 * l10) * i11;
    let d2 = a22 - l20 * l20 - l21 * l21;
    let l22 = d2.sqrt();
    let i22 = 1.0 / l22;
    if !(a00 > 0.0 && d1 > 0.0 && d2 > 0.0 && i22.is_finite()) {
        return None;
    }
    let y0 = f[0] * i00;
    let y1 = (f[1] - l10 * y0) * i11;
    let y2 = (f[2] - l20 * y0 - l21 * y1) * i22;
    let x2 = y2 * i22;
    let x1 = (y1 - l21 * x2) * i11;
    let x0 = (y0 - l10 * x1 - l20 * x2) * i00;
    Some([x0, x1, x2])
}

/// The LDLᵀ solve that [`crate::emit`] inlines into `xdot`, as a function (for
/// tests and the `solve3` benchmark): `M x = f` for a symmetric `M` given by
/// its upper triangle; NaN unless `M` is positive definite.
pub fn solve_ldlt3(mu: &[f64; 6], f: &[f64; 3]) -> [f64; 3] {
    let [a00, a01, a02, a11, a12, a22] = *mu;
    let inv_d0 = 1.0 / a00;
    let l10 = a01 * inv_d0;
    let l20 = a02 * inv_d0;
    let d1 = a11 - l10 * a01;
    let inv_d1 = 1.0 / d1;
    let e21 = a12 - l20 * a01;
    let l21 = e21 * inv_d1;
    let d2 = a22 - l20 * a02 - l21 * e21;
    let d2 = d2 + 0.0 * a00.min(d1).min(d2).sqrt();
    let y1 = f[1] - l10 * f[0];
    let y2 = f[2] - l20 * f[0] - l21 * y1;
    let w5 = y2 / d2;
    let w4 = y1 * inv_d1 - l21 * w5;
    let w3 = f[0] * inv_d0 - l10 * w4 - l20 * w5;
    [w3, w4, w5]
}

/// Why a surface could not be made into a model.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The surface expression does not parse or uses something unsupported.
    #[error("surface: {0}")]
    Surface(String),
    /// Kane's method failed.
    #[error(transparent)]
    Kane(#[from] KaneError),
    /// Lowering failed.
    #[error(transparent)]
    Tape(#[from] crate::tape::TapeError),
}

/// The top on a surface (expression text or built-in name) as a generic
/// [`Model`], named `top`: for what works on any model (the Jacobian, the
/// linearization).
pub fn model_on(surface: &str) -> Result<Model, ModelError> {
    model_on_with(surface, Orientation::Euler123)
}

/// [`model_on`] with the orientation described by `orientation`: named
/// `top` (the paper's angles) or `top_quaternion` (state q1, q2, e0..e3,
/// w1, w2, w3).
pub fn model_on_with(surface: &str, orientation: Orientation) -> Result<Model, ModelError> {
    let mut top = TopDerivation::derive_with(orientation)?;
    let src = crate::surface::builtin(surface).unwrap_or(surface);
    let h = crate::surface::parse_str(&mut top.graph, src)
        .map_err(|e| ModelError::Surface(e.to_string()))?;
    model_bound(top, h)
}

/// The top on the surface `h`, an expression in the symbols `x` and `y`
/// already built in `top.graph` (by [`crate::surface::parse_str`], the
/// derive macro's [`crate::surface::parse_expr`], or directly, bypassing
/// the parser's limits), as the generic [`Model`] named `top`.
pub fn model_bound(mut top: TopDerivation, h: Id) -> Result<Model, ModelError> {
    let out = top.bind_surface(h);
    let name = if top.sym.quaternion.is_some() {
        "top_quaternion"
    } else {
        "top"
    };
    top.into_model(name, &out)
        .map_err(|b| ModelError::Surface(b.to_string()))
}

/// The outputs of the top's [`Model`], in order: what the contact force,
/// the Coulomb switch, the energy check and the view read from any
/// `System<8>` that is a top (`kanegen_runtime::TopSystem`).
pub const OUTPUT_NAMES: [&str; 4] = ["dependent_speeds", "contact", "energy", "surface"];

/// What the `jellett` output of the top's models is.
pub const JELLETT_DOC: &str = "Jellett's quantity L_M · (r1 n + r2 d3), L_M the angular momentum about the mass centre (g cm^2/s · cm); constant on a flat surface under any friction at the contact, with no torque";

/// What the `axes` output of the top's models is.
pub const AXES_DOC: &str = "the body axes e1, e2, e3 (e3 = d3, the symmetry axis) on C's basis (e_k's three components in turn): the tilt is acos of the last";

/// The number of values of each of [`OUTPUT_NAMES`].
pub const OUTPUT_SIZES: [usize; 4] = [2, 15, 1, 6];

/// The input of the top's [`Model`]: the torque τ about the symmetry axis.
pub const INPUT_NAMES: [&str; 1] = ["tau"];

/// Table 1 of the paper: m, g, r1, r2, I1, I3 (g, cm, s).
pub const PAPER_PARAMS: [f64; 6] = [2.81, 981.0, 0.064, 0.71234, 0.583271, 0.856495];

#[cfg(test)]
mod solve_tests {
    use super::*;

    #[test]
    fn ldlt_and_cholesky_agree_and_reject_indefinite_matrices() {
        let m = [4.0, 1.0, 0.5, 3.0, -0.7, 2.5];
        let f = [1.0, -2.0, 0.3];
        let a = solve_ldlt3(&m, &f);
        let b = solve_spd3(&m, &f).unwrap();
        for k in 0..3 {
            assert!((a[k] - b[k]).abs() < 1e-14);
        }
        let bad = [1.0, 2.0, 0.0, 1.0, 0.0, 1.0];
        assert!(solve_ldlt3(&bad, &f).iter().all(|v| v.is_nan()));
        assert!(solve_spd3(&bad, &f).is_none());
    }
}
