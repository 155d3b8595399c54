//! The interactive 3D view of a run (`kanegen view`, `simulate --view`):
//! one self-contained HTML file with three.js (vendored, pinned:
//! `assets/vendor/three/VERSION.md`) and the scene inlined.
//!
//! The scene is computed here from a run's CSV (the text `simulate` writes,
//! so `simulate --view` and `view run.csv` give the same file byte for byte)
//! and the model the run used:
//!
//! - the top (in the paper's angles or, `--orientation quaternion`, in
//!   Euler parameters; a tippe top, r2 < 0, drawn as a ball with a stem):
//!   the surface the tip rolls on, the top's pose and the contact
//!   point. The model's h(x, y) is the height of the tip centre R (eq. 4:
//!   R = (q1, q2, h(q1, q2))); the tip of radius r1 touches the surface at
//!   P = R − r1 n (eqs. 2-3, 8), so the mesh drawn is that surface, the
//!   points (x, y, h) − r1 n(x, y) of a grid, with h, ∂h/∂x, ∂h/∂y from the
//!   model's own `surface`. The body's orientation is C_E = R1(q3) R2(q4)
//!   R3(q5) (the paper's 1-2-3 rotations), computed in the page from the
//!   interpolated angles; its mass centre is r2 along e3 from R. Only r1
//!   and r2 are the model's: the cone, disc and handle are drawn to a disc
//!   radius √(2 I3 / m) (a uniform disc of the top's axial inertia). The
//!   points and the frame come from the library (`kanegen_runtime::pose`);
//!   this module only lays them out for the page.
//! - `pendulum:N`: the cart at q0 on its rail and each bob at the previous
//!   end plus l_i (sin q_i, −cos q_i), the links as cylinders.
//! - `rolling_disk`: the disk (a rim, a face and a spoke so the spin
//!   shows) posed by its rotations q1 (n3), q2 (a1), q3 (b2), its contact
//!   at (q4, q5, 0) on the ground and its centre r b3 above it.
//! - `rattleback`, `rattleback:paraboloid`: the hull (the lower half of the
//!   ellipsoid, or the paraboloid up to the deck through its centre O),
//!   posed by O and its Euler parameters, on the plane it rolls on, and the
//!   contact point from the model's `contact` output (the model's n3
//!   points down; the page's z is up, a half turn about n1).
//! - any other system: each state as a marker, its height the value over
//!   the largest magnitude that state reaches in the run.
//!
//! A CSV does not say which surface or parameters made it; the caller
//! names them, and they are checked against the run: the top's `energy`
//! column (and every output column of another system) must agree with the
//! model's own value at each row kept, or the view is refused.
//!
//! Rows closer than [`MIN_DT`] to the last kept row are dropped (a 30 s
//! run keeps at most 15,000), and the rows are stored as float32 in base64.

use std::fmt::Write as _;

use kanegen_runtime::{TopModel, TopParams};

use crate::cmd::system::Values;
use kanegen_systems::Resolved;

/// three.js r170, `build/three.module.min.js`.
const THREE_JS: &str = include_str!("../assets/vendor/three/three.module.min.js");
/// three.js r170, `examples/jsm/controls/OrbitControls.js`.
const ORBIT_JS: &str = include_str!("../assets/vendor/three/OrbitControls.js");
/// The page's own script.
const APP_JS: &str = include_str!("../assets/view/view.js");
/// The page, with `@TITLE@`, `@SCENE@`, `@THREE@`, `@ORBIT@`, `@APP@`.
const TEMPLATE: &str = include_str!("../assets/view/view.html");

/// Smallest time between two rows kept, s.
pub const MIN_DT: f64 = 0.002;
/// Most rows kept (a longer run keeps rows further apart).
pub const MAX_FRAMES: usize = 100_000;
/// Grid points along each side of the top's surface mesh.
pub const SURFACE_GRID: usize = 128;

/// What made the run: the model and the settings the CSV does not record.
pub enum Source<'a> {
    /// The paper's top.
    Top {
        /// The surface's model.
        model: &'a dyn TopModel,
        /// The surface as given (for the title).
        surface: &'a str,
        /// Parameters.
        params: TopParams,
        /// The torque band r3 < r < r4 of a powered run.
        band: Option<(f64, f64)>,
        /// Static friction coefficient: rows with Ff/Fn above it (or Fn ≤ 0)
        /// are drawn as slip.
        mu_s: f64,
        /// A run in quaternion coordinates (`--orientation quaternion`):
        /// its models, whose energy the rows are checked against; `None`
        /// for the paper's angles.
        quaternion: Option<QuaternionTop<'a>>,
        /// The sliding top in the paper's angles, for a run under the
        /// smooth law (`--friction smooth`): its rows' energy is the
        /// sliding model's (q1..q5, u1..u5), not the rolling one's.
        sliding: Option<&'a dyn kanegen_runtime::System<10>>,
    },
    /// Any other built-in system.
    System {
        /// The system.
        system: &'a Resolved,
        /// Parameters and constant inputs.
        values: &'a Values,
    },
}

/// The top in quaternion coordinates, as `kanegen simulate --orientation
/// quaternion` runs it on the surface: the rolling model (state
/// [`ROLLING_QUATERNION_STATE`](kanegen_runtime::coulomb::ROLLING_QUATERNION_STATE))
/// and the sliding one (with u1, u2: the smooth law's and the exact law's
/// rows, which while rolling carry the rolling constraint's u1, u2, so its
/// energy is the top's at every row).
#[derive(Clone, Copy)]
pub struct QuaternionTop<'a> {
    /// The rolling top, q1, q2, e0..e3, w1..w3.
    pub rolling: &'a dyn kanegen_runtime::System<9>,
    /// The sliding top, q1, q2, e0..e3, u1, u2, w1..w3.
    pub sliding: &'a dyn kanegen_runtime::System<11>,
}

