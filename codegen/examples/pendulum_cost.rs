fn main() {
    for n in [1usize, 2, 4, 8, 12, 16, 20] {
        let t0 = std::time::Instant::now();
        let m = kanegen_codegen::systems::pendulum(n).unwrap();
        let d = t0.elapsed().as_secs_f64() * 1e3;
        let (_, st) = kanegen_codegen::emit::model_module(&m, &Default::default()).unwrap();
        println!(
            "n {n}: derive {d:.2} ms, cse {:.2} ms, emit {:.2} ms, ops {}",
            st.cse_ms, st.emit_ms, st.ops
        );
    }
}
