//! The 3D view (`kanegen view`, `simulate --view`): the scene's geometry
//! against the model, the file's size and determinism, bad input, and the
//! page in a real browser (headless Chromium).
//!
//! The browser tests need `/usr/bin/chromium` (Debian's `chromium`
//! package; `.ci/run` installs it and sets `KANEGEN_BROWSER_TEST=1`). With
//! `KANEGEN_BROWSER_TEST=1` and no Chromium they fail; without the variable
//! and without Chromium they print that they did not run and return.
//! `KANEGEN_VIEW_SAMPLES=/some/dir` keeps their screenshots there.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use kanegen::view::{self, Source};
use kanegen_runtime::TopModel;
use kanegen_runtime::simulate::{Powered, SimConfig, simulate};

mod common;

const BIN: &str = env!("CARGO_BIN_EXE_kanegen");
const CHROMIUM: &str = "/usr/bin/chromium";

/// A fresh directory for one test.
fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("kanegen-view-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn kanegen(args: &[&str]) -> std::process::Output {
    Command::new(BIN)
        .args(args)
        .stdin(Stdio::null())
        .output()
        .unwrap()
}

/// The CSV of a powered Case 3 run of `duration` s on the bowl.
fn case3_csv(duration: f64) -> String {
    let c = kanegen_runtime::cases::case(3).unwrap();
    let cfg = SimConfig {
        powered: Some(Powered::paper()),
        ..SimConfig::default()
    };
    let tr = simulate(&kanegen_systems::top::Bowl, c.x0, duration, &cfg).unwrap();
    kanegen::cmd::simulate::csv(&tr)
}

fn top_source(model: &dyn TopModel) -> Source<'_> {
    Source::Top {
        model,
        surface: "bowl",
        params: kanegen_runtime::TopParams::paper(),
        band: Some((0.6, 2.5)),
        mu_s: 0.3,
        quaternion: None,
        sliding: None,
    }
}

/// Height of the drawn (triangulated) mesh above (x, y), found by the
/// triangle whose projection holds the point, as the page triangulates it.
fn mesh_height(m: &view::Mesh, x: f64, y: f64) -> Option<f64> {
    let p = |i: usize, j: usize| m.points[j * m.nx + i].map(f64::from);
    let (a0, b0) = (p(0, 0), p(m.nx - 1, m.ny - 1));
    let fi = (x - a0[0]) / (b0[0] - a0[0]) * (m.nx - 1) as f64;
    let fj = (y - a0[1]) / (b0[1] - a0[1]) * (m.ny - 1) as f64;
    let (ci, cj) = (fi.floor() as isize, fj.floor() as isize);
    // the points are moved off the grid by r1 n, so look at the cells around
    for dj in -2..=2 {
        for di in -2..=2 {
            let (i, j) = (ci + di, cj + dj);
            if i < 0 || j < 0 || i as usize + 1 >= m.nx || j as usize + 1 >= m.ny {
                continue;
            }
            let (i, j) = (i as usize, j as usize);
            let (a, b, c, d) = (p(i, j), p(i + 1, j), p(i, j + 1), p(i + 1, j + 1));
            for tri in [[a, b, d], [a, d, c]] {
                let [u, v, w] = tri;
                let det = (v[0] - u[0]) * (w[1] - u[1]) - (w[0] - u[0]) * (v[1] - u[1]);
                let l1 = ((x - u[0]) * (w[1] - u[1]) - (w[0] - u[0]) * (y - u[1])) / det;
                let l2 = ((v[0] - u[0]) * (y - u[1]) - (x - u[0]) * (v[1] - u[1])) / det;
                let l0 = 1.0 - l1 - l2;
                if l0 >= -1e-9 && l1 >= -1e-9 && l2 >= -1e-9 {
                    return Some(l0 * u[2] + l1 * v[2] + l2 * w[2]);
                }
            }
        }
    }
    None
}

/// The contact point drawn for every frame lies on the drawn surface, r1
/// from the tip centre R = (q1, q2, h) along −n: the mesh is the surface
/// the tip touches (h is the height of R, eq. 4), not h itself, which lies
/// r1 above it.
#[test]
fn contact_point_lies_on_the_drawn_surface() {
    let model = &kanegen_systems::top::Bowl;
    let s = view::scene(&case3_csv(10.0), &top_source(model)).unwrap();
    let mesh = s.surface.as_ref().unwrap();
    let ch = |n: &str| s.channel(n).unwrap();
    let (q1, q2, z, px, py, pz) = (ch("q1"), ch("q2"), ch("z"), ch("px"), ch("py"), ch("pz"));
    let r1 = kanegen_runtime::TopParams::paper().r1;
    let (mut worst_mesh, mut worst_h) = (0.0f64, f64::MAX);
    for k in 0..s.frames.len() {
        let (x, y) = (f64::from(q1[k]), f64::from(q2[k]));
        let sp = model.surface(x, y);
        assert!((f64::from(z[k]) - sp.h).abs() < 1e-6, "R is not at h");
        let n = view::normal(sp.hx, sp.hy);
        let p = [f64::from(px[k]), f64::from(py[k]), f64::from(pz[k])];
        let rp = [x - p[0], y - p[1], sp.h - p[2]];
        for i in 0..3 {
            assert!(
                (rp[i] - r1 * n[i]).abs() < 1e-6,
                "R − P is not r1 n at frame {k}"
            );
        }
        let zm = mesh_height(mesh, p[0], p[1]).expect("P is over the mesh");
        worst_mesh = worst_mesh.max((zm - p[2]).abs());
        worst_h = worst_h.min(sp.h - p[2]);
    }
    // the grid's interpolation error is ~1e-5 cm here; h itself is ~r1 above
    assert!(worst_mesh < 1e-3, "P is {worst_mesh} cm off the mesh");
    assert!(worst_h > 0.9 * r1, "P should be about r1 below h");
}

