//! Parquet output: the rows of a command written as a Parquet file, with
//! the same columns and values as its CSV.
//!
//! - [`Table`] (`table.rs`): the one writer: Float64 and Utf8 column
//!   builders, rows appended as CSV text or as `f64`s, flushed every
//!   [`table::BATCH`] rows, the footer's metadata written at the end;
//! - [`Stream`] (`stream.rs`): the Parquet sink of
//!   [`crate::output::OutStream`] for `simulate --out F.parquet`: what the
//!   command writes goes straight into a [`Table`] on a temporary file
//!   beside `F.parquet`, renamed onto it at commit (no CSV is written);
//! - [`convert`]: a finished CSV into Parquet, for `sweep --out F.parquet`,
//!   whose partial file stays CSV (for `--resume`) and is converted when
//!   the sweep completes (a sweep has one row a run: the conversion is
//!   cheap);
//! - [`read::csv_lines`] (`read.rs`): a finished Parquet file read back as
//!   CSV lines (`sweep --resume` on a finished `F.parquet`).
//!
//! Values are bit-exact either way: each CSV number is the shortest text
//! that reads back to the same `f64` (`kanegen_systems::csv::push_f64`), and
//! Rust's `str::parse::<f64>` rounds correctly; `tests/parquet.rs` checks
//! every value's bits against the CSV of the same command.
//!
//! Columns: the header's names; a column listed as text ([`Columnar::text`],
//! the sweep's `outcome` and `detail`) is Utf8, every other column Float64.
//! An empty field or a non-finite value is a null (as in the CSV).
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

use std::path::Path;

pub mod read;
mod stream;
pub mod table;

pub use stream::Stream;
pub use table::{Table, convert};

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
