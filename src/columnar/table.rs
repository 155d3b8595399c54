//! A Parquet file written as its rows come: Float64 and Utf8 column
//! builders, flushed to the file as a record batch every [`BATCH`] rows
//! (one row group every [`ROW_GROUP`] rows), so a long run's memory stays
//! bounded; the `#` lines and the run's facts go into the footer's
//! key-value metadata when the table is finished.
//!
//! Rows arrive either as CSV text ([`Table::line`], for any producer: the
//! sweep's converted partial file, a system's rows) or as the `f64`s
//! themselves ([`Table::record`], the top's and the sliding top's rows:
//! no text round trip). Both give the same bits: the CSV's numbers are the
//! shortest text that reads back to the same `f64`, and Rust's parser rounds
//! correctly; a non-finite value (an empty CSV field) is a null.

use std::borrow::Cow;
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

use super::Columnar;

/// Rows held in the builders before they are handed to the writer.
pub const BATCH: usize = 1 << 14;

/// Rows a row group holds at most (the writer's encoded pages for one row
/// group are what stays in memory: about 25 MB for 12 Float64 columns).
pub const ROW_GROUP: usize = 1 << 18;

enum Col {
    Num(Float64Builder),
    Text(StringBuilder),
}

pub(crate) fn bad(what: String) -> std::io::Error {
    std::io::Error::new(std::io::ErrorKind::InvalidData, what)
}

/// The fields of one CSV line (without its newline): split at commas, or
/// through the csv crate when the line has a quoted field.
pub(crate) fn fields<'a>(line: &'a str, out: &mut Vec<Cow<'a, str>>) -> std::io::Result<()> {
    out.clear();
    if !line.contains('"') {
        out.extend(line.split(',').map(Cow::Borrowed));
        return Ok(());
    }
    let mut r = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(line.as_bytes());
    let mut rec = csv::StringRecord::new();
    r.read_record(&mut rec)
        .map_err(|e| bad(format!("a CSV line cannot be read: {e}")))?;
    out.extend(rec.iter().map(|f| Cow::Owned(f.to_string())));
    Ok(())
}

/// A Parquet file being written, row by row.
pub struct Table {
    names: Vec<String>,
    schema: Arc<Schema>,
    cols: Vec<Col>,
    w: ArrowWriter<std::fs::File>,
    comments: Vec<(usize, String)>,
    rows: usize,
    in_batch: usize,
    /// The metadata the command adds ([`Columnar::meta`]).
    meta: Vec<(String, String)>,
}

/// The writer's settings: Snappy, no dictionary for the float columns
/// (they do not repeat: it cost time for nothing), a dictionary for the
/// text columns (`outcome` repeats).
fn properties(names: &[String], text: &[bool]) -> WriterProperties {
    let mut props = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_dictionary_enabled(false)
        .set_max_row_group_row_count(Some(ROW_GROUP));
    for (n, t) in names.iter().zip(text) {
        if *t {
            props = props.set_column_dictionary_enabled(ColumnPath::from(n.as_str()), true);
        }
    }
    props.build()
}

impl Table {
    /// Starts writing `file` with the columns of the CSV header line
    /// `header` (without its newline); `c` says which columns are text and
    /// what metadata the file gets. `comments` are `#` lines before the
    /// header.
    pub fn create(
        file: std::fs::File,
        header: &str,
        c: &Columnar,
        comments: Vec<String>,
    ) -> std::io::Result<Table> {
        let mut head = Vec::new();
        fields(header, &mut head)?;
        let names: Vec<String> = head.iter().map(|s| s.to_string()).collect();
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
        let w = ArrowWriter::try_new(file, schema.clone(), Some(properties(&names, &text)))
            .map_err(std::io::Error::other)?;
        let cols = text
            .iter()
            .map(|t| match t {
                true => Col::Text(StringBuilder::new()),
                false => Col::Num(Float64Builder::with_capacity(BATCH)),
            })
            .collect();
        Ok(Table {
            names,
            schema,
            cols,
            w,
            comments: comments.into_iter().map(|l| (0, l)).collect(),
            rows: 0,
            in_batch: 0,
            meta: c.meta.clone(),
        })
    }

    /// The number of columns.
    pub fn width(&self) -> usize {
        self.cols.len()
    }

