//! The top in quaternion coordinates from the command line (issue 27):
//! `kanegen simulate --orientation quaternion` gives the paper's motion
//! where both orientations are valid (rolling, the smooth law, the exact
//! stick-slip law), turns a tippe top over (`--surface flat --contact
//! coulomb --param r2=-... --fall-limit none`, under the smooth law and the
//! exact one) with Jellett's integral conserved and the energy never
//! rising, and refuses what it does not run in one line with exit status 2.
//! `cargo test --test tippe_top -- --nocapture` prints the measured numbers
//! docs/tops.md quotes.

mod common;

/// A CSV's columns by name.
struct Csv {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
    events: Vec<String>,
}

impl Csv {
    /// The `# event` lines' (time, kind).
    fn kinds(&self) -> Vec<(f64, String)> {
        self.events
            .iter()
            .map(|l| {
                let mut f = l.splitn(3, ',');
                (
                    f.next().unwrap().parse().unwrap(),
                    f.next().unwrap().to_string(),
                )
            })
            .collect()
    }

    fn col(&self, name: &str) -> Vec<f64> {
        let k = self
            .header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.header));
        self.rows.iter().map(|r| r[k]).collect()
    }
}

/// Runs `kanegen simulate ARGS` and reads its CSV from standard output
/// (an empty field is NaN).
fn simulate(args: &[&str]) -> Csv {
    let mut a = vec!["simulate"];
    a.extend_from_slice(args);
    let out = common::kanegen(&a, "");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{a:?}: {err}");
    let text = String::from_utf8(out.stdout).expect("UTF-8");
    let mut lines = text.lines();
    let header = lines
        .next()
        .expect("header")
        .split(',')
        .map(String::from)
        .collect();
    let mut rows = Vec::new();
    let mut events = Vec::new();
    for l in lines {
        if let Some(e) = l.strip_prefix("# event ") {
            events.push(e.to_string());
        } else if !l.starts_with('#') {
            rows.push(
                l.split(',')
                    .map(|v| {
                        if v.is_empty() {
                            f64::NAN
                        } else {
                            v.parse().unwrap()
                        }
                    })
                    .collect(),
            );
        }
    }
    Csv {
        header,
        rows,
        events,
    }
}

/// What both tippe-top runs check: the tilt at the end and when it first
/// passes 170°, Jellett's integral's largest relative drift, the energy's
/// largest rise between rows, the largest |e·e − 1| and the smallest Fn.
struct Turnover {
    last: f64,
    first_170: Option<f64>,
    dj: f64,
    rise: f64,
    max_norm: f64,
    min_fn: f64,
}

impl Turnover {
    fn of(c: &Csv) -> Turnover {
        let (t, tilt, j, e) = (c.col("t"), c.col("tilt"), c.col("jellett"), c.col("energy"));
        Turnover {
            last: *tilt.last().unwrap(),
            first_170: t
                .iter()
                .zip(&tilt)
                .find(|(_, a)| **a > 170.0)
                .map(|(t, _)| *t),
            dj: j
                .iter()
                .map(|v| (v - j[0]).abs() / j[0].abs())
                .fold(0.0, f64::max),
            rise: e.windows(2).map(|w| w[1] - w[0]).fold(f64::MIN, f64::max),
            max_norm: c
                .col("norm_residual")
                .iter()
                .fold(0.0f64, |m, v| m.max(v.abs())),
            min_fn: c.col("fn").iter().fold(f64::INFINITY, |m, v| m.min(*v)),
        }
    }
}

/// The largest |a − b| / scale over two columns.
fn worst(a: &[f64], b: &[f64], scale: f64) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / scale)
        .fold(0.0, f64::max)
}

/// The largest difference of two angles, modulo 2π.
fn worst_angle(a: &[f64], b: &[f64]) -> f64 {
    let tau = std::f64::consts::TAU;
    a.iter()
        .zip(b)
        .map(|(x, y)| {
            let d = (x - y).rem_euclid(tau);
            d.min(tau - d)
        })
        .fold(0.0, f64::max)
}

