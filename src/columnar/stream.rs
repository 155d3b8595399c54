//! The Parquet side of an output stream: what the command writes as CSV
//! text (header, `#` lines, rows) and as numbers, in the order it comes,
//! into a [`Table`] on a temporary file, which [`Stream::finish`] closes.
//! The header (the first line that is not a `#` line, or
//! [`Columnar::header`]) makes the table; text arrives in any pieces and
//! is taken a complete line at a time.

use super::{Columnar, Table};

/// A Parquet file being written from a command's output.
pub struct Stream {
    /// Before the header: the file to write, and what it carries.
    pending: Option<(std::fs::File, Columnar)>,
    /// `#` lines before the header.
    before: Vec<String>,
    table: Option<Table>,
    /// Text after the last complete line.
    partial: Vec<u8>,
}

impl Stream {
    /// A stream writing `file` (created empty); `c` is set later with
    /// [`Stream::set_columnar`] (before anything is written).
    pub fn new(file: std::fs::File) -> Stream {
        Stream {
            pending: Some((file, Columnar::default())),
            before: Vec::new(),
            table: None,
            partial: Vec::new(),
        }
    }

    /// What the file carries beyond the rows (before anything is written;
    /// ignored after the header).
    pub fn set_columnar(&mut self, c: Columnar) {
        if let Some((_, old)) = &mut self.pending {
            *old = c;
        }
    }

    /// CSV text: any part of the output, complete lines taken as they come.
    pub fn write(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        let mut rest = bytes;
        while let Some(i) = rest.iter().position(|b| *b == b'\n') {
            let (line, tail) = rest.split_at(i);
            rest = &tail[1..];
            if self.partial.is_empty() {
                self.line(line)?;
            } else {
                let mut l = std::mem::take(&mut self.partial);
                l.extend_from_slice(line);
                self.line(&l)?;
            }
        }
        self.partial.extend_from_slice(rest);
        Ok(())
    }

    fn line(&mut self, line: &[u8]) -> std::io::Result<()> {
        let line = std::str::from_utf8(line)
            .map_err(|_| super::table::bad("a line of the output is not UTF-8".into()))?;
        match &mut self.table {
            Some(t) => t.line(line),
            None if line.starts_with('#') => {
                self.before.push(line.to_string());
                Ok(())
            }
            // the header is given: this line is a row
            None if self
                .pending
                .as_ref()
                .is_some_and(|(_, c)| c.header.is_some()) =>
            {
                self.started()?.line(line)
            }
            None => self.start(line),
        }
    }

    /// Makes the table with the columns of `header`.
    fn start(&mut self, header: &str) -> std::io::Result<()> {
        let (file, c) = self
            .pending
            .take()
            .ok_or_else(|| super::table::bad("the Parquet file was already started".into()))?;
        let before = std::mem::take(&mut self.before);
        self.table = Some(Table::create(file, header, &c, before)?);
        Ok(())
    }

    /// Starts the table from [`Columnar::header`] if there is one and no
    /// header was written.
    fn started(&mut self) -> std::io::Result<&mut Table> {
        if self.table.is_none() {
            let h = self
                .pending
                .as_ref()
                .and_then(|(_, c)| c.header.clone())
                .ok_or_else(|| super::table::bad("the output has no header".into()))?;
            self.start(h.trim_end())?;
        }
        self.table
            .as_mut()
            .ok_or_else(|| super::table::bad("the output has no header".into()))
    }

    /// Rows of numbers, `width` a row (the table's width), after the
    /// header: no text round trip.
    pub fn records(&mut self, values: &[f64], width: usize) -> std::io::Result<()> {
        if !self.partial.is_empty() {
            return Err(super::table::bad(
                "rows written in the middle of a line".into(),
            ));
        }
        let t = self.started()?;
        for row in values.chunks(width.max(1)) {
            t.record(row)?;
        }
        Ok(())
    }

    /// Writes the footer and closes the file; a last line without its
    /// newline is taken as a line.
    pub fn finish(mut self) -> std::io::Result<()> {
        if !self.partial.is_empty() {
            let l = std::mem::take(&mut self.partial);
            self.line(&l)?;
        }
        self.started()?;
        match self.table {
            Some(t) => t.finish(),
            None => Ok(()),
        }
    }
}
