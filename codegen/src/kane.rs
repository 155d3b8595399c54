//! Kane's method for systems of rigid bodies and particles, with
//! nonholonomic constraints linear in the speeds.
//!
//! Given generalized coordinates and speeds, the kinematic differential
//! equations, constraints `A(q)·u = 0`, bodies (mass, velocity of the mass
//! centre, angular velocity, central inertia dyadic) and loads (forces at
//! points, torques on frames), [`derive`]:
//! 1. solves the constraints symbolically for the dependent speeds;
//! 2. substitutes them into every velocity, so that the nonholonomic partial
//!    velocities are plain partial derivatives with respect to the
//!    independent speeds;
//! 3. forms the generalized active forces `Fr = Σ F·vᵣ + T·ωᵣ` and the
//!    generalized inertia forces, whose `u̇`-coefficients are
//!    `Mᵣₛ = Σ m vᵣ·vₛ + ωᵣ·I·ωₛ` (symmetric by construction) and whose
//!    remainder comes from the accelerations with every `u̇` set to zero;
//! 4. returns `M(q,u) u̇ = f(q,u)`.
//!
//! Nothing here knows about tops: see the rolling-disk test and
//! [`crate::top`].

use crate::expr::{Graph, Id, SymId};
use crate::frame::{Dyadic, Frames, Vector};

/// A rigid body, or a particle when `inertia` is `None`.
#[derive(Clone, Debug)]
pub struct Body {
    /// Name, for messages.
    pub name: String,
    /// Mass.
    pub mass: Id,
    /// Velocity of the mass centre in the root frame.
    pub velocity: Vector,
    /// Angular velocity in the root frame (ignored for a particle).
    pub angular_velocity: Vector,
    /// Central inertia dyadic (None for a particle).
    pub inertia: Option<Dyadic>,
}

/// An applied load.
#[derive(Clone, Debug)]
pub enum Load {
    /// A force applied at a point moving with `velocity`.
    Force {
        /// Velocity of the point of application.
        velocity: Vector,
        /// The force.
        force: Vector,
    },
    /// A torque (couple) applied to a body turning with `angular_velocity`.
    Torque {
        /// Angular velocity of the body.
        angular_velocity: Vector,
        /// The torque.
        torque: Vector,
    },
}

/// A mechanical system for Kane's method.
#[derive(Clone, Debug, Default)]
pub struct System {
    /// Generalized coordinates.
    pub coordinates: Vec<SymId>,
    /// Independent generalized speeds.
    pub speeds: Vec<SymId>,
    /// Dependent generalized speeds (solved from the constraints).
    pub dependent: Vec<SymId>,
    /// Kinematic differential equations `q̇ = rate`, one per coordinate
    /// (rates may use dependent speeds).
    pub kinematics: Vec<(SymId, Id)>,
    /// Nonholonomic constraints `c(q, u) = 0`, linear in the speeds;
    /// together with the configuration constraints, as many as there are
    /// dependent speeds.
    pub constraints: Vec<Id>,
    /// Dependent coordinates: those the configuration constraints fix
    /// (locally) given the others.
    pub dependent_coordinates: Vec<SymId>,
    /// Configuration (holonomic) constraints `h(q) = 0`, as many as there
    /// are dependent coordinates. Their time derivatives through the
    /// kinematic equations, `ḣ = Σ ∂h/∂qᵢ · q̇ᵢ`, are linear in the speeds
    /// and join the nonholonomic constraints (they take one dependent speed
    /// each); the dependent coordinates stay in the state, integrated with
    /// the others, and `h` is reported as the model's
    /// `configuration_residual` output.
    pub configuration_constraints: Vec<Id>,
    /// Coordinates that are Euler parameters `(e0, e1, e2, e3)` of a frame
    /// oriented by [`Frames::orient_quaternion`], with the kinematic
    /// equations of [`crate::frame::quaternion_kinematics`]. Their unit
    /// norm is not one of the [`System::configuration_constraints`]: those
    /// kinematic equations keep `e·e` constant exactly, so its velocity
    /// form is identically zero and takes no dependent speed, and the
    /// frame's direction cosines are those of `e/|e|`, so the motion does
    /// not depend on the norm. The model still declares `e·e − 1 = 0` a
    /// configuration constraint with `e0` its dependent coordinate
    /// ([`crate::model::Model::dependent_coordinates`]): its residual is
    /// reported in the `configuration_residual` output, a start is made
    /// consistent by solving it, and a linearization eliminates `e0`
    /// through it (singular where `e0 = 0`, a half turn from the
    /// reference: a typed error there).
    pub unit_quaternions: Vec<[SymId; 4]>,
    /// Bodies and particles.
    pub bodies: Vec<Body>,
    /// Applied loads.
    pub loads: Vec<Load>,
    /// Auxiliary speeds (Kane and Levinson's device for constraint forces):
    /// speeds written into the velocities of bodies and points of
    /// application, whose value and rate are zero in the motion. Each gives
    /// one extra row of Kane's equations, which the motion does not satisfy
    /// by itself: its residual is the generalized constraint force along
    /// that speed (for a speed along a contact normal added to the contact
    /// point's velocity, the normal force). See
    /// [`Equations::auxiliary_mass`]. They may not appear in the
    /// constraints or the kinematic equations.
    pub auxiliary_speeds: Vec<SymId>,
}