/// The tilt acos(cos q3 cos q4) of the paper's angles, degrees.
fn tilt_of(q3: &[f64], q4: &[f64]) -> Vec<f64> {
    q3.iter()
        .zip(q4)
        .map(|(a, b)| (a.cos() * b.cos()).clamp(-1.0, 1.0).acos().to_degrees())
        .collect()
}

const TIGHT: [&str; 4] = ["--rtol", "1e-12", "--atol", "1e-12"];

/// Compares the paper's-angle run `e` with the quaternion run `q` on the
/// columns both have; returns the largest difference, each relative to
/// its scale (positions in cm, angles and the tilt in rad, the rest
/// relative to their largest magnitude).
fn compare(e: &Csv, q: &Csv, with_jellett: bool) -> f64 {
    assert_eq!(e.col("t"), q.col("t"));
    let mut w = 0.0f64;
    for c in ["q1", "q2"] {
        w = w.max(worst(&e.col(c), &q.col(c), 1.0));
    }
    for c in ["q3", "q4", "q5"] {
        w = w.max(worst_angle(&e.col(c), &q.col(c)));
    }
    let tilt_e = tilt_of(&e.col("q3"), &e.col("q4"));
    // the tilt is in degrees: its difference in radians, as the angles'
    w = w.max(worst(&tilt_e, &q.col("tilt"), 1f64.to_degrees()));
    // the symmetry axis d3 on C's basis, from the paper's angles (d3 =
    // sin q4 c1 − sin q3 cos q4 c2 + cos q3 cos q4 c3), against the
    // quaternion run's columns (and the angles' own, where written)
    let (q3, q4) = (e.col("q3"), e.col("q4"));
    let axis: [Vec<f64>; 3] = [
        q4.iter().map(|b| b.sin()).collect(),
        q3.iter()
            .zip(&q4)
            .map(|(a, b)| -a.sin() * b.cos())
            .collect(),
        q3.iter().zip(&q4).map(|(a, b)| a.cos() * b.cos()).collect(),
    ];
    for (k, c) in ["axis_x", "axis_y", "axis_z"].into_iter().enumerate() {
        w = w.max(worst(&axis[k], &q.col(c), 1.0));
        if e.header.iter().any(|h| h == c) {
            assert!(worst(&axis[k], &e.col(c), 1.0) < 1e-14, "{c}");
        }
    }
    let mut cols = vec!["energy", "fn"];
    if with_jellett {
        cols.push("jellett");
    }
    for c in cols {
        let a = e.col(c);
        let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        w = w.max(worst(&a, &q.col(c), scale));
    }
    w
}

/// Table 2's Case 3 on the bowl, rolling, 1 s, in both orientations; and
/// a sliding tippe top under the smooth law in both: the same motion to
/// 1e-9 (q4 stays well away from ±90° in both runs).
#[test]
fn both_orientations_give_the_same_motion() {
    let mut a = vec!["--case", "3", "--duration", "1", "--grid", "0.01"];
    a.extend(TIGHT);
    let e = simulate(&a);
    a.extend(["--orientation", "quaternion"]);
    let q = simulate(&a);
    assert_eq!(
        q.header,
        "t,q1,q2,e0,e1,e2,e3,w1,w2,w3,q3,q4,q5,tilt,axis_x,axis_y,axis_z,fn,ff,energy,jellett,norm_residual"
            .split(',')
            .collect::<Vec<_>>()
    );
    assert_eq!(e.rows.len(), 101);
    let w = compare(&e, &q, false);
    println!("rolling, bowl, Case 3, 1 s: largest difference {w:.2e}");
    assert!(w < 1e-9, "{w}");
    let norm = q.col("norm_residual");
    assert!(worst(&norm, &vec![0.0; norm.len()], 1.0) < 1e-10);

    let mut s = vec![
        "--surface",
        "flat",
        "--contact",
        "coulomb",
        "--friction",
        "smooth",
        "--mu-k",
        "0.3",
        "--x0",
        "0,0,0.2,-0.1,0,5,-3,1,2,150",
        "--duration",
        "1",
        "--grid",
        "0.01",
    ];
    s.extend(common::TIPPE_PARAMS);
    s.extend(TIGHT);
    let e = simulate(&s);
    s.extend(["--orientation", "quaternion"]);
    let q = simulate(&s);
    let w = compare(&e, &q, true);
    println!("sliding (smooth law), flat, tippe top, 1 s: largest difference {w:.2e}");
    assert!(w < 1e-9, "{w}");
    for c in ["slip_speed", "ff"] {
        let scale = e.col(c).iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(worst(&e.col(c), &q.col(c), scale) < 1e-9, "{c}");
    }
}

