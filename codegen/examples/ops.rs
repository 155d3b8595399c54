use kanegen_codegen::top::*;
fn main() {
    let m = TopTape::new("bowl").unwrap();
    for x in [
        [1.5, 0.0, 0.05, 0.0, 0.0, 0.0, 0.0, 314.0],
        [0.5, 1.0, -0.01, 0.033, 0.2, 0.025, -0.011, 314.0],
        [2.0, -0.7, 0.3, -0.2, 1.0, 1.5, -2.0, 150.0],
    ] {
        let d: [f64; 11] = m
            .dynamics
            .eval(&tape_inputs(&x, &PAPER_PARAMS, 0.0))
            .try_into()
            .unwrap();
        let xd = assemble_xdot(&x, &d).unwrap();
        println!(
            "{}",
            xd.iter()
                .map(|v| format!("{v:.17e}"))
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
}