/// The equations of motion `M u̇ = f` for the independent speeds.
#[derive(Clone, Debug)]
pub struct Equations {
    /// Independent speeds, in order.
    pub speeds: Vec<SymId>,
    /// Symbols standing for the speeds' time derivatives.
    pub udots: Vec<SymId>,
    /// Mass matrix (symmetric), row-major.
    pub mass: Vec<Vec<Id>>,
    /// Forcing vector.
    pub forcing: Vec<Id>,
    /// Dependent speeds in terms of coordinates and independent speeds.
    pub dependent: Vec<(SymId, Id)>,
    /// Kinematic equations with the dependent speeds substituted.
    pub kinematics: Vec<(SymId, Id)>,
    /// Nonholonomic partial velocities per body, per independent speed.
    pub partial_velocities: Vec<Vec<Vector>>,
    /// Remainder accelerations (all `u̇` = 0) of each body's mass centre.
    pub remainder_accelerations: Vec<Vector>,
    /// Velocities of each body's mass centre, dependent speeds substituted.
    pub velocities: Vec<Vector>,
    /// Angular velocities of each body, dependent speeds substituted.
    pub angular_velocities: Vec<Vector>,
    /// The dependent coordinates, in the order of [`System`].
    pub dependent_coordinates: Vec<SymId>,
    /// The configuration constraints `h(q) = 0`.
    pub configuration_constraints: Vec<Id>,
    /// The Euler parameters of [`System::unit_quaternions`].
    pub unit_quaternions: Vec<[SymId; 4]>,
    /// One row per auxiliary speed `k` ([`System::auxiliary_speeds`]): the
    /// generalized constraint force along it is
    /// `Rₖ = Σₛ auxiliary_mass[k][s] u̇ₛ − auxiliary_forcing[k]`, with
    /// `auxiliary_mass[k][s] = Σ m vₖ·vₛ + ωₖ·I·ωₛ` (vₖ, ωₖ the partial
    /// velocities for the auxiliary speed, vₛ, ωₛ for the independent
    /// speed s) and `auxiliary_forcing[k]` the known generalized active
    /// forces along it minus the remainder inertia forces, as in the
    /// forcing vector.
    pub auxiliary_mass: Vec<Vec<Id>>,
    /// See [`Equations::auxiliary_mass`].
    pub auxiliary_forcing: Vec<Id>,
}