/// The tippe top of docs/tops.md (R = 1.5 cm, mass centre 0.3 cm below
/// the sphere's centre, I1/I3 = 0.9: inside 1 − α < I1/I3 < 1 + α with α =
/// 0.2) spun at 150 rad/s from a tilt of 0.1 rad turns over: the tilt goes
/// from 5.73° to above 170°, Jellett's integral holds to integration
/// accuracy, the energy never rises and the top stays on the surface.
#[test]
fn simulate_turns_a_tippe_top_over() {
    let c = simulate(&[common::TIPPE_TOP, common::TIPPE_PARAMS, common::TIPPE_RUN].concat());
    let (tilt, j, e) = (c.col("tilt"), c.col("jellett"), c.col("energy"));
    assert!((tilt[0] - 0.1f64.to_degrees()).abs() < 1e-9, "{}", tilt[0]);
    let Turnover {
        last,
        first_170,
        dj,
        rise,
        max_norm,
        min_fn,
    } = Turnover::of(&c);
    println!(
        "tippe top, 6 s: tilt {:.2} -> {last:.2} deg (first above 170 deg at {first_170:?} s), energy {:.1} -> {:.1} erg, largest rise between rows {rise:.3e} erg, J0 = {:.6}, |dJ/J0| <= {dj:.2e}, |e.e - 1| <= {max_norm:.2e}, smallest Fn {:.1} dyne",
        tilt[0],
        e[0],
        e.last().unwrap(),
        j[0],
        min_fn
    );
    assert!(last > 170.0, "{last}");
    assert!(dj < 1e-8, "{dj}");
    // the smooth law only dissipates: the energy falls, up to the
    // integration's error on a 1.5e5 erg run
    assert!(rise < 1e-4, "{rise}");
    assert!(e.last().unwrap() < &(0.6 * e[0]));
    assert!(c.col("fn").iter().all(|v| *v > 0.0), "{min_fn}");
    assert!(max_norm < 1e-9, "{max_norm}");
    // the paper's angles are recovered where defined, absent through
    // q4 = ±90° they are not (the CSV's fields are then empty)
    assert!(
        c.col("q3")
            .iter()
            .all(|v| v.is_nan() || v.abs() <= std::f64::consts::PI)
    );
    assert!(c.events.is_empty(), "{:?}", c.events);
}

/// A bad orientation or combination: exit status 2 with one line.
#[test]
fn bad_values_exit_2_with_one_line() {
    let cases: &[(&[&str], &str)] = &[
        (
            &["simulate", "--case", "1", "--orientation", "euler"],
            "--orientation: unknown orientation `euler` (euler123, quaternion)",
        ),
        (
            &[
                "simulate",
                "--case",
                "1",
                "--orientation",
                "quaternion",
                "--contact",
                "coulomb",
                "--mu-k",
                "0.5",
            ],
            "--mu-k: mu_k = 0.5 is outside its domain (within [0, 0.3])",
        ),
        (
            &["simulate", "--case", "1", "--friction", "smooth"],
            "--friction: only with --contact coulomb",
        ),
        (
            &[
                "simulate",
                "--case",
                "1",
                "--contact",
                "coulomb",
                "--friction",
                "sticky",
            ],
            "--friction: unknown friction law `sticky` (exact, smooth)",
        ),
        (
            &[
                "simulate",
                "--case",
                "1",
                "--contact",
                "coulomb",
                "--friction",
                "smooth",
                "--v-eps",
                "0",
            ],
            "--v-eps: expected a positive slip speed",
        ),
        (
            &["simulate", "--case", "1", "--v-eps", "2"],
            "--v-eps: only with --friction smooth",
        ),
        (
            &[
                "simulate",
                "--case",
                "1",
                "--orientation",
                "quaternion",
                "--model",
                "eq40",
            ],
            "--model: eq40 and eq40-corrected are in the paper's angles",
        ),
        (
            &[
                "sweep",
                "--param",
                "q1=1:2:2",
                "--orientation",
                "quaternion",
            ],
            "--orientation: kanegen sweep runs the paper's angles only",
        ),
        (
            &[
                "simulate",
                "--system",
                "pendulum:1",
                "--x0",
                "0,0,0,0",
                "--duration",
                "1",
                "--orientation",
                "quaternion",
            ],
            "--orientation: only for --system top",
        ),
    ];
    for (args, want) in cases {
        let out = common::kanegen(args, "");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: `{err}` lacks `{want}`");
        assert!(out.stdout.is_empty(), "{args:?}");
    }
}

