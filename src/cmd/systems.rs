//! `kanegen systems`: the built-in systems, their states, parameters and
//! inputs.

use super::CliError;

/// Arguments of `kanegen systems`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// One JSON array instead of text.
    #[arg(long)]
    pub json: bool,
}

pub use kanegen_systems::catalogue::json;

/// Runs the command.
pub fn run(a: &Args) -> Result<(), CliError> {
    if a.json {
        println!("{}", json()?);
        return Ok(());
    }
    let cat = kanegen_systems::catalogue::catalogue()?;
    for (name, info, how) in &cat {
        println!("{name}: {}", info.doc);
        println!("  {how}");
        println!("  state: {}", info.state.join(" "));
        let q = |v: &[kanegen_runtime::QuantityInfo]| {
            v.iter()
                .map(|q| format!("{}={} {}", q.name, q.default, q.unit))
                .collect::<Vec<_>>()
                .join(", ")
        };
        println!("  parameters: {}", q(&info.params));
        if !info.inputs.is_empty() {
            println!("  inputs: {}", q(&info.inputs));
        }
        let outs: Vec<String> = info
            .outputs
            .iter()
            .map(|o| format!("{} ({})", o.name, o.len))
            .collect();
        println!("  outputs: {}", outs.join(", "));
    }
    Ok(())
}