/// The page's orientation, C_E = R1(q3) R2(q4) R3(q5), against the
/// generated model: the partial velocities of M for u3, u4, u5 are
/// c1 × ρ, c2' × ρ and d3 × ρ with ρ = r1 n + r2 d3 (eq. 12 with rolling),
/// so the d3 drawn must reproduce the model's `contact` outputs.
#[test]
fn orientation_matches_the_generated_partial_velocities() {
    let model = &kanegen_systems::top::Bowl;
    let p = kanegen_runtime::TopParams::paper();
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    for x in [
        [1.5, 0.0, 0.05, 0.0, 0.0, 0.0, 0.0, 314.0],
        [0.7, -1.1, 0.3, -0.4, 2.0, 1.0, -2.0, 100.0],
        [-2.0, 0.4, -0.6, 0.5, -1.0, 0.0, 3.0, -50.0],
    ] {
        let c = view::orientation(x[2], x[3], x[4]);
        let d3 = [c[0][2], c[1][2], c[2][2]];
        let s = model.surface(x[0], x[1]);
        let n = view::normal(s.hx, s.hy);
        let rho: [f64; 3] = std::array::from_fn(|i| p.r1 * n[i] + p.r2 * d3[i]);
        let cp2 = [0.0, x[2].cos(), x[2].sin()];
        let k = model.contact(&x, &p);
        for (axis, pv) in [[1.0, 0.0, 0.0], cp2, d3].iter().zip(k.partial_velocity) {
            let want = cross(*axis, rho);
            for i in 0..3 {
                assert!(
                    (want[i] - pv[i]).abs() < 1e-9,
                    "x = {x:?}: {want:?} vs {pv:?}"
                );
            }
        }
        // e1, e2, e3 orthonormal and right-handed
        let e = |k: usize| [c[0][k], c[1][k], c[2][k]];
        let e3 = cross(e(0), e(1));
        for i in 0..3 {
            assert!((e3[i] - d3[i]).abs() < 1e-12);
        }
    }
}

#[test]
fn inlined_scripts_cannot_close_their_element() {
    assert!(
        view::script_breakers().is_empty(),
        "{:?}",
        view::script_breakers()
    );
}

