//! Scratch: operation counts of the bowl's dynamics, per output and shared.
use kanegen_codegen::tape::Tape;
use kanegen_codegen::top::*;

fn main() {
    let surface = std::env::args().nth(1).unwrap_or_else(|| "bowl".into());
    let t0 = std::time::Instant::now();
    let mut top = TopDerivation::derive().unwrap();
    let t1 = t0.elapsed();
    let src = kanegen_codegen::surface::builtin(&surface).unwrap_or(&surface);
    let h = kanegen_codegen::surface::parse_str(&mut top.graph, src).unwrap();
    let out = top.bind_surface(h);
    let t2 = t0.elapsed();
    let inputs = top.inputs();
    let g = &top.graph;
    let dynamics = Tape::build(g, &inputs, &out.dynamics()).unwrap();
    let t3 = t0.elapsed();
    println!(
        "derive {:.3} ms, bind {:.3} ms, lower {:.3} ms; dag nodes {}",
        t1.as_secs_f64() * 1e3,
        (t2 - t1).as_secs_f64() * 1e3,
        (t3 - t2).as_secs_f64() * 1e3,
        g.dag_size(&out.dynamics())
    );
    let names = [
        "u1", "u2", "m00", "m01", "m02", "m11", "m12", "m22", "f0", "f1", "f2",
    ];
    for (n, &o) in names.iter().zip(&out.dynamics()) {
        let t = Tape::build(g, &inputs, &[o]).unwrap();
        println!("{n:>4}: {:4} ops alone", t.op_count());
    }
    let surf = Tape::build(g, &inputs, &out.surface[1..]).unwrap();
    println!("surface derivatives: {} ops", surf.op_count());
    let mass = Tape::build(g, &inputs, &out.dynamics()[..8]).unwrap();
    println!("dependent + mass: {} ops", mass.op_count());
    println!("dynamics tape: {} ops", dynamics.op_count());
    let model = model_on(&surface).unwrap();
    let generated =
        kanegen_codegen::emit::model_items(&model, &kanegen_codegen::emit::EmitOptions::default())
            .unwrap();
    println!(
        "emitted xdot: {} ops, {} temporaries",
        generated.stats.ops, generated.stats.temporaries
    );
    if std::env::args().any(|a| a == "--print") {
        let text = kanegen_codegen::emit::file_text(&generated.text, src);
        let start = text.find("pub fn xdot").unwrap();
        let end = start + text[start..].find("\n}\n").unwrap();
        println!("{}", &text[start..end + 2]);
    }
    for x in [
        [1.5, 0.0, 0.05, 0.0, 0.0, 0.0, 0.0, 314.0],
        [0.5, 1.0, -0.01, 0.033, 0.2, 0.025, -0.011, 314.0],
        [2.0, -0.7, 0.3, -0.2, 1.0, 1.5, -2.0, 150.0],
    ] {
        let xd = model
            .tapes()
            .unwrap()
            .xdot(&x, &PAPER_PARAMS, &[0.0])
            .unwrap();
        println!(
            "{}",
            xd.iter()
                .map(|v| format!("{v:.17e}"))
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
}
