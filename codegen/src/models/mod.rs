//! The catalogue as data: each model a function that builds a
//! [`crate::model::Model`] through the public API (frames, bodies, loads,
//! `kane::derive`), exactly as a user's build script would.
//!
//! - [`top`]: the paper's top rolling on a surface h(x, y), eqs. (1)-(23);
//! - [`sliding`]: the same top with no rolling constraint (friction an input);
//! - [`rattleback`]: Kane and Levinson's ellipsoid rolling on a plane,
//!   oriented by Euler parameters;
//! - [`systems`]: the rolling disk, PyDy's n-link pendulum on a cart and
//!   the Whipple bicycle.

pub mod top;
pub mod sliding;
pub mod rattleback;
pub mod systems;