/// `simulate --view` and `view run.csv` write the same bytes, and so does
/// a second run.
#[test]
fn simulate_view_equals_view_of_its_csv_and_repeats() {
    let d = dir("same");
    let (csv, a, b, c) = (
        d.join("r.csv"),
        d.join("a.html"),
        d.join("b.html"),
        d.join("c.html"),
    );
    let args = |v: &Path| {
        let o = kanegen(&[
            "simulate",
            "--case",
            "3",
            "--duration",
            "5",
            "--powered",
            "--out",
            csv.to_str().unwrap(),
            "--view",
            v.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    args(&a);
    let o = kanegen(&[
        "view",
        csv.to_str().unwrap(),
        "--out",
        b.to_str().unwrap(),
        "--powered",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    args(&c);
    let (a, b, c) = (
        std::fs::read(a).unwrap(),
        std::fs::read(b).unwrap(),
        std::fs::read(c).unwrap(),
    );
    assert!(a == b, "simulate --view and view differ");
    assert!(a == c, "two runs differ");
    let text = String::from_utf8(a).unwrap();
    // self-contained: no element that loads anything (the scripts are
    // inline; the modules come from blob URLs made of them)
    for needle in ["<link", "<script src", "<img", "<iframe", "@import"] {
        assert!(!text.contains(needle), "the page has {needle}");
    }
    let _ = std::fs::remove_dir_all(d);
}

/// A 30 s powered Case 3 view is under 5 MB (the budget).
#[test]
fn case3_view_is_under_5_mb() {
    let model = &kanegen_systems::top::Bowl;
    let html = view::html(&case3_csv(30.0), &top_source(model)).unwrap();
    assert!(html.len() < 5_000_000, "{} bytes", html.len());
}

#[test]
fn pendulum_scene_puts_the_bobs_where_the_model_does() {
    let d = dir("pend");
    let csv = d.join("p.csv");
    let o = kanegen(&[
        "simulate",
        "--system",
        "pendulum:2",
        "--x0",
        "0.1,1.0,-0.5,0,0,0",
        "--duration",
        "2",
        "--param",
        "l2=0.5",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&csv).unwrap();
    let r = kanegen_systems::resolve("pendulum:2", false).unwrap();
    let values = kanegen::cmd::system::values(&r.info(), &["l2=0.5".to_string()]).unwrap();
    let s = view::scene(
        &text,
        &Source::System {
            system: &r,
            values: &values,
        },
    )
    .unwrap();
    assert_eq!(s.kind, "pendulum");
    let (q0, q1, q2, bx, by) = (
        s.channel("q0").unwrap(),
        s.channel("q1").unwrap(),
        s.channel("q2").unwrap(),
        s.channel("bx").unwrap(),
        s.channel("by").unwrap(),
    );
    for k in 0..q0.len() {
        let (a, b) = (f64::from(q1[k]), f64::from(q2[k]));
        let x = f64::from(q0[k]) + a.sin() + 0.5 * b.sin();
        let y = -a.cos() - 0.5 * b.cos();
        assert!((x - f64::from(bx[k])).abs() < 1e-5 && (y - f64::from(by[k])).abs() < 1e-5);
    }
    // the wrong lengths are caught by the energy column
    let wrong = kanegen::cmd::system::values(&r.info(), &[]).unwrap();
    let e = view::scene(
        &text,
        &Source::System {
            system: &r,
            values: &wrong,
        },
    )
    .unwrap_err();
    assert!(e.contains("energy"), "{e}");
    let _ = std::fs::remove_dir_all(d);
}

fn assert_refused(o: &std::process::Output, contains: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "not one line: {err}");
    assert!(
        err.starts_with("kanegen: ") && err.contains(contains),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn bad_input_is_one_line_and_status_2() {
    let d = dir("bad");
    let csv = d.join("r.csv");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let o = kanegen(&[
        "simulate",
        "--case",
        "2",
        "--duration",
        "0.5",
        "--out",
        &s(&csv),
    ]);
    assert!(o.status.success());
    let html = s(&d.join("v.html"));
    // another surface than the run's
    assert_refused(
        &kanegen(&["view", &s(&csv), "--out", &html, "--surface", "paraboloid"]),
        "energy",
    );
    // other parameters than the run's
    assert_refused(
        &kanegen(&["view", &s(&csv), "--out", &html, "--param", "r2=0.8"]),
        "energy",
    );
    // another system than the run's
    assert_refused(
        &kanegen(&["view", &s(&csv), "--out", &html, "--system", "pendulum:2"]),
        "no column",
    );
    assert_refused(
        &kanegen(&["view", &s(&d.join("none.csv")), "--out", &html]),
        "cannot read",
    );
    assert_refused(
        &kanegen(&["view", &s(&csv), "--out", &s(&d.join("v.png"))]),
        ".html",
    );
    assert_refused(
        &kanegen(&["view", &s(&csv), "--out", &s(&d.join("no/such/v.html"))]),
        "--out",
    );
    std::fs::write(d.join("junk.csv"), "a,b\n1,2\n").unwrap();
    assert_refused(
        &kanegen(&["view", &s(&d.join("junk.csv")), "--out", &html]),
        "not a kanegen run",
    );
    std::fs::write(d.join("nan.csv"), "t,q1\n0,x\n").unwrap();
    assert_refused(
        &kanegen(&["view", &s(&d.join("nan.csv")), "--out", &html]),
        "not a number",
    );
    assert!(!d.join("v.html").exists(), "a refused view left a file");
    // --view is checked before the run: nothing is written
    let out2 = d.join("r2.csv");
    assert_refused(
        &kanegen(&[
            "simulate",
            "--case",
            "2",
            "--out",
            &s(&out2),
            "--view",
            &s(&d.join("no/v.html")),
        ]),
        "--view",
    );
    assert_refused(
        &kanegen(&[
            "simulate",
            "--case",
            "2",
            "--out",
            &s(&out2),
            "--view",
            &s(&out2),
        ]),
        ".html",
    );
    let same = s(&d.join("same.html"));
    assert_refused(
        &kanegen(&["simulate", "--case", "2", "--out", &same, "--view", &same]),
        "the same file as --out",
    );
    assert!(!out2.exists() && !d.join("same.html").exists());
    let _ = std::fs::remove_dir_all(d);
}

// --- the browser -----------------------------------------------------------

/// Chromium, or why the browser tests do not run here.
fn chromium() -> Option<&'static str> {
    let required = std::env::var("KANEGEN_BROWSER_TEST").is_ok_and(|v| v == "1");
    if Path::new(CHROMIUM).exists() {
        return Some(CHROMIUM);
    }
    assert!(
        !required,
        "KANEGEN_BROWSER_TEST=1 but {CHROMIUM} is missing: apt-get install -y --no-install-recommends chromium"
    );
    eprintln!(
        "view browser test NOT RUN: no {CHROMIUM} (set KANEGEN_BROWSER_TEST=1 to require it)"
    );
    None
}

/// One Chromium at a time (the tests of this file run in parallel; the
/// open-time check should not share the machine with another browser).
static BROWSER: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Runs headless Chromium on `url` with `extra` arguments (and a virtual
/// time budget of 5 s unless `real_time`); returns its standard output and
/// the console lines it logged. Fails after 120 s.
fn run_chromium(exe: &str, url: &str, extra: &[String]) -> (String, Vec<String>) {
    run_chromium_with(exe, url, extra, false)
}

fn run_chromium_with(
    exe: &str,
    url: &str,
    extra: &[String],
    real_time: bool,
) -> (String, Vec<String>) {
    let _one = BROWSER.lock().unwrap_or_else(|e| e.into_inner());
    let profile = dir(&format!("profile-{}", extra.len() + url.len()));
    let mut child = Command::new(exe)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--enable-unsafe-swiftshader",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            "--window-size=900,640",
            "--enable-logging=stderr",
            "--v=0",
        ])
        .args((!real_time).then_some("--virtual-time-budget=5000"))
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(url)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start chromium");
    let (mut so, mut se) = (child.stdout.take().unwrap(), child.stderr.take().unwrap());
    let out_t = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut so, &mut s).ok();
        s
    });
    let err_t = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut se, &mut s).ok();
        s
    });
    let start = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if start.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("chromium did not finish in 120 s on {url}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let (stdout, stderr) = (out_t.join().unwrap(), err_t.join().unwrap());
    let _ = std::fs::remove_dir_all(profile);
    // every console line, except the GL driver's own performance notes
    // about reading the software-rendered frame back for the screenshot
    // ("[.WebGL-0x…]GL Driver Message (OpenGL, Performance, …): GPU stall
    // due to ReadPixels"), which no script on the page writes
    let console: Vec<String> = stderr
        .lines()
        .filter(|l| l.contains(":CONSOLE"))
        .filter(|l| !l.contains("]GL Driver Message (OpenGL, Performance,"))
        .map(String::from)
        .collect();
    (stdout, console)
}

/// The probe the page writes after each draw, from the DOM Chromium dumps.
fn parse_probe(dom: &str, url: &str) -> serde_json::Value {
    let start = dom
        .find("<pre id=\"probe\">")
        .unwrap_or_else(|| panic!("no probe on {url}: the page's script did not run"))
        + 16;
    let end = start + dom[start..].find("</pre>").unwrap();
    let text = dom[start..end]
        .replace("&quot;", "\"")
        .replace("&amp;", "&");
    let v: serde_json::Value =
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}: {text}"));
    assert_eq!(v["ready"], true, "{v}");
    assert_eq!(
        v["errors"],
        serde_json::json!([]),
        "script errors on {url}: {v}"
    );
    v
}

struct Shot {
    w: usize,
    h: usize,
    rgb: Vec<u8>,
}

