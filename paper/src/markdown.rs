//! Markdown pieces the report's sections share.

/// A Markdown table cell: `|` escaped and line breaks flattened, so a
/// message cannot change the table's shape.
pub fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace(['\n', '\r'], " ")
}

/// The cell count of each line of each Markdown table in `md` (one `Vec`
/// per table: header, separator, rows), splitting on `|` that is not
/// escaped; the report's tests check that no table is ragged.
pub fn table_shapes(md: &str) -> Vec<Vec<usize>> {
    let mut tables: Vec<Vec<usize>> = Vec::new();
    let mut open = false;
    for line in md.lines().map(str::trim) {
        if !line.starts_with('|') {
            open = false;
            continue;
        }
        let mut cells = 0;
        let mut prev = ' ';
        for c in line.chars() {
            if c == '|' && prev != '\\' {
                cells += 1;
            }
            prev = c;
        }
        if !open {
            tables.push(Vec::new());
            open = true;
        }
        tables.last_mut().unwrap().push(cells - 1);
    }
    tables
}