impl QuaternionTop<'_> {
    /// The model's `energy` output at the state `x` (9 or 11 numbers).
    fn energy(&self, x: &[f64], p: &TopParams) -> Result<f64, String> {
        fn of<const N: usize>(
            s: &dyn kanegen_runtime::System<N>,
            x: &[f64],
            p: &TopParams,
        ) -> Result<f64, String> {
            let info = s.info();
            let k = info
                .output_index("energy")
                .ok_or("the quaternion top has no energy output")?;
            let xs: [f64; N] = x.try_into().map_err(|_| "a state of the wrong size")?;
            let inputs = vec![0.0; info.inputs.len()];
            let mut o = [f64::NAN];
            s.output(k, &xs, &p.as_array(), &inputs, &mut o);
            Ok(o[0])
        }
        match x.len() {
            9 => of(self.rolling, x, p),
            _ => of(self.sliding, x, p),
        }
    }
}

/// The `energy` output of the sliding top in the paper's angles at `x`.
fn sliding_energy(
    s: &dyn kanegen_runtime::System<10>,
    x: &[f64; 10],
    p: &TopParams,
) -> Result<f64, String> {
    let info = s.info();
    let k = info
        .output_index("energy")
        .ok_or("the sliding top has no energy output")?;
    let inputs = vec![0.0; info.inputs.len()];
    let mut o = [f64::NAN];
    s.output(k, x, &p.as_array(), &inputs, &mut o);
    Ok(o[0])
}

/// A run's CSV: the header's names and the rows (an empty field is NaN);
/// `#` lines are skipped.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// Column names.
    pub columns: Vec<String>,
    /// Rows, each as long as `columns`.
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// The index of a column.
    pub fn col(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }
}

/// Parses a run's CSV.
pub fn parse_csv(text: &str) -> Result<Table, String> {
    let mut r = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .has_headers(true)
        .from_reader(text.as_bytes());
    let columns: Vec<String> = r
        .headers()
        .map_err(|e| format!("cannot read the CSV header: {e}"))?
        .iter()
        .map(|s| s.trim().to_string())
        .collect();
    if columns.first().map(String::as_str) != Some("t") {
        return Err("not a kanegen run: the CSV header does not start with `t`".into());
    }
    let mut rows = Vec::new();
    for (k, rec) in r.records().enumerate() {
        let rec = rec.map_err(|e| format!("CSV row {}: {e}", k + 1))?;
        if rec.len() != columns.len() {
            return Err(format!(
                "CSV row {}: {} fields, the header has {}",
                k + 1,
                rec.len(),
                columns.len()
            ));
        }
        let row = rec
            .iter()
            .map(|f| {
                let f = f.trim();
                if f.is_empty() {
                    Ok(f64::NAN)
                } else {
                    f.parse::<f64>()
                        .map_err(|_| format!("CSV row {}: `{f}` is not a number", k + 1))
                }
            })
            .collect::<Result<Vec<f64>, String>>()?;
        if !row[0].is_finite() || rows.last().is_some_and(|p: &Vec<f64>| row[0] < p[0]) {
            return Err(format!(
                "CSV row {}: the times must be finite and increasing",
                k + 1
            ));
        }
        rows.push(row);
    }
    if rows.is_empty() {
        return Err("the CSV has no rows".into());
    }
    Ok(Table { columns, rows })
}

/// The rows kept: the first, then each at least `MIN_DT` (or duration /
/// `MAX_FRAMES`) after the last kept, and the last.
pub fn decimate(times: &[f64]) -> Vec<usize> {
    let (Some(&first), Some(&last)) = (times.first(), times.last()) else {
        return Vec::new();
    };
    let dt = MIN_DT.max((last - first) / MAX_FRAMES as f64);
    let mut keep = vec![0];
    let mut t_kept = first;
    for (i, &t) in times.iter().enumerate().skip(1) {
        if t - t_kept >= dt || i + 1 == times.len() {
            if t == t_kept {
                // a repeated time (an event row): keep one
                continue;
            }
            keep.push(i);
            t_kept = t;
        }
    }
    keep
}

/// A surface mesh: `nx × ny` points, row by row (x fastest).
#[derive(Clone, Debug)]
pub struct Mesh {
    /// Points along x.
    pub nx: usize,
    /// Points along y.
    pub ny: usize,
    /// The points (NaN where the surface is not defined).
    pub points: Vec<[f32; 3]>,
}

/// The scene the page draws.
#[derive(Clone, Debug)]
pub struct Scene {
    /// `top`, `pendulum`, `disk` or `generic`.
    pub kind: &'static str,
    /// The page title.
    pub title: String,
    /// Channel names of a frame.
    pub channels: Vec<String>,
    /// Frames, each `channels.len()` values.
    pub frames: Vec<Vec<f32>>,
    /// The top's surface.
    pub surface: Option<Mesh>,
    /// Per frame: 0 rolling, 1 in the torque band, 2 slip (the top).
    pub phase: Option<Vec<u8>>,
    /// Everything else the page reads (sizes, camera, readout, legend).
    pub extra: serde_json::Map<String, serde_json::Value>,
}

impl Scene {
    /// The values of channel `name` over the frames.
    pub fn channel(&self, name: &str) -> Option<Vec<f32>> {
        let k = self.channels.iter().position(|c| c == name)?;
        Some(self.frames.iter().map(|f| f[k]).collect())
    }
}

pub use kanegen_runtime::pose::{contact_point, normal, orientation};

fn need(t: &Table, names: &[String]) -> Result<Vec<usize>, String> {
    names
        .iter()
        .map(|n| {
            t.col(n).ok_or_else(|| {
                format!(
                    "the CSV has no column `{n}` (its header: {}); is it a run of this system?",
                    t.columns.join(",")
                )
            })
        })
        .collect()
}

