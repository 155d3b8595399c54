//! Integration tests of `kanegen::plot`: every figure is rendered to SVG and
//! PNG with synthetic data and the files are checked; the error paths must
//! return `Err` and leave nothing behind.
//!
//! Set `KANEGEN_PLOT_SAMPLES=/some/dir` to get copies of the PNGs there.

use std::fs;
use std::path::{Path, PathBuf};

use kanegen::plot::*;

const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];

/// A fresh, empty directory for one test, removed on drop.
struct TestDir(PathBuf);

impl TestDir {
    fn new(name: &str) -> TestDir {
        let dir =
            std::env::temp_dir().join(format!("kanegen-plot-test-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        TestDir(dir)
    }

    fn path(&self, file: &str) -> PathBuf {
        self.0.join(file)
    }

    /// Names of the files in the directory, sorted.
    fn files(&self) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(&self.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }
}

impl Drop for TestDir {
    fn drop(&mut self) {
        let _ = fs::remove_dir_all(&self.0);
    }
}

fn keep_sample(path: &Path) {
    if let Some(dir) = std::env::var_os("KANEGEN_PLOT_SAMPLES") {
        let dir = PathBuf::from(dir);
        fs::create_dir_all(&dir).unwrap();
        fs::copy(path, dir.join(path.file_name().unwrap())).unwrap();
    }
}

/// The PNG is valid-looking, `w` x `h` and not blank.
fn check_png(path: &Path, w: u32, h: u32) {
    let bytes = fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(bytes.len() > 24, "{}: too short", path.display());
    assert_eq!(bytes[..8], PNG_SIGNATURE, "{}: not a PNG", path.display());
    assert_eq!(&bytes[12..16], b"IHDR", "{}: no IHDR chunk", path.display());
    let width = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let height = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    assert_eq!((width, height), (w, h), "{}: size", path.display());
    assert!(
        bytes.len() > 8 * 1024,
        "{}: only {} bytes, probably blank",
        path.display(),
        bytes.len()
    );
    keep_sample(path);
}

/// The SVG looks like an SVG document and contains every one of `texts`.
fn check_svg(path: &Path, texts: &[&str]) {
    let text = fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let start = text.trim_start();
    assert!(
        start.starts_with("<svg") || start.starts_with("<?xml"),
        "{}: does not start like an SVG: {:?}",
        path.display(),
        &start[..start.len().min(60)]
    );
    assert!(
        text.trim_end().ends_with("</svg>"),
        "{}: no </svg>",
        path.display()
    );
    assert!(
        text.len() > 2048,
        "{}: only {} bytes",
        path.display(),
        text.len()
    );
    assert_eq!(
        text.matches('<').count(),
        text.matches('>').count(),
        "{}: unbalanced tags",
        path.display()
    );
    for t in texts {
        assert!(text.contains(t), "{}: missing text {t:?}", path.display());
    }
}

/// The `font-size` of the `<text>` element whose content is `text`.
fn svg_font_size(svg: &str, text: &str) -> f64 {
    let end = svg
        .find(&format!("\n{text}\n</text>"))
        .or_else(|| svg.find(&format!(">{text}</text>")))
        .unwrap_or_else(|| panic!("no <text> element {text:?}"));
    let start = svg[..end].rfind("<text").unwrap();
    let tag = &svg[start..end];
    let at = tag.find("font-size=\"").unwrap() + "font-size=\"".len();
    let len = tag[at..].find('"').unwrap();
    tag[at..at + len].parse().unwrap()
}

#[test]
fn svg_text_is_large_enough() {
    let dir = TestDir::new("fontsize");
    let pts = rosette(300);
    let series = [Series {
        label: "R",
        points: &pts,
        kind: SeriesKind::Line,
    }];
    let path = dir.path("t.svg");
    trajectory(&path, "Title here", &series, None).unwrap();
    let svg = fs::read_to_string(&path).unwrap();
    assert!(svg_font_size(&svg, "Title here") >= 24.0);
    assert!(svg_font_size(&svg, "x = q1 (cm)") >= 18.0);
    assert!(svg_font_size(&svg, "y = q2 (cm)") >= 18.0);
    let path = dir.path("ts.svg");
    time_series(&path, "TS", "time t (s)", "ratio Ff/Fn", &series, None).unwrap();
    let svg = fs::read_to_string(&path).unwrap();
    assert!(svg_font_size(&svg, "TS") >= 24.0);
    assert!(svg_font_size(&svg, "time t (s)") >= 18.0);
    assert!(svg_font_size(&svg, "ratio Ff/Fn") >= 18.0);
}

/// A rosette like the top's wandering in the bowl (cm), with a gap of NaNs.
fn rosette(n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|k| {
            let t = std::f64::consts::TAU * 3.0 * k as f64 / n as f64;
            if (1000..1003).contains(&k) {
                return (f64::NAN, 0.0);
            }
            // A slowly precessing, slowly shrinking rosette.
            let a = 2.2 * (1.0 - 0.02 * t / std::f64::consts::TAU);
            (
                a * (t.cos() + 0.3 * (6.6 * t).cos()),
                a * (t.sin() - 0.3 * (6.6 * t).sin()),
            )
        })
        .collect()
}

/// Eq. (46) of the paper: the bowl's shape h(r).
fn h46(r: f64) -> f64 {
    0.0508 - 0.137381 * r + 0.119742 * r.powi(2) - 0.038818 * r.powi(3) + 0.004544 * r.powi(4)
}

#[test]
fn trajectory_with_overlay_and_band_svg_and_png() {
    let dir = TestDir::new("traj");
    let full = rosette(3000);
    let reduced: Vec<(f64, f64)> = full
        .iter()
        .step_by(25)
        .map(|&(x, y)| (x * 1.01, y * 0.99))
        .collect();
    let series = [
        Series {
            label: "full equations",
            points: &full,
            kind: SeriesKind::Line,
        },
        Series {
            label: "eq. (40) model",
            points: &reduced,
            kind: SeriesKind::Points,
        },
    ];
    let title = "Powered Case 3: trajectory of R";
    for ext in ["svg", "png"] {
        let path = dir.path(&format!("trajectory.{ext}"));
        trajectory(&path, title, &series, Some((0.6, 2.5))).unwrap();
        if ext == "png" {
            check_png(&path, 900, 900);
        } else {
            check_svg(
                &path,
                &[
                    title,
                    "x = q1 (cm)",
                    "y = q2 (cm)",
                    "full equations",
                    "eq. (40) model",
                ],
            );
        }
    }
    assert_eq!(dir.files(), ["trajectory.png", "trajectory.svg"]);
}

#[test]
fn trajectory_single_dashed_series_off_centre() {
    let dir = TestDir::new("traj1");
    let pts: Vec<(f64, f64)> = rosette(1500)
        .into_iter()
        .map(|(x, y)| (0.3 * x + 2.0, 0.5 * y + 1.0))
        .collect();
    let series = [Series {
        label: "Unpowered Case 4",
        points: &pts,
        kind: SeriesKind::DashedLine,
    }];
    for ext in ["svg", "PNG"] {
        let path = dir.path(&format!("case4.{ext}"));
        trajectory(&path, "Unpowered Case 4", &series, None).unwrap();
        if ext == "PNG" {
            check_png(&path, 900, 900);
        } else {
            check_svg(&path, &["Unpowered Case 4", "x = q1 (cm)", "y = q2 (cm)"]);
        }
    }
}

#[test]
fn trajectory_overwrites_existing_file() {
    let dir = TestDir::new("overwrite");
    let path = dir.path("t.png");
    fs::write(&path, b"old contents").unwrap();
    let pts = rosette(500);
    let series = [Series {
        label: "R",
        points: &pts,
        kind: SeriesKind::Line,
    }];
    trajectory(&path, "again", &series, Some((0.6, 2.5))).unwrap();
    check_png(&path, 900, 900);
    assert_eq!(dir.files(), ["t.png"]);
}

#[test]
fn time_series_peak_with_reference_line_svg_and_png() {
    let dir = TestDir::new("ts");
    let ratio: Vec<(f64, f64)> = (0..=400)
        .map(|k| {
            let t = 12.0 + 0.6 * k as f64 / 400.0;
            (t, 0.04 + 0.184 * (-((t - 12.3) / 0.06).powi(2)).exp())
        })
        .collect();
    let other: Vec<(f64, f64)> = ratio.iter().map(|&(t, r)| (t, 0.9 * r)).collect();
    let series = [
        Series {
            label: "Ff/Fn (full model)",
            points: &ratio,
            kind: SeriesKind::Line,
        },
        Series {
            label: "Ff/Fn (eq. 40 model)",
            points: &other,
            kind: SeriesKind::DashedLine,
        },
    ];
    let title = "Peak Ff/Fn, Powered Case 3";
    for ext in ["svg", "png"] {
        let path = dir.path(&format!("ratio.{ext}"));
        time_series(
            &path,
            title,
            "t (s)",
            "Ff/Fn",
            &series,
            Some((0.224, "paper peak 0.224")),
        )
        .unwrap();
        if ext == "png" {
            check_png(&path, 1000, 600);
        } else {
            check_svg(&path, &[title, "t (s)", "Ff/Fn", "paper peak 0.224"]);
        }
    }
    // One series, no reference line.
    let path = dir.path("single.png");
    time_series(&path, "single", "t (s)", "y", &series[..1], None).unwrap();
    check_png(&path, 1000, 600);
}

/// Running estimates on log-log axes: a 1/t fall with its reference line,
/// one levelling off, a series sharing its colour, points with a
/// non-positive value skipped; a bad reference and no positive point are
/// errors.
#[test]
fn loglog_running_estimates_svg_and_png() {
    let dir = TestDir::new("loglog");
    let falling: Vec<(f64, f64)> = (1..=1200)
        .map(|k| {
            let t = 0.1 * k as f64;
            (t, (3.0 + 0.3 * (t * 2.0).sin()) / t)
        })
        .collect();
    let level: Vec<(f64, f64)> = (1..=1200)
        .map(|k| {
            let t = 0.1 * k as f64;
            (t, 1.3 + 2.0 / t - if k == 5 { 10.0 } else { 0.0 })
        })
        .collect();
    let series = [
        (
            Series {
                label: "regular",
                points: &falling,
                kind: SeriesKind::Line,
            },
            0,
        ),
        (
            Series {
                label: "",
                points: &falling[600..],
                kind: SeriesKind::DashedLine,
            },
            0,
        ),
        (
            Series {
                label: "chaotic",
                points: &level,
                kind: SeriesKind::Line,
            },
            1,
        ),
    ];
    let title = "Running estimate";
    for ext in ["svg", "png"] {
        let path = dir.path(&format!("l.{ext}"));
        loglog(
            &path,
            title,
            "t (s)",
            "estimate (1/s)",
            &series,
            Some((3.0, "1/t")),
        )
        .unwrap();
        if ext == "png" {
            check_png(&path, 1000, 600);
        } else {
            check_svg(&path, &[title, "t (s)", "estimate (1/s)", "1/t", "chaotic"]);
        }
    }
    let dir = TestDir::new("loglog-bad");
    let bad = dir.path("bad.png");
    let r = loglog(&bad, "x", "t", "y", &series, Some((-1.0, "ref")));
    assert_fails(&dir, &bad, r, "reference line");
    let negative: Vec<(f64, f64)> = falling.iter().map(|&(t, y)| (t, -y)).collect();
    let none = [(
        Series {
            label: "n",
            points: &negative,
            kind: SeriesKind::Line,
        },
        0,
    )];
    let r = loglog(&bad, "x", "t", "y", &none, None);
    assert_fails(&dir, &bad, r, "no finite points");
}

#[test]
fn profile_of_eq_46_svg_and_png() {
    let dir = TestDir::new("profile");
    let pts: Vec<(f64, f64)> = (0..=350)
        .map(|k| {
            let r = 3.5 * k as f64 / 350.0;
            (r, h46(r))
        })
        .collect();
    let title = "Bowl profile, eq. (46)";
    for ext in ["svg", "png"] {
        let path = dir.path(&format!("profile.{ext}"));
        profile(&path, title, &pts, Some((0.6, 2.5))).unwrap();
        if ext == "png" {
            check_png(&path, 1000, 600);
        } else {
            check_svg(&path, &[title, "r (cm)", "h (cm)", "torque band"]);
        }
    }
    let path = dir.path("profile-noband.png");
    profile(&path, title, &pts, None).unwrap();
    check_png(&path, 1000, 600);
}

fn grid_6x5() -> Vec<MapCell> {
    let mut cells = Vec::new();
    for i in 0..6 {
        for j in 0..5 {
            let x = 0.5 + 0.5 * i as f64; // q1(0), cm
            let y = 0.02 * j as f64; // q3(0), rad
            let category = match (i + 2 * j) % 7 {
                0..=2 => 0,
                3 | 4 => 1,
                5 => 2,
                _ => 3,
            };
            let value = match category {
                1 => Some(2.0 + i as f64 * 1.5 + j as f64),
                2 => Some(f64::NAN),
                _ => None,
            };
            cells.push(MapCell {
                x,
                y,
                category,
                value,
            });
        }
    }
    cells
}

#[test]
fn outcome_map_6x5_svg_and_png() {
    let dir = TestDir::new("map");
    let cells = grid_6x5();
    let categories = ["ran", "fell", "lost_contact", "error"];
    let title = "Sweep of initial q1 and q3";
    for ext in ["svg", "png"] {
        let path = dir.path(&format!("map.{ext}"));
        outcome_map(
            &path,
            title,
            "q1(0) (cm)",
            "q3(0) (rad)",
            &cells,
            &categories,
            "time to fall (s)",
        )
        .unwrap();
        if ext == "png" {
            check_png(&path, 1400, 650);
        } else {
            check_svg(
                &path,
                &[
                    title,
                    "q1(0) (cm)",
                    "q3(0) (rad)",
                    "time to fall (s)",
                    "lost_contact",
                ],
            );
        }
    }
}

#[test]
fn outcome_map_single_row_no_values_and_unknown_category() {
    let dir = TestDir::new("map1");
    let cells: Vec<MapCell> = (0..4)
        .map(|i| MapCell {
            x: i as f64,
            y: 7.0,
            category: i % 3,
            value: None,
        })
        .chain([MapCell {
            x: f64::NAN,
            y: 1.0,
            category: 0,
            value: Some(1.0),
        }])
        .collect();
    let path = dir.path("map-row.png");
    outcome_map(&path, "one row", "a", "b", &cells, &["ran", "fell"], "t").unwrap();
    check_png(&path, 1400, 650);
}

/// `f` must fail with a message naming the path, and leave `dir` empty.
fn assert_fails(dir: &TestDir, path: &Path, err: Result<(), PlotError>, expect: &str) {
    let e = err.expect_err("expected an error");
    let msg = e.to_string();
    assert!(
        msg.contains(&path.display().to_string()),
        "message {msg:?} does not name {}",
        path.display()
    );
    assert!(
        msg.contains(expect),
        "message {msg:?} does not mention {expect:?}"
    );
    assert_eq!(e.path(), path);
    assert!(dir.files().is_empty(), "left behind: {:?}", dir.files());
}

#[test]
fn unknown_extension_is_an_error() {
    let dir = TestDir::new("ext");
    let pts = rosette(100);
    let series = [Series {
        label: "R",
        points: &pts,
        kind: SeriesKind::Line,
    }];
    for name in ["t.jpg", "t", "t.svg.txt", "t.pdf"] {
        let path = dir.path(name);
        let r = trajectory(&path, "x", &series, None);
        assert!(matches!(r, Err(PlotError::UnsupportedFormat { .. })));
        assert_fails(&dir, &path, r, "extension");
        let r = profile(&path, "x", &pts, None);
        assert_fails(&dir, &path, r, "extension");
    }
}

#[test]
fn unwritable_directory_is_an_error() {
    let dir = TestDir::new("unwritable");
    let pts = rosette(100);
    let series = [Series {
        label: "R",
        points: &pts,
        kind: SeriesKind::Line,
    }];
    // A directory that does not exist (and cannot be created) under /proc.
    for path in [
        PathBuf::from("/proc/kanegen-no-such-dir/y.png"),
        PathBuf::from("/proc/kanegen-no-such-dir/y.svg"),
    ] {
        let e = trajectory(&path, "x", &series, None).unwrap_err();
        assert!(matches!(e, PlotError::Io { .. }), "{e:?}");
        assert!(e.to_string().contains(&path.display().to_string()));
        assert!(std::error::Error::source(&e).is_some());
    }
    // A path "under" a regular file.
    let file = dir.path("plain-file");
    fs::write(&file, b"x").unwrap();
    for name in ["y.png", "y.svg"] {
        let path = file.join(name);
        let e = time_series(&path, "x", "t", "y", &series, None).unwrap_err();
        assert!(matches!(e, PlotError::Io { .. }), "{e:?}");
        assert!(e.to_string().contains(&path.display().to_string()));
    }
    assert_eq!(dir.files(), ["plain-file"]);
}

#[test]
fn empty_data_is_an_error() {
    let dir = TestDir::new("empty");
    let nan = [(f64::NAN, 1.0), (1.0, f64::INFINITY)];
    let empty: [(f64, f64); 0] = [];
    for ext in ["png", "svg"] {
        let path = dir.path(&format!("e.{ext}"));
        let r = trajectory(&path, "x", &[], Some((0.6, 2.5)));
        assert_fails(&dir, &path, r, "no data");
        let all_empty = [
            Series {
                label: "a",
                points: &empty,
                kind: SeriesKind::Line,
            },
            Series {
                label: "b",
                points: &nan,
                kind: SeriesKind::Points,
            },
        ];
        let r = trajectory(&path, "x", &all_empty, None);
        assert_fails(&dir, &path, r, "no data");
        let r = time_series(&path, "x", "t", "y", &all_empty, Some((0.2, "ref")));
        assert_fails(&dir, &path, r, "no data");
        let r = profile(&path, "x", &nan, None);
        assert_fails(&dir, &path, r, "no data");
        let r = outcome_map(&path, "x", "a", "b", &[], &["ran"], "t");
        assert_fails(&dir, &path, r, "no data");
        let bad_cells = [MapCell {
            x: f64::NAN,
            y: 0.0,
            category: 0,
            value: Some(1.0),
        }];
        let r = outcome_map(&path, "x", "a", "b", &bad_cells, &["ran"], "t");
        assert_fails(&dir, &path, r, "no data");
    }
}

#[test]
fn bad_band_and_reference_line_are_errors() {
    let dir = TestDir::new("badband");
    let pts = rosette(200);
    let series = [Series {
        label: "R",
        points: &pts,
        kind: SeriesKind::Line,
    }];
    let path = dir.path("b.png");
    for band in [(2.5, 0.6), (1.0, 1.0), (-1.0, 2.0), (0.0, f64::NAN)] {
        let r = trajectory(&path, "x", &series, Some(band));
        assert_fails(&dir, &path, r, "torque band");
        let r = profile(&path, "x", &pts, Some(band));
        assert_fails(&dir, &path, r, "torque band");
    }
    let r = time_series(&path, "x", "t", "y", &series, Some((f64::NAN, "ref")));
    assert_fails(&dir, &path, r, "not finite");
}

#[test]
fn concurrent_renders_do_not_collide() {
    let dir = TestDir::new("threads");
    let pts = rosette(800);
    std::thread::scope(|s| {
        for k in 0..4 {
            let dir = &dir;
            let pts = &pts;
            s.spawn(move || {
                let series = [Series {
                    label: "R",
                    points: pts,
                    kind: SeriesKind::Line,
                }];
                let ext = if k % 2 == 0 { "png" } else { "svg" };
                // Two threads write the same file: the last rename wins and
                // the file is always complete.
                let path = dir.path(&format!("same.{ext}"));
                trajectory(&path, "threads", &series, None).unwrap();
            });
        }
    });
    check_png(&dir.path("same.png"), 900, 900);
    check_svg(&dir.path("same.svg"), &["threads"]);
    assert_eq!(dir.files(), ["same.png", "same.svg"]);
}

#[test]
fn degenerate_data_does_not_panic() {
    let dir = TestDir::new("degenerate");
    let one = [(1.5, -0.5)];
    let flat: Vec<(f64, f64)> = (0..50).map(|k| (k as f64, 0.224)).collect();
    let vertical: Vec<(f64, f64)> = (0..50).map(|k| (2.0, k as f64)).collect();
    for ext in ["png", "svg"] {
        for (name, pts, kind) in [
            ("one", &one[..], SeriesKind::Points),
            ("flat", &flat[..], SeriesKind::Line),
            ("vertical", &vertical[..], SeriesKind::DashedLine),
        ] {
            let series = [Series {
                label: name,
                points: pts,
                kind,
            }];
            let p = dir.path(&format!("{name}-traj.{ext}"));
            trajectory(&p, name, &series, None).unwrap();
            let p = dir.path(&format!("{name}-ts.{ext}"));
            time_series(&p, name, "t", "y", &series, Some((0.224, ""))).unwrap();
            let p = dir.path(&format!("{name}-profile.{ext}"));
            profile(&p, "", pts, Some((0.0, 2.5))).unwrap();
        }
        let cell = [MapCell {
            x: 0.0,
            y: 0.0,
            category: 5,
            value: Some(3.0),
        }];
        let p = dir.path(&format!("one-map.{ext}"));
        outcome_map(&p, "", "", "", &cell, &[], "").unwrap();
    }
    assert_eq!(dir.files().len(), 2 * 10);
    assert!(dir.files().iter().all(|f| !f.contains(".tmp")));
}
