//! The paper's top at run time: everything its scenario adds to
//! integrating a [`crate::System`].
//!
//! - [`model`]: the top as a system (`TopSystem`, the `TopModel` view the
//!   scenario reads, `TopParams`, `Top` on the tape);
//! - [`scenario`]: a run of the top (torque band, falls, loss of contact,
//!   slip) on the one driver;
//! - [`contact`]: the contact force and the rolling check (section 6);
//! - [`coulomb`]: rolling and sliding with Coulomb friction, exact switches;
//! - [`friction`]: the sliding top (either orientation) under a smooth
//!   friction law, as an ordinary system;
//! - [`general`]: the top as an ordinary system on the generic driver
//!   (either orientation; rolling, or sliding under the smooth law) with
//!   the top's events and columns;
//! - [`orientation`]: the 1-2-3 angles and the Euler parameters, both ways;
//! - [`eq40`]: the paper's hand-derived model, eqs. (40)-(45), (48)-(49);
//! - [`cases`]: Table 2;
//! - [`pose`]: where the top's points are at a state (the 3D view's
//!   kinematics).

pub mod model;
pub mod scenario;
pub mod contact;
pub mod coulomb;
pub mod friction;
pub mod general;
pub mod orientation;
pub mod eq40;
pub mod cases;
pub mod pose;