/// Relative agreement used for the consistency checks.
const AGREE: f64 = 1e-7;

fn agrees(a: f64, b: f64) -> bool {
    (a - b).abs() <= AGREE * a.abs().max(b.abs()).max(1.0)
}

/// The scene of a run.
pub fn scene(csv_text: &str, src: &Source) -> Result<Scene, String> {
    let table = parse_csv(csv_text)?;
    let times: Vec<f64> = table.rows.iter().map(|r| r[0]).collect();
    let keep = decimate(&times);
    match src {
        Source::Top {
            model,
            surface,
            params,
            band,
            mu_s,
            quaternion,
            sliding,
        } => top_scene(
            &table,
            &keep,
            (*model, surface),
            params,
            *band,
            *mu_s,
            (quaternion.as_ref(), *sliding),
        ),
        Source::System { system, values } => system_scene(&table, &keep, system, values),
    }
}

fn num(v: f64) -> serde_json::Value {
    serde_json::Number::from_f64(v).map_or(serde_json::Value::Null, serde_json::Value::Number)
}

fn readout(label: &str, channel: &str, unit: &str, scale: f64, digits: u32) -> serde_json::Value {
    serde_json::json!({"label": label, "channel": channel, "unit": unit, "scale": num(scale), "digits": digits})
}

