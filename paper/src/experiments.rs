//! Every run of the paper's experiments, in the order `kanegen paper`
//! makes them: the eq. (40) comparison and the critical spins, the Table 2
//! cases unpowered and powered (each with eq. (40) beside it), the
//! extended powered runs, the largest Lyapunov exponents and the top with
//! Coulomb friction. What is drawn and written from them is the caller's.

use kanegen_runtime::cases::CASES;
use kanegen_runtime::simulate::{Powered, SimConfig, simulate};
use kanegen_runtime::{System, TopModel};

use crate::Error;
use crate::lyapunov::{self, LyapunovSection};
use crate::report::{Eq40Summary, eq40_summary};
use crate::results::{RunData, RunSummary, one_run, summarize};
use crate::sliding::{self, Computed};

/// The steps [`run`] reports to its `progress` callback.
pub const STEPS: usize = 1 + 3 * CASES.len() + 2;

/// What the runs gave.
pub struct Experiments {
    /// The eq. (40) comparison and the critical spins.
    pub eq40: Eq40Summary,
    /// Every Table 2 case, unpowered then powered, with its rows.
    pub runs: Vec<RunData>,
    /// The extended powered runs.
    pub extended: Vec<RunSummary>,
    /// The largest Lyapunov exponents.
    pub lyapunov: LyapunovSection,
    /// Rolling or sliding: the Coulomb runs beside the rolling ones.
    pub sliding: Computed,
}

/// Runs everything on the top `model` (the bowl) and its sliding form
/// `sliding_top`: the Table 2 runs with the integrator of `base`, extended
/// powered runs of `extended` s, Lyapunov estimates over `lyapunov` s.
/// `progress` is told the name of each of the [`STEPS`] steps as it
/// starts. A run that fails is recorded as an error in its summary; only
/// the eq. (40) comparison's failure is an error here.
pub fn run(
    model: &dyn TopModel,
    sliding_top: &(dyn System<10> + Sync),
    base: &SimConfig,
    extended: f64,
    lyapunov: f64,
    progress: &mut dyn FnMut(&str),
) -> Result<Experiments, Error> {
    progress("critical spins and eq. (40) comparison");
    let eq40 = eq40_summary()?;
    let mut runs = Vec::new();
    for powered in [false, true] {
        for c in &CASES {
            progress(&format!(
                "Case {} {}",
                c.number,
                if powered { "powered" } else { "unpowered" }
            ));
            runs.push(one_run(model, c, powered, c.duration, base));
        }
    }
    let mut ext = Vec::new();
    for c in &CASES {
        progress(&format!(
            "extended powered Case {} ({extended} s)",
            c.number
        ));
        let cfg = SimConfig {
            powered: Some(Powered::paper()),
            ..base.clone()
        };
        let t0 = std::time::Instant::now();
        let tr = simulate(model, c.x0, extended, &cfg).map_err(|e| e.to_string());
        ext.push(summarize(
            c,
            true,
            extended,
            &tr,
            t0.elapsed().as_secs_f64() * 1e3,
        ));
    }
    progress(&format!("largest Lyapunov exponents ({lyapunov} s)"));
    let lyap = lyapunov::compute(model, lyapunov, base);
    progress("rolling or sliding: Coulomb friction");
    let sliding = sliding::compute(model, sliding_top, base, extended);
    Ok(Experiments {
        eq40,
        runs,
        extended: ext,
        lyapunov: lyap,
        sliding,
    })
}
