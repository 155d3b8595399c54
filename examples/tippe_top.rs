//! The tippe top (`docs/tops.md`): the top in quaternion coordinates
//! (`kanegen_codegen::sliding::model_on_with(.., Orientation::Quaternion)`),
//! sliding on the flat surface under the smooth friction law
//! (`kanegen_runtime::friction`), its tilt, energy and Jellett's quantity
//! against time. Run with
//! `cargo run --example tippe_top -- RATIO MU V_EPS DURATION [PLOT]`
//! (I1/I3, the friction coefficient, the slip speed below which friction
//! fades out (cm/s), seconds, and a .png or .svg path for the figure);
//! prints the tilt every tenth of the run.

use kanegen_codegen::sliding;
use kanegen_codegen::top::Orientation;
use kanegen_runtime::driver::{DriveConfig, SystemRun, simulate_system};
use kanegen_runtime::friction::{SmoothFriction, SmoothSliding};
use kanegen_runtime::integrate::{Method, Output};
use kanegen_runtime::orientation::{sliding_to_quaternion, tilt_deg};
use kanegen_runtime::{System, TapeSystem, TopParams};
use plotters::prelude::*;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let num = |i: usize, default: f64| {
        args.get(i).map_or(default, |s| {
            s.parse().unwrap_or_else(|_| {
                eprintln!("tippe_top: `{s}` is not a number");
                std::process::exit(2)
            })
        })
    };
    let (ratio, mu, v_eps, duration) = (num(0, 1.1), num(1, 0.2), num(2, 1.0), num(3, 10.0));
    let p = TopParams {
        m: 15.0,
        g: 981.0,
        r1: 1.5,
        r2: -0.3,
        i1: ratio * 13.5,
        i3: 13.5,
    };
    let model = sliding::model_on_with("flat", Orientation::Quaternion).expect("derives");
    let s = SmoothSliding::new(
        TapeSystem::<11>::new(&model).expect("lowers"),
        SmoothFriction { mu, v_eps },
    )
    .unwrap_or_else(|e| {
        eprintln!("tippe_top: {e}");
        std::process::exit(2)
    });
    let info = s.info();
    let col = |name: &str| {
        let k = info
            .outputs
            .iter()
            .position(|o| o.name == name)
            .expect(name);
        info.outputs[..k].iter().map(|o| o.len).sum::<usize>()
    };
    let (ia, ie, ij) = (col("axes"), col("energy"), col("jellett"));
    let mut run = SystemRun::new(&s);
    run.params = p.as_array().to_vec();
    let cfg = DriveConfig {
        method: Method::Dop853,
        rtol: 1e-10,
        atol: 1e-10,
        max_steps: 10_000_000,
        output: Output::Grid(duration / 1000.0),
    };
    let x0 = sliding_to_quaternion(&[0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 150.0]);
    let mut rows: Vec<(f64, f64, f64, f64)> = Vec::new();
    simulate_system(&run, x0, duration, &cfg, &mut |r| {
        let axes: [f64; 9] = std::array::from_fn(|k| r.outputs[ia + k]);
        rows.push((r.t, tilt_deg(&axes), r.outputs[ie], r.outputs[ij]));
    })
    .unwrap_or_else(|e| {
        eprintln!("tippe_top: {e}");
        std::process::exit(1)
    });
    let (e0, j0) = (rows[0].2, rows[0].3);
    let dj = rows.iter().map(|r| (r.3 - j0).abs()).fold(0.0, f64::max) / j0.abs();
    for r in rows.iter().step_by(100) {
        println!(
            "t {:6.2} s  tilt {:7.2} deg  E {:10.1} erg  J {:.6}",
            r.0, r.1, r.2, r.3
        );
    }
    let last = rows.last().expect("rows");
    println!(
        "I1/I3 = {ratio}, mu = {mu}: tilt {:.2} -> {:.2} deg, energy {e0:.1} -> {:.1} erg, |dJ/J0| <= {dj:.2e}",
        rows[0].1, last.1, last.2
    );
    if let Some(path) = args.get(4) {
        let title =
            format!("tippe top, I1/I3 = {ratio}, alpha = 0.2, mu = {mu}, v_eps = {v_eps} cm/s");
        let r = if path.ends_with(".svg") {
            plot(
                SVGBackend::new(path, (900, 720)).into_drawing_area(),
                &rows,
                &title,
            )
        } else {
            plot(
                BitMapBackend::new(path, (900, 720)).into_drawing_area(),
                &rows,
                &title,
            )
        };
        r.unwrap_or_else(|e| {
            eprintln!("tippe_top: {path}: {e}");
            std::process::exit(1)
        });
    }
}

type Rows = [(f64, f64, f64, f64)];

fn plot<DB: DrawingBackend>(
    area: DrawingArea<DB, plotters::coord::Shift>,
    rows: &Rows,
    title: &str,
) -> Result<(), Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    let area = area.titled(title, ("sans-serif", 22))?;
    let panels = area.split_evenly((3, 1));
    let t1 = rows.last().map_or(1.0, |r| r.0);
    let j0 = rows[0].3;
    let series: [(&str, Box<dyn Fn(&(f64, f64, f64, f64)) -> f64>); 3] = [
        ("tilt, deg", Box::new(|r| r.1)),
        ("energy, erg", Box::new(|r| r.2)),
        ("(J - J0)/J0", Box::new(move |r| (r.3 - j0) / j0)),
    ];
    for (panel, (label, f)) in panels.iter().zip(series.iter()) {
        let ys: Vec<f64> = rows.iter().map(f).collect();
        let (lo, hi) = ys
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &y| (a.min(y), b.max(y)));
        let pad = ((hi - lo) * 0.05).max(1e-15 * hi.abs().max(1.0));
        let mut chart = ChartBuilder::on(panel)
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(80)
            .build_cartesian_2d(0.0..t1, (lo - pad)..(hi + pad))?;
        chart
            .configure_mesh()
            .x_desc("t, s")
            .y_desc(*label)
            .y_label_formatter(&|v| format!("{v:.3e}"))
            .draw()?;
        chart.draw_series(LineSeries::new(
            rows.iter().zip(&ys).map(|(r, y)| (r.0, *y)),
            &BLUE,
        ))?;
    }
    area.present()?;
    Ok(())
}
