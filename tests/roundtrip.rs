//! The CSV is exact: every number `kanegen simulate` and `kanegen sweep`
//! write parses back to the bits the library computed (shortest round-trip
//! formatting), for the top's trajectory and for another system's.

use std::process::Command;

use kanegen_runtime::cases::case;
use kanegen_runtime::simulate::{SimConfig, simulate};

fn kanegen(args: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_kanegen"))
        .args(args)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).unwrap()
}

fn bits(field: &str) -> Option<u64> {
    (!field.is_empty()).then(|| field.parse::<f64>().unwrap().to_bits())
}

#[test]
fn top_rows_read_back_to_the_same_bits() {
    let text = kanegen(&["simulate", "--case", "3", "--duration", "3", "--powered"]);
    let model = kanegen_systems::top::compiled("bowl").unwrap();
    let cfg = SimConfig {
        powered: Some(kanegen_runtime::simulate::Powered::paper()),
        ..SimConfig::default()
    };
    let tr = simulate(model, case(3).unwrap().x0, 3.0, &cfg).unwrap();
    let rows: Vec<&str> = text
        .lines()
        .skip(1)
        .filter(|l| !l.starts_with('#'))
        .collect();
    assert_eq!(rows.len(), tr.rows.len());
    assert!(rows.len() > 500);
    for (line, r) in rows.iter().zip(&tr.rows) {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), 12, "{line}");
        let want = std::iter::once(r.t)
            .chain(r.x)
            .chain([r.fn_, r.ff, r.energy]);
        for (field, v) in f.iter().zip(want) {
            assert_eq!(bits(field), Some(v.to_bits()), "{field} vs {v:?} in {line}");
        }
    }
}

#[test]
fn sweep_values_read_back_exactly() {
    // grid values such as 0.1 * k / 7 are not short decimals: each must come
    // back as the same f64 the sweep used
    let text = kanegen(&[
        "sweep",
        "--system",
        "pendulum:1",
        "--x0",
        "0,0.3,0,0",
        "--param",
        "q1=0:0.1:8",
        "--duration",
        "0.5",
        "--quiet",
    ]);
    let rows: Vec<&str> = text.lines().skip(1).collect();
    assert_eq!(rows.len(), 8);
    for (k, line) in rows.iter().enumerate() {
        let v = 0.1 * k as f64 / 7.0;
        let first = line.split(',').next().unwrap();
        assert_eq!(bits(first), Some(v.to_bits()), "{line}");
    }
}
