//! kanegen-codegen: the symbolic engine, Kane's method, and the emitter.
//!
//! The modules read as the data flow: a surface expression ([`surface`]) and
//! the symbolic engine ([`expr`], [`diff`]) feed reference frames and vectors
//! ([`frame`]), from which Kane's method ([`kane`]) derives the equations of
//! the top ([`top`]); [`linearize`] expands them to first order and
//! [`paper`] holds the paper's printed coefficients to compare with; [`tape`]
//! lowers equations with common-subexpression elimination, and the tape is
//! evaluated directly or printed as Rust by [`emit`]. [`print`] writes
//! expressions as text and LaTeX; [`sample`] is the deterministic random
//! stream of the sampled checks. [`autolev`] reads Autolev model files into
//! models.
//!
//! ```
//! use kanegen_codegen::top::{PAPER_PARAMS, model_on};
//! // derive the top by Kane's method on a surface typed at run time: an
//! // ordinary model, lowered with CSE to tapes and evaluated
//! let model = model_on("0.05 * (x * x + y * y)").unwrap();
//! let tapes = model.tapes().unwrap();
//! let x = [1.0, 0.0, 0.05, 0.0, 0.0, 0.0, 0.0, 314.0]; // q1..q5, u3, u4, u5
//! let xdot = tapes.xdot(&x, &PAPER_PARAMS, &[0.0]).unwrap(); // τ = 0
//! assert!(xdot.iter().all(|v| v.is_finite()));
//! // tilted by q3 = 0.05 rad, the top accelerates about c1
//! assert!(xdot[5].abs() > 0.0);
//! ```

pub mod expr;
pub mod diff;
pub mod surface;
pub mod frame;
pub mod kane;
pub mod model;
pub mod jacobian;
pub mod constraint;
pub mod linear;
pub mod models;
/// The models under their short paths (`kanegen_codegen::top::model_on`).
pub use models::{rattleback, sliding, systems, top};
pub mod linearize;
pub mod paper;
pub mod sample;
pub mod tape;
pub mod linalg;
pub mod emit;
pub mod print;
pub mod autolev;
pub mod urdf;
