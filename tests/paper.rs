//! `kanegen paper` end to end: every figure is a well-formed SVG and PNG of
//! plausible size, results.json parses and holds every case, report.md has
//! the sections a reader looks for.

use std::process::Command;

#[test]
fn paper_writes_report_results_and_every_figure() {
    let dir = std::env::temp_dir().join(format!("kanegen-paper-{}", std::process::id()));
    // a figure left by an earlier run goes; a file of the user's stays
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("fig99_stale_case9.png"), "old").unwrap();
    std::fs::write(dir.join("fig99_stale_case9.html"), "old").unwrap();
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_kanegen"))
        .args([
            "paper",
            "--quiet",
            "--extended",
            "20",
            "--lyapunov",
            "30",
            "--data",
            "csv",
            "--out",
        ])
        .arg(&dir)
        .output()
        .expect("kanegen paper runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).unwrap()).unwrap();
    assert!(
        !dir.join("fig99_stale_case9.png").exists() && !dir.join("fig99_stale_case9.html").exists(),
        "stale figure kept"
    );
    // a 3D view beside each trajectory figure
    for name in kanegen::cmd::view::paper_view_names() {
        let text =
            std::fs::read_to_string(dir.join(&name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(text.starts_with("<!doctype html>"), "{name}");
        assert!(text.contains("\"kind\":\"top\""), "{name}");
        assert!(text.len() < 5_000_000, "{name}: {} bytes", text.len());
    }
    assert!(
        dir.join("notes.txt").exists(),
        "a file that is not a figure was removed"
    );
    assert_eq!(json["schema_version"], 3);
    for key in ["m", "g", "r1", "r2", "i1", "i3"] {
        assert!(json["params"][key].as_f64().is_some(), "params.{key}");
    }
    for key in ["torque", "r3", "r4", "nu"] {
        assert!(json["powered"][key].as_f64().is_some(), "powered.{key}");
    }
    for p in json["eq40_disagree"].as_array().unwrap() {
        assert!(p["row"].is_string() && p["column"].is_string(), "{p}");
    }
    let outcomes = ["finished", "fell", "lost_contact", "slipped", "error"];
    for r in json["runs"]
        .as_array()
        .unwrap()
        .iter()
        .chain(json["extended"].as_array().unwrap())
    {
        for key in ["outcome", "eq40_outcome", "eq40_corrected_outcome"] {
            if let Some(o) = r[key].as_str() {
                assert!(outcomes.contains(&o), "{key} = {o}");
            }
        }
        assert!(outcomes.contains(&r["outcome"].as_str().unwrap()));
    }
    let runs = json["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 8);
    for powered in [false, true] {
        for case in 1..=4 {
            let r = runs
                .iter()
                .find(|r| r["case"] == case && r["powered"] == powered)
                .unwrap_or_else(|| panic!("case {case} powered {powered} missing"));
            assert!(r["peak_friction_ratio"].as_f64().unwrap().is_finite());
            assert!(r["eq40_corrected_max_deviation_cm"].as_f64().is_some());
        }
    }
    assert_eq!(json["extended"].as_array().unwrap().len(), 4);
    // the largest Lyapunov exponents: every case, unpowered and powered, with
    // finite numbers; the runs that do not fall average over all 30 s
    let ly = &json["lyapunov"];
    assert_eq!(ly["method"], "two_trajectory");
    assert_eq!(ly["duration"], 30.0);
    for key in ["separation", "segment", "transient", "tolerance"] {
        assert!(
            ly[key].as_f64().is_some_and(f64::is_finite),
            "lyapunov.{key}"
        );
    }
    let lruns = ly["runs"].as_array().unwrap();
    assert_eq!(lruns.len(), 8);
    let verdicts = [
        "no_exponential_growth",
        "exponential_growth",
        "undecided",
        "too_short",
    ];
    for r in lruns {
        let finite = |k: &str| r[k].as_f64().is_some_and(f64::is_finite);
        for key in [
            "span",
            "exponent",
            "at_10",
            "growth_end",
            "fit_from",
            "growth_rate",
            "loglog_slope",
        ] {
            assert!(finite(key), "lyapunov run {r}: {key}");
        }
        assert!(verdicts.contains(&r["verdict"].as_str().unwrap()), "{r}");
        let h = r["history"].as_array().unwrap();
        assert!(!h.is_empty());
        for p in h {
            assert!(
                p[0].as_f64().is_some_and(f64::is_finite)
                    && p[1].as_f64().is_some_and(f64::is_finite)
            );
        }
        // powered Cases 1 and 2 fall at about 12 s; the others run 30 s
        if r["powered"] == true && (r["case"] == 1 || r["case"] == 2) {
            assert!(
                r["stopped"].is_string() && r["span"].as_f64().unwrap() < 30.0,
                "{r}"
            );
            assert_eq!(r["verdict"], "too_short");
        } else {
            assert!(r["stopped"].is_null(), "{r}");
            assert!((r["span"].as_f64().unwrap() - 30.0).abs() < 1e-6, "{r}");
            assert!(finite("at_20") && finite("at_30"), "{r}");
        }
    }
    assert!((json["fixed_tip_rad_s"].as_f64().unwrap() - 146.67).abs() < 0.01);
    assert!((json["finite_tip_rad_s"].as_f64().unwrap() - 134.25).abs() < 0.01);
    let figures: Vec<String> = json["figures"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap().to_string())
        .collect();
    // Figs. 4-17: the bowl, eight trajectories, the friction ratio, the
    // Lyapunov estimates, the sliding path, spin and sweep; SVG and PNG each
    assert_eq!(figures.len(), 28, "{figures:?}");
    assert!(figures.iter().any(|f| f == "fig14_lyapunov.png"));
    assert!(
        figures
            .iter()
            .any(|f| f == "fig17_sliding_sweep_powered_case3.svg")
    );
    // the top with Coulomb friction: every Table 2 case, the extended
    // powered runs, the sweep with mu_k <= mu_s only; energy balanced
    let sl = &json["sliding"];
    assert_eq!(sl["mu_s"], 0.3);
    assert_eq!(sl["runs"].as_array().unwrap().len(), 8);
    assert_eq!(sl["extended"].as_array().unwrap().len(), 4);
    let sweep = sl["sweep"].as_array().unwrap();
    assert!(sweep.len() >= 40, "{}", sweep.len());
    for p in sweep {
        assert!(
            p["mu_k"].as_f64().unwrap() <= p["mu_s"].as_f64().unwrap(),
            "{p}"
        );
        assert_ne!(p["outcome"], "error", "{p}");
    }
    for r in sl["runs"].as_array().unwrap() {
        assert!(r["error"].is_null(), "{r}");
        assert!(r["energy_balance_error"].as_f64().unwrap() < 1e-5, "{r}");
        // the unpowered cases roll throughout at mu_s = 0.3; powered Case 3 slides
        if r["powered"] == false {
            assert_eq!(r["slides"], 0, "{r}");
        }
        if r["powered"] == true && r["case"] == 3 {
            assert!(r["slides"].as_u64().unwrap() >= 1, "{r}");
            assert!(r["work_friction"].as_f64().unwrap() > 0.0, "{r}");
        }
    }
    for f in &figures {
        let bytes = std::fs::read(dir.join(f)).unwrap();
        if f.ends_with(".png") {
            assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{f}");
            let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
            let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
            assert!(w >= 800 && h >= 500, "{f}: {w}x{h}");
            assert!(bytes.len() > 20_000, "{f}: {} bytes", bytes.len());
        } else {
            let text = String::from_utf8(bytes).unwrap();
            assert!(
                text.contains("<svg") && text.trim_end().ends_with("</svg>"),
                "{f}"
            );
            assert!(text.len() > 5_000, "{f}");
        }
    }
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    for section in [
        "## Table 1",
        "## Table 2",
        "## Critical spin rates",
        "## Eq. (40)",
        "## Extended powered runs",
        "## Are the powered motions chaotic?",
        "**Answer.**",
        "(fig14_lyapunov.png)",
        "## Rolling or sliding? The top with Coulomb friction at the tip",
        "**What follows.**",
        "(fig16_sliding_spin_powered.png)",
        "## Figures",
        "DOP853",
    ] {
        assert!(report.contains(section), "report.md lacks {section}");
    }
    // every table: as many cells in each row as in its header
    let shapes = kanegen_paper::markdown::table_shapes(&report);
    // six, the sliding runs and the four sweep tables
    assert_eq!(shapes.len(), 11, "{shapes:?}");
    for t in &shapes {
        assert!(t.iter().all(|w| *w == t[0]), "ragged table {t:?}");
    }
    let table2 = report
        .lines()
        .find(|l| l.starts_with("| Case | power |"))
        .unwrap();
    assert!(table2.contains("eq. (40) corrected run"), "{table2}");
    // the runs' rows: a file per trajectory, the same bytes as `simulate`
    let data = dir.join("data");
    for powered in [false, true] {
        for case in 1..=4 {
            for (name, _) in kanegen::cmd::paper::data_names(case, powered, "csv") {
                let text = std::fs::read_to_string(data.join(&name))
                    .unwrap_or_else(|e| panic!("{name}: {e}"));
                assert!(
                    text.starts_with("t,q1,q2,q3,q4,q5,u3,u4,u5,fn,ff,energy\n"),
                    "{name}"
                );
            }
        }
    }
    let f = dir.join("simulate_case2.csv");
    let sim = Command::new(env!("CARGO_BIN_EXE_kanegen"))
        .args(["simulate", "--case", "2", "--out"])
        .arg(&f)
        .output()
        .expect("kanegen simulate runs");
    assert!(
        sim.status.success(),
        "{}",
        String::from_utf8_lossy(&sim.stderr)
    );
    assert!(
        std::fs::read(&f).unwrap() == std::fs::read(data.join("unpowered_case2.csv")).unwrap(),
        "data/unpowered_case2.csv differs from `kanegen simulate --case 2 --out`"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn paper_refuses_an_unknown_data_format() {
    let out = Command::new(env!("CARGO_BIN_EXE_kanegen"))
        .args(["paper", "--data", "xlsx", "--out", "/nonexistent/never"])
        .output()
        .expect("kanegen runs");
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("--data") && e.contains("parquet"), "{e}");
}
