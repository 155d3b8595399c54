//! The top's runs that are an ordinary system on the generic driver
//! ([`kanegen_runtime::general`]): the top in quaternion coordinates
//! (rolling, or sliding under the smooth law) and the sliding top in the
//! paper's angles under the smooth law; with them the exact stick-slip law
//! in quaternion coordinates (the Coulomb run of
//! [`kanegen_runtime::coulomb`], its rows in the same columns). Set up here
//! once from a checked [`TopRun`] for `kanegen simulate` and the Python
//! package.
//!
//! The start is given in the paper's angles in either orientation (a Table
//! 2 case, or `--x0` with 8 numbers, or 10 with the Coulomb contact) and
//! converted ([`kanegen_runtime::orientation`]); a sliding run from an
//! 8-number start takes u1, u2 from the rolling constraint.

use kanegen_codegen::top::Orientation;
use kanegen_runtime::general::{
    GeneralContact, GeneralTrajectory, extra_columns, simulate_general, simulate_general_exact,
};
use kanegen_runtime::orientation::{rolling_to_quaternion, sliding_to_quaternion};
use kanegen_runtime::simulate::SimError;
use kanegen_runtime::{System, TapeSystem};

use crate::Error;
use crate::scenario::TopRun;

/// The system a general run integrates.
pub enum GeneralSystem {
    /// The rolling top in quaternion coordinates (derived now, on the tape).
    RollingQuaternion(TapeSystem<9>),
    /// The sliding top in the paper's angles (compiled for a built-in
    /// surface), under the smooth law.
    SlidingAngles(Box<dyn System<10> + Send + Sync>),
    /// The sliding top in quaternion coordinates (on the tape), under the
    /// smooth law.
    SlidingQuaternion(TapeSystem<11>),
    /// The rolling and the sliding top in quaternion coordinates (on the
    /// tape), under the exact stick-slip law.
    ExactQuaternion(Box<(TapeSystem<9>, TapeSystem<11>)>),
}

/// A general run of the top, set up: the system, its contact and start.
pub struct GeneralTop {
    /// The system.
    pub system: GeneralSystem,
    /// Rolling, the smooth law or the exact one.
    pub contact: GeneralContact,
    /// The start in the system's own state.
    pub x0: Vec<f64>,
}

fn surface_error(e: impl std::fmt::Display) -> Error {
    Error::arg("--surface", e.to_string())
}

impl GeneralTop {
    /// The general run of `run` (`run.scenario.general()` must hold):
    /// `force_tape` runs a built-in surface's sliding top in the paper's
    /// angles on the tape too.
    pub fn new(run: &TopRun, force_tape: bool) -> Result<GeneralTop, Error> {
        let sc = &run.scenario;
        if !sc.general() {
            return Err(Error(
                "internal: the paper's run is not a general run".into(),
            ));
        }
        let quaternion = sc.orientation == Orientation::Quaternion;
        let surface = sc.surface.as_str();
        let rolling_q = || -> Result<TapeSystem<9>, Error> {
            let m = kanegen_codegen::top::model_on_with(surface, Orientation::Quaternion)
                .map_err(surface_error)?;
            TapeSystem::<9>::new(&m).map_err(surface_error)
        };
        let sliding_q = || -> Result<TapeSystem<11>, Error> {
            let m = kanegen_codegen::sliding::model_on_with(surface, Orientation::Quaternion)
                .map_err(surface_error)?;
            TapeSystem::<11>::new(&m).map_err(surface_error)
        };
        // the sliding start in the paper's angles: `--x0`'s 10 numbers, or
        // u1, u2 from the rolling constraint at the 8-number start (as the
        // paper's Coulomb run takes them)
        let x10 = || -> Result<[f64; 10], Error> {
            match run.x10 {
                Some(x) => Ok(x),
                None => {
                    let rolling = sc.top(force_tape)?;
                    Ok(run.sliding_x0(rolling.get()))
                }
            }
        };
        match (sc.smooth, sc.friction) {
            (None, None) => Ok(GeneralTop {
                system: GeneralSystem::RollingQuaternion(rolling_q()?),
                contact: GeneralContact::Rolling,
                x0: rolling_to_quaternion(&run.x0).to_vec(),
            }),
            (None, Some(friction)) => {
                if !quaternion {
                    return Err(Error(
                        "internal: the exact law in the paper's angles is the paper's run".into(),
                    ));
                }
                Ok(GeneralTop {
                    system: GeneralSystem::ExactQuaternion(Box::new((rolling_q()?, sliding_q()?))),
                    contact: GeneralContact::Exact(friction),
                    x0: sliding_to_quaternion(&x10()?).to_vec(),
                })
            }
            (Some(law), _) => {
                let x10 = x10()?;
                let (system, x0) = if quaternion {
                    (
                        GeneralSystem::SlidingQuaternion(sliding_q()?),
                        sliding_to_quaternion(&x10).to_vec(),
                    )
                } else {
                    (
                        GeneralSystem::SlidingAngles(sc.sliding(force_tape)?),
                        x10.to_vec(),
                    )
                };
                Ok(GeneralTop {
                    system,
                    contact: GeneralContact::Smooth(law),
                    x0,
                })
            }
        }
    }