/// The exact stick-slip law in both orientations: Table 2's Case 1 on the
/// bowl with μs = 0.1, μk = 0.08 slides from the start, sticks at 0.019 s
/// and slips again at 0.345 s (tilt below 10°): the same events, and the
/// same motion to 1e-9, in the paper's angles (`kanegen_runtime::coulomb`'s
/// run) and in quaternion coordinates (the same problem through
/// `GeneralTop`); the quaternion CSV has the quaternion columns with the
/// Coulomb CSV's `sliding`, `work_drive` and `work_friction`.
#[test]
fn the_exact_law_gives_the_same_stick_slip_in_both_orientations() {
    let mut a = vec![
        "--case",
        "1",
        "--contact",
        "coulomb",
        "--mu-s",
        "0.1",
        "--mu-k",
        "0.08",
        "--duration",
        "0.4",
        "--grid",
        "0.01",
    ];
    a.extend(TIGHT);
    let e = simulate(&a);
    a.extend(["--orientation", "quaternion"]);
    let q = simulate(&a);
    assert_eq!(
        q.header,
        "t,q1,q2,e0,e1,e2,e3,u1,u2,w1,w2,w3,q3,q4,q5,tilt,axis_x,axis_y,axis_z,sliding,slip_speed,fn,ff,energy,jellett,norm_residual,work_drive,work_friction"
            .split(',')
            .collect::<Vec<_>>()
    );
    assert_eq!(e.rows.len(), 41);
    // the events: the same kinds in the same order, at the same times
    let kinds = |c: &Csv| -> Vec<(f64, String)> {
        c.events
            .iter()
            .map(|l| {
                let mut f = l.splitn(3, ',');
                let t: f64 = f.next().unwrap().parse().unwrap();
                (t, f.next().unwrap().to_string())
            })
            .collect()
    };
    let (ke, kq) = (kinds(&e), kinds(&q));
    assert_eq!(
        ke.iter().map(|k| k.1.as_str()).collect::<Vec<_>>(),
        ["stick", "slide"],
        "{:?}",
        e.events
    );
    assert_eq!(ke.len(), kq.len(), "{:?} vs {:?}", e.events, q.events);
    let mut dt = 0.0f64;
    for (x, y) in ke.iter().zip(&kq) {
        assert_eq!(x.1, y.1);
        dt = dt.max((x.0 - y.0).abs());
    }
    assert_eq!(e.col("sliding"), q.col("sliding"));
    let mut w = compare(&e, &q, false);
    let uscale = ["u1", "u2"]
        .iter()
        .flat_map(|c| e.col(c))
        .fold(0.0f64, |m, v| m.max(v.abs()));
    for c in ["u1", "u2", "slip_speed"] {
        w = w.max(worst(&e.col(c), &q.col(c), uscale));
    }
    for c in ["ff", "work_friction"] {
        let scale = e.col(c).iter().fold(0.0f64, |m, v| m.max(v.abs()));
        w = w.max(worst(&e.col(c), &q.col(c), scale));
    }
    let norm = q.col("norm_residual");
    let max_norm = norm.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    println!(
        "exact stick-slip, bowl, Case 1, mu_s 0.1, mu_k 0.08, 0.4 s: events {:?}, largest difference of the event times {dt:.2e} s, of the columns {w:.2e}, |e.e - 1| <= {max_norm:.2e}",
        ke.iter().map(|k| (k.0, k.1.as_str())).collect::<Vec<_>>()
    );
    assert!(dt < 1e-9, "{dt}");
    assert!(w < 1e-9, "{w}");
    assert!(max_norm < 1e-10, "{max_norm}");
}

