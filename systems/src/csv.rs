//! CSV fields as every front end writes them: numbers in their shortest
//! form that reads back to the same bits (zmij), an empty field for a
//! value that is not finite, records quoted where a field needs it (the
//! csv crate).

/// Appends `v` in the shortest form that parses back to the same bits
/// (`0.1`, `1e-7`, `-2.5e+300`); a non-finite value as an empty field (CSV
/// readers see a missing value, never `NaN` text).
pub fn push_f64(buf: &mut Vec<u8>, v: f64) {
    if v.is_finite() {
        let mut b = zmij::Buffer::new();
        buf.extend_from_slice(b.format_finite(v).as_bytes());
    }
}

/// [`push_f64`] as a `String`.
pub fn fmt_f64(v: f64) -> String {
    let mut b = Vec::with_capacity(24);
    push_f64(&mut b, v);
    // zmij writes ASCII
    String::from_utf8(b).unwrap_or_default()
}

/// Appends a CSV record of numbers: `v0,v1,...\n`.
pub fn push_record(buf: &mut Vec<u8>, values: impl IntoIterator<Item = f64>) {
    for (i, v) in values.into_iter().enumerate() {
        if i > 0 {
            buf.push(b',');
        }
        push_f64(buf, v);
    }
    buf.push(b'\n');
}

/// One CSV record, quoted where a field needs it (the csv crate), ending in
/// a newline.
pub fn csv_record<I, T>(fields: I) -> String
where
    I: IntoIterator<Item = T>,
    T: AsRef<[u8]>,
{
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    // writing to a Vec cannot fail
    let _ = w.write_record(fields);
    let bytes = w.into_inner().unwrap_or_default();
    String::from_utf8(bytes).unwrap_or_default()
}
