//! `kanegen paper`'s figures of "rolling or sliding?": the comparison itself
//! (the runs, the sweep, the report's section and results.json's object) is
//! [`kanegen_paper::sliding`].

use std::path::Path;

pub use kanegen_paper::sliding::*;

use super::CliError;
use crate::plot::{self, Series, SeriesKind};

/// The figure stems this section writes.
pub const FIGURES: [&str; 3] = [
    "fig15_sliding_path_powered_case3",
    "fig16_sliding_spin_powered",
    "fig17_sliding_sweep_powered_case3",
];

/// Writes the figures into `out`; returns the file names.
pub fn figures(out: &Path, c: &Computed, band: (f64, f64)) -> Result<Vec<String>, CliError> {
    let mut names = Vec::new();
    let mut save =
        |name: &str, f: &dyn Fn(&Path) -> Result<(), plot::PlotError>| -> Result<(), CliError> {
            for ext in ["svg", "png"] {
                let file = format!("{name}.{ext}");
                f(&out.join(&file)).map_err(|e| CliError(e.to_string()))?;
                names.push(file);
            }
            Ok(())
        };
    if let Some(t) = c.traces.iter().find(|t| t.case == 3 && !t.extended) {
        let roll: Vec<(f64, f64)> = t.rolling.iter().map(|r| (r[1], r[2])).collect();
        let coul: Vec<(f64, f64)> = t.coulomb.iter().map(|(r, _)| (r[1], r[2])).collect();
        let slid: Vec<(f64, f64)> = t
            .coulomb
            .iter()
            .filter(|(_, s)| *s)
            .map(|(r, _)| (r[1], r[2]))
            .collect();
        let mut series = vec![
            // (a run that failed before its first row leaves no figure)
            Series {
                label: "rolling (the paper's model)",
                points: &roll,
                kind: SeriesKind::Line,
            },
            Series {
                label: "Coulomb friction, mu_s 0.3, mu_k 0.25",
                points: &coul,
                kind: SeriesKind::DashedLine,
            },
        ];
        if !slid.is_empty() {
            series.push(Series {
                label: "sliding",
                points: &slid,
                kind: SeriesKind::Points,
            });
        }
        let drawable = !roll.is_empty() || !coul.is_empty();
        if drawable {
            save(FIGURES[0], &|p| {
                plot::trajectory(
                    p,
                    "Fig. 15: powered Case 3, rolling and with Coulomb friction (path of R)",
                    &series,
                    Some(band),
                )
            })?;
        }
    }
    let spin = |case: usize, coulomb: bool| -> Vec<(f64, f64)> {
        c.traces
            .iter()
            .find(|t| t.case == case && t.extended)
            .map(|t| {
                if coulomb {
                    t.coulomb.iter().map(|(r, _)| (r[0], r[3])).collect()
                } else {
                    t.rolling.iter().map(|r| (r[0], r[3])).collect()
                }
            })
            .unwrap_or_default()
    };
    let (r3, k3, r4, k4) = (spin(3, false), spin(3, true), spin(4, false), spin(4, true));
    let series = [
        Series {
            label: "Case 3 rolling",
            points: &r3,
            kind: SeriesKind::Line,
        },
        Series {
            label: "Case 3 Coulomb",
            points: &k3,
            kind: SeriesKind::DashedLine,
        },
        Series {
            label: "Case 4 rolling",
            points: &r4,
            kind: SeriesKind::Line,
        },
        Series {
            label: "Case 4 Coulomb",
            points: &k4,
            kind: SeriesKind::DashedLine,
        },
    ];
    let balance = c.results.balance_spin;
    let hl = format!("torque/drag balance T/(nu I3) = {balance:.1} rad/s");
    let drawn = |v: &[Series]| {
        v.iter()
            .any(|s| s.points.iter().any(|(x, y)| x.is_finite() && y.is_finite()))
    };
    if drawn(&series) {
        save(FIGURES[1], &|p| {
            plot::time_series(
                p,
                "Fig. 16: spin u5 of the powered top, rolling and with Coulomb friction",
                "t (s)",
                "u5 (rad/s)",
                &series,
                Some((balance, &hl)),
            )
        })?;
    }
    let per_mu_s: Vec<(String, Vec<(f64, f64)>)> = SWEEP_MU_S
        .iter()
        .map(|&ms| {
            (
                format!("mu_s = {ms}"),
                c.results
                    .sweep
                    .iter()
                    .filter(|p| p.case == 3 && p.mu_s == ms)
                    .map(|p| (p.mu_k, p.time_sliding))
                    .collect(),
            )
        })
        .collect();
    let series: Vec<Series> = per_mu_s
        .iter()
        .map(|(l, pts)| Series {
            label: l,
            points: pts,
            kind: SeriesKind::Line,
        })
        .collect();
    if !drawn(&series) {
        return Ok(names);
    }
    save(FIGURES[2], &|p| {
        plot::time_series(
            p,
            "Fig. 17: time spent sliding in powered Case 3 (30 s) against mu_k",
            "mu_k",
            "time sliding (s)",
            &series,
            None,
        )
    })?;
    Ok(names)
}

#[cfg(test)]
mod tests {
    /// The comparison's μk is `kanegen simulate --mu-k`'s default.
    #[test]
    fn the_comparison_uses_the_default_mu_k() {
        assert_eq!(super::MU_K, super::super::simulate::DEFAULT_MU_K);
    }
}
