//! Markdown pieces the report's sections share.

/// A Markdown table cell: `|` escaped and line breaks flattened, so a
/// message cannot change the table's shape.
pub fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace(['\n', '\r'], " ")
}
