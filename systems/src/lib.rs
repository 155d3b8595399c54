//! kanegen-systems: every system by name, the one registry the command
//! line and the Python package share.
//!
//! A name resolves ([`resolve`]) to a [`Resolved`] system: a built-in
//! compiled by this crate's build script (the rolling disk, the bicycle,
//! pendulums, the sliding top), the paper's top compiled by
//! `#[derive(TopModel)]` for the built-in surfaces ([`top`]), any of them
//! derived now and run on the tape, or an Autolev model file (`FILE.al`)
//! read and run on the tape. Around it: values given by name
//! ([`values`]), checked run settings ([`settings`]), the catalogue
//! ([`catalogue`]) and the one error type ([`Error`]).
//!
//! ```
//! let r = kanegen_systems::resolve("pendulum:2", false).unwrap();
//! let info = r.info();
//! assert_eq!(info.state.len(), 6);
//! assert!(r.compiled);
//! ```

mod error;
pub mod registry;
pub mod top;
pub mod scenario;
pub mod general;
pub mod values;
pub mod settings;
pub mod catalogue;
pub mod csv;
pub mod rattleback;

pub use error::Error;
pub use registry::*;
