//! The top's scenario as one checked value: the options only the rolling
//! top has ([`TopOptions`]: the surface, the torque band, the equations,
//! the fall limit, the friction and the contact), checked in one place
//! ([`TopOptions::check`]) into a [`TopScenario`], which turns into the
//! runtime's [`SimConfig`] with the top's parameters and the integrator.
//! [`TopRun`] is the physics set-up of one run (its start from a Table 2
//! case or a state, its duration and output, its settings), the same for
//! `kanegen simulate`, `sweep`, `view` and the Python package.
//!
//! The errors are one line naming the command-line option (`--r3/--r4:
//! expected 0 <= r3 < r4 ...`); Python turns the option into its keyword.
//!
//! ```
//! use kanegen_systems::scenario::TopOptions;
//! let s = TopOptions { powered: true, ..TopOptions::default() }.check().unwrap();
//! assert_eq!(s.band(), Some((0.6, 2.5)));
//! let bad = TopOptions { powered: true, r3: 3.0, ..TopOptions::default() };
//! assert!(bad.check().unwrap_err().0.starts_with("--r3/--r4: expected 0 <= r3 < r4"));
//! ```

use kanegen_codegen::top::Orientation;
use kanegen_runtime::coulomb::{self, Friction};
use kanegen_runtime::driver::DriveConfig;
use kanegen_runtime::friction::SmoothFriction;
use kanegen_runtime::simulate::{BAND_HYSTERESIS_CM, ModelKind, Powered, SimConfig};
use kanegen_runtime::{TopModel, TopParams};

use crate::Error;
use crate::top::TopOn;
use crate::values::{friction_error, param_error, parse_numbers};

/// The kinetic friction coefficient `--mu-k` defaults to (docs/sliding.md
/// says where the value comes from).
pub const DEFAULT_MU_K: f64 = 0.25;

/// The options only the top has, as given (unchecked): the command line's
/// `--surface`, `--powered`, `--torque`, `--r3`, `--r4`, `--nu`, `--model`,
/// `--fall-limit`, `--mu-s`, `--contact`, `--mu-k`, `--stop-on-slip`,
/// `--orientation`, `--friction`, `--v-eps`.
/// [`Default`] is what each option defaults to.
#[derive(Clone, Debug, PartialEq)]
pub struct TopOptions {
    /// The surface h(x, y): a built-in name or an expression.
    pub surface: String,
    /// The powered model: torque in the band r3 < r < r4 and drag.
    pub powered: bool,
    /// Torque constant in the band, dyne cm.
    pub torque: f64,
    /// Inner radius of the torque band, cm.
    pub r3: f64,
    /// Outer radius of the torque band, cm.
    pub r4: f64,
    /// Aerodynamic drag coefficient, 1/s.
    pub nu: f64,
    /// The equations: `full`, `eq40` or `eq40-corrected`.
    pub model: String,
    /// Fall limit on the tilt, degrees.
    pub fall_limit: f64,
    /// Static friction coefficient.
    pub mu_s: f64,
    /// The contact: `rolling` or `coulomb`.
    pub contact: String,
    /// Kinetic friction coefficient (with `coulomb`).
    pub mu_k: f64,
    /// End the run when the top would slip.
    pub stop_on_slip: bool,
    /// The orientation's coordinates: `euler123` (the paper's angles) or
    /// `quaternion` (Euler parameters e0..e3, speeds w1..w3).
    pub orientation: String,
    /// The friction law of `coulomb`: `exact` (stick and slip with exact
    /// switches) or `smooth` (`-mu_k Fn v_P / sqrt(|v_P|^2 + v_eps^2)`),
    /// either in either orientation.
    pub friction: String,
    /// The smooth law's slip speed v_eps, cm/s.
    pub v_eps: f64,
}

/// The smooth friction law's `--v-eps` default, cm/s.
pub const DEFAULT_V_EPS: f64 = 1.0;

impl Default for TopOptions {
    fn default() -> Self {
        let pw = Powered::paper();
        TopOptions {
            surface: "bowl".into(),
            powered: false,
            torque: pw.torque,
            r3: pw.r3,
            r4: pw.r4,
            nu: pw.nu,
            model: "full".into(),
            fall_limit: 60.0,
            mu_s: 0.3,
            contact: "rolling".into(),
            mu_k: DEFAULT_MU_K,
            stop_on_slip: false,
            orientation: "euler123".into(),
            friction: "exact".into(),
            v_eps: DEFAULT_V_EPS,
        }
    }
}