/// The top's scene: the surface, the top posed at each row and its
/// contact. In the paper's angles the state is q1..q5, u3..u5 (the
/// orientation drawn from q3, q4, q5); in quaternion coordinates (`quaternion`)
/// q1, q2, e0..e3, [u1, u2,] w1..w3, the orientation drawn from the Euler
/// parameters (channels qw, qx, qy, qz, kept on one hemisphere from frame
/// to frame so that the page's normalised interpolation takes the short
/// way) and every row's energy checked against the model's.
fn top_scene(
    table: &Table,
    keep: &[usize],
    (model, surface): (&dyn TopModel, &str),
    p: &TopParams,
    band: Option<(f64, f64)>,
    mu_s: f64,
    (quaternion, smooth): (
        Option<&QuaternionTop>,
        Option<&dyn kanegen_runtime::System<10>>,
    ),
) -> Result<Scene, String> {
    // the smooth law in the paper's angles: q1..q5, u1..u5 and no
    // `sliding` column (every row slides a little)
    let smooth = smooth.filter(|_| {
        quaternion.is_none() && table.col("u1").is_some() && table.col("sliding").is_none()
    });
    let ku = match smooth {
        Some(_) => need(table, &["u1".to_string(), "u2".to_string()])?,
        None => Vec::new(),
    };
    use kanegen_runtime::coulomb::{ROLLING_QUATERNION_STATE, SLIDING_QUATERNION_STATE};
    let state: Vec<String> = match quaternion {
        None => ["q1", "q2", "q3", "q4", "q5", "u3", "u4", "u5"].to_vec(),
        Some(_) if table.col("u1").is_some() => SLIDING_QUATERNION_STATE.to_vec(),
        Some(_) => ROLLING_QUATERNION_STATE.to_vec(),
    }
    .into_iter()
    .map(String::from)
    .collect();
    let ks = need(table, &state)?;
    let mut last_q = [1.0, 0.0, 0.0, 0.0];
    let (kfn, kff, ke) = (table.col("fn"), table.col("ff"), table.col("energy"));
    // a run with `--contact coulomb` says where it slides
    let ksl = table.col("sliding");
    let mut frames = Vec::with_capacity(keep.len());
    let mut phase = Vec::with_capacity(keep.len());
    // rows whose energy was checked, and rows where it could be
    let (mut checked, mut rolling) = (0usize, 0usize);
    for &i in keep {
        let row = &table.rows[i];
        let xs: Vec<f64> = ks.iter().map(|&k| row[k]).collect();
        if xs.iter().any(|v| !v.is_finite()) {
            return Err(format!("CSV row {}: the state is not finite", i + 1));
        }
        let sliding = ksl.is_some_and(|k| row[k] == 1.0);
        rolling += usize::from(!sliding || quaternion.is_some());
        // in the paper's angles, while sliding, u1 and u2 are free: the
        // rolling energy is not it (the quaternion rows carry them)
        if let Some(ke) = ke
            && row[ke].is_finite()
            && (!sliding || quaternion.is_some())
        {
            checked += 1;
            let e = match (quaternion, smooth) {
                (Some(qt), _) => qt.energy(&xs, p)?,
                (None, Some(sl)) => {
                    // q1..q5, u1, u2, u3..u5
                    let x10: [f64; 10] = std::array::from_fn(|k| match k {
                        0..5 => xs[k],
                        5 | 6 => row[ku[k - 5]],
                        _ => xs[k - 2],
                    });
                    sliding_energy(sl, &x10, p)?
                }
                (None, None) => model.energy(&std::array::from_fn(|k| xs[k]), p),
            };
            if !agrees(e, row[ke]) {
                return Err(format!(
                    "the CSV's energy at t = {} is {}, but the top on --surface {} with these parameters has {e}: give the run's --surface and --param{}",
                    row[0],
                    row[ke],
                    surface.chars().take(40).collect::<String>(),
                    if quaternion.is_none()
                        && smooth.is_none()
                        && table.col("u1").is_some()
                        && table.col("sliding").is_none()
                    {
                        " (a run of the smooth law: and --contact coulomb --friction smooth)"
                    } else {
                        ""
                    }
                ));
            }
        }
        // the tip centre's height, the orientation's channels (q3, q4, q5
        // or the quaternion), the speeds, the contact point and the tilt
        let (z, orient, speeds, pc, tilt) = match quaternion {
            None => {
                let x: [f64; 8] = std::array::from_fn(|k| xs[k]);
                let pose = kanegen_runtime::pose::pose(model, p, &x);
                (
                    pose.tip[2],
                    vec![x[2], x[3], x[4]],
                    [x[5], x[6], x[7]],
                    pose.contact,
                    pose.tilt,
                )
            }
            Some(_) => {
                let e = [xs[2], xs[3], xs[4], xs[5]];
                let c = kanegen_runtime::orientation::direction_cosines(&e)
                    .ok_or(format!("CSV row {}: the Euler parameters are zero", i + 1))?;
                let n = e.iter().map(|v| v * v).sum::<f64>().sqrt();
                let mut q = e.map(|v| v / n);
                if q.iter().zip(&last_q).map(|(u, v)| u * v).sum::<f64>() < 0.0 {
                    q = q.map(|v| -v);
                }
                last_q = q;
                let w = xs.len() - 3;
                (
                    model.surface(xs[0], xs[1]).h,
                    q.to_vec(),
                    [xs[w], xs[w + 1], xs[w + 2]],
                    contact_point(model, p.r1, xs[0], xs[1]),
                    c[2][2].clamp(-1.0, 1.0).acos(),
                )
            }
        };
        let x = [xs[0], xs[1]];
        let (fnv, ffv) = (
            kfn.map_or(f64::NAN, |k| row[k]),
            kff.map_or(f64::NAN, |k| row[k]),
        );
        let ratio = if fnv > 0.0 { ffv / fnv } else { f64::NAN };
        let slip = match ksl {
            Some(_) => sliding || fnv <= 0.0,
            None => fnv.is_finite() && (fnv <= 0.0 || ratio > mu_s),
        };
        let r = x[0].hypot(x[1]);
        let in_band = band.is_some_and(|(r3, r4)| r > r3 && r < r4);
        phase.push(if slip {
            2
        } else if in_band {
            1
        } else {
            0
        });
        frames.push(
            [row[0], x[0], x[1], z]
                .into_iter()
                .chain(orient)
                .chain(speeds)
                .chain(pc)
                .chain([tilt, ratio])
                .map(|v| v as f32)
                .collect(),
        );
    }
    // without a single energy to compare, any --surface would be drawn
    if checked == 0 && rolling > 0 {
        return Err(
            "the CSV has no energy values (its `energy` column is missing or empty): the run's --surface and --param cannot be checked against it".into(),
        );
    }
    let channels: Vec<String> = match quaternion {
        None => [
            "t", "q1", "q2", "z", "q3", "q4", "q5", "u3", "u4", "u5", "px", "py", "pz", "tilt",
            "ffn",
        ]
        .to_vec(),
        Some(_) => [
            "t", "q1", "q2", "z", "qw", "qx", "qy", "qz", "w1", "w2", "w3", "px", "py", "pz",
            "tilt", "ffn",
        ]
        .to_vec(),
    }
    .into_iter()
    .map(String::from)
    .collect();
    // the mesh: a square over the path of R with a margin
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for row in &table.rows {
        let (x, y) = (row[ks[0]], row[ks[1]]);
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let half = (0.65 * (x1 - x0).max(y1 - y0)).max(1.5) + 0.5;
    let n = SURFACE_GRID;
    let mut points = Vec::with_capacity(n * n);
    for j in 0..n {
        for i in 0..n {
            let x = cx - half + 2.0 * half * i as f64 / (n - 1) as f64;
            let y = cy - half + 2.0 * half * j as f64 / (n - 1) as f64;
            let s = model.surface(x, y);
            points.push(if s.h.is_finite() {
                contact_point(model, p.r1, x, y).map(|v| v as f32)
            } else {
                [f32::NAN; 3]
            });
        }
    }
    let hc = model.surface(cx, cy).h;
    let radius = (2.0 * p.i3 / p.m).sqrt();
    let mut legend =
        vec![serde_json::json!({"color": "#f2f2f2", "label": "path of the contact point P"})];
    if let Some((r3, r4)) = band {
        legend.push(serde_json::json!({"color": "#ffa229", "label": format!("torque band {r3} < r < {r4} cm (path; tinted on the surface)")}));
    }
    if phase.contains(&2) {
        let label = if ksl.is_some() {
            "sliding (Coulomb friction) or Fn <= 0".to_string()
        } else {
            format!("Ff/Fn > mu_s = {mu_s} or Fn <= 0 (slip)")
        };
        legend.push(serde_json::json!({"color": "#ff3b3b", "label": label}));
    }
    let deg = 180.0 / std::f64::consts::PI;
    let mut extra = serde_json::Map::new();
    extra.insert("up".into(), serde_json::json!([0, 0, 1]));
    extra.insert(
        "focus".into(),
        serde_json::json!([num(cx), num(cy), num(if hc.is_finite() { hc } else { 0.0 })]),
    );
    extra.insert("view_dir".into(), serde_json::json!([0.55, -1.0, 0.75]));
    extra.insert("extent".into(), num(half));
    extra.insert(
        "top".into(),
        serde_json::json!({
            "r1": num(p.r1), "r2": num(p.r2), "radius": num(radius),
            "thickness": num(0.35 * radius), "handle": num(0.6 * radius),
            "quaternion": quaternion.is_some(),
        }),
    );
    let readouts = match quaternion {
        None => serde_json::json!([
            readout("q1", "q1", "cm", 1.0, 4),
            readout("q2", "q2", "cm", 1.0, 4),
            readout("q3", "q3", "deg", deg, 3),
            readout("q4", "q4", "deg", deg, 3),
            readout("tilt", "tilt", "deg", deg, 3),
            readout("u5", "u5", "rad/s", 1.0, 2),
            readout("Ff/Fn", "ffn", "", 1.0, 4),
        ]),
        Some(_) => serde_json::json!([
            readout("q1", "q1", "cm", 1.0, 4),
            readout("q2", "q2", "cm", 1.0, 4),
            readout("tilt", "tilt", "deg", deg, 3),
            readout("w3", "w3", "rad/s", 1.0, 2),
            readout("Ff/Fn", "ffn", "", 1.0, 4),
        ]),
    };
    extra.insert("readout".into(), readouts);
    extra.insert(
        "trail".into(),
        serde_json::json!({"channels": ["px", "py", "pz"], "phase": base64(&phase)}),
    );
    extra.insert(
        "band".into(),
        band.map_or(serde_json::Value::Null, |(r3, r4)| {
            serde_json::json!([num(r3), num(r4)])
        }),
    );
    extra.insert("legend".into(), serde_json::Value::Array(legend));
    let last = table.rows.last().map_or(0.0, |r| r[0]);
    Ok(Scene {
        kind: "top",
        title: format!(
            "kanegen view: top on {}{}{}, {last:.1} s",
            surface.chars().take(60).collect::<String>(),
            if band.is_some() { ", powered" } else { "" },
            if quaternion.is_some() {
                ", quaternion coordinates"
            } else {
                ""
            }
        ),
        channels,
        frames,
        surface: Some(Mesh {
            nx: n,
            ny: n,
            points,
        }),
        phase: Some(phase),
        extra,
    })
}

fn system_scene(
    table: &Table,
    keep: &[usize],
    r: &Resolved,
    values: &Values,
) -> Result<Scene, String> {
    let info = r.info();
    let ks = need(table, &info.state)?;
    let outs = info.output_columns();
    // a rattleback's Coulomb run (`simulate --system rattleback --contact
    // coulomb`): its rows carry the sliding model's state, whose e, x, y, w
    // are the rolling model's, and of the rolling model's outputs what the
    // run writes; while sliding (its `sliding` column) vx, vy are free, so
    // the rolling energy is not the row's
    let coulomb = rattleback_surface(&r.name).and(table.col("sliding"));
    let ko: Vec<Option<usize>> = match coulomb {
        Some(_) => outs.iter().map(|n| table.col(n)).collect(),
        None => need(table, &outs)?.into_iter().map(Some).collect(),
    };
    let mut frames = Vec::with_capacity(keep.len());
    let mut energies = 0usize;
    for &i in keep {
        let row = &table.rows[i];
        let x: Vec<f64> = ks.iter().map(|&k| row[k]).collect();
        if x.iter().any(|v| !v.is_finite()) {
            return Err(format!("CSV row {}: the state is not finite", i + 1));
        }
        let y = outputs(r, &x, values);
        let sliding = coulomb.is_some_and(|k| row[k] == 1.0);
        for (k, (c, v)) in ko.iter().zip(&y).enumerate() {
            let Some(c) = *c else { continue };
            if outs[k] == "energy" {
                if sliding {
                    continue;
                }
                energies += usize::from(row[c].is_finite());
            }
            if row[c].is_finite() && !agrees(*v, row[c]) {
                return Err(format!(
                    "the CSV's {} at t = {} is {}, but {} with these parameters gives {v}: give the run's --system and --param",
                    outs[k], row[0], row[c], r.name
                ));
            }
        }
        let mut f = vec![row[0] as f32];
        f.extend(x.iter().map(|v| *v as f32));
        frames.push(f);
    }
    // a Coulomb run's parameters are checked by the energy of its rolling rows
    if coulomb.is_some() && energies == 0 {
        return Err(
            "the CSV has no rolling row with an energy value: the run's --param cannot be checked against it".into(),
        );
    }
    let mut channels = vec!["t".to_string()];
    channels.extend(info.state.iter().cloned());
    let mut extra = serde_json::Map::new();
    extra.insert("up".into(), serde_json::json!([0, 1, 0]));
    extra.insert("legend".into(), serde_json::json!([]));
    let mut readouts = Vec::new();
    let pendulum_n = r
        .name
        .strip_prefix("pendulum:")
        .and_then(|n| n.parse::<usize>().ok());
    let kind = if let Some(n) = pendulum_n {
        let lengths: Vec<f64> = (1..=n)
            .map(|i| info.param_index(&format!("l{i}")).map(|k| values.params[k]))
            .collect::<Option<Vec<f64>>>()
            .ok_or("the pendulum has no lengths l1..lN")?;
        let total: f64 = lengths.iter().sum();
        // the joints over the run, for the camera and the rail
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, 0.0f64, 0.0f64);
        let (mut c0, mut c1) = (f64::MAX, f64::MIN);
        for &i in keep {
            let row = &table.rows[i];
            let (mut x, mut y) = (row[ks[0]], 0.0);
            c0 = c0.min(x);
            c1 = c1.max(x);
            for (k, l) in lengths.iter().enumerate() {
                let q = row[ks[k + 1]];
                x += l * q.sin();
                y -= l * q.cos();
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
        x0 = x0.min(c0);
        x1 = x1.max(c1);
        let half = (0.5 * (x1 - x0).max(y1 - y0)).max(total) * 0.75;
        extra.insert(
            "focus".into(),
            serde_json::json!([num((x0 + x1) / 2.0), num((y0 + y1) / 2.0), 0]),
        );
        extra.insert("view_dir".into(), serde_json::json!([0.3, 0.25, 1.0]));
        extra.insert("extent".into(), num(half));
        extra.insert(
            "pendulum".into(),
            serde_json::json!({
                "lengths": lengths.iter().map(|l| num(*l)).collect::<Vec<_>>(),
                "rail": [num(c0 - 0.4 * total), num(c1 + 0.4 * total)],
            }),
        );
        // the last bob's path
        for f in &mut frames {
            let (mut x, mut y) = (f64::from(f[1]), 0.0);
            for (k, l) in lengths.iter().enumerate() {
                let q = f64::from(f[2 + k]);
                x += l * q.sin();
                y -= l * q.cos();
            }
            f.extend([x as f32, y as f32, 0.0]);
        }
        channels.extend(["bx", "by", "bz"].map(String::from));
        extra.insert(
            "trail".into(),
            serde_json::json!({"channels": ["bx", "by", "bz"], "phase": null}),
        );
        extra.insert(
            "legend".into(),
            serde_json::json!([{"color": "#f2f2f2", "label": format!("path of bob {n}")}]),
        );
        readouts.push(readout("q0", "q0", "m", 1.0, 4));
        for i in 1..=n.min(4) {
            let q = format!("q{i}");
            readouts.push(readout(&q, &q, "deg", 180.0 / std::f64::consts::PI, 2));
        }
        "pendulum"
    } else if r.name == "rolling_disk" {
        disk_scene(
            &info,
            values,
            &mut channels,
            &mut frames,
            &mut extra,
            &mut readouts,
        )?;
        "disk"
    } else if let Some(surface) = rattleback_surface(&r.name) {
        rattleback_scene(
            (table, keep, &ks),
            r,
            values,
            surface,
            (&mut channels, &mut frames),
            &mut extra,
            &mut readouts,
        )?;
        "rattleback"
    } else {
        let names = info.state.clone();
        let scales: Vec<f64> = (0..names.len())
            .map(|k| {
                let m = frames
                    .iter()
                    .map(|f| f64::from(f[1 + k]).abs())
                    .fold(0.0, f64::max);
                if m > 0.0 { m } else { 1.0 }
            })
            .collect();
        let spacing = 0.6;
        let width = spacing * (names.len().max(1) - 1) as f64;
        extra.insert("focus".into(), serde_json::json!([num(width / 2.0), 0, 0]));
        extra.insert("view_dir".into(), serde_json::json!([0.0, 0.35, 1.0]));
        extra.insert("extent".into(), num((width / 2.0 + 0.5).max(1.2)));
        extra.insert(
            "generic".into(),
            serde_json::json!({"names": names, "scales": scales.iter().map(|s| num(*s)).collect::<Vec<_>>(), "spacing": spacing}),
        );
        extra.insert("trail".into(), serde_json::Value::Null);
        extra.insert(
            "legend".into(),
            serde_json::json!([{"color": "#8a8f99", "label": format!("{}: each state over its largest magnitude in the run ({})", r.name, info.state.join(" "))}]),
        );
        for s in info.state.iter().take(6) {
            readouts.push(readout(s, s, "", 1.0, 4));
        }
        "generic"
    };
    extra.insert("readout".into(), serde_json::Value::Array(readouts));
    let last = table.rows.last().map_or(0.0, |r| r[0]);
    Ok(Scene {
        kind,
        title: format!("kanegen view: {}, {last:.1} s", r.name),
        channels,
        frames,
        surface: None,
        phase: None,
        extra,
    })
}

/// The body surface of a built-in rattleback's name, `None` for any other
/// system.
fn rattleback_surface(name: &str) -> Option<&'static str> {
    match name {
        "rattleback" => Some("ellipsoid"),
        "rattleback:paraboloid" => Some("paraboloid"),
        _ => None,
    }
}

/// The rattleback (`kanegen_codegen::rattleback`, either body surface) on
/// its plane. The model's N has n3 **down**; the page's z is up, so the
/// scene is N turned a half turn about n1: view = D N with D = diag(1, −1,
/// −1), a rotation, and the body's orientation in the view is D C (C from
/// the Euler parameters, [`orientation::direction_cosines`]), whose
/// quaternion is (0, 1, 0, 0) ⊗ e = (−e1, e0, −e3, e2), kept on one
/// hemisphere from frame to frame so that the page's interpolation between
/// frames (normalised) takes the short way. From the model's own `contact`
/// output p (the contact point from the ellipsoid's centre O on the body's
/// axes) and G = (x, y) horizontally: r_PG = (−p1, −p2, h − p3) on the
/// body, P on the plane, G's depth (C r_PG)·n3, O = G − h b3. Adds the body
/// centre (ox, oy, oz), its quaternion (qw, qx, qy, qz), the contact point
/// (cx, cy, cz), the spin and the tilt (the angle between b3 and the
/// downward vertical, degrees) to the frames.
fn rattleback_scene(
    (table, keep, ks): (&Table, &[usize], &[usize]),
    r: &Resolved,
    values: &Values,
    surface: &'static str,
    (channels, frames): (&mut Vec<String>, &mut [Vec<f32>]),
    extra: &mut serde_json::Map<String, serde_json::Value>,
    readouts: &mut Vec<serde_json::Value>,
) -> Result<(), String> {
    use kanegen_runtime::orientation;
    let info = r.info();
    let par = |n: &str| {
        info.param_index(n)
            .map(|k| values.params[k])
            .ok_or(format!("the rattleback has no parameter {n}"))
    };
    let (a, b, c, h) = (par("a")?, par("b")?, par("c")?, par("h")?);
    let off = |n: &str| {
        info.output_offset(n)
            .ok_or(format!("the rattleback has no output {n}"))
    };
    let (kp, ksp) = (off("contact")?, off("spin")?);
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    let mut last = [1.0, 0.0, 0.0, 0.0];
    for (f, &i) in frames.iter_mut().zip(keep) {
        let row = &table.rows[i];
        let x: Vec<f64> = ks.iter().map(|&k| row[k]).collect();
        let e = [x[0], x[1], x[2], x[3]];
        let cm = orientation::direction_cosines(&e)
            .ok_or(format!("CSV row {}: the Euler parameters are zero", i + 1))?;
        let y = outputs(r, &x, values);
        let p = [y[kp], y[kp + 1], y[kp + 2]];
        let rpg = [-p[0], -p[1], h - p[2]];
        let rn: [f64; 3] = std::array::from_fn(|k| (0..3).map(|j| cm[k][j] * rpg[j]).sum());
        // G on N: (x, y, depth); P = G − r_PG on the plane n3 = 0
        let g = [x[4], x[5], rn[2]];
        let pn = [g[0] - rn[0], g[1] - rn[1], 0.0];
        let on: [f64; 3] = std::array::from_fn(|k| g[k] - h * cm[k][2]);
        // the view: y and z turned over
        let flip = |v: [f64; 3]| [v[0], -v[1], -v[2]];
        let (ov, pv) = (flip(on), flip(pn));
        let n = e.iter().map(|v| v * v).sum::<f64>().sqrt();
        let mut q = [-e[1] / n, e[0] / n, -e[3] / n, e[2] / n];
        if q.iter().zip(&last).map(|(u, v)| u * v).sum::<f64>() < 0.0 {
            q = q.map(|v| -v);
        }
        last = q;
        let tilt = cm[2][2].clamp(-1.0, 1.0).acos().to_degrees();
        x0 = x0.min(pv[0]);
        x1 = x1.max(pv[0]);
        y0 = y0.min(pv[1]);
        y1 = y1.max(pv[1]);
        f.extend(
            ov.into_iter()
                .chain(q)
                .chain(pv)
                .chain([y[ksp], tilt])
                .map(|v| v as f32),
        );
    }
    channels.extend(
        [
            "ox", "oy", "oz", "qw", "qx", "qy", "qz", "cx", "cy", "cz", "spin", "tilt",
        ]
        .map(String::from),
    );
    let half = (0.6 * (x1 - x0).max(y1 - y0)).max(1.6 * a.max(b));
    extra.insert("up".into(), serde_json::json!([0, 0, 1]));
    extra.insert(
        "focus".into(),
        serde_json::json!([num((x0 + x1) / 2.0), num((y0 + y1) / 2.0), num(c)]),
    );
    extra.insert("view_dir".into(), serde_json::json!([0.5, -1.0, 0.6]));
    extra.insert("extent".into(), num(half));
    extra.insert(
        "rattleback".into(),
        serde_json::json!({"a": num(a), "b": num(b), "c": num(c), "h": num(h), "surface": surface}),
    );
    // a Coulomb run's sliding rows, coloured on the path as the top's slip
    let phase: Option<Vec<u8>> = table.col("sliding").map(|k| {
        keep.iter()
            .map(|&i| if table.rows[i][k] == 1.0 { 2 } else { 0 })
            .collect()
    });
    let mut legend =
        vec![serde_json::json!({"color": "#f2f2f2", "label": "path of the contact point"})];
    if phase.as_ref().is_some_and(|p| p.contains(&2)) {
        legend.push(serde_json::json!({"color": "#ff3b3b", "label": "sliding (Coulomb friction)"}));
    }
    extra.insert(
        "trail".into(),
        serde_json::json!({"channels": ["cx", "cy", "cz"], "phase": phase.as_deref().map(base64)}),
    );
    extra.insert("legend".into(), serde_json::Value::Array(legend));
    readouts.push(readout("spin (up)", "spin", "rad/s", 1.0, 3));
    readouts.push(readout("tilt", "tilt", "deg", 1.0, 3));
    readouts.push(readout("x", "x", "m", 1.0, 5));
    readouts.push(readout("y", "y", "m", 1.0, 5));
    Ok(())
}

/// The rolling disk: frames A, B, C by rotations q1 about n3, q2 about
/// a1, q3 about b2 (`kanegen_codegen::systems::rolling_disk`); the contact
/// at (q4, q5, 0), the centre r b3 above it, the axis c2 = b2. Adds the
/// contact (cx, cy, cz) to the frames for the path.
fn disk_scene(
    info: &kanegen_runtime::SystemInfo,
    values: &Values,
    channels: &mut Vec<String>,
    frames: &mut [Vec<f32>],
    extra: &mut serde_json::Map<String, serde_json::Value>,
    readouts: &mut Vec<serde_json::Value>,
) -> Result<(), String> {
    let radius = info
        .param_index("r")
        .map(|k| values.params[k])
        .ok_or("the rolling disk has no radius r")?;
    let (kx, ky) = (1 + 3, 1 + 4);
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for f in frames.iter_mut() {
        let (x, y) = (f64::from(f[kx]), f64::from(f[ky]));
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
        f.extend([f[kx], f[ky], 0.0]);
    }
    channels.extend(["cx", "cy", "cz"].map(String::from));
    let half = (0.6 * (x1 - x0).max(y1 - y0)).max(3.0 * radius);
    extra.insert("up".into(), serde_json::json!([0, 0, 1]));
    extra.insert(
        "focus".into(),
        serde_json::json!([num((x0 + x1) / 2.0), num((y0 + y1) / 2.0), num(radius)]),
    );
    extra.insert("view_dir".into(), serde_json::json!([0.6, -1.0, 0.55]));
    extra.insert("extent".into(), num(half));
    extra.insert("disk".into(), serde_json::json!({"r": num(radius)}));
    extra.insert(
        "trail".into(),
        serde_json::json!({"channels": ["cx", "cy", "cz"], "phase": null}),
    );
    extra.insert(
        "legend".into(),
        serde_json::json!([{"color": "#f2f2f2", "label": "path of the contact point"}]),
    );
    let deg = 180.0 / std::f64::consts::PI;
    readouts.push(readout("heading q1", "q1", "deg", deg, 2));
    readouts.push(readout("lean q2", "q2", "deg", deg, 2));
    readouts.push(readout("spin q3", "q3", "deg", deg, 1));
    readouts.push(readout("q4", "q4", "m", 1.0, 4));
    readouts.push(readout("q5", "q5", "m", 1.0, 4));
    readouts.push(readout("u3", "u3", "rad/s", 1.0, 3));
    Ok(())
}

fn outputs(r: &Resolved, x: &[f64], v: &Values) -> Vec<f64> {
    kanegen_systems::with_system!(&r.system, s, N => {
        let mut xs = [0.0; N];
        xs.copy_from_slice(x);
        let info = s.info();
        let mut all = Vec::new();
        for (k, o) in info.outputs.iter().enumerate() {
            let mut out = vec![0.0; o.len];
            s.output(k, &xs, &v.params, &v.inputs, &mut out);
            all.extend(out);
        }
        all
    })
}

/// Standard base64 with padding.
pub fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let v = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= c.len() {
                s.push(A[((v >> (18 - 6 * k)) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

fn f32_base64<'a>(values: impl IntoIterator<Item = &'a f32>) -> String {
    let bytes: Vec<u8> = values.into_iter().flat_map(|v| v.to_le_bytes()).collect();
    base64(&bytes)
}

fn html_escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            _ => o.push(c),
        }
    }
    o
}

impl Scene {
    /// The scene as the page's JSON (sorted keys; `<` escaped so that no
    /// text in it can close the script element).
    pub fn json(&self) -> String {
        let mut m = self.extra.clone();
        m.insert("kind".into(), self.kind.into());
        m.insert("title".into(), self.title.clone().into());
        m.insert("channels".into(), serde_json::json!(self.channels));
        m.insert("n".into(), self.frames.len().into());
        m.insert(
            "frames".into(),
            f32_base64(self.frames.iter().flatten()).into(),
        );
        if let Some(s) = &self.surface {
            m.insert(
                "surface".into(),
                serde_json::json!({"nx": s.nx, "ny": s.ny, "positions": f32_base64(s.points.iter().flatten())}),
            );
        }
        serde_json::Value::Object(m)
            .to_string()
            .replace('<', "\\u003c")
    }

    /// The self-contained HTML page.
    pub fn html(&self) -> String {
        let mut out = String::with_capacity(THREE_JS.len() + ORBIT_JS.len() + 4096);
        let mut rest = TEMPLATE;
        while let Some(k) = rest.find('@') {
            let (head, tail) = rest.split_at(k);
            out.push_str(head);
            let key = ["@TITLE@", "@SCENE@", "@THREE@", "@ORBIT@", "@APP@"]
                .into_iter()
                .find(|p| tail.starts_with(p));
            match key {
                Some(p) => {
                    match p {
                        "@TITLE@" => out.push_str(&html_escape(&self.title)),
                        "@SCENE@" => out.push_str(&self.json()),
                        "@THREE@" => out.push_str(THREE_JS),
                        "@ORBIT@" => out.push_str(ORBIT_JS),
                        _ => out.push_str(APP_JS),
                    }
                    rest = &tail[p.len()..];
                }
                None => {
                    out.push('@');
                    rest = &tail[1..];
                }
            }
        }
        out.push_str(rest);
        out
    }
}

/// The page for a run.
pub fn html(csv_text: &str, src: &Source) -> Result<String, String> {
    Ok(scene(csv_text, src)?.html())
}

/// Text that would end an inline script early, if any of the inlined
/// scripts holds it (checked by a test: they are inlined as they are).
pub fn script_breakers() -> Vec<&'static str> {
    let mut v = Vec::new();
    for (name, s) in [
        ("three.module.min.js", THREE_JS),
        ("OrbitControls.js", ORBIT_JS),
        ("view.js", APP_JS),
    ] {
        if s.to_ascii_lowercase().contains("</script") {
            v.push(name);
        }
    }
    v
}

