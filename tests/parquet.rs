//! `--out F.parquet`: the same columns, values (bits) and `#` lines as the
//! CSV of the same command, read back with the parquet crate's arrow reader,
//! for each way `simulate` and `sweep` write (the top, the sliding top, any
//! other system; a sweep of the top and of another system, a shard).

use std::path::{Path, PathBuf};
use std::process::Command;

use arrow_array::{Array, Float64Array, StringArray};
use arrow_schema::DataType;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("kanegen-parquet-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn kanegen(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_kanegen"))
        .args(args)
        .output()
        .unwrap()
}

fn ok(args: &[&str]) {
    let o = kanegen(args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// A CSV as written: header, rows of fields, `#` lines with the number of
/// rows before each.
struct Csv {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
    comments: Vec<(usize, String)>,
}

fn read_csv(p: &Path) -> Csv {
    let text = std::fs::read_to_string(p).unwrap();
    let mut c = Csv {
        header: Vec::new(),
        rows: Vec::new(),
        comments: Vec::new(),
    };
    for (i, line) in text.lines().enumerate() {
        if line.starts_with('#') {
            c.comments.push((c.rows.len(), line.to_string()));
            continue;
        }
        let rec = csv::ReaderBuilder::new()
            .has_headers(false)
            .from_reader(line.as_bytes())
            .records()
            .next()
            .unwrap()
            .unwrap();
        let f: Vec<String> = rec.iter().map(str::to_string).collect();
        if i == 0 {
            c.header = f;
        } else {
            c.rows.push(f);
        }
    }
    c
}

/// Checks that the Parquet file `pq` holds exactly the CSV `csv` (every
/// value's bits, nulls where empty, the `#` lines), with `text` the Utf8
/// columns; returns its key-value metadata.
fn same(csv: &Path, pq: &Path, text: &[&str]) -> Vec<(String, String)> {
    let want = read_csv(csv);
    assert!(!want.rows.is_empty());
    let b = ParquetRecordBatchReaderBuilder::try_new(std::fs::File::open(pq).unwrap()).unwrap();
    let meta: Vec<(String, String)> = b
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .unwrap()
        .iter()
        .map(|kv| (kv.key.clone(), kv.value.clone().unwrap_or_default()))
        .collect();
    let names: Vec<String> = b
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect();
    assert_eq!(names, want.header);
    for f in b.schema().fields() {
        let ty = match text.contains(&f.name().as_str()) {
            true => DataType::Utf8,
            false => DataType::Float64,
        };
        assert_eq!(f.data_type(), &ty, "{}", f.name());
    }
    let mut row = 0;
    for batch in b.build().unwrap() {
        let batch = batch.unwrap();
        for r in 0..batch.num_rows() {
            let fields = &want.rows[row + r];
            for (c, field) in fields.iter().enumerate() {
                let col = batch.column(c);
                let got = if let Some(a) = col.as_any().downcast_ref::<Float64Array>() {
                    (!a.is_null(r)).then(|| a.value(r).to_bits())
                } else {
                    let a = col.as_any().downcast_ref::<StringArray>().unwrap();
                    assert_eq!(a.is_null(r), field.is_empty());
                    if !a.is_null(r) {
                        assert_eq!(a.value(r), field);
                    }
                    continue;
                };
                let wanted = (!field.is_empty()).then(|| field.parse::<f64>().unwrap().to_bits());
                assert_eq!(got, wanted, "row {}, column {}", row + r, want.header[c]);
            }
        }
        row += batch.num_rows();
    }
    assert_eq!(row, want.rows.len());
    let get = |k: &str| {
        meta.iter()
            .find(|(key, _)| key == k)
            .map(|(_, v)| v.clone())
    };
    let listed: serde_json::Value =
        serde_json::from_str(&get("kanegen.comments").unwrap()).unwrap();
    let comments: Vec<(usize, String)> = listed
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            (
                c["row"].as_u64().unwrap() as usize,
                c["line"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    assert_eq!(comments, want.comments);
    assert_eq!(get("kanegen.rows"), Some(want.rows.len().to_string()));
    meta
}

fn both(d: &Path, name: &str, args: &[&str]) -> (PathBuf, PathBuf) {
    let (c, p) = (
        d.join(format!("{name}.csv")),
        d.join(format!("{name}.parquet")),
    );
    for out in [&c, &p] {
        let mut a = args.to_vec();
        a.extend(["--out", out.to_str().unwrap()]);
        ok(&a);
    }
    (c, p)
}

fn value(meta: &[(String, String)], k: &str) -> String {
    meta.iter().find(|(key, _)| key == k).unwrap().1.clone()
}

#[test]
fn simulate_parquet_is_the_csv() {
    let d = dir("simulate");
    let (c, p) = both(&d, "case3", &["simulate", "--case", "3", "--powered"]);
    let meta = same(&c, &p, &[]);
    assert_eq!(value(&meta, "kanegen.system"), "top");
    assert!(value(&meta, "kanegen.command").contains("--case 3"));
    // the run's events are there
    assert!(read_csv(&c).comments.len() > 5);
    // the sliding top and another system
    let (c, p) = both(
        &d,
        "coulomb",
        &[
            "simulate",
            "--case",
            "3",
            "--contact",
            "coulomb",
            "--duration",
            "1",
        ],
    );
    same(&c, &p, &[]);
    let (c, p) = both(
        &d,
        "pendulum",
        &[
            "simulate",
            "--system",
            "pendulum:2",
            "--x0",
            "0,0.5,0.2,0,0,0",
            "--duration",
            "2",
        ],
    );
    let meta = same(&c, &p, &[]);
    assert_eq!(value(&meta, "kanegen.system"), "pendulum:2");
    // nothing left beside the files
    let mut left: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    left.sort();
    assert_eq!(
        left,
        [
            "case3.csv",
            "case3.parquet",
            "coulomb.csv",
            "coulomb.parquet",
            "pendulum.csv",
            "pendulum.parquet"
        ]
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn sweep_parquet_is_the_csv_with_text_columns() {
    let d = dir("sweep");
    let sweep = [
        "sweep",
        "--param",
        "q1=0.3..2.8",
        "--param",
        "u5=40..340",
        "--samples",
        "6",
        "--powered",
        "--duration",
        "2",
        "--quiet",
    ];
    let (c, p) = both(&d, "top", &sweep);
    let meta = same(&c, &p, &["outcome", "detail"]);
    assert!(value(&meta, "kanegen.command").contains("--samples 6"));
    // --resume on the finished Parquet file reads it back, finds it is
    // this sweep's and runs nothing: the file is left as it was
    let before = std::fs::read(&p).unwrap();
    let mut again = sweep.to_vec();
    again.extend(["--out", p.to_str().unwrap(), "--resume"]);
    let o = kanegen(&again);
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("is complete") && err.contains("nothing to run"),
        "{err}"
    );
    assert_eq!(std::fs::read(&p).unwrap(), before);
    same(&c, &p, &["outcome", "detail"]);
    // another sweep's options on it: not this sweep's, so it runs
    let mut other = again.clone();
    other[6] = "5";
    let o = kanegen(&other);
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("is not this sweep's finished output"), "{err}");
    // a shard other than 0 writes no CSV header; its Parquet file has the names
    let mut shard = sweep.to_vec();
    shard.extend(["--shard", "1/2"]);
    let (c, p) = both(&d, "shard", &shard);
    let header = std::fs::read_to_string(d.join("top.csv")).unwrap();
    let body = std::fs::read_to_string(&c).unwrap();
    let with_header = d.join("shard_with_header.csv");
    std::fs::write(
        &with_header,
        format!("{}\n{body}", header.lines().next().unwrap()),
    )
    .unwrap();
    same(&with_header, &p, &["outcome", "detail"]);
    // another system's sweep
    let (c, p) = both(
        &d,
        "pendulum",
        &[
            "sweep",
            "--system",
            "pendulum:1",
            "--x0",
            "0,0.3,0,0",
            "--param",
            "q1=0.1:0.7:4",
            "--duration",
            "1",
            "--quiet",
        ],
    );
    same(&c, &p, &["outcome", "detail"]);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_parquet_file_in_a_missing_directory_is_one_line_and_status_2() {
    let d = dir("bad");
    let p = d.join("no/such/dir/f.parquet");
    for cmd in [
        vec!["simulate", "--case", "3", "--duration", "1"],
        vec![
            "sweep",
            "--param",
            "u5=200..340",
            "--samples",
            "2",
            "--quiet",
        ],
    ] {
        let mut a = cmd.clone();
        a.extend(["--out", p.to_str().unwrap()]);
        let o = kanegen(&a);
        assert_eq!(o.status.code(), Some(2), "{a:?}");
        let err = String::from_utf8(o.stderr).unwrap();
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains("f.parquet"), "{err}");
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_stopped_run_keeps_its_rows_and_says_why_in_the_metadata() {
    let d = dir("stopped");
    let (c, p) = (d.join("s.csv"), d.join("s.parquet"));
    for out in [&c, &p] {
        let o = kanegen(&[
            "simulate",
            "--case",
            "3",
            "--max-steps",
            "50",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2));
        assert_eq!(String::from_utf8_lossy(&o.stderr).lines().count(), 1);
    }
    let meta = same(&c, &p, &[]);
    assert!(value(&meta, "kanegen.stopped").starts_with("too many steps"));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn an_interrupted_parquet_simulation_keeps_its_rows_and_says_so() {
    let d = dir("interrupted");
    let p = d.join("long.parquet");
    let child = Command::new(env!("CARGO_BIN_EXE_kanegen"))
        .args(["simulate", "--case", "3", "--duration", "100000"])
        .args(["--max-steps", "1000000000", "--out"])
        .arg(&p)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // written straight into a temporary Parquet file: no CSV partial file
    std::thread::sleep(std::time::Duration::from_millis(1500));
    assert!(!d.join("long.parquet.partial").exists());
    let st = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130));
    let b = ParquetRecordBatchReaderBuilder::try_new(std::fs::File::open(&p).unwrap()).unwrap();
    let meta = b.metadata().file_metadata().key_value_metadata().unwrap();
    let get = |k: &str| {
        meta.iter()
            .find(|kv| kv.key == k)
            .and_then(|kv| kv.value.clone())
    };
    assert_eq!(get("kanegen.stopped").as_deref(), Some("interrupted"));
    let rows: usize = get("kanegen.rows").unwrap().parse().unwrap();
    assert!(rows > 100, "{rows}");
    let read: usize = b.build().unwrap().map(|b| b.unwrap().num_rows()).sum();
    assert_eq!(read, rows);
    // only the file and nothing beside it (no temporary, no lock)
    let left: Vec<_> = std::fs::read_dir(&d).unwrap().collect();
    assert_eq!(left.len(), 1);
    std::fs::remove_dir_all(&d).unwrap();
}
