//! A run that fails part-way keeps the rows it finished: the CSV ends in a
//! `# stopped: <cause>` line and the exit status is 2.

use std::process::Command;

fn check(args: &[&str], file: &str) {
    let out = std::env::temp_dir().join(format!("kanegen-partial-{}-{file}", std::process::id()));
    let status = Command::new(env!("CARGO_BIN_EXE_kanegen"))
        .args(args)
        .arg("--out")
        .arg(&out)
        .status()
        .unwrap();
    assert_eq!(status.code(), Some(2));
    let text = std::fs::read_to_string(&out).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines.len() > 20, "rows before the failure are kept");
    let last = lines.last().unwrap();
    assert!(last.starts_with("# stopped: too many steps"), "{last}");
    // every row before the marker is a full row of finite numbers
    let width = lines[0].split(',').count();
    for l in &lines[1..lines.len() - 1] {
        let cells: Vec<&str> = l.split(',').collect();
        assert_eq!(cells.len(), width);
        assert!(
            cells[..width.min(9)]
                .iter()
                .all(|c| c.parse::<f64>().is_ok_and(f64::is_finite))
        );
    }
    std::fs::remove_file(&out).unwrap();
}

#[test]
fn a_run_that_hits_the_step_limit_keeps_its_rows() {
    check(
        &[
            "simulate",
            "--case",
            "3",
            "--duration",
            "5",
            "--max-steps",
            "100",
        ],
        "top.csv",
    );
    check(
        &[
            "simulate",
            "--system",
            "pendulum:1",
            "--x0",
            "0,1,0,0",
            "--duration",
            "100",
            "--max-steps",
            "50",
        ],
        "pendulum.csv",
    );
}