/// A tippe top under the exact stick-slip law turns over while it slides
/// and then rolls on its stem: R = 1.5 cm, the mass centre 0.6 cm below
/// the sphere's centre (α = 0.4, so 0.6 < I1/I3 < 1.4), I1/I3 = 0.9, μs =
/// μk = 0.03, spun at 150 rad/s from a tilt of 0.1 rad. Jellett's integral
/// holds, the energy never rises and what it loses is the friction's work.
#[test]
fn the_exact_law_turns_a_tippe_top_over() {
    let c = simulate(&[
        "--surface",
        "flat",
        "--orientation",
        "quaternion",
        "--contact",
        "coulomb",
        "--mu-s",
        "0.03",
        "--mu-k",
        "0.03",
        "--fall-limit",
        "none",
        "--param",
        "m=15",
        "--param",
        "r1=1.5",
        "--param",
        "r2=-0.6",
        "--param",
        "I1=12.15",
        "--param",
        "I3=13.5",
        "--x0",
        "0,0,0.1,0,0,0,0,0,0,150",
        "--duration",
        "8.5",
        "--grid",
        "0.01",
    ]);
    let (t, tilt, j, e, wf, sl) = (
        c.col("t"),
        c.col("tilt"),
        c.col("jellett"),
        c.col("energy"),
        c.col("work_friction"),
        c.col("sliding"),
    );
    assert!((tilt[0] - 0.1f64.to_degrees()).abs() < 1e-9, "{}", tilt[0]);
    let Turnover {
        last,
        first_170,
        dj,
        rise,
        max_norm,
        min_fn,
    } = Turnover::of(&c);
    let balance = e
        .iter()
        .zip(&wf)
        .map(|(e1, w)| (e1 + w - e[0]).abs())
        .fold(0.0, f64::max);
    let stick = c.events.first().cloned().unwrap_or_default();
    println!(
        "tippe top, exact law, 8.5 s: tilt {:.2} -> {last:.2} deg (first above 170 deg at {first_170:?} s), energy {:.1} -> {:.1} erg, largest rise between rows {rise:.3e} erg, |E + W_friction - E0| <= {balance:.2e} erg, J0 = {:.6}, |dJ/J0| <= {dj:.2e}, |e.e - 1| <= {max_norm:.2e}, smallest Fn {:.1} dyne, events {:?}",
        tilt[0],
        e[0],
        e.last().unwrap(),
        j[0],
        min_fn,
        c.events
    );
    assert!(last > 170.0, "{last}");
    assert!(dj < 1e-8, "{dj}");
    // friction only dissipates: up to the integration's error
    assert!(rise < 1e-6, "{rise}");
    assert!(balance < 1e-5 * e[0], "{balance}");
    assert!(e.last().unwrap() < &(0.5 * e[0]));
    assert!(c.col("fn").iter().all(|v| *v > 0.0), "{min_fn}");
    assert!(max_norm < 1e-8, "{max_norm}");
    // it slides until it has turned over, then sticks and rolls
    assert_eq!(c.events.len(), 1, "{:?}", c.events);
    assert!(
        stick.contains(",stick,") && stick.ends_with("rolls"),
        "{stick}"
    );
    let t_stick: f64 = stick.split(',').next().unwrap().parse().unwrap();
    assert!(t_stick > first_170.unwrap(), "{t_stick}");
    for (k, s) in sl.iter().enumerate() {
        assert_eq!(*s, if t[k] < t_stick { 1.0 } else { 0.0 }, "t = {}", t[k]);
    }
}

