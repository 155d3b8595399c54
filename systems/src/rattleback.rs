//! Kane and Levinson's rattleback under Coulomb friction, as
//! `kanegen simulate --system rattleback --contact coulomb` runs it: the
//! rolling and the sliding rattleback on the tape, the checked
//! coefficients, the start, the run's columns.

use kanegen_runtime::coulomb::{
    self, CoulombRow, CoulombTrajectory, Friction, SlidingRattleback, rattleback_spin_and_residual,
    rolling_to_sliding_state_rattleback,
};
use kanegen_runtime::driver::DriveConfig;
use kanegen_runtime::simulate::SimError;
use kanegen_runtime::{System, TapeSystem};

use crate::Error;
use crate::values::friction_error;
use kanegen_codegen::rattleback::BodySurface;

/// The two models of the rattleback's Coulomb run.
pub struct Coulomb {
    /// The rolling rattleback (`kanegen_codegen::rattleback::model`).
    pub rolling: TapeSystem<9>,
    /// The sliding rattleback (`kanegen_codegen::rattleback::sliding_model`).
    pub sliding: TapeSystem<11>,
}

/// The columns after `t` of the run's rows: the sliding rattleback's
/// state (e0..e3, x, y, vx, vy, w1, w2, w3; while rolling, vx, vy from the
/// constraint), the Coulomb run's outputs ([`CoulombRow::OUTPUT_NAMES`]:
/// sliding, slip_speed, fn, ff, energy, work_drive, work_friction), then
/// `spin` and `configuration_residual` (e·e − 1).
pub fn columns() -> Vec<&'static str> {
    coulomb::SLIDING_RATTLEBACK_STATE
        .iter()
        .chain(CoulombRow::<11>::OUTPUT_NAMES.iter())
        .chain(["spin", "configuration_residual"].iter())
        .copied()
        .collect()
}

/// Checks the coefficients as the top's Coulomb run does: μs positive, μk
/// from 0 to μs (`--mu-k: mu_k = 0.5 is outside its domain (0 to 0.3)`).
pub fn friction(mu_s: f64, mu_k: f64) -> Result<Friction, Error> {
    let f = Friction { mu_s, mu_k };
    f.check().map_err(friction_error)?;
    Ok(f)
}

/// The body surface of a rattleback's name (`rattleback`,
/// `rattleback:paraboloid`), `None` for any other system.
pub fn surface_of(name: &str) -> Option<BodySurface> {
    match name {
        "rattleback" => Some(BodySurface::Ellipsoid),
        "rattleback:paraboloid" => Some(BodySurface::Paraboloid),
        _ => None,
    }
}

impl Coulomb {
    /// Derives both models of the ellipsoid and puts them on the tape.
    pub fn new() -> Result<Coulomb, Error> {
        Coulomb::on(BodySurface::Ellipsoid)
    }

    /// The Coulomb run's models of the rattleback `name` (`rattleback`,
    /// `rattleback:paraboloid`).
    pub fn of(name: &str) -> Result<Coulomb, Error> {
        let surface = surface_of(name).ok_or_else(|| {
            Error::arg(
                "--system",
                format!("`{name}` has no Coulomb run (rattleback, rattleback:paraboloid)"),
            )
        })?;
        Coulomb::on(surface)
    }

    /// Derives both models with the body surface `surface` and puts them
    /// on the tape.
    pub fn on(surface: BodySurface) -> Result<Coulomb, Error> {
        let bad = |e: String| Error::arg("--system", format!("rattleback: {e}"));
        let r = kanegen_codegen::rattleback::model_of(surface).map_err(|e| bad(e.to_string()))?;
        let s = kanegen_codegen::rattleback::sliding_model_of(surface)
            .map_err(|e| bad(e.to_string()))?;
        Ok(Coulomb {
            rolling: TapeSystem::new(&r).map_err(|e| bad(e.to_string()))?,
            sliding: TapeSystem::new(&s).map_err(|e| bad(e.to_string()))?,
        })
    }

    /// The 11-number start of a Coulomb run from `x0`: the rolling
    /// rattleback's 9 numbers (e0..e3, x, y, w1, w2, w3; vx, vy from the
    /// rolling constraint) or the sliding one's 11 (vx, vy as given: it
    /// slides if they are not those of rolling).
    pub fn start(&self, x0: &[f64], p: &[f64]) -> Result<[f64; 11], Error> {
        if let Ok(x) = <[f64; 11]>::try_from(x0) {
            return Ok(x);
        }
        let x9: [f64; 9] = x0.try_into().map_err(|_| {
            Error::arg(
                "--x0",
                format!(
                    "expected 9 numbers ({}) or, with --contact coulomb, 11 ({}), found {}",
                    coulomb::ROLLING_RATTLEBACK_STATE.join(","),
                    coulomb::SLIDING_RATTLEBACK_STATE.join(","),
                    x0.len()
                ),
            )
        })?;
        Ok(rolling_to_sliding_state_rattleback(&self.rolling, &x9, p))
    }

    /// Runs it (`coulomb::simulate_coulomb_rattleback`), each row to
    /// `sink` as `t` and the values of [`columns`].
    #[allow(clippy::too_many_arguments)]
    pub fn simulate(
        &self,
        p: &[f64],
        x0: [f64; 11],
        duration: f64,
        drive: &DriveConfig,
        friction: Friction,
        sink: &mut dyn FnMut(f64, &[f64]),
    ) -> Result<CoulombTrajectory<11, 13>, SimError> {
        let view = SlidingRattleback::new(&self.sliding)?;
        let mut v = Vec::with_capacity(20);
        coulomb::simulate_coulomb_rattleback(
            &self.rolling,
            &self.sliding,
            p,
            x0,
            duration,
            drive,
            friction,
            &mut |r| {
                v.clear();
                v.extend_from_slice(&r.x);
                v.extend(r.outputs());
                v.extend(rattleback_spin_and_residual(&view, &r.x, p));
                sink(r.t, &v);
            },
        )
    }

    /// The rolling rattleback's info (its parameters by name).
    pub fn info(&self) -> kanegen_runtime::SystemInfo {
        self.rolling.info()
    }
}
