//! Parquet output: a finished CSV (as [`crate::output::OutStream`] writes
//! it) turned into a Parquet file with the same columns and values.
//!
//! Design: the run writes its CSV exactly as for `--out F.csv`, into the
//! temporary or partial file, and [`convert`] reads it back at commit and
//! writes Parquet into a temporary file beside `F.parquet` that is renamed
//! onto it. So `sweep --resume`, Ctrl-C and the partial-file logic stay
//! what they are for CSV (the partial file is CSV until the end), and the
//! values are bit-exact by construction: each CSV number is the shortest
//! text that reads back to the same `f64` (`kanegen_systems::csv::push_f64`),
//! and Rust's `str::parse::<f64>` rounds correctly. The cost is one parse
//! of the text at the end; `docs/output.md` has the measurement against a
//! CSV and no output.
//!
//! Columns: the header's names; a column listed as text ([`Columnar::text`],
//! the sweep's `outcome` and `detail`) is Utf8, every other column Float64.
//! An empty field is a null (a non-finite or missing value, as in the CSV).
//! A field of a Float64 column that is not a number is an error (the CSV
//! writer never makes one).
//!
//! Metadata (Parquet key-value file metadata):
//! - `kanegen.comments`: JSON array of `{"row": n, "line": "# ..."}`, each
//!   `#` line of the CSV as written and the number of data rows before it
//!   (events, notes, `# stopped:`);
//! - `kanegen.stopped`: the cause of the last `# stopped: <cause>` line, if
//!   any;
//! - `kanegen.rows`: the number of data rows;
//! - the keys the command sets ([`Columnar::meta`]: `kanegen.version`,
//!   `kanegen.command`, `kanegen.system`).

use std::io::BufRead;
use std::path::Path;
use std::sync::Arc;

use arrow_array::builder::{Float64Builder, StringBuilder};
use arrow_array::{ArrayRef, RecordBatch};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use parquet::schema::types::ColumnPath;

/// Rows converted per record batch (bounded memory for a long run).
const BATCH: usize = 1 << 16;

/// What a Parquet file needs beyond its CSV.
#[derive(Clone, Debug, Default)]
pub struct Columnar {
    /// The header line, when the CSV has none (a sweep's shard other than
    /// 0 writes no header, but its Parquet file has the column names).
    pub header: Option<String>,
    /// Columns written as Utf8 text; every other column is Float64.
    pub text: Vec<String>,
    /// Key-value metadata added to the file's.
    pub meta: Vec<(String, String)>,
}

/// Whether `path` is to be written as Parquet (its extension is
/// `.parquet`, any case).
pub fn is_parquet(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("parquet"))
}

enum Col {
    Num(Float64Builder),
    Text(StringBuilder),
}

fn bad(what: String) -> std::io::Error {
    std::io::Error::new(std::io::ErrorKind::InvalidData, what)
}

/// The fields of one CSV line (without its newline): split at commas, or
/// through the csv crate when the line has a quoted field.
fn fields<'a>(line: &'a str, out: &mut Vec<std::borrow::Cow<'a, str>>) -> std::io::Result<()> {
    out.clear();
    if !line.contains('"') {
        out.extend(line.split(',').map(std::borrow::Cow::Borrowed));
        return Ok(());
    }
    let mut r = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(line.as_bytes());
    let mut rec = csv::StringRecord::new();
    r.read_record(&mut rec)
        .map_err(|e| bad(format!("a CSV line cannot be read: {e}")))?;
    out.extend(rec.iter().map(|f| std::borrow::Cow::Owned(f.to_string())));
    Ok(())
}

