//! `kanegen eig`: the eigenvalues of a system's exact linearization against
//! forward speed, and its critical speeds; for the bicycle, the
//! benchmark's Table 2 and its weave and capsize speeds.
//!
//! At each speed the state named `--speed-state` (the bicycle's `v`) is set
//! to the speed, every other state to zero, the dependent coordinates are
//! made consistent by Newton's method, and `A` comes from the symbolic
//! Jacobian with the dependent coordinates eliminated
//! ([`kanegen_codegen::linear`]); states that drive nothing (the
//! bicycle's position, heading and wheel angles, and its speed) are set
//! aside ([`kanegen_runtime::eig::coupled_states`]) and the eigenvalues of
//! the rest are sorted by real part, then imaginary part. The weave speed
//! (oscillatory modes turn stable) and the capsize speed (a real mode turns
//! unstable) are bracketed by neighbouring speeds of the list and refined
//! by bisection to 1e-13; `null` when the list brackets none.

use std::path::PathBuf;

use kanegen_runtime::eig::{Spectrum, SpeedAnalysis};

use super::CliError;

/// Arguments of `kanegen eig`.
#[derive(clap::Args, Debug)]
pub struct Args {
    // The system; its help lists `kanegen_systems::NAMES`.
    #[arg(
        long,
        default_value = "bicycle",
        allow_hyphen_values = true,
        help = format!(
            "The system (`kanegen systems`: {}); the top with --speed-state u5 (and --surface)",
            kanegen_systems::NAMES
        )
    )]
    pub system: String,
    /// Surface h(x, y) of the top and the sliding top: a Rust expression in
    /// x and y, or a built-in (bowl, flat, paraboloid). The operating point
    /// has q1 = q2 = 0, where the bowl is not differentiable: the top's
    /// linear stability is that of the flat surface.
    #[arg(long, default_value = "bowl", allow_hyphen_values = true)]
    pub surface: String,
    /// Speeds: FROM:TO:COUNT (COUNT evenly spaced values, both ends
    /// included) or a comma-separated increasing list.
    #[arg(long, default_value = "0:10:201", allow_hyphen_values = true)]
    pub speeds: String,
    /// The state set to each speed.
    #[arg(long, default_value = "v", allow_hyphen_values = true)]
    pub speed_state: String,
    /// Set a parameter or a constant input: name=value, repeatable.
    #[arg(long = "param", allow_hyphen_values = true)]
    pub params: Vec<String>,
    /// Print one JSON object {"speeds", "eigenvalues", "stable_intervals", "weave_speed", "capsize_speed"}.
    #[arg(long)]
    pub json: bool,
    /// Also draw the real and imaginary parts against speed (.png or .svg).
    #[arg(long, allow_hyphen_values = true)]
    pub plot: Option<PathBuf>,
}

/// Most speeds one run takes.
pub const MAX_SPEEDS: usize = 100_000;

/// Parses `--speeds`.
pub fn parse_speeds(s: &str) -> Result<Vec<f64>, CliError> {
    let bad = |why: String| CliError::arg("--speeds", why);
    let num = |t: &str| -> Result<f64, CliError> {
        match t.trim().parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(bad(format!("`{}` is not a finite number", t.trim()))),
        }
    };
    let v = if s.contains(':') {
        let parts: Vec<&str> = s.split(':').collect();
        let [from, to, count] = parts[..] else {
            return Err(bad(format!("`{s}`: expected FROM:TO:COUNT")));
        };
        let (from, to) = (num(from)?, num(to)?);
        let count: usize = count
            .trim()
            .parse()
            .map_err(|_| bad(format!("`{}`: COUNT must be a whole number", count.trim())))?;
        if !(2..=MAX_SPEEDS).contains(&count) {
            return Err(bad(format!("COUNT must be 2 to {MAX_SPEEDS}, got {count}")));
        }
        if to <= from {
            return Err(bad(format!("`{s}`: TO must be greater than FROM")));
        }
        if !(to - from).is_finite() {
            return Err(bad(format!(
                "`{s}`: TO - FROM overflows (is not a finite number)"
            )));
        }
        (0..count)
            .map(|i| from + (to - from) * i as f64 / (count - 1) as f64)
            .collect()
    } else {
        let v: Vec<f64> = s.split(',').map(num).collect::<Result<_, _>>()?;
        if v.len() > MAX_SPEEDS {
            return Err(bad(format!("more than {MAX_SPEEDS} speeds")));
        }
        v
    };
    if v.windows(2).any(|w| w[1] <= w[0]) {
        return Err(bad(
            "speeds must be in increasing order (steps too small to tell apart count as not increasing)".into(),
        ));
    }
    Ok(v)
}

/// The spectra and critical speeds of one run.
pub struct Sweep {
    /// One per speed.
    pub spectra: Vec<Spectrum>,
    /// The weave speed, if the speeds bracket it.
    pub weave_speed: Option<f64>,
    /// The capsize speed, if the speeds bracket it.
    pub capsize_speed: Option<f64>,
    /// The intervals of speed where every eigenvalue has real part <= 0
    /// ([`SpeedAnalysis::stable_intervals`]).
    pub stable_intervals: Vec<[f64; 2]>,
}

