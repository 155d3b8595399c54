//! Explicit Runge-Kutta integrators on stack-allocated states `[f64; N]`.
//!
//! The data flow of one call of [`integrate`]:
//! 1. `problem`: the system ([`OdeSystem`]), the method ([`Method`]), the
//!    tolerances and settings ([`Config`]) are checked.
//! 2. `run`: the driver loop. For each step it asks `step` for a trial
//!    step (the stages of the method's `tableau` and the scaled error
//!    norm), lets `controller` accept or reject it and choose the next
//!    size, builds the `dense` output of an accepted step when an event
//!    crossing must be located on it or a requested time falls inside it,
//!    and emits the rows of the `output` schedule to the observer.
//! 3. `outcome`: why and where it stopped, the work counters, the events;
//!    or an `error`.
//!
//! Three methods ([`Method`]):
//! - **RK4**: the classical fourth-order scheme with a fixed step (the last
//!   step is shortened to land on `t_end`), dense output by cubic Hermite
//!   interpolation from the endpoint values and derivatives.
//! - **DOPRI5**: Dormand-Prince 5(4) with the step-size control of Hairer's
//!   `dopri5.f` (safety 0.9, `1/fac1 <= h_old/h_new <= 1/fac2` with
//!   fac1 = 0.2, fac2 = 10, Lund/PI stabilisation beta = 0.04, initial step
//!   by `hinit`) and Shampine's 4th-order continuous extension (`contd5`).
//! - **DOP853**: Dormand-Prince 8(5,3) with the combined 5th/3rd-order error
//!   estimate and step control of `dop853.f` (safety 0.9, fac1 = 0.333,
//!   fac2 = 6, beta = 0, as in Hairer's defaults) and the 7th-order dense
//!   output of `contd8` (three extra stages per step, computed only when
//!   dense output is needed: events present or `Output::At`/`Output::Grid`).
//!
//! Both embedded methods reuse the last stage as the first stage of the next
//! step (FSAL). The error norm is
//! `sqrt(mean_i((err_i / (atol_i + rtol_i * max(|x_i|, |x_new_i|)))^2))`.
//!
//! No heap allocation is made per step: stages, dense-output coefficients
//! and states are arrays on the stack. The only allocations are made once
//! per call (event-value buffers) and when something is reported (an
//! [`EventHit`](crate::events::EventHit), an error).
//!
//! Only forward integration (`t_end >= t0`) is supported.
//!
//! The module was `crate::integrate`, which remains as a re-export.

mod controller;
mod dense;
mod error;
mod outcome;
mod output;
mod problem;
mod run;
mod step;
mod tableau;

#[cfg(test)]
mod tests;

pub use error::IntegrateError;
pub use outcome::{Outcome, Stats, Stop};
pub use output::Output;
pub use problem::{Config, Method, OdeSystem, Tolerances};
pub use run::integrate;
pub use tableau::rk4::RK4_ALARM;
