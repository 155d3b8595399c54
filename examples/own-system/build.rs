// A double pendulum (point masses on massless links, angles from the
// downward vertical) derived by Kane's method and emitted into OUT_DIR.
use kanegen_codegen::emit::Config;
use kanegen_codegen::expr::Graph;
use kanegen_codegen::frame::{Frames, Vector};
use kanegen_codegen::kane::{self, Body, Load, System};
use kanegen_codegen::model::Model;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("cargo::rerun-if-changed=build.rs");
    let mut g = Graph::new();
    let q = [g.symbol("q1"), g.symbol("q2")];
    let u = [g.symbol("u1"), g.symbol("u2")];
    let [m1, m2, l1, l2, grav, torque] = ["m1", "m2", "l1", "l2", "g", "T"].map(|s| g.var(s));
    let (ue, zero) = ([g.sym(u[0]), g.sym(u[1])], g.num(0.0));
    let fr = Frames::new("N");
    let n = fr.root();
    let kin = vec![(q[0], ue[0]), (q[1], ue[1])];
    let (mut tip, mut bodies, mut loads, mut pe) = (Vector::zero(), vec![], vec![], vec![]);
    for (i, (m, l)) in [(m1, l1), (m2, l2)].into_iter().enumerate() {
        let qi = g.sym(q[i]);
        let (s, c) = (g.sin(qi), g.cos(qi));
        let (x, y) = (g.mul(l, s), g.mul(l, c));
        let down = g.neg(y);
        tip = fr.add(&mut g, &tip, &Vector::new(n, [x, down, zero]));
        let v = fr.dt(&mut g, &tip, n, &kin);
        let w = g.mul(m, grav);
        let weight = Vector::new(n, [zero, g.neg(w), zero]);
        loads.push(Load::Force {
            velocity: v.clone(),
            force: weight,
        });
        let height = fr.express(&mut g, &tip, n)[1];
        pe.push((g.product(&[m, grav, height]), 1.0));
        let angular_velocity = Vector::zero();
        bodies.push(Body {
            name: format!("bob{i}"),
            mass: m,
            velocity: v,
            angular_velocity,
            inertia: None,
        });
    }
    // a motor at the pivot turns link 1 with torque T (an input)
    let omega1 = Vector::new(n, [zero, zero, ue[0]]);
    let motor = Vector::new(n, [zero, zero, torque]);
    loads.push(Load::Torque {
        angular_velocity: omega1,
        torque: motor,
    });
    let sys = System {
        coordinates: q.to_vec(),
        speeds: u.to_vec(),
        kinematics: kin,
        bodies,
        loads,
        ..Default::default()
    };
    let eq = kane::derive(&mut g, &fr, &sys)?;
    pe.push((kane::kinetic_energy(&mut g, &fr, &sys, &eq), 1.0));
    let energy = g.add_terms(0.0, &pe);
    let model = Model::builder("double_pendulum", g, &sys, &eq)
        .doc("a double pendulum with a motor at the pivot")
        .param("m1", 1.0, "kg", "inner mass")
        .param("m2", 0.5, "kg", "outer mass")
        .param("l1", 1.0, "m", "inner link")
        .param("l2", 0.7, "m", "outer link")
        .param("g", 9.81, "m/s^2", "gravity")
        .input("T", 0.0, "N m", "motor torque on link 1")
        .output("energy", "kinetic plus potential energy", &[energy])
        .build()?;
    Config::new().compile(&model, "double_pendulum")?;
    Ok(())
}