/// What can go wrong in [`derive`].
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum KaneError {
    /// The constraint count (nonholonomic plus configuration) differs from
    /// the dependent-speed count.
    #[error("{constraints} constraints for {dependent} dependent speeds")]
    ConstraintCount {
        /// Number of constraints.
        constraints: usize,
        /// Number of dependent speeds.
        dependent: usize,
    },
    /// A constraint is not linear in the speeds.
    #[error("constraint {0} is not linear in the generalized speeds")]
    Nonlinear(usize),
    /// The constraints cannot be solved for the dependent speeds.
    #[error("the constraints cannot be solved for the dependent speeds (singular)")]
    Singular,
    /// A coordinate has no kinematic equation.
    #[error("coordinate `{0}` has no kinematic differential equation")]
    MissingKinematics(String),
    /// The configuration constraints do not match the dependent coordinates.
    #[error("{constraints} configuration constraints for {dependent} dependent coordinates")]
    ConfigurationCount {
        /// Number of configuration constraints.
        constraints: usize,
        /// Number of dependent coordinates.
        dependent: usize,
    },
    /// A dependent coordinate is not a coordinate (or is listed twice).
    #[error("dependent coordinate `{0}` is not one of the coordinates (or is listed twice)")]
    NotACoordinate(String),
    /// A unit quaternion's component is not a coordinate, is a dependent
    /// coordinate, or is listed twice.
    #[error(
        "Euler parameter `{0}` is not one of the coordinates (or is a dependent coordinate, or is listed twice)"
    )]
    NotAQuaternion(String),
    /// A configuration constraint depends on a speed.
    #[error(
        "configuration constraint {0} depends on a generalized speed (it must be a function of the coordinates)"
    )]
    ConfigurationSpeeds(usize),
    /// An auxiliary speed appears in a constraint or kinematic equation,
    /// or is also an independent or dependent speed.
    #[error(
        "auxiliary speed `{0}` appears in a constraint or kinematic equation, or is also a generalized speed"
    )]
    Auxiliary(String),
}

/// Solves `A x = b` symbolically by Gaussian elimination, pivoting on a
/// nonzero constant where one exists (so `A = I` costs nothing).
pub fn solve_linear(g: &mut Graph, a: &[Vec<Id>], b: &[Id]) -> Result<Vec<Id>, KaneError> {
    let n = b.len();
    let mut a: Vec<Vec<Id>> = a.to_vec();
    let mut b: Vec<Id> = b.to_vec();
    let mut perm: Vec<usize> = (0..n).collect();
    for k in 0..n {
        let nonzero = |g: &Graph, r: usize, a: &Vec<Vec<Id>>| !g.is_num(a[r][k], 0.0);
        let pivot = (k..n)
            .find(|&r| nonzero(g, r, &a) && g.as_num(a[r][k]).is_some())
            .or_else(|| (k..n).find(|&r| nonzero(g, r, &a)))
            .ok_or(KaneError::Singular)?;
        a.swap(k, pivot);
        b.swap(k, pivot);
        perm.swap(k, pivot);
        for r in k + 1..n {
            if g.is_num(a[r][k], 0.0) {
                continue;
            }
            let f = g.div(a[r][k], a[k][k]);
            let (top, bottom) = a.split_at_mut(r);
            for (x, &p) in bottom[0][k..].iter_mut().zip(&top[k][k..]) {
                let t = g.mul(f, p);
                *x = g.sub(*x, t);
            }
            let t = g.mul(f, b[k]);
            b[r] = g.sub(b[r], t);
        }
    }
    let mut x = vec![g.num(0.0); n];
    for k in (0..n).rev() {
        let mut s = b[k];
        for c in k + 1..n {
            let t = g.mul(a[k][c], x[c]);
            s = g.sub(s, t);
        }
        x[k] = g.div(s, a[k][k]);
    }
    Ok(x)
}

/// `v` with the dependent speeds replaced by their expressions, where it has
/// any: a time derivative in a rotating frame takes that frame's angular
/// velocity as defined, which may be written with dependent speeds (a
/// bicycle's yaw rate), while the vector differentiated already had them
/// substituted. (Returned unchanged otherwise, so no expression moves.)
fn eliminate(g: &mut Graph, fr: &Frames, v: &Vector, dep: &[(SymId, Id)]) -> Vector {
    let comps: Vec<Id> = v
        .terms
        .iter()
        .flat_map(|(_, c)| c.iter().copied())
        .collect();
    if g.free_symbols(&comps)
        .iter()
        .any(|s| dep.iter().any(|(d, _)| d == s))
    {
        fr.substitute(g, v, dep)
    } else {
        v.clone()
    }
}

