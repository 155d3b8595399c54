//! A finished Parquet file read back as the CSV lines of its rows, for
//! `sweep --resume` on a finished `F.parquet`: each Float64 value as its
//! shortest round-trip text ([`kanegen_systems::csv::fmt_f64`], the text
//! the sweep wrote, except that an integer column such as `steps` reads
//! `12.0` for `12`), a null as an empty field, text fields quoted as the
//! sweep quotes them ([`kanegen_systems::csv::csv_record`]).

use std::path::Path;

use arrow_array::{Array, Float64Array, StringArray};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

use super::table::bad;

/// The header line and the rows (each without its newline) of the
/// Parquet file at `path`, or why it cannot be read.
pub fn csv_lines(path: &Path) -> std::io::Result<(String, Vec<String>)> {
    let b = ParquetRecordBatchReaderBuilder::try_new(std::fs::File::open(path)?)
        .map_err(std::io::Error::other)?;
    let names: Vec<String> = b
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect();
    let header = kanegen_systems::csv::csv_record(&names);
    let mut rows = Vec::new();
    let mut fields: Vec<String> = Vec::with_capacity(names.len());
    for batch in b.build().map_err(std::io::Error::other)? {
        let batch = batch.map_err(std::io::Error::other)?;
        for r in 0..batch.num_rows() {
            fields.clear();
            for col in batch.columns() {
                let any = col.as_any();
                let f = if col.is_null(r) {
                    String::new()
                } else if let Some(a) = any.downcast_ref::<Float64Array>() {
                    kanegen_systems::csv::fmt_f64(a.value(r))
                } else if let Some(a) = any.downcast_ref::<StringArray>() {
                    a.value(r).to_string()
                } else {
                    return Err(bad(format!(
                        "column type {} is not one kanegen writes",
                        col.data_type()
                    )));
                };
                fields.push(f);
            }
            let line = kanegen_systems::csv::csv_record(&fields);
            rows.push(line.trim_end_matches('\n').to_string());
        }
    }
    Ok((header.trim_end_matches('\n').to_string(), rows))
}
