//! kanegen-paper: the experiments of *Motions of a Powered Top with a
//! Spherical Tip on a Curved Surface* (Shock and Vibration, 1995) as a
//! library, shared by `kanegen paper`, the other commands and the Python
//! package.
//!
//! - [`stability`]: the critical spins of the upright top on the flat
//!   surface from the generated linearization (eqs. 29-39);
//! - [`eq40`]: the printed eq. (40)-(45) against the generated partial
//!   linearization, coefficient by coefficient, and eq. (40)'s runs beside
//!   the full model;
//! - [`results`]: the Table 2 runs and what each measured (`results.json`);
//! - [`lyapunov`]: the largest Lyapunov exponents and their verdicts ("are
//!   the powered motions chaotic?");
//! - [`sliding`]: the top with Coulomb friction beside the rolling runs
//!   ("rolling or sliding?");
//! - [`experiments`]: every run of `kanegen paper`, in order;
//! - [`report`]: the whole of `results.json` and `report.md`'s text;
//! - [`sweep`]: the top's parameter sweeps, run by run.
//!
//! ```no_run
//! let s = kanegen_paper::stability::compute(
//!     &kanegen_codegen::top::TopDerivation::derive().unwrap(),
//! )
//! .unwrap();
//! assert!((s.finite_tip - 134.25).abs() < 0.01);
//! ```

pub use kanegen_systems::Error;

pub mod stability;
pub mod eq40;
pub mod experiments;
pub mod lyapunov;
pub mod markdown;
pub mod report;
pub mod results;
pub mod sliding;
pub mod sweep;