/// Computes everything for `a`.
pub fn compute(a: &Args) -> Result<Sweep, CliError> {
    let speeds = parse_speeds(&a.speeds)?;
    let model = kanegen_systems::model_on(&a.system, &a.surface)?;
    let info = kanegen_runtime::SystemInfo::of_model(&model);
    let vals = super::system::values(&info, &a.params)?;
    let an = SpeedAnalysis::new(
        &model,
        &a.speed_state,
        vec![0.0; model.n_state()],
        vals.params,
        vals.inputs,
    )
    .map_err(|e| CliError::arg("--speed-state", e))?;
    let err = |e: kanegen_runtime::eig::EigError| CliError(format!("{}: {e}", a.system));
    // an operating point the model cannot be evaluated at is named (the
    // top on the bowl at q1 = q2 = 0, where the bowl has no derivative)
    let spectra = speeds
        .iter()
        .map(|&v| {
            an.at(v).map_err(|e| {
                CliError(format!(
                    "{}: at {} = {v} with every other state 0: {e} (is every function of the model defined there?)",
                    a.system, a.speed_state
                ))
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Sweep {
        spectra,
        weave_speed: an.weave_speed(&speeds).map_err(err)?,
        capsize_speed: an.capsize_speed(&speeds).map_err(err)?,
        stable_intervals: an.stable_intervals(&speeds).map_err(err)?,
    })
}

/// The JSON object of a run.
pub fn json(s: &Sweep) -> serde_json::Value {
    let speeds: Vec<f64> = s.spectra.iter().map(|x| x.speed).collect();
    let ev: Vec<Vec<[f64; 2]>> = s
        .spectra
        .iter()
        .map(|x| x.eigenvalues.iter().map(|z| [z.re, z.im]).collect())
        .collect();
    serde_json::json!({
        "speeds": speeds,
        "eigenvalues": ev,
        "stable_intervals": s.stable_intervals,
        "weave_speed": s.weave_speed,
        "capsize_speed": s.capsize_speed,
    })
}

fn plot(
    path: &std::path::Path,
    system: &str,
    speed_state: &str,
    s: &Sweep,
) -> Result<(), CliError> {
    use crate::plot::{Series, SeriesKind, time_series};
    let re: Vec<(f64, f64)> = s
        .spectra
        .iter()
        .flat_map(|x| x.eigenvalues.iter().map(move |z| (x.speed, z.re)))
        .collect();
    let im: Vec<(f64, f64)> = s
        .spectra
        .iter()
        .flat_map(|x| {
            x.eigenvalues
                .iter()
                .filter(|z| z.im > 0.0)
                .map(move |z| (x.speed, z.im))
        })
        .collect();
    let title = format!("{system}: eigenvalues against forward speed");
    time_series(
        path,
        &title,
        &format!("speed: the state {speed_state}"),
        "eigenvalue (1/s)",
        &[
            Series {
                label: "real part",
                points: &re,
                kind: SeriesKind::Points,
            },
            Series {
                label: "imaginary part (> 0)",
                points: &im,
                kind: SeriesKind::Points,
            },
        ],
        Some((0.0, "0")),
    )
    .map_err(|e| CliError::arg("--plot", e))
}

/// Runs the command.
pub fn run(a: &Args) -> Result<(), CliError> {
    if let Some(p) = &a.plot {
        // fail on the path before the work
        let ext = p.extension().and_then(|e| e.to_str()).unwrap_or("");
        if !matches!(ext, "png" | "svg") {
            return Err(CliError::arg(
                "--plot",
                format!("`{}`: expected a .png or .svg path", p.display()),
            ));
        }
    }
    let s = compute(a)?;
    if let Some(p) = &a.plot {
        plot(p, &a.system, &a.speed_state, &s)?;
    }
    if a.json {
        println!("{}", json(&s));
        return Ok(());
    }
    let states = s
        .spectra
        .first()
        .map(|x| x.states.join(", "))
        .unwrap_or_default();
    println!(
        "{}: eigenvalues of the exact linearization about {} = speed, every other state 0 (coupled states: {states})",
        a.system, a.speed_state
    );
    let followed = kanegen_runtime::eig::follow_modes(&s.spectra);
    let n_modes = followed.first().map_or(0, Vec::len);
    let width = 34;
    println!(
        "  {:<8} {}   (each column follows one mode by continuity from the first speed; --json sorts each row)",
        "speed",
        (1..=n_modes)
            .map(|k| format!("{:<width$}", format!("mode {k}")))
            .collect::<Vec<_>>()
            .join("  ")
            .trim_end()
    );
    for (x, row) in s.spectra.iter().zip(&followed) {
        let ev: Vec<String> = row
            .iter()
            .map(|z| {
                if z.im == 0.0 {
                    format!("{:.14}", z.re)
                } else {
                    format!("{:.14}{:+.14}i", z.re, z.im)
                }
            })
            .map(|v| format!("{v:<width$}"))
            .collect();
        println!(
            "  {:<8} {}",
            format!("{:.4}", x.speed),
            ev.join("  ").trim_end()
        );
    }
    let v = &a.speed_state;
    let show = |x: Option<f64>| {
        x.map_or("none in the speed range".into(), |x| {
            format!("{x:.14} (the state {v})")
        })
    };
    let intervals = if s.stable_intervals.is_empty() {
        "none in the speed range".to_string()
    } else {
        s.stable_intervals
            .iter()
            .map(|[f, t]| format!("{v} in [{f:.14}, {t:.14}]"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!("stable (every real part <= 0): {intervals}");
    println!("weave speed:   {}", show(s.weave_speed));
    println!("capsize speed: {}", show(s.capsize_speed));
    Ok(())
}
