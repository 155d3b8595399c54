//! kanegen-runtime: what users run with the generated equations.
//!
//! The data flow: a [`System`] (emitted by a build script or the derive
//! macro, or a [`TapeSystem`] derived at run time; the paper's top is one,
//! a [`models::TopSystem`], read through [`models::TopModel`]) is integrated by
//! [`ode`] (RK4, DOPRI5, DOP853 with dense output) with [`events`]
//! located on the dense output; [`contact`] gives the contact force and the
//! rolling check; [`eq40`] is the paper's hand-derived model; [`simulate`]
//! drives a run (torque band, falls, loss of contact, slip) into rows.

pub mod system;
pub mod models;
pub mod ode;
/// The integrators' former path: [`ode`] under its old name, so that
/// `kanegen_runtime::integrate::...` keeps working.
pub use crate::ode as integrate;
pub mod events;
pub mod contact;
pub mod eq40;
pub mod driver;
pub mod simulate;
pub mod coulomb;
pub mod cases;
pub mod math;
pub mod linear;
pub mod eig;
pub mod lyapunov;

pub use kanegen_codegen::model::Domain;
pub use models::{
    ContactKinematics, EvalError, SurfacePoint, Top, TopError, TopModel, TopParams, TopSystem,
    checked_xdot,
};
pub use system::{OutputInfo, ParamError, QuantityInfo, System, SystemInfo, TapeSystem};
