//! The top's options, declared once and flattened into `simulate`,
//! `sweep` and `view`: the command line's face of
//! [`kanegen_systems::scenario::TopOptions`], which checks them.

use kanegen_systems::scenario::{DEFAULT_MU_K, TopOptions};

/// The options only the top has (its scenario's arguments).
#[derive(clap::Args, Debug, Clone)]
pub struct TopArgs {
    /// Surface h(x, y): a Rust expression in x and y, or a built-in (bowl, flat, paraboloid).
    #[arg(long, default_value = "bowl", allow_hyphen_values = true)]
    pub surface: String,
    /// Powered model: torque in the band r3 < r < r4 and drag, eqs. (48)-(49).
    #[arg(long)]
    pub powered: bool,
    /// Torque constant in the band, dyne cm.
    #[arg(
        long,
        default_value_t = 85.0,
        allow_hyphen_values = true,
        requires = "powered"
    )]
    pub torque: f64,
    /// Inner radius of the torque band, cm.
    #[arg(
        long,
        default_value_t = 0.6,
        allow_hyphen_values = true,
        requires = "powered"
    )]
    pub r3: f64,
    /// Outer radius of the torque band, cm.
    #[arg(
        long,
        default_value_t = 2.5,
        allow_hyphen_values = true,
        requires = "powered"
    )]
    pub r4: f64,
    /// Aerodynamic drag coefficient nu, 1/s.
    #[arg(
        long,
        default_value_t = 0.09,
        allow_hyphen_values = true,
        requires = "powered"
    )]
    pub nu: f64,
    /// Equations: full (generated), eq40 (the paper's, as printed) or eq40-corrected (eq. 40 with the generated coefficients).
    #[arg(long, default_value = "full", allow_hyphen_values = true)]
    pub model: String,
    /// Fall limit on the tilt acos(cos q3 cos q4), degrees in (0, 180], or
    /// `none` (no fall event: a tippe top turns upside down).
    #[arg(long, default_value = "60", allow_hyphen_values = true, value_parser = fall_limit)]
    pub fall_limit: f64,
    /// Static friction coefficient: the slip check (rolling), where
    /// sliding starts (coulomb), rows coloured as slip (view); a sweep may
    /// sweep `mu_s` instead.
    #[arg(long, default_value_t = 0.3, allow_hyphen_values = true)]
    pub mu_s: f64,
    /// The contact: rolling (no slip, the paper's model; slip is only
    /// reported) or coulomb (rolling while the friction needed is within
    /// mu_s Fn, sliding with friction mu_k Fn otherwise, exact switches).
    #[arg(long, default_value = "rolling", allow_hyphen_values = true)]
    pub contact: String,
    /// Kinetic friction coefficient of sliding (with --contact coulomb; a
    /// sweep may sweep `mu_k` instead).
    #[arg(long, default_value_t = DEFAULT_MU_K, allow_hyphen_values = true)]
    pub mu_k: f64,
    /// End the run when the top would slip.
    #[arg(long)]
    pub stop_on_slip: bool,
    /// The orientation's coordinates: euler123 (the paper's angles q3, q4,
    /// q5; singular at q4 = ±90°) or quaternion (Euler parameters e0..e3,
    /// speeds w1, w2, w3 on the body's axes: the top may turn over).
    #[arg(long, default_value = "euler123", allow_hyphen_values = true)]
    pub orientation: String,
    /// The friction law of --contact coulomb: exact (stick and slip, exact
    /// switches) or smooth (-mu_k Fn v_P / sqrt(|v_P|^2 + v_eps^2)), either
    /// in either orientation.
    #[arg(long, default_value = "exact", allow_hyphen_values = true)]
    pub friction: String,
    /// The smooth law's slip speed v_eps, cm/s (below it friction fades out
    /// linearly).
    #[arg(long, default_value_t = kanegen_systems::scenario::DEFAULT_V_EPS, allow_hyphen_values = true)]
    pub v_eps: f64,
}

impl TopArgs {
    /// The options as the library takes them (checked by
    /// [`TopOptions::check`]).
    pub fn options(&self) -> TopOptions {
        TopOptions {
            surface: self.surface.clone(),
            powered: self.powered,
            torque: self.torque,
            r3: self.r3,
            r4: self.r4,
            nu: self.nu,
            model: self.model.clone(),
            fall_limit: self.fall_limit,
            mu_s: self.mu_s,
            contact: self.contact.clone(),
            mu_k: self.mu_k,
            stop_on_slip: self.stop_on_slip,
            orientation: self.orientation.clone(),
            friction: self.friction.clone(),
            v_eps: self.v_eps,
        }
    }
}

/// `--fall-limit`: a number of degrees, or `none`
/// ([`kanegen_runtime::simulate::NO_FALL_LIMIT`]); the range is checked with
/// the other options by [`kanegen_systems::scenario`].
fn fall_limit(s: &str) -> Result<f64, String> {
    if s == "none" {
        return Ok(kanegen_runtime::simulate::NO_FALL_LIMIT);
    }
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("expected degrees in (0, 180] or none, got `{s}`")),
    }
}
