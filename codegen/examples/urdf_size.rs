//! Derivation time and symbolic size of URDF models, for docs/urdf.md:
//! `cargo run -p kanegen-codegen --example urdf_size -- FILE.urdf ...`
//! prints, per file, the degrees of freedom, the Kane derivation time, the
//! size of the dynamics' DAG (nodes plus operands) and the instructions of
//! its tape (q̇, the mass matrix's upper triangle and the forcing, after CSE).
fn main() {
    for path in std::env::args().skip(1) {
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
        let t0 = std::time::Instant::now();
        let m = kanegen_codegen::urdf::read_named("robot", &text)
            .unwrap_or_else(|e| panic!("{path}: {e}"));
        let derive = t0.elapsed().as_secs_f64() * 1e3;
        let t0 = std::time::Instant::now();
        let (_, w) =
            kanegen_codegen::tape::Tape::build_measured(&m.graph, &m.tape_inputs(), &m.dynamics())
                .unwrap();
        let lower = t0.elapsed().as_secs_f64() * 1e3;
        println!(
            "{path}: {} DoF, derive {derive:.0} ms, lower {lower:.0} ms, DAG {}, tape {} instructions",
            m.n_speeds(),
            w.input,
            w.instrs
        );
    }
}