/// One Chromium run on `url`: the probe (from the DOM) and a screenshot.
fn open(exe: &str, url: &str, file: &Path) -> (serde_json::Value, Shot) {
    let (dom, console) = run_chromium(
        exe,
        url,
        &[
            "--dump-dom".into(),
            format!("--screenshot={}", file.display()),
        ],
    );
    assert!(console.is_empty(), "console output on {url}: {console:#?}");
    let probe = parse_probe(&dom, url);
    let dec = png::Decoder::new(std::fs::File::open(file).expect("no screenshot"));
    let mut r = dec.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size()];
    let info = r.next_frame(&mut buf).unwrap();
    let ch = info.color_type.samples();
    let rgb = buf[..info.buffer_size()]
        .chunks(ch)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    if let Ok(keep) = std::env::var("KANEGEN_VIEW_SAMPLES") {
        let _ = std::fs::copy(file, Path::new(&keep).join(file.file_name().unwrap()));
    }
    let shot = Shot {
        w: info.width as usize,
        h: info.height as usize,
        rgb,
    };
    (probe, shot)
}

impl Shot {
    /// The share of pixels in the square of half-side `r` around (x, y)
    /// that differ from `o`'s by more than 40 (summed over R, G, B).
    fn changed(&self, o: &Shot, (x, y): (f64, f64), r: usize) -> f64 {
        let (mut n, mut hit) = (0usize, 0usize);
        let (x, y) = (x as isize, y as isize);
        for j in (y - r as isize).max(0)..(y + r as isize).min(self.h as isize) {
            for i in (x - r as isize).max(0)..(x + r as isize).min(self.w as isize) {
                let k = 3 * (j as usize * self.w + i as usize);
                let d: u32 = (0..3)
                    .map(|c| u32::from(self.rgb[k + c].abs_diff(o.rgb[k + c])))
                    .sum();
                n += 1;
                hit += usize::from(d > 40);
            }
        }
        hit as f64 / n.max(1) as f64
    }

    /// The share of the central box (clear of the page's panels) not of
    /// the background colour #1d2330: zero when nothing was drawn.
    fn drawn(&self) -> f64 {
        let (mut n, mut hit) = (0usize, 0usize);
        for j in self.h / 5..self.h * 4 / 5 {
            for i in self.w / 4..self.w * 3 / 4 {
                let k = 3 * (j * self.w + i);
                let d: u32 = [29u8, 35, 48]
                    .iter()
                    .zip(&self.rgb[k..k + 3])
                    .map(|(a, b)| u32::from(a.abs_diff(*b)))
                    .sum();
                n += 1;
                hit += usize::from(d > 30);
            }
        }
        hit as f64 / n as f64
    }

    /// Distinct colours (a blank or one-colour page has few).
    fn colours(&self) -> usize {
        let mut set = std::collections::BTreeSet::new();
        for p in self.rgb.chunks(3) {
            set.insert((p[0] >> 3, p[1] >> 3, p[2] >> 3));
        }
        set.len()
    }
}

/// The moving body's place in the screenshot. The DOM is dumped with a
/// shorter viewport than the screenshot's (the same width, the window's
/// chrome taken off the height); the camera's vertical field of view is
/// fixed, so offsets from the centre scale with the height.
fn screen(v: &serde_json::Value, s: &Shot) -> (f64, f64) {
    let f = |a: &str, i: usize| v[a][i].as_f64().unwrap();
    let (vw, vh) = (f("viewport", 0), f("viewport", 1));
    let k = s.h as f64 / vh;
    (
        s.w as f64 / 2.0 + (f("screen", 0) - vw / 2.0) * k,
        s.h as f64 / 2.0 + (f("screen", 1) - vh / 2.0) * k,
    )
}

/// Opens a view at two times: no script or console error, a scene that is
/// not blank, the moving body's region changed between the screenshots.
fn check_moves(
    exe: &str,
    html: &Path,
    name: &str,
    ta: f64,
    tb: f64,
) -> (serde_json::Value, serde_json::Value) {
    let url = |t: f64| format!("file://{}#t={t}", html.display());
    let d = html.parent().unwrap();
    let (pa, a) = open(exe, &url(ta), &d.join(format!("{name}-a.png")));
    let (pb, b) = open(exe, &url(tb), &d.join(format!("{name}-b.png")));
    assert_eq!(pa["t"].as_f64(), Some(ta));
    assert_eq!(pb["t"].as_f64(), Some(tb));
    for s in [&a, &b] {
        assert!(
            s.drawn() > 0.01,
            "{name}: the scene looks blank ({:.3} of the centre drawn)",
            s.drawn()
        );
        assert!(
            s.colours() > 60,
            "{name}: the scene looks blank ({} colours)",
            s.colours()
        );
    }
    let (sa, sb) = (screen(&pa, &a), screen(&pb, &b));
    let moved = (sa.0 - sb.0).hypot(sa.1 - sb.1);
    assert!(
        moved > 20.0,
        "{name}: the body moved {moved} px on the screen"
    );
    // where the body was and where it is: both regions changed
    let (da, db) = (a.changed(&b, sa, 12), a.changed(&b, sb, 12));
    eprintln!(
        "{name}: {:.2} and {:.2} of the centre drawn, {} and {} colours; moved {moved:.0} px; {da:.2} and {db:.2} of the pixels around it changed",
        a.drawn(),
        b.drawn(),
        a.colours(),
        b.colours()
    );
    assert!(
        da > 0.1 && db > 0.1,
        "{name}: pixel change {da}, {db} at {sa:?}, {sb:?}"
    );
    (pa, pb)
}