/// Derives the equations of motion of `sys` by Kane's method (with the
/// constraint-force rows of its auxiliary speeds, if it has any).
pub fn derive(g: &mut Graph, fr: &Frames, sys: &System) -> Result<Equations, KaneError> {
    if sys.auxiliary_speeds.is_empty() {
        return derive_motion(g, fr, sys);
    }
    let aux = &sys.auxiliary_speeds;
    let speeds: Vec<SymId> = sys.speeds.iter().chain(&sys.dependent).copied().collect();
    let mut roots: Vec<Id> = sys.constraints.clone();
    roots.extend(sys.kinematics.iter().map(|(_, r)| *r));
    let in_equations = g.free_symbols(&roots);
    if let Some(&a) = aux
        .iter()
        .find(|a| in_equations.contains(a) || speeds.contains(a))
    {
        return Err(KaneError::Auxiliary(g.symbol_name(a).to_string()));
    }
    // the motion: every auxiliary speed zero
    let zero = g.num(0.0);
    let zero_aux: Vec<(SymId, Id)> = aux.iter().map(|&a| (a, zero)).collect();
    let mut motion = sys.clone();
    motion.auxiliary_speeds.clear();
    for (b, b0) in motion.bodies.iter_mut().zip(&sys.bodies) {
        b.velocity = fr.substitute(g, &b0.velocity, &zero_aux);
        b.angular_velocity = fr.substitute(g, &b0.angular_velocity, &zero_aux);
    }
    for (l, l0) in motion.loads.iter_mut().zip(&sys.loads) {
        match (l, l0) {
            (Load::Force { velocity, .. }, Load::Force { velocity: v0, .. })
            | (
                Load::Torque {
                    angular_velocity: velocity,
                    ..
                },
                Load::Torque {
                    angular_velocity: v0,
                    ..
                },
            ) => *velocity = fr.substitute(g, v0, &zero_aux),
            _ => unreachable!("the loads were cloned in order"),
        }
    }
    let mut eq = derive_motion(g, fr, &motion)?;
    // the partial velocities for each auxiliary speed (dependent speeds
    // substituted first, then the auxiliary speeds zeroed)
    let partial_aux = |g: &mut Graph, v: &Vector, a: SymId| {
        let v = fr.substitute(g, v, &eq.dependent);
        let p = fr.partial(g, &v, a);
        fr.substitute(g, &p, &zero_aux)
    };
    let root = fr.root();
    let n = eq.speeds.len();
    for &a in aux {
        let mut row = vec![zero; n];
        let mut f = zero;
        for (bi, bd) in sys.bodies.iter().enumerate() {
            let va = partial_aux(g, &bd.velocity, a);
            let wa = partial_aux(g, &bd.angular_velocity, a);
            let pv = eq.partial_velocities[bi].clone();
            let pw: Vec<Vector> = eq
                .speeds
                .iter()
                .map(|&s| fr.partial(g, &eq.angular_velocities[bi], s))
                .collect();
            for s in 0..n {
                let t = fr.dot(g, &va, &pv[s]);
                let mut t = g.mul(bd.mass, t);
                if let Some(d) = &bd.inertia {
                    let iw = fr.dyadic_dot(g, d, &pw[s]);
                    let rot = fr.dot_in(g, &wa, &iw, d.frame);
                    t = g.add(t, rot);
                }
                row[s] = g.add(row[s], t);
            }
            let t = fr.dot(g, &eq.remainder_accelerations[bi], &va);
            let t = g.mul(bd.mass, t);
            f = g.sub(f, t);
            if let Some(d) = &bd.inertia {
                let w = &eq.angular_velocities[bi];
                let alpha0 = fr.dt(g, w, root, &eq.kinematics);
                let alpha0 = eliminate(g, fr, &alpha0, &eq.dependent);
                let i_alpha = fr.dyadic_dot(g, d, &alpha0);
                let i_w = fr.dyadic_dot(g, d, w);
                let gyro = fr.cross_in(g, w, &i_w, d.frame);
                let tot = fr.add(g, &i_alpha, &gyro);
                let t = fr.dot_in(g, &tot, &wa, d.frame);
                f = g.sub(f, t);
            }
        }
        for load in &sys.loads {
            let (vel, force) = match load {
                Load::Force { velocity, force } => (velocity, force),
                Load::Torque {
                    angular_velocity,
                    torque,
                } => (angular_velocity, torque),
            };
            let p = partial_aux(g, vel, a);
            let force = fr.substitute(g, force, &eq.dependent);
            let t = fr.dot(g, &force, &p);
            f = g.add(f, t);
        }
        eq.auxiliary_mass.push(row);
        eq.auxiliary_forcing.push(f);
    }
    Ok(eq)
}

