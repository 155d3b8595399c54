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
//! stream of the sampled checks.

pub mod expr;
pub mod diff;
pub mod surface;
pub mod frame;
pub mod kane;
pub mod top;
pub mod linearize;
pub mod paper;
pub mod sample;
pub mod tape;
pub mod emit;
pub mod print;