/// What a sweep varies of the options (its axes), so that the fixed
/// values are checked against the swept ones.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Swept {
    /// The largest `mu_s` swept, if `mu_s` is swept: `mu_k` must stay
    /// within [0, it].
    pub mu_s_max: Option<f64>,
    /// Whether `mu_k` is swept (then the fixed `mu_k` is not used).
    pub mu_k: bool,
}

/// The contact of the tip with the surface.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Contact {
    /// No slip (the paper's model); slip is only reported.
    Rolling,
    /// Rolling while the friction needed is within mu_s Fn, sliding with
    /// friction mu_k Fn otherwise.
    Coulomb,
}

impl Contact {
    /// Parses `rolling` or `coulomb`.
    pub fn parse(name: &str) -> Result<Contact, Error> {
        match name {
            "rolling" => Ok(Contact::Rolling),
            "coulomb" => Ok(Contact::Coulomb),
            other => Err(Error::arg(
                "--contact",
                format!("unknown contact `{other}` (rolling, coulomb)"),
            )),
        }
    }
}

impl TopOptions {
    /// The options given away from their defaults, in declaration order,
    /// by their command-line names.
    pub fn given(&self) -> Vec<&'static str> {
        let d = TopOptions::default();
        [
            (self.surface != d.surface, "--surface"),
            (self.powered, "--powered"),
            (self.torque != d.torque, "--torque"),
            (self.r3 != d.r3, "--r3"),
            (self.r4 != d.r4, "--r4"),
            (self.nu != d.nu, "--nu"),
            (self.model != d.model, "--model"),
            (self.fall_limit != d.fall_limit, "--fall-limit"),
            (self.mu_s != d.mu_s, "--mu-s"),
            (self.stop_on_slip, "--stop-on-slip"),
            (self.contact != d.contact, "--contact"),
            (self.mu_k != d.mu_k, "--mu-k"),
            (self.orientation != d.orientation, "--orientation"),
            (self.friction != d.friction, "--friction"),
            (self.v_eps != d.v_eps, "--v-eps"),
        ]
        .into_iter()
        .filter(|(set, _)| *set)
        .map(|(_, name)| name)
        .collect()
    }

    /// For a system other than the top: refused if any of these options,
    /// or of the command's own top-only ones in `also` (`--case`, `--plot`:
    /// (given, name)), is given: `--powered: only for --system top`.
    pub fn only_for_the_top(&self, also: &[(bool, &'static str)]) -> Result<(), Error> {
        let first = also
            .iter()
            .filter(|(set, _)| *set)
            .map(|(_, n)| *n)
            .chain(self.given())
            .next();
        match first {
            Some(opt) => Err(Error::arg(opt, "only for --system top")),
            None => Ok(()),
        }
    }

    /// Checks every option (a run with nothing swept).
    pub fn check(&self) -> Result<TopScenario, Error> {
        self.check_swept(Swept::default())
    }

    /// Checks every option, with a sweep's axes `swept` in mind.
    pub fn check_swept(&self, swept: Swept) -> Result<TopScenario, Error> {
        let contact = Contact::parse(&self.contact)?;
        let orientation = Orientation::parse(&self.orientation).ok_or_else(|| {
            Error::arg(
                "--orientation",
                format!(
                    "unknown orientation `{}` (euler123, quaternion)",
                    self.orientation
                ),
            )
        })?;
        let smooth = match self.friction.as_str() {
            "exact" => false,
            "smooth" => true,
            other => {
                return Err(Error::arg(
                    "--friction",
                    format!("unknown friction law `{other}` (exact, smooth)"),
                ));
            }
        };
        let model = ModelKind::parse(&self.model).ok_or_else(|| {
            Error::arg(
                "--model",
                format!(
                    "unknown model `{}` (full, eq40, eq40-corrected)",
                    self.model
                ),
            )
        })?;
        let fall = self.fall_limit;
        if !(fall > 0.0 && fall <= 180.0 || fall == kanegen_runtime::simulate::NO_FALL_LIMIT) {
            return Err(Error::arg(
                "--fall-limit",
                format!("expected degrees in (0, 180] or none, got {fall}"),
            ));
        }
        coulomb::check_mu_s(self.mu_s).map_err(friction_error)?;
        let quaternion = orientation == Orientation::Quaternion;
        if quaternion && model != ModelKind::Full {
            return Err(Error::arg(
                "--model",
                "eq40 and eq40-corrected are in the paper's angles (not with --orientation quaternion)",
            ));
        }
        if smooth && contact != Contact::Coulomb {
            return Err(Error::arg("--friction", "only with --contact coulomb"));
        }
        if !smooth && self.v_eps != DEFAULT_V_EPS {
            return Err(Error::arg("--v-eps", "only with --friction smooth"));
        }
        let mut smooth_law = None;
        let friction = match contact {
            Contact::Coulomb if smooth => {
                if !(self.v_eps > 0.0 && self.v_eps.is_finite()) {
                    return Err(Error::arg(
                        "--v-eps",
                        format!("expected a positive slip speed, cm/s, got {}", self.v_eps),
                    ));
                }
                if !swept.mu_k && !kanegen_runtime::Domain::NonNegative.contains(self.mu_k) {
                    return Err(Error::arg(
                        "--mu-k",
                        format!(
                            "mu_k = {} is outside its domain (zero or positive)",
                            self.mu_k
                        ),
                    ));
                }
                if self.stop_on_slip {
                    return Err(Error::arg(
                        "--stop-on-slip",
                        "not with --contact coulomb (the top slides instead)",
                    ));
                }
                smooth_law = Some(SmoothFriction {
                    mu: self.mu_k,
                    v_eps: self.v_eps,
                });
                None
            }
            Contact::Coulomb => {
                if !swept.mu_k {
                    let top = swept.mu_s_max.unwrap_or(self.mu_s);
                    kanegen_runtime::system::check_value(
                        "mu_k",
                        coulomb::mu_k_domain(top),
                        self.mu_k,
                    )
                    .map_err(friction_error)?;
                }
                if model != ModelKind::Full {
                    return Err(Error::arg(
                        "--contact",
                        "coulomb runs the full model only (not --model eq40 or eq40-corrected)",
                    ));
                }
                if self.stop_on_slip {
                    return Err(Error::arg(
                        "--stop-on-slip",
                        "not with --contact coulomb (the top slides instead)",
                    ));
                }
                Some(Friction {
                    mu_s: self.mu_s,
                    mu_k: self.mu_k,
                })
            }
            Contact::Rolling => {
                if swept.mu_k || self.mu_k != DEFAULT_MU_K {
                    return Err(Error::arg("--mu-k", "only with --contact coulomb"));
                }
                None
            }
        };
        Ok(TopScenario {
            surface: self.surface.clone(),
            model,
            powered: self.powered()?,
            fall_limit_deg: fall,
            mu_s: self.mu_s,
            friction,
            slip_terminal: self.stop_on_slip,
            orientation,
            smooth: smooth_law,
        })
    }

    /// The torque band and drag of `--powered`, checked; refused without
    /// it (the command line's parser says so first).
    fn powered(&self) -> Result<Option<Powered>, Error> {
        if !self.powered {
            let d = TopOptions::default();
            let stray = [
                (self.torque != d.torque, "--torque"),
                (self.r3 != d.r3, "--r3"),
                (self.r4 != d.r4, "--r4"),
                (self.nu != d.nu, "--nu"),
            ];
            if let Some((_, opt)) = stray.iter().find(|(set, _)| *set) {
                return Err(Error::arg(opt, "only with --powered"));
            }
            return Ok(None);
        }
        let min_width = 2.0 * BAND_HYSTERESIS_CM;
        if !(self.r3 >= 0.0 && self.r4 - self.r3 > min_width && self.r4.is_finite()) {
            return Err(Error::arg(
                "--r3/--r4",
                format!(
                    "expected 0 <= r3 < r4 with r4 - r3 > {min_width:e} cm (twice the band edges' hysteresis)"
                ),
            ));
        }
        if !self.torque.is_finite() {
            return Err(Error::arg("--torque", "expected a finite number"));
        }
        if !(self.nu >= 0.0 && self.nu.is_finite()) {
            return Err(Error::arg("--nu", "expected a non-negative number"));
        }
        Ok(Some(Powered {
            torque: self.torque,
            r3: self.r3,
            r4: self.r4,
            nu: self.nu,
        }))
    }
}

/// The top's scenario, checked: what a run of the top does beyond
/// integrating its equations.
#[derive(Clone, Debug, PartialEq)]
pub struct TopScenario {
    /// The surface as given (resolved by [`TopScenario::top`]).
    pub surface: String,
    /// The equations.
    pub model: ModelKind,
    /// The torque band and drag; None: unpowered.
    pub powered: Option<Powered>,
    /// Fall limit on the tilt, degrees, in (0, 180].
    pub fall_limit_deg: f64,
    /// Static friction coefficient (the slip check), positive.
    pub mu_s: f64,
    /// With the Coulomb contact: the coefficients (mu_k within [0, mu_s]).
    pub friction: Option<Friction>,
    /// End the run when the top would slip.
    pub slip_terminal: bool,
    /// The orientation's coordinates.
    pub orientation: Orientation,
    /// With the Coulomb contact under the smooth law: its coefficients
    /// (then `friction` is None).
    pub smooth: Option<SmoothFriction>,
}

impl TopScenario {
    /// Whether the run is set up by [`crate::general::GeneralTop`]: in
    /// quaternion coordinates (rolling, the smooth law, or the exact
    /// stick-slip law), or sliding under the smooth law. The paper's runs
    /// (rolling in its angles, the exact Coulomb law in its angles, the
    /// torque band, eq. (40)) are not.
    pub fn general(&self) -> bool {
        self.orientation == Orientation::Quaternion || self.smooth.is_some()
    }

    /// For a command that runs the paper's angles with the exact contact
    /// only (`command`: `kanegen sweep`, `kanegen view`): refused otherwise,
    /// naming the option.
    pub fn paper_path_only(&self, command: &str) -> Result<(), Error> {
        if self.orientation == Orientation::Quaternion {
            return Err(Error::arg(
                "--orientation",
                format!(
                    "{command} runs the paper's angles only (not quaternion; kanegen simulate runs it)"
                ),
            ));
        }
        if self.smooth.is_some() {
            return Err(Error::arg(
                "--friction",
                format!("{command} runs the exact law only (not smooth; kanegen simulate runs it)"),
            ));
        }
        Ok(())
    }

    /// The torque band (r3, r4) of a powered run.
    pub fn band(&self) -> Option<(f64, f64)> {
        self.powered.map(|p| (p.r3, p.r4))
    }

    /// The rolling top on the surface: compiled for a built-in name
    /// (unless `force_tape`), else derived now and run on the tape.
    pub fn top(&self, force_tape: bool) -> Result<TopOn, Error> {
        TopOn::new(&self.surface, force_tape)
    }

    /// The sliding top on the surface (for the Coulomb contact).
    pub fn sliding(
        &self,
        force_tape: bool,
    ) -> Result<Box<dyn kanegen_runtime::System<10> + Send + Sync>, Error> {
        crate::sliding_top(&self.surface, force_tape)
    }

    /// The runtime's settings of a run with the parameters `params` and
    /// the integrator of `drive`; with the Coulomb contact the parameters
    /// are checked in the sliding top's own domains.
    pub fn config(&self, params: TopParams, drive: &DriveConfig) -> Result<SimConfig, Error> {
        if self.friction.is_some() || self.smooth.is_some() {
            params
                .check_in(&kanegen_codegen::sliding::PARAM_DOMAINS)
                .map_err(param_error)?;
        }
        Ok(SimConfig {
            model: self.model,
            params,
            powered: self.powered,
            method: drive.method,
            rtol: drive.rtol,
            atol: drive.atol,
            output: drive.output.clone(),
            fall_limit_deg: self.fall_limit_deg,
            mu_s: self.mu_s,
            slip_terminal: self.slip_terminal,
            max_steps: drive.max_steps,
            energy: true,
        })
    }
}

/// Where a run of the top starts and what it writes, as given: a Table 2
/// case or a state, the duration, the output times, the parameters.
#[derive(Clone, Copy, Debug, Default)]
pub struct TopStart<'a> {
    /// `--case`: a Table 2 case, 1 to 4 (its state and duration).
    pub case: Option<usize>,
    /// `--x0`: the state q1,q2,q3,q4,q5,u3,u4,u5 (with the Coulomb contact
    /// also the 10 numbers q1..q5,u1..u5).
    pub x0: Option<&'a str>,
    /// `--duration`, s (default: the case's).
    pub duration: Option<f64>,
    /// `--at`: output times, comma-separated.
    pub at: Option<&'a str>,
    /// `--grid`: output spacing, s.
    pub grid: Option<f64>,
    /// `--param name=value`: the top's parameters.
    pub params: &'a [String],
}