/// [`derive`] without auxiliary speeds.
fn derive_motion(g: &mut Graph, fr: &Frames, sys: &System) -> Result<Equations, KaneError> {
    let all_speeds: Vec<SymId> = sys.speeds.iter().chain(&sys.dependent).copied().collect();
    for &q in &sys.coordinates {
        if !sys.kinematics.iter().any(|(k, _)| *k == q) {
            return Err(KaneError::MissingKinematics(g.symbol_name(q).to_string()));
        }
    }
    // 0. configuration constraints, at the velocity level
    if sys.configuration_constraints.len() != sys.dependent_coordinates.len() {
        return Err(KaneError::ConfigurationCount {
            constraints: sys.configuration_constraints.len(),
            dependent: sys.dependent_coordinates.len(),
        });
    }
    for (i, &q) in sys.dependent_coordinates.iter().enumerate() {
        if !sys.coordinates.contains(&q) || sys.dependent_coordinates[..i].contains(&q) {
            return Err(KaneError::NotACoordinate(g.symbol_name(q).to_string()));
        }
    }
    for (i, e) in sys.unit_quaternions.iter().enumerate() {
        for (k, &q) in e.iter().enumerate() {
            let repeated =
                sys.unit_quaternions[..i].iter().any(|p| p.contains(&q)) || e[..k].contains(&q);
            if !sys.coordinates.contains(&q) || sys.dependent_coordinates.contains(&q) || repeated {
                return Err(KaneError::NotAQuaternion(g.symbol_name(q).to_string()));
            }
        }
    }
    let mut constraints = sys.constraints.clone();
    for (i, &h) in sys.configuration_constraints.iter().enumerate() {
        if g.free_symbols(&[h]).iter().any(|f| all_speeds.contains(f)) {
            return Err(KaneError::ConfigurationSpeeds(i));
        }
        let hdot = g.time_derivative(h, &sys.kinematics);
        constraints.push(hdot);
    }
    // 1. dependent speeds
    if constraints.len() != sys.dependent.len() {
        return Err(KaneError::ConstraintCount {
            constraints: constraints.len(),
            dependent: sys.dependent.len(),
        });
    }
    let zero = g.num(0.0);
    let zero_dep: Vec<(SymId, Id)> = sys.dependent.iter().map(|&s| (s, zero)).collect();
    let mut a = Vec::new();
    let mut b = Vec::new();
    for (i, &c) in constraints.iter().enumerate() {
        for &s in &all_speeds {
            let d = g.diff(c, s);
            if g.free_symbols(&[d]).iter().any(|f| all_speeds.contains(f)) {
                return Err(KaneError::Nonlinear(i));
            }
        }
        a.push(
            sys.dependent
                .iter()
                .map(|&s| g.diff(c, s))
                .collect::<Vec<_>>(),
        );
        let rest = g.substitute(&[c], &zero_dep)[0];
        b.push(g.neg(rest));
    }
    let dep_exprs = solve_linear(g, &a, &b)?;
    let dep: Vec<(SymId, Id)> = sys.dependent.iter().copied().zip(dep_exprs).collect();

    // 2. substitute into kinematics and velocities
    let kin_rates: Vec<Id> = sys.kinematics.iter().map(|(_, r)| *r).collect();
    let kin_rates = g.substitute(&kin_rates, &dep);
    let kinematics: Vec<(SymId, Id)> = sys
        .kinematics
        .iter()
        .map(|(q, _)| *q)
        .zip(kin_rates)
        .collect();
    let vels: Vec<Vector> = sys
        .bodies
        .iter()
        .map(|bd| fr.substitute(g, &bd.velocity, &dep))
        .collect();
    let omegas: Vec<Vector> = sys
        .bodies
        .iter()
        .map(|bd| fr.substitute(g, &bd.angular_velocity, &dep))
        .collect();

    // partial velocities
    let pv: Vec<Vec<Vector>> = vels
        .iter()
        .map(|v| sys.speeds.iter().map(|&s| fr.partial(g, v, s)).collect())
        .collect();
    let pw: Vec<Vec<Vector>> = omegas
        .iter()
        .map(|w| sys.speeds.iter().map(|&s| fr.partial(g, w, s)).collect())
        .collect();

    let n = sys.speeds.len();
    let udots: Vec<SymId> = sys
        .speeds
        .iter()
        .map(|&s| {
            let name = format!("{}_dot", g.symbol_name(s));
            g.symbol(&name)
        })
        .collect();

    // 3. mass matrix from the partial velocities, remainder from accelerations with u̇ = 0
    let root = fr.root();
    let mut mass = vec![vec![zero; n]; n];
    let mut forcing = vec![zero; n];
    let mut rem_acc = Vec::new();
    for (bi, bd) in sys.bodies.iter().enumerate() {
        let inertia_w: Vec<Vector> = match &bd.inertia {
            Some(d) => pw[bi].iter().map(|w| fr.dyadic_dot(g, d, w)).collect(),
            None => Vec::new(),
        };
        for r in 0..n {
            for s in r..n {
                let mut t = fr.dot(g, &pv[bi][r], &pv[bi][s]);
                t = g.mul(bd.mass, t);
                if let Some(d) = &bd.inertia {
                    let rot = fr.dot_in(g, &pw[bi][r], &inertia_w[s], d.frame);
                    t = g.add(t, rot);
                }
                mass[r][s] = g.add(mass[r][s], t);
            }
        }
        let a0 = fr.dt(g, &vels[bi], root, &kinematics);
        let a0 = eliminate(g, fr, &a0, &dep);
        for r in 0..n {
            let t = fr.dot(g, &a0, &pv[bi][r]);
            let t = g.mul(bd.mass, t);
            forcing[r] = g.sub(forcing[r], t);
        }
        if let Some(d) = &bd.inertia {
            let alpha0 = fr.dt(g, &omegas[bi], root, &kinematics);
            let alpha0 = eliminate(g, fr, &alpha0, &dep);
            let i_alpha = fr.dyadic_dot(g, d, &alpha0);
            let i_w = fr.dyadic_dot(g, d, &omegas[bi]);
            let gyro = fr.cross_in(g, &omegas[bi], &i_w, d.frame);
            let tot = fr.add(g, &i_alpha, &gyro);
            for r in 0..n {
                let t = fr.dot_in(g, &tot, &pw[bi][r], d.frame);
                forcing[r] = g.sub(forcing[r], t);
            }
        }
        rem_acc.push(a0);
    }
    for r in 1..n {
        let (top, bottom) = mass.split_at_mut(r);
        for (s, row) in top.iter().enumerate() {
            bottom[0][s] = row[r];
        }
    }
    // generalized active forces
    for load in &sys.loads {
        let (vel, f) = match load {
            Load::Force { velocity, force } => (velocity, force),
            Load::Torque {
                angular_velocity,
                torque,
            } => (angular_velocity, torque),
        };
        let v = fr.substitute(g, vel, &dep);
        for (r, &s) in sys.speeds.iter().enumerate() {
            let p = fr.partial(g, &v, s);
            let t = fr.dot(g, f, &p);
            forcing[r] = g.add(forcing[r], t);
        }
    }
    Ok(Equations {
        speeds: sys.speeds.clone(),
        udots,
        mass,
        forcing,
        dependent: dep,
        kinematics,
        partial_velocities: pv,
        remainder_accelerations: rem_acc,
        velocities: vels,
        angular_velocities: omegas,
        dependent_coordinates: sys.dependent_coordinates.clone(),
        configuration_constraints: sys.configuration_constraints.clone(),
        unit_quaternions: sys.unit_quaternions.clone(),
        auxiliary_mass: Vec::new(),
        auxiliary_forcing: Vec::new(),
    })
}