    /// One line of CSV text after the header (without its newline): a `#`
    /// line (kept with the number of rows before it) or a data row.
    pub fn line(&mut self, line: &str) -> std::io::Result<()> {
        if line.starts_with('#') {
            self.comments.push((self.rows, line.to_string()));
            return Ok(());
        }
        let mut buf = Vec::with_capacity(self.cols.len());
        fields(line, &mut buf)?;
        if buf.len() != self.cols.len() {
            return Err(bad(format!(
                "row {} has {} fields, the header {}",
                self.rows + 1,
                buf.len(),
                self.cols.len()
            )));
        }
        for (i, (col, f)) in self.cols.iter_mut().zip(&buf).enumerate() {
            match col {
                Col::Num(b) if f.is_empty() => b.append_null(),
                Col::Num(b) => b.append_value(f.parse::<f64>().map_err(|_| {
                    bad(format!(
                        "row {}, column `{}`: `{f}` is not a number",
                        self.rows + 1,
                        self.names[i]
                    ))
                })?),
                Col::Text(b) if f.is_empty() => b.append_null(),
                Col::Text(b) => b.append_value(f),
            }
        }
        self.row_done()
    }

    /// One data row of numbers (exactly [`Table::width`] of them): a
    /// non-finite value is a null, as an empty CSV field; a text column gets
    /// the number's CSV text.
    pub fn record(&mut self, values: &[f64]) -> std::io::Result<()> {
        if values.len() != self.cols.len() {
            return Err(bad(format!(
                "row {} has {} values, the header {} columns",
                self.rows + 1,
                values.len(),
                self.cols.len()
            )));
        }
        for (col, &v) in self.cols.iter_mut().zip(values) {
            match col {
                Col::Num(b) if v.is_finite() => b.append_value(v),
                Col::Num(b) => b.append_null(),
                Col::Text(b) if v.is_finite() => b.append_value(kanegen_systems::csv::fmt_f64(v)),
                Col::Text(b) => b.append_null(),
            }
        }
        self.row_done()
    }

    fn row_done(&mut self) -> std::io::Result<()> {
        self.rows += 1;
        self.in_batch += 1;
        if self.in_batch == BATCH {
            self.flush()?;
        }
        Ok(())
    }

    /// Hands the builders' rows to the writer as one record batch.
    fn flush(&mut self) -> std::io::Result<()> {
        let arrays: Vec<ArrayRef> = self
            .cols
            .iter_mut()
            .map(|c| match c {
                Col::Num(b) => Arc::new(b.finish()) as ArrayRef,
                Col::Text(b) => Arc::new(b.finish()) as ArrayRef,
            })
            .collect();
        self.in_batch = 0;
        let batch =
            RecordBatch::try_new(self.schema.clone(), arrays).map_err(std::io::Error::other)?;
        self.w.write(&batch).map_err(std::io::Error::other)
    }

    /// Writes the last rows and the footer with the metadata
    /// (`kanegen.comments`, `kanegen.rows`, `kanegen.stopped`, then the
    /// [`Columnar::meta`] keys) and closes the file.
    pub fn finish(mut self) -> std::io::Result<()> {
        if self.in_batch > 0 || self.rows == 0 {
            self.flush()?;
        }
        let listed: Vec<serde_json::Value> = self
            .comments
            .iter()
            .map(|(r, l)| serde_json::json!({ "row": r, "line": l }))
            .collect();
        let mut meta = vec![
            (
                "kanegen.comments".to_string(),
                serde_json::Value::Array(listed).to_string(),
            ),
            ("kanegen.rows".to_string(), self.rows.to_string()),
        ];
        if let Some((_, l)) = self
            .comments
            .iter()
            .rev()
            .find(|(_, l)| l.starts_with("# stopped:"))
        {
            meta.push((
                "kanegen.stopped".into(),
                l["# stopped:".len()..].trim().to_string(),
            ));
        }
        meta.append(&mut self.meta);
        for (k, v) in meta {
            self.w.append_key_value_metadata(KeyValue::new(k, v));
        }
        self.w.close().map_err(std::io::Error::other)?;
        Ok(())
    }
}

/// Reads the CSV at `csv_path` and writes it as Parquet to `parquet_path`
/// (created or truncated).
pub fn convert(csv_path: &Path, parquet_path: &Path, c: &Columnar) -> std::io::Result<()> {
    use std::io::BufRead;
    let reader = std::io::BufReader::with_capacity(1 << 16, std::fs::File::open(csv_path)?);
    let mut lines = reader.lines();
    let mut before = Vec::new();
    let header = match &c.header {
        Some(h) => h.trim_end().to_string(),
        None => loop {
            match lines.next() {
                None => return Err(bad("the output has no header".into())),
                Some(l) => {
                    let l = l?;
                    if l.starts_with('#') {
                        before.push(l);
                    } else {
                        break l;
                    }
                }
            }
        },
    };
    let mut t = Table::create(std::fs::File::create(parquet_path)?, &header, c, before)?;
    for line in lines {
        t.line(&line?)?;
    }
    t.finish()
}