/// The powered top (`--powered`: the paper's torque band and drag) in
/// quaternion coordinates from the command line, rolling and under the
/// exact law, against the paper's angles: powered Case 3 on the bowl, 30
/// s at the default tolerances, every 0.1 s. The drag acts on u5 = q̇5 in
/// the paper's angles and on w3 = ω·d3 (= q̇5 + sin q4 q̇3) in quaternion
/// coordinates, so the runs differ by that term: the same events (kinds,
/// in order; the rolling run's grazing `slip` reports only counted, to
/// one) at times within 1e-3 s (1.1e-4 s measured, rolling, at 1e-12:
/// `cargo test -p kanegen-runtime --test powered_quaternion`, where the
/// paper's angles with the drag moved onto ω·d3 agree with the quaternion
/// run to 2.4e-9 s), q1, q2 within 1e-2 cm, the energy within 1e-4 of its
/// largest. With the exact law the quaternion CSV's energy balance E = E0
/// + W_drive − W_friction closes, with the drive's work positive.
#[test]
fn the_powered_top_runs_in_quaternion_coordinates() {
    for contact in ["rolling", "coulomb"] {
        let a = [
            "--case",
            "3",
            "--powered",
            "--contact",
            contact,
            "--grid",
            "0.1",
        ];
        let e = simulate(&a);
        let mut b = a.to_vec();
        b.extend(["--orientation", "quaternion"]);
        let q = simulate(&b);
        assert_eq!(e.col("t"), q.col("t"));
        assert_eq!(q.rows.len(), 301);
        // the rolling run's `slip` events are reports (not terminal) where
        // Ff/Fn touches mu_s = 0.3 at its peak (0.3000 in the details): a
        // grazing crossing, which the drag's term adds or removes (the
        // quaternion run has one more, at 27.399 s); the rest are compared
        let (all_e, all_q) = (e.kinds(), q.kinds());
        let no_slip = |k: &[(f64, String)]| -> Vec<(f64, String)> {
            k.iter().filter(|k| k.1 != "slip").cloned().collect()
        };
        let slips = |k: &[(f64, String)]| k.iter().filter(|k| k.1 == "slip").count();
        assert!(slips(&all_e).abs_diff(slips(&all_q)) <= 1);
        let (ke, kq) = (no_slip(&all_e), no_slip(&all_q));
        assert_eq!(ke.len(), kq.len(), "{:?} vs {:?}", e.events, q.events);
        let mut dt = 0.0f64;
        for (x, y) in ke.iter().zip(&kq) {
            assert_eq!(x.1, y.1, "{:?} vs {:?}", e.events, q.events);
            dt = dt.max((x.0 - y.0).abs());
        }
        let bands = kq.iter().filter(|k| k.1.starts_with("band_")).count();
        let dq = worst(&e.col("q1"), &q.col("q1"), 1.0).max(worst(&e.col("q2"), &q.col("q2"), 1.0));
        let en = e.col("energy");
        let emax = en.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let de = worst(&en, &q.col("energy"), emax);
        let res = q
            .col("norm_residual")
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        println!(
            "powered Case 3, {contact}, 30 s: {} / {} events (angles / quaternion; {bands} band, {} / {} slip), other events' times {dt:.1e} s, q1/q2 {dq:.1e} cm, energy {de:.1e} of its largest, max |e.e - 1| {res:.1e}",
            all_e.len(),
            all_q.len(),
            slips(&all_e),
            slips(&all_q)
        );
        assert!(bands >= 10, "{:?}", q.events);
        assert!(dt < 1e-3, "{dt}");
        assert!(dq < 1e-2, "{dq}");
        assert!(de < 1e-4, "{de}");
        // the drift of e·e over 30 s at rtol = atol = 1e-10 (4.4e-9 rolling)
        assert!(res < 1e-8, "{res}");
        if contact == "coulomb" {
            let (w_d, w_f) = (q.col("work_drive"), q.col("work_friction"));
            let en = q.col("energy");
            let bal = (0..en.len())
                .map(|i| (en[i] - (en[0] + w_d[i] - w_f[i])).abs())
                .fold(0.0f64, f64::max);
            println!(
                "  energy balance {bal:.1e} erg; drive work {:.6e} erg",
                w_d[w_d.len() - 1]
            );
            assert!(w_d[w_d.len() - 1] > 1e5);
            assert!(bal < 1e-6 * emax, "{bal}");
            assert!(kq.iter().any(|k| k.1 == "slide") && kq.iter().any(|k| k.1 == "stick"));
        }
    }
}

