pub mod events;
pub mod integrate;
pub mod models;

pub use models::{
    ContactKinematics, EvalError, SurfacePoint, TapeTop, TopModel, TopParams, checked_xdot,
};
