//! kanegen-runtime: what users run with the generated equations.
//!
//! The data flow: a [`System`] (emitted by a build script or the derive
//! macro, or a [`TapeSystem`] derived at run time) is integrated by
//! [`ode`] (RK4, DOPRI5, DOP853 with dense output) with [`events`]
//! located on the dense output, driven by [`driver`] (modes, restarts,
//! events by value); [`linear`], [`eig`] and [`lyapunov`] analyse any
//! system. The paper's top is one system with a scenario of its own,
//! [`top`]: its model view, the run with torque band, falls, loss of
//! contact and slip, the contact force, Coulomb friction, eq. (40) and
//! Table 2.

pub mod system;
pub mod ode;
/// The integrators' former path: [`ode`] under its old name, so that
/// `kanegen_runtime::integrate::...` keeps working.
pub use crate::ode as integrate;
pub mod events;
pub mod driver;
pub mod math;
pub mod linear;
pub mod eig;
pub mod lyapunov;
pub mod top;
/// The top's parts under their short paths (`kanegen_runtime::simulate`,
/// `kanegen_runtime::models`, `kanegen_runtime::coulomb`, ...).
pub use top::{
    cases, contact, coulomb, eq40, friction, general, model as models, orientation, pose,
    scenario as simulate,
};

pub use kanegen_codegen::model::Domain;
pub use system::{OutputInfo, ParamError, QuantityInfo, System, SystemInfo, TapeSystem};
pub use top::model::{
    ContactKinematics, EvalError, SurfacePoint, Top, TopError, TopModel, TopParams, TopSystem,
    checked_xdot,
};