/// The torque band under the smooth law (`--powered --friction smooth`),
/// powered Case 3 on the bowl. Without the drag (`--nu 0`: the drag acts
/// on u5 = q5' in the paper's angles and on w3 = ω·d3 in quaternion
/// coordinates) both orientations give the same motion: the band's events
/// and the rows every 0.1 s over 10 s, at rtol = atol = 1e-12. With the
/// drag, in quaternion coordinates, the energy's change over 3 s (all in
/// the band) is the integral of the power (τ − ν I3 w3) w3 − Ff |v_P| over
/// rows every 0.001 s (Simpson's rule).
#[test]
fn the_powered_top_runs_under_the_smooth_law() {
    let a = [
        "--case",
        "3",
        "--powered",
        "--nu",
        "0",
        "--contact",
        "coulomb",
        "--friction",
        "smooth",
        "--duration",
        "10",
        "--rtol",
        "1e-12",
        "--atol",
        "1e-12",
        "--grid",
        "0.1",
    ];
    let e = simulate(&a);
    let mut b = a.to_vec();
    b.extend(["--orientation", "quaternion"]);
    let q = simulate(&b);
    assert_eq!(e.col("t"), q.col("t"));
    let (ee, eq) = (e.kinds(), q.kinds());
    assert_eq!(
        ee.iter().map(|k| &k.1).collect::<Vec<_>>(),
        eq.iter().map(|k| &k.1).collect::<Vec<_>>()
    );
    assert!(ee.len() >= 4, "{:?}", e.events);
    let dt = ee
        .iter()
        .zip(&eq)
        .map(|(x, y)| (x.0 - y.0).abs())
        .fold(0.0f64, f64::max);
    let en = e.col("energy");
    let emax = en.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let dq = worst(&e.col("q1"), &q.col("q1"), 1.0).max(worst(&e.col("q2"), &q.col("q2"), 1.0));
    let de = worst(&en, &q.col("energy"), emax);
    let ds = worst(&e.col("slip_speed"), &q.col("slip_speed"), 1.0);
    // the motor spins it up: the energy grows
    assert!(*en.last().unwrap() > 2.0 * en[0], "{en:?}");
    // the drag on w3: the energy balance
    let g = simulate(&[
        "--case",
        "3",
        "--powered",
        "--contact",
        "coulomb",
        "--friction",
        "smooth",
        "--orientation",
        "quaternion",
        "--duration",
        "3",
        "--rtol",
        "1e-12",
        "--atol",
        "1e-12",
        "--grid",
        "0.001",
    ]);
    assert!(
        g.events.is_empty(),
        "in the band throughout: {:?}",
        g.events
    );
    let (t, w3, ff, vp, eg) = (
        g.col("t"),
        g.col("w3"),
        g.col("ff"),
        g.col("slip_speed"),
        g.col("energy"),
    );
    let (torque, nu, i3) = (85.0, 0.09, kanegen_runtime::TopParams::paper().i3);
    let power: Vec<f64> = (0..t.len())
        .map(|i| (torque - nu * i3 * w3[i]) * w3[i] - ff[i] * vp[i])
        .collect();
    let n = (t.len() - 1) & !1;
    let h = t[1] - t[0];
    let simpson = h / 3.0
        * (power[0]
            + power[n]
            + (1..n)
                .map(|i| if i % 2 == 1 { 4.0 } else { 2.0 } * power[i])
                .sum::<f64>());
    let change = eg[n] - eg[0];
    let bal = (change - simpson).abs() / change.abs();
    println!(
        "powered Case 3, smooth law, nu = 0, 10 s: {} events, times {dt:.1e} s apart (angles / quaternion), q1/q2 {dq:.1e} cm, energy {de:.1e} of its largest, slip speed {ds:.1e} cm/s; with the drag, 3 s: energy change {change:.6e} erg, the power's integral {simpson:.6e} (relative difference {bal:.1e})",
        ee.len()
    );
    assert!(dt < 1e-9, "{dt}");
    assert!(dq < 1e-7 && de < 1e-8 && ds < 1e-6, "{dq} {de} {ds}");
    assert!(bal < 1e-7, "{bal}");
}
