//! `kanegen paper` end to end: every figure is a well-formed SVG and PNG of
//! plausible size, results.json parses and holds every case, report.md has
//! the sections a reader looks for.

use std::process::Command;

#[test]
fn paper_writes_report_results_and_every_figure() {
    let dir = std::env::temp_dir().join(format!("kanegen-paper-{}", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_kanegen"))
        .args(["paper", "--quiet", "--extended", "20", "--out"])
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
    assert!((json["fixed_tip_rad_s"].as_f64().unwrap() - 146.67).abs() < 0.01);
    assert!((json["finite_tip_rad_s"].as_f64().unwrap() - 134.25).abs() < 0.01);
    let figures: Vec<String> = json["figures"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap().to_string())
        .collect();
    // Figs. 4-13: the bowl, eight trajectories, the friction ratio; SVG and PNG each
    assert_eq!(figures.len(), 20, "{figures:?}");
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
        "## Figures",
        "DOP853",
    ] {
        assert!(report.contains(section), "report.md lacks {section}");
    }
    std::fs::remove_dir_all(&dir).ok();
}
