//! The tippe top (`docs/tops.md`): the top in quaternion coordinates
//! (`kanegen_codegen::sliding::model_on_with(.., Orientation::Quaternion)`),
//! sliding on the flat surface under the smooth friction law
//! (`kanegen_runtime::friction`), for I1/I3 = 0.9 (inside 1 − α < I1/I3 <
//! 1 + α, α = 0.2), 0.7 (below) and 1.4 (above): tilt, energy and Jellett's
//! quantity against time. Run with
//! `cargo run --example tippe_top -- [MU [V_EPS [DURATION [PREFIX]]]]`
//! (the friction coefficient, the slip speed in cm/s below which friction
//! fades out, seconds; PREFIX writes PREFIX_tilt.png, PREFIX_energy.png and
//! PREFIX_jellett.png).

use kanegen::plot::{Series, SeriesKind, time_series};
use kanegen_codegen::sliding;
use kanegen_codegen::top::Orientation;
use kanegen_runtime::driver::{DriveConfig, SystemRun, simulate_system};
use kanegen_runtime::friction::{SmoothFriction, SmoothSliding};
use kanegen_runtime::integrate::{Method, Output};
use kanegen_runtime::orientation::{sliding_to_quaternion, tilt_deg};
use kanegen_runtime::{System, TapeSystem, TopParams};

/// The ratios I1/I3 run.
const RATIOS: [f64; 3] = [0.9, 0.7, 1.4];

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
    let (mu, v_eps, duration) = (num(0, 0.2), num(1, 1.0), num(2, 10.0));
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
    let mut curves: Vec<[Vec<(f64, f64)>; 3]> = Vec::new();
    for ratio in RATIOS {
        let p = TopParams {
            m: 15.0,
            g: 981.0,
            r1: 1.5,
            r2: -0.3,
            i1: ratio * 13.5,
            i3: 13.5,
        };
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
        let last = rows.last().expect("rows");
        let t150 = rows.iter().find(|r| r.1 > 150.0).map(|r| r.0);
        println!(
            "I1/I3 = {ratio}, mu = {mu}, v_eps = {v_eps}: tilt {:.2} -> {:.2} deg (first above 150 deg at {t150:?} s), energy {e0:.1} -> {:.1} erg, J0 = {j0:.6}, |dJ/J0| <= {dj:.2e}",
            rows[0].1, last.1, last.2
        );
        curves.push([
            rows.iter().map(|r| (r.0, r.1)).collect(),
            rows.iter().map(|r| (r.0, r.2)).collect(),
            rows.iter().map(|r| (r.0, (r.3 - j0) / j0)).collect(),
        ]);
    }
    let Some(prefix) = args.get(3) else { return };
    let labels: Vec<String> = RATIOS.iter().map(|r| format!("I1/I3 = {r}")).collect();
    let figs = [
        ("tilt", "tilt of the symmetry axis (deg)"),
        ("energy", "energy (erg)"),
        ("jellett", "(J - J0)/J0"),
    ];
    for (k, (name, y_label)) in figs.iter().enumerate() {
        let series: Vec<Series> = curves
            .iter()
            .zip(&labels)
            .map(|(c, l)| Series {
                label: l,
                points: &c[k],
                kind: SeriesKind::Line,
            })
            .collect();
        let path = format!("{prefix}_{name}.png");
        let title = format!("tippe top (alpha = 0.2, mu = {mu}, v_eps = {v_eps} cm/s): {name}");
        if let Err(e) = time_series(
            std::path::Path::new(&path),
            &title,
            "t (s)",
            y_label,
            &series,
            None,
        ) {
            eprintln!("tippe_top: {e}");
            std::process::exit(2);
        }
    }
}
