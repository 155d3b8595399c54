//! A second mechanical system from the same generic API, checked against a
//! published result: a thin uniform disk rolling without slipping on a
//! horizontal plane (Kane and Levinson's classic nonholonomic example).
//!
//! Published result: straight, upright rolling at spin Ω is stable when
//! Ω² > m g r I / (J (J + m r²)), with J the axial and I the diametral central
//! moment of inertia; for a uniform thin disk (J = m r²/2, I = m r²/4) that is
//! Ω² > g / (3 r) (e.g. Neimark and Fufaev, *Dynamics of Nonholonomic
//! Systems*; O'Reilly, Nonlinear Dynamics 10 (1996)). Linearized about that
//! motion, the lean θ obeys θ̈ = −c θ with
//! c = (J (J + m r²) Ω² / I − m g r) / (I + m r²).
//! The test derives the disk with `kane::derive`, linearizes the generated
//! equations by central differences, and checks c against this formula on
//! both sides of the critical spin; it also checks energy conservation.

use kanegen_codegen::expr::{Graph, Id, SymId};
use kanegen_codegen::frame::{Dyadic, Frames, Vector};
use kanegen_codegen::kane::{self, Body, Load, System};
use kanegen_codegen::tape::Tape;

struct Disk {
    /// Inputs: q1..q5, u1, u2, u3, m, g, r. Outputs: M (3x3, row-major), f (3),
    /// then the dependent speeds u4, u5, then the energy.
    tape: Tape,
}

/// Yaw q1 about n3, lean q2 about a1, spin q3 about b2 (the disk's axis);
/// contact point at (q4, q5); speeds u_i = q̇_i, with u4, u5 dependent.
fn disk() -> Disk {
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
    };
    let eq = kane::derive(&mut g, &fr, &sys).expect("the disk derives");
    let ke = kane::kinetic_energy(&mut g, &fr, &sys, &eq);
    let z = fr.express(&mut g, &p_centre, n)[2];
    let pe = g.product(&[m, grav, z]);
    let energy = g.add(ke, pe);
    let mut outs: Vec<Id> = eq.mass.iter().flatten().copied().collect();
    outs.extend(&eq.forcing);
    outs.extend(eq.dependent.iter().map(|(_, e)| *e));
    outs.push(energy);
    let mut inputs = q.clone();
    inputs.extend(&u[..3]);
    for name in ["m", "g", "r"] {
        inputs.push(g.find_symbol(name).expect("declared"));
    }
    Disk {
        tape: Tape::build(&g, &inputs, &outs).expect("lowers"),
    }
}

const P: [f64; 3] = [0.5, 9.81, 0.1]; // m (kg), g (m/s²), r (m)

impl Disk {
    fn eval(&self, q: &[f64; 5], u: &[f64; 3]) -> Vec<f64> {
        let mut x = q.to_vec();
        x.extend(u);
        x.extend(P);
        self.tape.eval(&x)
    }
    /// (q̇1..q̇5, u̇1..u̇3)
    fn xdot(&self, s: &[f64; 8]) -> [f64; 8] {
        let q = [s[0], s[1], s[2], s[3], s[4]];
        let u = [s[5], s[6], s[7]];
        let o = self.eval(&q, &u);
        let ud = solve3(
            [[o[0], o[1], o[2]], [o[3], o[4], o[5]], [o[6], o[7], o[8]]],
            [o[9], o[10], o[11]],
        );
        [u[0], u[1], u[2], o[12], o[13], ud[0], ud[1], ud[2]]
    }
    fn energy(&self, s: &[f64; 8]) -> f64 {
        self.eval(&[s[0], s[1], s[2], s[3], s[4]], &[s[5], s[6], s[7]])[14]
    }
}

fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> [f64; 3] {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    std::array::from_fn(|k| {
        let mut m = a;
        for (row, bi) in m.iter_mut().zip(b) {
            row[k] = bi;
        }
        det(m) / d
    })
}

/// c of θ̈ = −c θ from the generated equations: the lean subsystem
/// z = (θ, θ̇, ψ̇) linearized by central differences at upright rolling with
/// spin Ω; with ż = A z, det(λ − A) = λ³ + c λ.
fn lean_stiffness(d: &Disk, spin: f64) -> (f64, f64, f64) {
    let base = [0.3, 0.0, 0.7, 1.0, -2.0, 0.0, 0.0, spin];
    // state indices of θ, θ̇, ψ̇ and their derivatives in xdot
    let idx = [1usize, 6, 5];
    let h = 1e-6;
    let mut a = [[0.0; 3]; 3];
    for (j, &sj) in idx.iter().enumerate() {
        let (mut p, mut m) = (base, base);
        p[sj] += h;
        m[sj] -= h;
        let (fp, fm) = (d.xdot(&p), d.xdot(&m));
        for (i, &si) in idx.iter().enumerate() {
            a[i][j] = (fp[si] - fm[si]) / (2.0 * h);
        }
    }
    let trace = a[0][0] + a[1][1] + a[2][2];
    let minors = a[0][0] * a[1][1] - a[0][1] * a[1][0] + a[0][0] * a[2][2] - a[0][2] * a[2][0]
        + a[1][1] * a[2][2]
        - a[1][2] * a[2][1];
    let det = solve_det(a);
    (minors, trace, det)
}

fn solve_det(m: [[f64; 3]; 3]) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

#[test]
fn upright_rolling_disk_stability_matches_the_published_condition() {
    let d = disk();
    let [m, g, r] = P;
    let (j, i) = (m * r * r / 2.0, m * r * r / 4.0);
    let critical = (g / (3.0 * r)).sqrt();
    // the general formula reduces to g / (3 r) for the uniform disk
    assert!(((m * g * r * i / (j * (j + m * r * r))).sqrt() - critical).abs() < 1e-12);
    for factor in [0.5, 0.9, 1.1, 2.0, 5.0] {
        let spin = factor * critical;
        let (c, trace, det) = lean_stiffness(&d, spin);
        let want = (j * (j + m * r * r) * spin * spin / i - m * g * r) / (i + m * r * r);
        eprintln!(
            "spin {factor} x critical: c = {c:.9}, published {want:.9}, trace {trace:.1e}, det {det:.1e}"
        );
        assert!(
            (c - want).abs() < 1e-6 * want.abs().max(1.0),
            "c = {c}, published {want}"
        );
        assert!(trace.abs() < 1e-6 && det.abs() < 1e-6);
        assert_eq!(
            c > 0.0,
            factor > 1.0,
            "stable exactly above the critical spin"
        );
    }
}

#[test]
fn rolling_disk_conserves_energy() {
    let d = disk();
    let mut s = [0.0, 0.2, 0.0, 0.0, 0.0, 0.5, -0.3, 12.0];
    let e0 = d.energy(&s);
    let h = 1e-4;
    let mut worst = 0.0f64;
    for _ in 0..5000 {
        let k1 = d.xdot(&s);
        let k2 = d.xdot(&std::array::from_fn(|i| s[i] + 0.5 * h * k1[i]));
        let k3 = d.xdot(&std::array::from_fn(|i| s[i] + 0.5 * h * k2[i]));
        let k4 = d.xdot(&std::array::from_fn(|i| s[i] + h * k3[i]));
        s = std::array::from_fn(|i| s[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        worst = worst.max(((d.energy(&s) - e0) / e0).abs());
    }
    eprintln!("rolling disk, 0.5 s RK4 h = 1e-4: relative energy drift {worst:e}");
    assert!(worst < 1e-10, "energy drift {worst}");
    assert!(s[1].abs() > 1e-3, "the disk moved");
}
