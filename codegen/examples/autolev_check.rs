//! Reads an Autolev file and prints the model's state, parameters, inputs
//! and outputs, or the error (with its caret): `cargo run -p
//! kanegen-codegen --example autolev_check -- FILE.al`.

fn main() {
    let Some(path) = std::env::args().nth(1) else {
        eprintln!("usage: autolev_check FILE.al");
        std::process::exit(2);
    };
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("{path}: {e}");
            std::process::exit(2);
        }
    };
    match kanegen_codegen::autolev::read(&text) {
        Ok(r) => {
            let m = &r.model;
            println!("state: {:?}", m.state_names());
            println!(
                "params: {:?}",
                m.params
                    .iter()
                    .map(|p| (&p.name, p.default))
                    .collect::<Vec<_>>()
            );
            println!(
                "inputs: {:?}",
                m.inputs
                    .iter()
                    .map(|p| (&p.name, p.default))
                    .collect::<Vec<_>>()
            );
            println!(
                "outputs: {:?}",
                m.outputs.iter().map(|o| &o.name).collect::<Vec<_>>()
            );
            println!("initial state: {:?}", r.initial_state);
            for i in &r.ignored {
                println!("ignored (line {}): {}: {}", i.line, i.statement, i.reason);
            }
        }
        Err(e) => {
            eprintln!("{path}:{e}");
            std::process::exit(1);
        }
    }
}