/// A summary line for the command's report: frames and size.
pub fn describe(scene: &Scene, bytes: usize) -> String {
    let mut s = String::new();
    let _ = write!(
        s,
        "{} frames, {:.2} MB",
        scene.frames.len(),
        bytes as f64 / 1e6
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc_4648_vectors() {
        for (plain, coded) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(plain.as_bytes()), coded);
        }
        assert_eq!(base64(&[0xff, 0xfe, 0xfd]), "//79");
    }

    #[test]
    fn decimate_keeps_the_ends_and_spaces_the_rest() {
        let t: Vec<f64> = (0..=1000).map(|k| k as f64 * 1e-4).collect();
        let keep = decimate(&t);
        assert_eq!(keep.first(), Some(&0));
        assert_eq!(keep.last(), Some(&1000));
        for w in keep.windows(2).take(keep.len() - 2) {
            assert!(t[w[1]] - t[w[0]] >= MIN_DT - 1e-12);
        }
        assert_eq!(keep.len(), 51);
        // a repeated last time is kept once
        assert_eq!(decimate(&[0.0, 0.0]), vec![0]);
        assert!(decimate(&[]).is_empty());
    }

    #[test]
    fn csv_parsing_refuses_what_is_not_a_run() {
        assert!(parse_csv("t,q1\n0,1\n# event 0,x,y\n0.1,2\n").is_ok());
        assert!(parse_csv("x,q1\n0,1\n").unwrap_err().contains("`t`"));
        assert!(parse_csv("t,q1\n").unwrap_err().contains("no rows"));
        assert!(
            parse_csv("t,q1\n1,1\n0,1\n")
                .unwrap_err()
                .contains("increasing")
        );
        assert!(parse_csv("t,q1\n0,1,2\n").is_err());
        let t = parse_csv("t,q1\n0,\n").unwrap();
        assert!(t.rows[0][1].is_nan());
    }

    #[test]
    fn titles_and_json_cannot_break_the_page() {
        let mut s = Scene {
            kind: "generic",
            title: "</title><script>x</script>".into(),
            channels: vec!["t".into()],
            frames: vec![vec![0.0]],
            surface: None,
            phase: None,
            extra: serde_json::Map::new(),
        };
        s.extra.insert("label".into(), "</script><b>".into());
        let html = s.html();
        assert!(!html.contains("</title><script>x"));
        assert!(!s.json().contains('<'));
        assert_eq!(
            html.matches("</script>").count(),
            TEMPLATE.matches("</script>").count()
        );
    }
}
