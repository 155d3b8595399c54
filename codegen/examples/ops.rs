fn main() {
    let t0 = std::time::Instant::now();
    let m = kanegen_codegen::top::TopTape::new(std::env::args().nth(1).as_deref().unwrap_or("bowl")).unwrap();
    println!("derive+tape {:?}", t0.elapsed());
    println!("dynamics ops {} surface ops {} contact {} energy {}", m.dynamics.op_count(), m.surface.op_count(), m.contact.op_count(), m.energy.op_count());
}