/// One run of the top, set up and checked: its start, duration, scenario
/// and the runtime's settings.
#[derive(Clone, Debug, PartialEq)]
pub struct TopRun {
    /// The initial state.
    pub x0: [f64; 8],
    /// With the Coulomb contact and 10 numbers in `--x0`: that state
    /// (which may be sliding).
    pub x10: Option<[f64; 10]>,
    /// The duration, s.
    pub duration: f64,
    /// The scenario.
    pub scenario: TopScenario,
    /// The runtime's settings.
    pub cfg: SimConfig,
}

impl TopRun {
    /// Sets up a run: `start` and `options` checked, the integrator from
    /// `drive` (its `output` replaced by `start`'s `at` or `grid`).
    pub fn new(
        start: &TopStart,
        options: &TopOptions,
        drive: &DriveConfig,
    ) -> Result<TopRun, Error> {
        let scenario = options.check()?;
        let coulomb = scenario.friction.is_some() || scenario.smooth.is_some();
        let mut x10: Option<[f64; 10]> = None;
        let (x0, dur) = match (start.case, start.x0) {
            (Some(n), _) => {
                let c = kanegen_runtime::cases::case(n).ok_or_else(|| {
                    Error::arg("--case", format!("expected 1, 2, 3 or 4, got {n}"))
                })?;
                (c.x0, start.duration.unwrap_or(c.duration))
            }
            (None, Some(s)) => {
                let v = parse_numbers(s).map_err(|e| Error::arg("--x0", e))?;
                let v = if v.len() == 10 && coulomb {
                    x10 = Some(std::array::from_fn(|i| v[i]));
                    vec![v[0], v[1], v[2], v[3], v[4], v[7], v[8], v[9]]
                } else {
                    v
                };
                let x: [f64; 8] = v.try_into().map_err(|v: Vec<f64>| {
                    Error::arg("--x0", x0_count_message(v.len(), coulomb))
                })?;
                let d = start
                    .duration
                    .ok_or_else(|| Error::arg("--duration", "required with --x0"))?;
                (x, d)
            }
            (None, None) => {
                return Err(Error(
                    "give --case 1..4 or --x0 q1,...,u5 --duration T".into(),
                ));
            }
        };
        let duration = crate::settings::positive("--duration", dur)?;
        let output = crate::settings::output(start.at, start.grid, duration)?;
        let params = crate::top::top_params(start.params)?;
        let cfg = scenario.config(
            params,
            &DriveConfig {
                output,
                ..drive.clone()
            },
        )?;
        Ok(TopRun {
            x0,
            x10,
            duration,
            scenario,
            cfg,
        })
    }

