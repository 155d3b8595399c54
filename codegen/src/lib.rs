//! kanegen-codegen: the symbolic engine, Kane's method, and the emitter.
//!
//! The modules read as the data flow: a surface expression ([`surface`]) and
//! the symbolic engine ([`expr`], [`diff`]) feed reference frames and vectors
//! ([`frame`]), from which Kane's method ([`kane`]) derives the equations of
//! the top ([`top`]); [`tape`] lowers them with common-subexpression
//! elimination, and the tape is evaluated directly or printed as Rust.

pub mod diff;
pub mod emit;
pub mod expr;
pub mod frame;
pub mod kane;
pub mod linearize;
pub mod paper;
pub mod print;
pub mod surface;
pub mod tape;
pub mod top;
