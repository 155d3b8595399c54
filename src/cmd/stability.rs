//! `kanegen stability`: the critical spin rates of the upright top on a flat
//! surface, from the generated linearization: a view of `kanegen eig
//! --system top --surface flat --speed-state u5` beside the paper's closed
//! forms (the computation is [`kanegen_paper::stability`]).

use kanegen_codegen::top::{PAPER_PARAMS, TopDerivation};
use kanegen_paper::stability::{PAPER_FINITE_TIP, PAPER_FIXED_TIP, compute, rpm};

use super::CliError;

/// Arguments of `kanegen stability`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Print one JSON object {"fixed_tip_rad_s": ..., "finite_tip_rad_s": ...}.
    #[arg(long)]
    pub json: bool,
}

/// Runs the command.
pub fn run(a: &Args) -> Result<(), CliError> {
    let top = TopDerivation::derive().map_err(|e| CliError(format!("derivation: {e}")))?;
    let s = compute(&top)?;
    if a.json {
        let j = serde_json::json!({
            "fixed_tip_rad_s": s.fixed_tip,
            "finite_tip_rad_s": s.finite_tip,
        });
        println!("{j}");
        return Ok(());
    }
    let p = PAPER_PARAMS;
    println!(
        "Critical spin rates of the upright top on a flat surface (Table 1: m = {}, g = {}, r1 = {}, r2 = {}, I1 = {}, I3 = {}),",
        p[0], p[1], p[2], p[3], p[4], p[5]
    );
    println!(
        "from the eigenvalues of the exact linearization of the generated equations (all 8 states): the start of the stable interval of `kanegen eig --system top --surface flat --speed-state u5`:"
    );
    println!();
    let lines = [
        (
            "fixed tip (r1 = 0)",
            s.fixed_tip,
            s.fixed_tip_partial,
            PAPER_FIXED_TIP,
            s.fixed_tip_closed_form,
            s.fixed_tip_generated_closed_form,
            "(33): sqrt(4*m*g*r2*(I1 + m*r2^2))/I3",
            &s.fixed_tip_u3dot_row,
        ),
        (
            "finite tip (r1 = 0.064)",
            s.finite_tip,
            s.finite_tip_partial,
            PAPER_FINITE_TIP,
            s.finite_tip_closed_form,
            s.finite_tip_generated_closed_form,
            "G2^2 = 4*K2 with (35)-(37): sqrt(4*m*g*r2*(I1 + m*(r1 + r2)^2))/(I3 + m*r1*(r1 + r2))",
            &s.finite_tip_u3dot_row,
        ),
    ];
    for (name, w, wp, paper, cf, gcf, formula, row) in lines {
        println!("  {name}:");
        println!(
            "    generated (eigenvalues):      {w:.6} rad/s ({:.1} RPM)",
            rpm(w)
        );
        println!("    4x4 partial linearization (q3, q4, u3, u4): {wp:.6} rad/s");
        println!("    generated closed form 2*sqrt(K)/(G/w): {gcf:.6} rad/s");
        println!("    paper closed form {formula}");
        println!("                                  = {cf:.6} rad/s");
        println!("    paper (printed):              {paper:.2} rad/s");
        println!(
            "    |generated - printed| = {:.4} rad/s: {}",
            (w - paper).abs(),
            if (w - paper).abs() <= 0.01 {
                "agrees to 0.01"
            } else {
                "DIFFERS by more than 0.01"
            }
        );
        println!(
            "    generated u3dot row (q3, q4, u3, u4): {}",
            row.join(", ")
        );
    }
    Ok(())
}