    /// Whether the state is in quaternion coordinates.
    pub fn quaternion(&self) -> bool {
        !matches!(self.system, GeneralSystem::SlidingAngles(_))
    }

    /// The state's names.
    pub fn state_names(&self) -> Vec<String> {
        match &self.system {
            GeneralSystem::RollingQuaternion(s) => s.info().state,
            GeneralSystem::SlidingAngles(s) => s.info().state,
            GeneralSystem::SlidingQuaternion(s) => s.info().state,
            GeneralSystem::ExactQuaternion(s) => s.1.info().state,
        }
    }

    /// The columns after the state ([`extra_columns`]).
    pub fn extra_columns(&self) -> Vec<&'static str> {
        extra_columns(self.quaternion(), self.contact)
    }

    /// Every column of a row: t, the state, [`Self::extra_columns`].
    pub fn columns(&self) -> Vec<String> {
        std::iter::once("t".to_string())
            .chain(self.state_names())
            .chain(self.extra_columns().into_iter().map(String::from))
            .collect()
    }

    /// Runs it with `run`'s duration and settings; each row to `sink` as
    /// (t, the values after t).
    pub fn simulate(
        &self,
        run: &TopRun,
        sink: &mut dyn FnMut(f64, &[f64]),
    ) -> Result<GeneralTrajectory, SimError> {
        let (q, c, d, cfg) = (self.quaternion(), self.contact, run.duration, &run.cfg);
        let law = match self.contact {
            GeneralContact::Smooth(law) => Some(law),
            GeneralContact::Rolling | GeneralContact::Exact(_) => None,
        };
        let smooth =
            |e: kanegen_runtime::friction::SmoothSlidingError| SimError::Invalid(e.to_string());
        match &self.system {
            GeneralSystem::RollingQuaternion(s) => {
                simulate_general(s, c, q, array::<9>(&self.x0)?, d, cfg, sink)
            }
            GeneralSystem::SlidingAngles(s) => {
                let law = law.ok_or_else(|| SimError::Invalid("no friction law".into()))?;
                let w = kanegen_runtime::friction::SmoothSliding::new::<10>(s.as_ref(), law)
                    .map_err(smooth)?;
                simulate_general(&w, c, q, array::<10>(&self.x0)?, d, cfg, sink)
            }
            GeneralSystem::SlidingQuaternion(s) => {
                let law = law.ok_or_else(|| SimError::Invalid("no friction law".into()))?;
                let w =
                    kanegen_runtime::friction::SmoothSliding::new::<11>(s, law).map_err(smooth)?;
                simulate_general(&w, c, q, array::<11>(&self.x0)?, d, cfg, sink)
            }
            GeneralSystem::ExactQuaternion(s) => {
                let GeneralContact::Exact(friction) = self.contact else {
                    return Err(SimError::Invalid("no friction coefficients".into()));
                };
                simulate_general_exact(&s.0, &s.1, array::<11>(&self.x0)?, d, cfg, friction, sink)
            }
        }
    }
}

fn array<const N: usize>(x: &[f64]) -> Result<[f64; N], SimError> {
    x.try_into().map_err(|_| {
        SimError::Invalid(format!("the start has {} numbers, the system {N}", x.len()))
    })
}