    /// The 10-number state a Coulomb run starts from: `--x0`'s 10 numbers,
    /// or u1, u2 from the rolling constraint at the 8-number start.
    pub fn sliding_x0(&self, model: &dyn TopModel) -> [f64; 10] {
        self.x10
            .unwrap_or_else(|| coulomb::rolling_to_sliding_state(model, &self.x0, &self.cfg.params))
    }
}

/// `--x0` with `n` numbers, not 8 (or 10 with the Coulomb contact).
fn x0_count_message(n: usize, coulomb: bool) -> String {
    if coulomb {
        format!("expected 8 numbers q1,q2,q3,q4,q5,u3,u4,u5 or 10 numbers q1..q5,u1..u5, found {n}")
    } else {
        format!(
            "expected 8 numbers q1,q2,q3,q4,q5,u3,u4,u5, found {n} (10 numbers q1..q5,u1..u5 need --contact coulomb)"
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(o: TopOptions) -> String {
        o.check().unwrap_err().0
    }

    #[test]
    fn the_defaults_are_the_papers_unpowered_rolling_run() {
        let s = TopOptions::default().check().unwrap();
        assert_eq!(s.model, ModelKind::Full);
        assert_eq!(
            (s.powered, s.friction, s.slip_terminal),
            (None, None, false)
        );
        assert_eq!((s.fall_limit_deg, s.mu_s), (60.0, 0.3));
        assert!(TopOptions::default().given().is_empty());
        let p = TopOptions {
            powered: true,
            ..TopOptions::default()
        };
        assert_eq!(p.check().unwrap().powered, Some(Powered::paper()));
    }

    #[test]
    fn each_option_is_checked_with_the_command_lines_message() {
        let d = TopOptions::default;
        let pw = || TopOptions {
            powered: true,
            ..d()
        };
        assert_eq!(
            err(TopOptions {
                contact: "slippy".into(),
                ..d()
            }),
            "--contact: unknown contact `slippy` (rolling, coulomb)"
        );
        assert!(
            err(TopOptions {
                model: "x".into(),
                ..d()
            })
            .starts_with("--model: unknown")
        );
        assert_eq!(
            err(TopOptions {
                fall_limit: 0.0,
                ..d()
            }),
            "--fall-limit: expected degrees in (0, 180] or none, got 0"
        );
        assert_eq!(
            err(TopOptions { mu_s: -1.0, ..d() }),
            "--mu-s: mu_s = -1 is outside its domain (positive)"
        );
        assert_eq!(
            err(TopOptions { mu_k: 0.2, ..d() }),
            "--mu-k: only with --contact coulomb"
        );
        let coulomb = || TopOptions {
            contact: "coulomb".into(),
            ..d()
        };
        assert_eq!(
            err(TopOptions {
                mu_k: 0.5,
                ..coulomb()
            }),
            "--mu-k: mu_k = 0.5 is outside its domain (within [0, 0.3])"
        );
        assert!(
            err(TopOptions {
                model: "eq40".into(),
                ..coulomb()
            })
            .starts_with("--contact: coulomb runs the full model only")
        );
        assert!(
            err(TopOptions {
                stop_on_slip: true,
                ..coulomb()
            })
            .starts_with("--stop-on-slip: not with --contact coulomb")
        );
        assert!(err(TopOptions { r3: 2.5, ..pw() }).contains("hysteresis"));
        assert!(
            err(TopOptions {
                r4: 0.6 + 1e-12,
                ..pw()
            })
            .starts_with("--r3/--r4")
        );
        assert_eq!(
            err(TopOptions {
                torque: f64::NAN,
                ..pw()
            }),
            "--torque: expected a finite number"
        );
        assert_eq!(
            err(TopOptions { nu: -0.1, ..pw() }),
            "--nu: expected a non-negative number"
        );
        assert_eq!(
            err(TopOptions { torque: 1.0, ..d() }),
            "--torque: only with --powered"
        );
    }

    #[test]
    fn the_orientation_and_the_friction_law_are_checked() {
        let d = TopOptions::default;
        let s = d().check().unwrap();
        assert_eq!(
            (s.orientation, s.smooth, s.general()),
            (Orientation::Euler123, None, false)
        );
        let q = TopOptions {
            orientation: "quaternion".into(),
            ..d()
        };
        let s = q.check().unwrap();
        assert!(s.general() && s.friction.is_none() && s.smooth.is_none());
        assert_eq!(q.given(), ["--orientation"]);
        let smooth = TopOptions {
            contact: "coulomb".into(),
            friction: "smooth".into(),
            mu_k: 0.5,
            v_eps: 0.1,
            ..d()
        };
        // the smooth law's coefficient is not bounded by mu_s
        let s = smooth.check().unwrap();
        assert_eq!(
            s.smooth,
            Some(SmoothFriction {
                mu: 0.5,
                v_eps: 0.1
            })
        );
        assert_eq!(s.friction, None);
        assert!(s.general());
        assert!(
            s.paper_path_only("kanegen sweep")
                .unwrap_err()
                .0
                .starts_with("--friction: kanegen sweep")
        );
        assert_eq!(
            err(TopOptions {
                orientation: "zyx".into(),
                ..d()
            }),
            "--orientation: unknown orientation `zyx` (euler123, quaternion)"
        );
        // the exact stick-slip law in quaternion coordinates (the default
        // friction law of --contact coulomb)
        let s = TopOptions {
            contact: "coulomb".into(),
            ..q.clone()
        }
        .check()
        .unwrap();
        assert!(s.general() && s.smooth.is_none());
        assert_eq!(
            s.friction,
            Some(Friction {
                mu_s: 0.3,
                mu_k: DEFAULT_MU_K
            })
        );
        // the torque band in quaternion coordinates, rolling or with the
        // exact law; not under the smooth law
        let s = TopOptions {
            powered: true,
            ..q.clone()
        }
        .check()
        .unwrap();
        assert!(s.general() && s.powered == Some(Powered::paper()));
        assert!(
            TopOptions {
                powered: true,
                contact: "coulomb".into(),
                ..q.clone()
            }
            .check()
            .unwrap()
            .friction
            .is_some()
        );
        // the torque band under the smooth law, in either orientation
        assert!(
            TopOptions {
                powered: true,
                ..smooth.clone()
            }
            .check()
            .unwrap()
            .powered
            .is_some()
        );
        assert_eq!(
            err(TopOptions {
                friction: "smooth".into(),
                ..d()
            }),
            "--friction: only with --contact coulomb"
        );
        assert_eq!(
            err(TopOptions { v_eps: 2.0, ..d() }),
            "--v-eps: only with --friction smooth"
        );
        assert!(
            err(TopOptions {
                v_eps: f64::NAN,
                ..smooth.clone()
            })
            .starts_with("--v-eps: expected a positive slip speed")
        );
        assert_eq!(
            err(TopOptions {
                mu_k: -0.1,
                ..smooth.clone()
            }),
            "--mu-k: mu_k = -0.1 is outside its domain (zero or positive)"
        );
    }

    #[test]
    fn a_sweep_checks_the_fixed_values_against_the_swept_ones() {
        let o = TopOptions {
            contact: "coulomb".into(),
            mu_k: 0.4,
            ..TopOptions::default()
        };
        // mu_k = 0.4 is above the fixed mu_s but within the swept ones
        assert!(o.check().is_err());
        let s = Swept {
            mu_s_max: Some(0.5),
            mu_k: false,
        };
        assert!(o.check_swept(s).is_ok());
        let rolling = TopOptions::default().check_swept(Swept {
            mu_s_max: None,
            mu_k: true,
        });
        assert_eq!(
            rolling.unwrap_err().0,
            "--mu-k: only with --contact coulomb"
        );
    }

    #[test]
    fn another_system_refuses_the_tops_options_in_one_place() {
        let o = TopOptions {
            contact: "coulomb".into(),
            ..TopOptions::default()
        };
        assert_eq!(
            o.only_for_the_top(&[]).unwrap_err().0,
            "--contact: only for --system top"
        );
        assert_eq!(
            o.only_for_the_top(&[(true, "--case")]).unwrap_err().0,
            "--case: only for --system top"
        );
        assert!(
            TopOptions::default()
                .only_for_the_top(&[(false, "--plot")])
                .is_ok()
        );
    }

    #[test]
    fn a_run_is_set_up_from_a_case_or_a_state() {
        let drive = DriveConfig {
            method: kanegen_runtime::ode::Method::Dop853,
            rtol: 1e-10,
            atol: 1e-10,
            max_steps: 1000,
            output: kanegen_runtime::ode::Output::Steps,
        };
        let case3 = kanegen_runtime::cases::case(3).unwrap();
        let start = TopStart {
            case: Some(3),
            grid: Some(0.5),
            ..TopStart::default()
        };
        let r = TopRun::new(&start, &TopOptions::default(), &drive).unwrap();
        assert_eq!((r.x0, r.duration), (case3.x0, case3.duration));
        assert_eq!(r.cfg.output, kanegen_runtime::ode::Output::Grid(0.5));
        assert_eq!(r.cfg.max_steps, 1000);
        assert_eq!(r.cfg.params, TopParams::paper());
        let e = |s: TopStart, o: TopOptions| TopRun::new(&s, &o, &drive).unwrap_err().0;
        let x10 = TopStart {
            x0: Some("1.5,0,0.05,0,0,0,0,0,0,314"),
            duration: Some(1.0),
            ..TopStart::default()
        };
        assert!(e(x10, TopOptions::default()).contains("need --contact coulomb"));
        let coulomb = TopOptions {
            contact: "coulomb".into(),
            ..TopOptions::default()
        };
        let r = TopRun::new(&x10, &coulomb, &drive).unwrap();
        assert_eq!(r.x10.map(|x| x[9]), Some(314.0));
        assert_eq!(r.x0[7], 314.0);
        let no_duration = TopStart {
            x0: Some("1,0,0,0,0,0,0,0"),
            ..TopStart::default()
        };
        assert_eq!(
            e(no_duration, TopOptions::default()),
            "--duration: required with --x0"
        );
        let case9 = TopStart {
            case: Some(9),
            ..TopStart::default()
        };
        assert_eq!(
            e(case9, TopOptions::default()),
            "--case: expected 1, 2, 3 or 4, got 9"
        );
    }
}