#[test]
fn browser_shows_the_top_moving() {
    let Some(exe) = chromium() else { return };
    let d = dir("browser-top");
    let html = d.join("top.html");
    let model = &kanegen_systems::top::Bowl;
    let scene = view::scene(&case3_csv(10.0), &top_source(model)).unwrap();
    std::fs::write(&html, scene.html()).unwrap();
    let (pa, _) = check_moves(exe, &html, "top", 2.0, 7.0);
    // the pose drawn is the scene's frame at t = 2 with C_E = R1 R2 R3
    let k = scene
        .channel("t")
        .unwrap()
        .iter()
        .position(|&t| f64::from(t) >= 2.0)
        .unwrap();
    let f = &scene.frames[k];
    let (t0, t1) = (f64::from(scene.frames[k - 1][0]), f64::from(f[0]));
    let w = (2.0 - t0) / (t1 - t0);
    let at = |c: usize| f64::from(scene.frames[k - 1][c]) * (1.0 - w) + f64::from(f[c]) * w;
    let c = view::orientation(at(4), at(5), at(6));
    let got = |key: &str, i: usize| pa["pose"][key][i].as_f64().unwrap();
    for (i, row) in c.iter().enumerate() {
        assert!((got("e3", i) - row[2]).abs() < 1e-4, "e3 {pa}");
        assert!((got("e1", i) - row[0]).abs() < 1e-4, "e1 {pa}");
    }
    assert!((got("R", 0) - at(1)).abs() < 1e-4 && (got("R", 1) - at(2)).abs() < 1e-4);
    assert!((got("R", 2) - at(3)).abs() < 1e-4);
    // the 30 s powered Case 3 page (the example) draws its first
    // frame within 2 s of navigation, in real time
    let html30 = d.join("case3.html");
    let page = view::html(&case3_csv(30.0), &top_source(model)).unwrap();
    std::fs::write(&html30, &page).unwrap();
    let url = format!("file://{}#t=15", html30.display());
    let (dom, console) = run_chromium_with(exe, &url, &["--dump-dom".into()], true);
    assert!(console.is_empty(), "console output: {console:#?}");
    let p = parse_probe(&dom, &url);
    let ms = p["first_draw_ms"].as_f64().unwrap();
    eprintln!(
        "case 3, 30 s: {} bytes, first draw {ms:.0} ms after navigation",
        page.len()
    );
    assert!(ms < 2000.0, "first draw after {ms} ms");
    // playing: t follows the page's clock times the speed, however many
    // frames were drawn (4 s of real time, from t = 1 at 0.25×)
    // (on a loaded machine the first frame can come so late that the dump
    // at 4 s finds the page not yet playing: then once more with a longer
    // budget, up to 16 s)
    let url = format!("file://{}#t=1&play&speed=0.25", html.display());
    let mut p = serde_json::Value::Null;
    for budget in [4000, 8000, 16000] {
        let (dom, console) = run_chromium_with(
            exe,
            &url,
            &["--dump-dom".into(), format!("--timeout={budget}")],
            true,
        );
        assert!(console.is_empty(), "console output: {console:#?}");
        p = parse_probe(&dom, &url);
        if !p["play_from"].is_null() {
            break;
        }
        eprintln!("not playing yet after {budget} ms: {p}");
    }
    let t = p["t"].as_f64().unwrap();
    let from = &p["play_from"];
    assert_eq!(from["speed"].as_f64(), Some(0.25), "{p}");
    let wall = (p["clock_ms"].as_f64().unwrap() - from["ms"].as_f64().unwrap()) / 1e3;
    let from_t = from["t"].as_f64().unwrap();
    eprintln!("playing at 0.25x: t {from_t} -> {t} over {wall:.3} s of the page's clock");
    assert!(wall > 0.2, "played for {wall} s only: {p}");
    assert!((from_t - 1.0).abs() < 1e-9, "{p}");
    assert!(((t - from_t) - 0.25 * wall).abs() < 1e-6, "{p}");
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn browser_shows_the_pendulum_moving() {
    let Some(exe) = chromium() else { return };
    let d = dir("browser-pendulum");
    let html = d.join("pendulum.html");
    let o = kanegen(&[
        "simulate",
        "--system",
        "pendulum:3",
        "--x0",
        "0,1.2,0.5,-0.3,0,0,0,0",
        "--duration",
        "4",
        "--out",
        d.join("p.csv").to_str().unwrap(),
        "--view",
        html.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    check_moves(exe, &html, "pendulum", 0.0, 0.6);
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn browser_shows_the_rolling_disk_moving_on_its_contact() {
    let Some(exe) = chromium() else { return };
    let d = dir("browser-disk");
    let html = d.join("disk.html");
    let o = kanegen(&[
        "simulate",
        "--system",
        "rolling_disk",
        "--x0",
        "0,0.15,0,0,0,0.8,0,-12",
        "--duration",
        "6",
        "--out",
        d.join("d.csv").to_str().unwrap(),
        "--view",
        html.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (pa, pb) = check_moves(exe, &html, "disk", 0.5, 3.0);
    // the rim drawn touches the ground at the contact (q4, q5, 0): its
    // lowest point is centre − r (e_z − (e_z·c2) c2)/|…| with c2 the axis
    for p in [pa, pb] {
        let v =
            |k: &str| -> [f64; 3] { std::array::from_fn(|i| p["pose"][k][i].as_f64().unwrap()) };
        let (c, c2, contact) = (v("centre"), v("c2"), v("contact"));
        let down: [f64; 3] = std::array::from_fn(|i| [0.0, 0.0, 1.0][i] - c2[2] * c2[i]);
        let len = down.iter().map(|x| x * x).sum::<f64>().sqrt();
        for i in 0..3 {
            let low = c[i] - 0.1 * down[i] / len;
            assert!((low - contact[i]).abs() < 1e-6, "{p}");
        }
    }
    let _ = std::fs::remove_dir_all(d);
}

/// A system without a scene of its own gets one marker per state.
#[test]
fn other_systems_get_the_generic_scene() {
    let d = dir("generic");
    let csv = d.join("d.csv");
    let o = kanegen(&[
        "simulate",
        "--system",
        "rolling_disk",
        "--x0",
        "0,0.15,0,0,0,0.8,0,-12",
        "--duration",
        "1",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&csv).unwrap();
    let r = kanegen_systems::Resolved {
        name: "a_new_system".into(),
        compiled: true,
        system: kanegen_systems::compiled("rolling_disk").unwrap(),
        defaults: Default::default(),
    };
    let values = kanegen::cmd::system::values(&r.info(), &[]).unwrap();
    let s = view::scene(
        &text,
        &Source::System {
            system: &r,
            values: &values,
        },
    )
    .unwrap();
    assert_eq!(s.kind, "generic");
    let info = r.info();
    assert_eq!(s.channels[1..], info.state[..]);
    let scales = s.extra["generic"]["scales"].as_array().unwrap();
    assert_eq!(scales.len(), info.state.len());
    for (k, sc) in scales.iter().enumerate() {
        let m = s
            .channel(&info.state[k])
            .unwrap()
            .iter()
            .fold(0.0f32, |a, v| a.max(v.abs()));
        let sc = sc.as_f64().unwrap();
        assert!(sc > 0.0 && (m == 0.0 || (f64::from(m) - sc).abs() <= 1e-6 * sc));
    }
    assert!(s.html().contains("\"kind\":\"generic\""));
    let _ = std::fs::remove_dir_all(d);
}

/// `--view` (or `--plot`) without `--out` writes the page and prints no CSV:
/// the README's own pendulum example filled the terminal (issue 25.12).
#[test]
fn view_without_out_prints_no_rows() {
    let d = dir("view-no-out");
    let html = d.join("p.html");
    let o = kanegen(&[
        "simulate",
        "--system",
        "pendulum:3",
        "--x0",
        "0,1.2,0.5,-0.3,0,0,0,0",
        "--duration",
        "2",
        "--view",
        html.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(o.stdout.is_empty(), "{} bytes on stdout", o.stdout.len());
    assert!(std::fs::metadata(&html).unwrap().len() > 10_000);
    let _ = std::fs::remove_dir_all(d);
}

/// A top's CSV whose `energy` column is blanked cannot vouch for its
/// surface: `view` refuses it instead of drawing any --surface (25.12).
#[test]
fn view_refuses_a_csv_without_energy_values() {
    let d = dir("no-energy");
    let csv = d.join("run.csv");
    let o = kanegen(&[
        "simulate",
        "--case",
        "3",
        "--duration",
        "0.5",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut k = None;
    let blanked: String = text
        .lines()
        .map(|l| {
            if l.starts_with('#') {
                return format!("{l}\n");
            }
            let mut f: Vec<&str> = l.split(',').collect();
            match k {
                None => k = f.iter().position(|c| *c == "energy"),
                Some(k) => f[k] = "",
            }
            format!("{}\n", f.join(","))
        })
        .collect();
    assert!(k.is_some(), "no energy column");
    std::fs::write(&csv, blanked).unwrap();
    let html = d.join("v.html");
    let o = kanegen(&[
        "view",
        csv.to_str().unwrap(),
        "--surface",
        "flat",
        "--out",
        html.to_str().unwrap(),
    ]);
    assert_refused(&o, "no energy values");
    assert!(!html.exists());
    let _ = std::fs::remove_dir_all(d);
}

/// A rattleback run (`--system rattleback` or `rattleback:paraboloid`)
/// with its scene.
fn rattleback_scene(system: &str, d: &Path, duration: &str) -> (view::Scene, PathBuf) {
    let csv = d.join(format!("{}.csv", system.replace(':', "_")));
    let o = kanegen(&[
        "simulate",
        "--system",
        system,
        "--duration",
        duration,
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&csv).unwrap();
    let r = kanegen_systems::resolve(system, false).unwrap();
    let values = kanegen::cmd::system::values(&r.info(), &[]).unwrap();
    let s = view::scene(
        &text,
        &Source::System {
            system: &r,
            values: &values,
        },
    )
    .unwrap();
    (s, csv)
}

/// The body's lowest point in the view, from its centre O, its quaternion
/// in the view and the closed form of its surface (Kane and Levinson's
/// defaults): the point whose outward normal is the view's −z.
fn lowest_point(surface: &str, o: [f64; 3], q: [f64; 4]) -> [f64; 3] {
    let (a, b, c) = (0.2, 0.03, 0.02);
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    let [w, x, y, z] = q.map(|v| v / n);
    // the body's axes in the view: the columns of the rotation
    let r = [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ];
    // the view's down on the body's axes: minus the third row
    let mu = [-r[2][0], -r[2][1], -r[2][2]];
    let p = if surface == "paraboloid" {
        let (r1, r2) = (a * a / c, b * b / c);
        let (px, py) = (r1 * mu[0] / mu[2], r2 * mu[1] / mu[2]);
        [px, py, c - (px * mu[0] + py * mu[1]) / (2.0 * mu[2])]
    } else {
        let l = [a * a * mu[0], b * b * mu[1], c * c * mu[2]];
        let s = (l[0] * mu[0] + l[1] * mu[1] + l[2] * mu[2]).sqrt();
        l.map(|v| v / s)
    };
    std::array::from_fn(|i| o[i] + (0..3).map(|j| r[i][j] * p[j]).sum::<f64>())
}

/// The rattleback's scene (either body surface): at every frame the drawn
/// body, posed by its centre and quaternion in the view, touches the plane
/// z = 0 at the contact point the scene draws, and the scene's tilt and
/// spin are the run's.
#[test]
fn rattleback_scene_touches_the_plane_at_its_contact() {
    let d = dir("rattleback-scene");
    for (system, surface) in [
        ("rattleback", "ellipsoid"),
        ("rattleback:paraboloid", "paraboloid"),
    ] {
        let (s, _) = rattleback_scene(system, &d, "20");
        assert_eq!(s.kind, "rattleback");
        assert_eq!(s.extra["rattleback"]["surface"], surface);
        let (spin, tilt) = (s.channel("spin").unwrap(), s.channel("tilt").unwrap());
        let worst = contact_gap(&s, surface);
        let max_tilt = tilt.iter().fold(0.0f32, |m, &v| m.max(v));
        eprintln!(
            "{system}: {} frames, the drawn body's lowest point within {worst:e} m of the contact; tilt up to {max_tilt} deg",
            s.frames.len()
        );
        // float32 channels: about 1e-7 of the body's size
        assert!(worst < 1e-6, "{system}: {worst:e}");
        assert!(max_tilt > 0.4 && max_tilt < 60.0, "{max_tilt}");
        // the spin reverses in the scene as in the run
        assert!(spin[0] > 4.9 && spin.iter().any(|&v| v < -1.0));
    }
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn browser_shows_the_rattleback_rocking_on_its_contact() {
    let Some(exe) = chromium() else { return };
    let d = dir("browser-rattleback");
    let html = d.join("rattleback.html");
    let (s, _) = rattleback_scene("rattleback", &d, "20");
    std::fs::write(&html, s.html()).unwrap();
    // open it at two frames' own times: between frames the page
    // interpolates, and the contact point moves over the hull about a²/c =
    // 2 m per radian of tilt, so only a frame's pose is exact
    let times = s.channel("t").unwrap();
    let at = |t: f64| f64::from(times[times.iter().position(|&v| f64::from(v) >= t).unwrap()]);
    let (pa, pb) = check_moves(exe, &html, "rattleback", at(1.0), at(4.0));
    // the body the page drew (its centre and axes from three's matrix)
    // touches the plane at the contact it drew
    for p in [pa, pb] {
        let v =
            |k: &str| -> [f64; 3] { std::array::from_fn(|i| p["pose"][k][i].as_f64().unwrap()) };
        let (o, b) = (v("O"), [v("b1"), v("b2"), v("b3")]);
        let mu: [f64; 3] = std::array::from_fn(|j| -b[j][2]);
        let (a, bb, c) = (0.2, 0.03, 0.02);
        let l = [a * a * mu[0], bb * bb * mu[1], c * c * mu[2]];
        let s = (l[0] * mu[0] + l[1] * mu[1] + l[2] * mu[2]).sqrt();
        let low: [f64; 3] =
            std::array::from_fn(|i| o[i] + (0..3).map(|j| b[j][i] * l[j] / s).sum::<f64>());
        let contact = v("contact");
        for i in 0..3 {
            assert!((low[i] - contact[i]).abs() < 2e-6, "{low:?} vs {p}");
        }
    }
    let _ = std::fs::remove_dir_all(d);
}

/// The tippe top of docs/tops.md (`--orientation quaternion`, the smooth
/// law, r2 < 0, no fall limit) written with `--view`, and its scene: every
/// row's energy was checked against the quaternion model's (or the page
/// would not have been written), the drawn orientation is the run's
/// (the scene's quaternion gives the CSV's tilt and symmetry axis), and it
/// turns over.
fn tippe_top(d: &Path) -> (PathBuf, PathBuf) {
    let sim = [common::TIPPE_TOP, common::TIPPE_PARAMS, common::TIPPE_RUN].concat();
    let view = [common::TIPPE_TOP, common::TIPPE_PARAMS].concat();
    (page_twice(d, "tippe", &sim, &view), d.join("tippe.html"))
}

/// `kanegen simulate SIM --out D/NAME.csv --view D/NAME.html`, then
/// `kanegen view` of that CSV with `view_args`: the same page, byte for
/// byte. Returns the CSV's path.
fn page_twice(d: &Path, name: &str, sim: &[&str], view_args: &[&str]) -> PathBuf {
    let (csv, html, again) = (
        d.join(format!("{name}.csv")),
        d.join(format!("{name}.html")),
        d.join(format!("{name}-again.html")),
    );
    let (c, h, a) = (
        csv.to_str().unwrap(),
        html.to_str().unwrap(),
        again.to_str().unwrap(),
    );
    let o = kanegen(&[&["simulate"][..], sim, &["--out", c, "--view", h]].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = kanegen(&[&["view", c][..], view_args, &["--out", a]].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read(&html).unwrap(),
        std::fs::read(&again).unwrap()
    );
    csv
}

/// `kanegen view CSV ARGS` is refused: exit status 2 and one line naming
/// the energy the rows did not match.
fn refused_by_energy(csv: &Path, args: &[&str]) {
    let out = csv.with_extension("refused.html");
    let o = kanegen(
        &[
            &["view", csv.to_str().unwrap()][..],
            args,
            &["--out", out.to_str().unwrap()],
        ]
        .concat(),
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(
        err.contains("energy") && err.trim().lines().count() == 1,
        "{args:?}: {err}"
    );
    assert!(!out.exists(), "nothing written");
}

/// The largest distance, over the frames, between the drawn rattleback's
/// lowest point (from its centre and quaternion in the view) and the
/// contact point the scene draws, each of which is on the plane.
fn contact_gap(s: &view::Scene, surface: &str) -> f64 {
    let c = |n: &str| s.channel(n).unwrap();
    let (o, q, p) = (
        ["ox", "oy", "oz"].map(c),
        ["qw", "qx", "qy", "qz"].map(c),
        ["cx", "cy", "cz"].map(c),
    );
    let mut worst = 0.0f64;
    for k in 0..s.frames.len() {
        let low = lowest_point(
            surface,
            o.each_ref().map(|v| f64::from(v[k])),
            q.each_ref().map(|v| f64::from(v[k])),
        );
        for i in 0..3 {
            worst = worst.max((low[i] - f64::from(p[i][k])).abs());
        }
        assert!(p[2][k] == 0.0, "the contact is on the plane");
    }
    worst
}

#[test]
fn the_tippe_top_view_draws_the_runs_orientation_and_turns_over() {
    let d = dir("tippe-scene");
    // `kanegen view` of the CSV gives the same page byte for byte
    let (csv, _) = tippe_top(&d);
    // another r2 does not match the run's energy: refused, one line
    let other: Vec<&str> = common::TIPPE_PARAMS
        .iter()
        .map(|a| if *a == "r2=-0.3" { "r2=-0.2" } else { a })
        .collect();
    refused_by_energy(&csv, &[common::TIPPE_TOP, &other[..]].concat());
    // the scene against the CSV's own tilt and axis columns
    let text = std::fs::read_to_string(&csv).unwrap();
    let table = view::parse_csv(&text).unwrap();
    let models = kanegen::cmd::view::QuaternionModels::on("flat").unwrap();
    let mut params = kanegen_runtime::TopParams::paper();
    (params.m, params.r1, params.r2, params.i1, params.i3) = (15.0, 1.5, -0.3, 12.15, 13.5);
    let s = view::scene(
        &text,
        &Source::Top {
            model: &kanegen_systems::top::Flat,
            surface: "flat",
            params,
            band: None,
            mu_s: 0.3,
            quaternion: Some(models.top()),
            sliding: None,
        },
    )
    .unwrap();
    assert_eq!(s.extra["top"]["quaternion"], true);
    let c = |n: &str| s.channel(n).unwrap();
    let (t, q, tilt) = (c("t"), ["qw", "qx", "qy", "qz"].map(c), c("tilt"));
    let (kt, ka) = (
        table.col("tilt").unwrap(),
        ["axis_x", "axis_y", "axis_z"].map(|n| table.col(n).unwrap()),
    );
    let mut worst = 0.0f64;
    for (k, &tk) in t.iter().enumerate() {
        let row = table
            .rows
            .iter()
            .find(|r| (r[0] as f32) == tk)
            .expect("a frame is a row");
        let [w, x, y, z] = q.each_ref().map(|v| f64::from(v[k]));
        // e3 on the ground's basis: the rotation's third column
        let e3 = [
            2.0 * (x * z + w * y),
            2.0 * (y * z - w * x),
            1.0 - 2.0 * (x * x + y * y),
        ];
        for i in 0..3 {
            worst = worst.max((e3[i] - row[ka[i]]).abs());
        }
        let tilt_deg = f64::from(tilt[k]).to_degrees();
        assert!(
            (tilt_deg - row[kt]).abs() < 1e-3,
            "{tilt_deg} vs {}",
            row[kt]
        );
    }
    eprintln!(
        "tippe top: {} frames; the scene's symmetry axis within {worst:e} of the CSV's; tilt from {:.2} to {:.2} deg",
        t.len(),
        f64::from(tilt[0]).to_degrees(),
        f64::from(*tilt.last().unwrap()).to_degrees()
    );
    assert!(worst < 1e-6, "{worst:e}");
    assert!(f64::from(tilt[0]).to_degrees() < 10.0);
    assert!(
        f64::from(*tilt.last().unwrap()).to_degrees() > 170.0,
        "it turns over"
    );
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn browser_shows_the_tippe_top_turning_over() {
    let Some(exe) = chromium() else { return };
    let d = dir("browser-tippe");
    let (_, html) = tippe_top(&d);
    let (pa, pb) = check_moves(exe, &html, "tippe", 0.5, 5.0);
    // stem up at 0.5 s, down at 5 s: the drawn e3's vertical component
    let e3z = |p: &serde_json::Value| p["pose"]["e3"][2].as_f64().unwrap();
    eprintln!(
        "tippe top drawn: e3 z {} at 0.5 s, {} at 5 s",
        e3z(&pa),
        e3z(&pb)
    );
    assert!(e3z(&pa) > 0.9 && e3z(&pb) < -0.9, "{pa} {pb}");
    let _ = std::fs::remove_dir_all(d);
}

/// The rattleback's Coulomb run with `--view`, from Kane and Levinson's
/// start with G pushed sideways (it slides, sticks and rolls): the page
/// equals `kanegen view` of its CSV; the drawn body touches the plane at
/// the contact at every frame, sliding or rolling; the sliding rows are
/// the path's red phase; another parameter is refused by the rolling rows'
/// energy.
#[test]
fn the_rattlebacks_coulomb_run_is_drawn_with_its_sliding() {
    let d = dir("rattleback-coulomb");
    let pushed = "0.9999809615320856,0.004363267749186967,0.004363267749186967,0.000019038467914355635,0,0,-0.0019559443652495075,-0.03692769957252447,0,0,-5";
    let sim = [
        "--system",
        "rattleback",
        "--contact",
        "coulomb",
        "--mu-s",
        "0.3",
        "--mu-k",
        "0.3",
        "--x0",
        pushed,
        "--duration",
        "2",
    ];
    let csv = page_twice(&d, "c", &sim, &["--system", "rattleback"]);
    refused_by_energy(&csv, &["--system", "rattleback", "--param", "h=0.012"]);
    let text = std::fs::read_to_string(&csv).unwrap();
    let r = kanegen_systems::resolve("rattleback", false).unwrap();
    let values = kanegen::cmd::system::values(&r.info(), &[]).unwrap();
    let s = view::scene(
        &text,
        &Source::System {
            system: &r,
            values: &values,
        },
    )
    .unwrap();
    assert_eq!(s.kind, "rattleback");
    // the path's phase: 2 on the frames of sliding rows
    let table = view::parse_csv(&text).unwrap();
    let ks = table.col("sliding").unwrap();
    let phase: Vec<u8> = s
        .channel("t")
        .unwrap()
        .iter()
        .map(|&t| {
            let row = table.rows.iter().find(|r| r[0] as f32 == t).unwrap();
            if row[ks] == 1.0 { 2 } else { 0 }
        })
        .collect();
    assert_eq!(s.extra["trail"]["phase"], view::base64(&phase).as_str());
    let slides = phase.iter().filter(|&&p| p == 2).count();
    assert!(
        slides > 0 && slides < phase.len(),
        "{slides} of {}",
        phase.len()
    );
    let worst = contact_gap(&s, "ellipsoid");
    eprintln!(
        "rattleback Coulomb run: {} frames, {slides} sliding; the drawn body's lowest point within {worst:e} m of the contact",
        s.frames.len()
    );
    assert!(worst < 1e-6, "{worst:e}");
    let _ = std::fs::remove_dir_all(d);
}

/// The smooth law in the paper's angles (`--contact coulomb --friction
/// smooth`): `simulate --view` and `kanegen view` of its CSV give the same
/// page, whose rows' energy was checked against the sliding top's (q1..q5,
/// u1..u5); another mass, or the view without the friction law (the
/// rolling model's energy), is refused in one line naming the energy.
#[test]
fn the_smooth_law_in_the_papers_angles_is_drawn() {
    let d = dir("smooth-angles");
    let law = ["--contact", "coulomb", "--friction", "smooth"];
    let sim = [&["--case", "3", "--duration", "2"][..], &law].concat();
    let csv = page_twice(&d, "s", &sim, &law);
    refused_by_energy(&csv, &[&law[..], &["--param", "m=21"]].concat());
    refused_by_energy(&csv, &[]);
    let _ = std::fs::remove_dir_all(d);
}