/// Reads the CSV at `csv_path` and writes it as Parquet to `parquet_path`
/// (created or truncated).
pub fn convert(csv_path: &Path, parquet_path: &Path, c: &Columnar) -> std::io::Result<()> {
    let reader = std::io::BufReader::with_capacity(1 << 16, std::fs::File::open(csv_path)?);
    let mut lines = reader.lines();
    let mut comments: Vec<(usize, String)> = Vec::new();
    let mut header = c.header.as_ref().map(|h| h.trim_end().to_string());
    // comments before the header (none today) and the header itself
    while header.is_none() {
        match lines.next() {
            None => return Err(bad("the output has no header".into())),
            Some(l) => {
                let l = l?;
                if l.starts_with('#') {
                    comments.push((0, l));
                } else {
                    header = Some(l);
                }
            }
        }
    }
    let header = header.unwrap_or_default();
    let mut names = Vec::new();
    let mut head = Vec::new();
    fields(&header, &mut head)?;
    names.extend(head.iter().map(|s| s.to_string()));
    let text: Vec<bool> = names.iter().map(|n| c.text.contains(n)).collect();
    let schema = Arc::new(Schema::new(
        names
            .iter()
            .zip(&text)
            .map(|(n, t)| {
                let ty = if *t {
                    DataType::Utf8
                } else {
                    DataType::Float64
                };
                Field::new(n, ty, true)
            })
            .collect::<Vec<_>>(),
    ));
    // floats do not repeat: no dictionary (it cost time for nothing); text
    // (`outcome`) does
    let mut props = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_dictionary_enabled(false)
        .set_max_row_group_row_count(Some(1 << 20));
    for (n, t) in names.iter().zip(&text) {
        if *t {
            props = props.set_column_dictionary_enabled(ColumnPath::from(n.as_str()), true);
        }
    }
    let file = std::fs::File::create(parquet_path)?;
    let mut w = ArrowWriter::try_new(file, schema.clone(), Some(props.build()))
        .map_err(std::io::Error::other)?;
    let new_cols = || -> Vec<Col> {
        text.iter()
            .map(|t| match t {
                true => Col::Text(StringBuilder::new()),
                false => Col::Num(Float64Builder::with_capacity(BATCH)),
            })
            .collect()
    };
    let mut cols = new_cols();
    let (mut rows, mut in_batch) = (0usize, 0usize);
    let flush = |cols: &mut Vec<Col>, w: &mut ArrowWriter<std::fs::File>| -> std::io::Result<()> {
        let arrays: Vec<ArrayRef> = cols
            .iter_mut()
            .map(|c| match c {
                Col::Num(b) => Arc::new(b.finish()) as ArrayRef,
                Col::Text(b) => Arc::new(b.finish()) as ArrayRef,
            })
            .collect();
        let batch = RecordBatch::try_new(schema.clone(), arrays).map_err(std::io::Error::other)?;
        w.write(&batch).map_err(std::io::Error::other)
    };
    for line in lines {
        let line = line?;
        if line.starts_with('#') {
            comments.push((rows, line));
            continue;
        }
        let mut buf = Vec::with_capacity(cols.len());
        fields(&line, &mut buf)?;
        if buf.len() != cols.len() {
            return Err(bad(format!(
                "row {} has {} fields, the header {}",
                rows + 1,
                buf.len(),
                cols.len()
            )));
        }
        for (i, (col, f)) in cols.iter_mut().zip(&buf).enumerate() {
            match col {
                Col::Num(b) if f.is_empty() => b.append_null(),
                Col::Num(b) => b.append_value(f.parse::<f64>().map_err(|_| {
                    bad(format!(
                        "row {}, column `{}`: `{f}` is not a number",
                        rows + 1,
                        names[i]
                    ))
                })?),
                Col::Text(b) if f.is_empty() => b.append_null(),
                Col::Text(b) => b.append_value(f),
            }
        }
        rows += 1;
        in_batch += 1;
        if in_batch == BATCH {
            flush(&mut cols, &mut w)?;
            in_batch = 0;
        }
    }
    if in_batch > 0 || rows == 0 {
        flush(&mut cols, &mut w)?;
    }
    drop(cols);
    let listed: Vec<serde_json::Value> = comments
        .iter()
        .map(|(r, l)| serde_json::json!({ "row": r, "line": l }))
        .collect();
    let mut meta = vec![
        (
            "kanegen.comments".to_string(),
            serde_json::Value::Array(listed).to_string(),
        ),
        ("kanegen.rows".to_string(), rows.to_string()),
    ];
    if let Some((_, l)) = comments
        .iter()
        .rev()
        .find(|(_, l)| l.starts_with("# stopped:"))
    {
        meta.push((
            "kanegen.stopped".into(),
            l["# stopped:".len()..].trim().to_string(),
        ));
    }
    meta.extend(c.meta.iter().cloned());
    for (k, v) in meta {
        w.append_key_value_metadata(KeyValue::new(k, v));
    }
    w.close().map_err(std::io::Error::other)?;
    Ok(())
}

/// The metadata every command adds: `kanegen.version`, `kanegen.command`
/// (the command line, `kanegen` and its arguments joined by spaces) and
/// `kanegen.system`.
pub fn command_meta(system: &str) -> Vec<(String, String)> {
    let words: Vec<String> = std::iter::once("kanegen".to_string())
        .chain(std::env::args().skip(1))
        .collect();
    vec![
        (
            "kanegen.version".into(),
            env!("CARGO_PKG_VERSION").to_string(),
        ),
        ("kanegen.command".into(), words.join(" ")),
        ("kanegen.system".into(), system.to_string()),
    ]
}