/// Kinetic energy `Σ ½ m v² + ½ ω·I·ω` of the bodies of `eq`.
pub fn kinetic_energy(g: &mut Graph, fr: &Frames, sys: &System, eq: &Equations) -> Id {
    let mut terms = Vec::new();
    for (bi, bd) in sys.bodies.iter().enumerate() {
        let v2 = fr.dot(g, &eq.velocities[bi], &eq.velocities[bi]);
        let t = g.mul(bd.mass, v2);
        terms.push((t, 0.5));
        if let Some(d) = &bd.inertia {
            let iw = fr.dyadic_dot(g, d, &eq.angular_velocities[bi]);
            let r = fr.dot_in(g, &eq.angular_velocities[bi], &iw, d.frame);
            terms.push((r, 0.5));
        }
    }
    g.add_terms(0.0, &terms)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A pendulum (a particle at distance l from a pivot, angle θ from the
    /// downward vertical) with an auxiliary speed along the rod: the
    /// constraint force along the rod is minus the tension,
    /// `R = −(m g cos θ + m l θ̇²)`, whatever θ̈ is (the rod is
    /// perpendicular to the motion).
    #[test]
    fn an_auxiliary_speed_gives_the_constraint_force() {
        let mut g = Graph::new();
        let (q, u, ua) = (g.symbol("th"), g.symbol("w"), g.symbol("ur"));
        let (m, l, grav) = (g.var("m"), g.var("l"), g.var("g"));
        let (qe, ue, uae) = (g.sym(q), g.sym(u), g.sym(ua));
        let fr = Frames::new("N");
        let n = fr.root();
        // x right, y down: e_r = (sin θ, cos θ), e_θ = (cos θ, −sin θ)
        let (s, c) = (g.sin(qe), g.cos(qe));
        let lw = g.mul(l, ue);
        let vx = {
            let a = g.mul(lw, c);
            let b = g.mul(uae, s);
            g.add(a, b)
        };
        let vy = {
            let a = g.mul(lw, s);
            let a = g.neg(a);
            let b = g.mul(uae, c);
            g.add(a, b)
        };
        let zero = g.num(0.0);
        let vel = Vector::new(n, [vx, vy, zero]);
        let weight = Vector::new(n, [zero, g.mul(m, grav), zero]);
        let sys = System {
            coordinates: vec![q],
            speeds: vec![u],
            kinematics: vec![(q, ue)],
            bodies: vec![Body {
                name: "bob".into(),
                mass: m,
                velocity: vel.clone(),
                angular_velocity: Vector::zero(),
                inertia: None,
            }],
            loads: vec![Load::Force {
                velocity: vel,
                force: weight,
            }],
            auxiliary_speeds: vec![ua],
            ..Default::default()
        };
        let eq = derive(&mut g, &fr, &sys).unwrap();
        assert_eq!(eq.auxiliary_mass.len(), 1);
        // env order: symbols in creation order th, w, ur, m, l, g
        let (th, w, mm, ll, gg) = (0.7, -1.3, 2.0, 0.5, 9.81);
        let env = [th, w, 0.0, mm, ll, gg];
        let row = g.eval(&[eq.auxiliary_mass[0][0], eq.auxiliary_forcing[0]], &env);
        let thdd = g.eval(&[eq.forcing[0], eq.mass[0][0]], &env);
        let thdd = thdd[0] / thdd[1];
        let r = row[0] * thdd - row[1];
        let expect = -(mm * gg * f64::cos(th) + mm * ll * w * w);
        assert!((r - expect).abs() < 1e-12, "{r} vs {expect}");
        assert!(row[0].abs() < 1e-15);
        // an auxiliary speed in the kinematics is refused
        let mut bad = sys.clone();
        bad.kinematics = vec![(q, uae)];
        assert!(matches!(
            derive(&mut g, &fr, &bad),
            Err(KaneError::Auxiliary(_))
        ));
    }

    #[test]
    fn linear_solve() {
        let mut g = Graph::new();
        let a = g.var("a");
        let b = g.var("b");
        let one = g.num(1.0);
        let two = g.num(2.0);
        let zero = g.num(0.0);
        // [[0, a], [2, 1]] x = [b, 1]  => x1 = b/a, x0 = (1 - b/a)/2
        let x = solve_linear(&mut g, &[vec![zero, a], vec![two, one]], &[b, one]).unwrap();
        let v = g.eval(&x, &[3.0, 1.5]);
        assert!((v[1] - 0.5).abs() < 1e-15 && (v[0] - 0.25).abs() < 1e-15);
        let s = solve_linear(&mut g, &[vec![zero, zero], vec![two, one]], &[b, one]);
        assert_eq!(s.unwrap_err(), KaneError::Singular);
    }
}
