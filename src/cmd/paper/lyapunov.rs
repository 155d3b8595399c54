//! `kanegen paper`'s figure of "are the powered motions chaotic?" (Fig.
//! 14): the estimates, their verdicts and the report's section are
//! [`kanegen_paper::lyapunov`].

use std::path::Path;

pub use kanegen_paper::lyapunov::*;

use super::super::CliError;
use crate::plot::{self, Series, SeriesKind};

/// Writes the figure (SVG and PNG): the running estimates from 1 s on, on
/// log-log axes, with the 1/t line of a zero exponent. Returns the file
/// names (none when no estimate reached 1 s).
pub fn figure(out: &Path, l: &LyapunovSection) -> Result<Vec<String>, CliError> {
    // every estimate failed (recorded in the table): no figure rather than
    // losing the others
    if l.curves
        .iter()
        .all(|c| c.iter().all(|&(t, _)| t < 1.0 - 1e-9))
    {
        return Ok(Vec::new());
    }
    // a colour per case, solid powered and dashed unpowered; the legend
    // names the cases once (on the powered series)
    let labels: Vec<String> = l.runs.iter().map(|r| format!("Case {}", r.case)).collect();
    // from 1 s of averaging on: the first estimates, over a few segments,
    // say nothing and would crowd the frame
    let curves: Vec<Vec<(f64, f64)>> = l
        .curves
        .iter()
        .map(|c| {
            c.iter()
                .copied()
                .filter(|(t, _)| *t >= 1.0 - 1e-9)
                .collect()
        })
        .collect();
    let series: Vec<(Series, usize)> = l
        .runs
        .iter()
        .zip(&curves)
        .zip(&labels)
        .map(|((r, c), label)| {
            (
                Series {
                    label: if r.powered { label } else { "" },
                    points: c,
                    kind: if r.powered {
                        SeriesKind::Line
                    } else {
                        SeriesKind::DashedLine
                    },
                },
                r.case.saturating_sub(1),
            )
        })
        .collect();
    // the zero exponent's 1/t through the typical S at the end
    let mut ends: Vec<f64> = l
        .runs
        .iter()
        .filter_map(|r| r.growth_end)
        .filter(|g| *g > 0.0)
        .collect();
    ends.sort_by(f64::total_cmp);
    let c = ends.get(ends.len() / 2).copied().unwrap_or(1.0);
    let mut names = Vec::new();
    for ext in ["svg", "png"] {
        let file = format!("{FIGURE}.{ext}");
        plot::loglog(
            &out.join(&file),
            "Fig. 14: largest Lyapunov exponent, running estimate λ(t) = S(t)/t",
            "averaging time t (s); solid: powered, dashed: unpowered",
            "λ(t) (1/s)",
            &series,
            Some((c, "S constant: λ ∝ 1/t (zero exponent)")),
        )
        .map_err(|e| CliError(e.to_string()))?;
        names.push(file);
    }
    Ok(names)
}
