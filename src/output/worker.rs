//! The writing end of an output: a sink of text and rows ([`Rows`]: a
//! buffered writer that formats the rows as CSV, or a Parquet stream)
//! used in place, or handed to a second thread that formats or encodes the
//! rows and writes them while the run goes on.
//!
//! Formatting a row of floats (shortest round-trip, [`push_record`]) and
//! the kernel's copy into the page cache cost about a third of a powered
//! Case 3 run that writes every step (`docs/output.md`); Parquet's column
//! building and encoding about a tenth. On a machine with a second core
//! that work need not wait for the integrator, nor the integrator for it:
//! [`Writer::records`] hands a block of rows to the
//! worker through a bounded channel (at most [`IN_FLIGHT`] blocks queued,
//! so memory stays bounded and a slow disk slows the run down rather than
//! filling memory) and returns. The bytes are the same bytes in the same
//! order: every write after the first handed-over block goes through the
//! same channel.
//!
//! The worker is started by the first block of at least [`THREAD_MIN`]
//! values; short outputs (a sweep's one row a run, `kanegen xdot`'s
//! replies) stay on the caller's thread, where a flush is a plain flush.
//! A write error stops the worker's writing (later rows are dropped, as
//! [`std::io::BufWriter`] would have failed them); the first error comes
//! back at the next [`Writer::flush`] or when the writer is taken back
//! ([`Writer::into_inner`]).
//!
//! Hand-written on `std::sync::mpsc` and `std::thread`: a writer thread is
//! two dozen lines, and what must hold (the order, the first error, the
//! writer handed back whole for the rename or the salvage of a full disk)
//! is specific to [`super::OutStream`].

use std::io::{BufWriter, Write};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;

use super::push_record;
use crate::columnar;

/// Where text and rows of numbers go, in order.
pub trait Rows: Send + 'static {
    /// Text (a header, `#` lines).
    fn text(&mut self, bytes: &[u8]) -> std::io::Result<()>;
    /// Rows of numbers, `width` a row; `scratch` is a buffer to reuse.
    fn rows(&mut self, values: &[f64], width: usize, scratch: &mut Vec<u8>) -> std::io::Result<()>;
    /// What is buffered, to the file.
    fn flush(&mut self) -> std::io::Result<()>;
}

/// CSV: the rows as records ([`push_record`], an empty field for a
/// non-finite value).
impl<W: Write + Send + 'static> Rows for BufWriter<W> {
    fn text(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        self.write_all(bytes)
    }
    fn rows(&mut self, values: &[f64], width: usize, scratch: &mut Vec<u8>) -> std::io::Result<()> {
        scratch.clear();
        for row in values.chunks(width.max(1)) {
            push_record(scratch, row.iter().copied());
        }
        self.write_all(scratch)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Write::flush(self)
    }
}

/// Parquet: the values appended to the columns as they are.
impl Rows for Box<columnar::Stream> {
    fn text(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        self.write(bytes)
    }
    fn rows(&mut self, values: &[f64], width: usize, _: &mut Vec<u8>) -> std::io::Result<()> {
        self.records(values, width)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        // a Parquet file is readable only whole: nothing to show early
        Ok(())
    }
}

/// Blocks queued for the worker at most.
pub const IN_FLIGHT: usize = 4;

/// The smallest block (values) that starts the worker.
pub const THREAD_MIN: usize = 4096;

enum Msg {
    Bytes(Vec<u8>),
    Rows(Vec<f64>, usize),
    /// Flush, then answer with the first error (taken) or none.
    Flush(SyncSender<Option<std::io::Error>>),
}

/// What the worker hands back when it ends.
type Ended<S> = (S, Option<std::io::Error>);

/// A worker thread that owns the buffered writer.
pub struct Worker<S: Rows> {
    tx: SyncSender<Msg>,
    /// Blocks of values the worker is done with, for reuse.
    spent: Receiver<Vec<f64>>,
    handle: JoinHandle<Option<Ended<S>>>,
}

/// A sink, in place or on its worker thread.
pub enum Writer<S: Rows> {
    /// Written on the caller's thread.
    Here(S),
    /// Written by a worker thread.
    Thread(Worker<S>),
    /// Between the two (only while a worker is being started).
    Moving,
}

impl<S: Rows> Writer<S> {
    /// `sink`, written in place until the first long block of rows.
    pub fn new(sink: S) -> Writer<S> {
        Writer::Here(sink)
    }

    /// The sink, while it is written in place (before any long block).
    pub fn here(&mut self) -> Option<&mut S> {
        match self {
            Writer::Here(s) => Some(s),
            _ => None,
        }
    }

    /// Writes `bytes` (in place, or queued after what was handed over).
    pub fn write_all(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        match self {
            Writer::Here(w) => w.text(bytes),
            Writer::Thread(t) => t.send(Msg::Bytes(bytes.to_vec())),
            Writer::Moving => Ok(()),
        }
    }

    /// Rows of numbers, `width` a row: written here (through `scratch`),
    /// or (for a block of [`THREAD_MIN`] values or more, and from then on)
    /// copied into a block for the worker.
    pub fn records(
        &mut self,
        values: &[f64],
        width: usize,
        scratch: &mut Vec<u8>,
    ) -> std::io::Result<()> {
        if values.len() >= THREAD_MIN && matches!(self, Writer::Here(_)) {
            self.start();
        }
        match self {
            Writer::Here(w) => w.rows(values, width, scratch),
            Writer::Thread(t) => {
                let mut block = t.spent.try_recv().unwrap_or_default();
                block.clear();
                block.extend_from_slice(values);
                t.send(Msg::Rows(block, width))
            }
            Writer::Moving => Ok(()),
        }
    }

    /// Flushes to the file: in place, or the worker writes what it was
    /// given and flushes, and this waits for it.
    pub fn flush(&mut self) -> std::io::Result<()> {
        match self {
            Writer::Here(w) => w.flush(),
            Writer::Thread(t) => {
                let (ack, answer) = sync_channel(1);
                t.send(Msg::Flush(ack))?;
                match answer.recv() {
                    Ok(None) => Ok(()),
                    Ok(Some(e)) => Err(e),
                    Err(_) => Err(gone()),
                }
            }
            Writer::Moving => Ok(()),
        }
    }

    /// The sink back (the worker, if any, done with everything it was
    /// given), and the first write error the worker met.
    pub fn into_inner(self) -> Ended<S> {
        match self {
            Writer::Here(w) => (w, None),
            Writer::Thread(t) => {
                drop(t.tx);
                match t.handle.join() {
                    Ok(Some(ended)) => ended,
                    Ok(None) => unreachable!("the output thread was given its writer"),
                    Err(p) => std::panic::resume_unwind(p),
                }
            }
            Writer::Moving => unreachable!("a writer is only moving inside `start`"),
        }
    }

    fn start(&mut self) {
        let (tx, rx) = sync_channel(IN_FLIGHT);
        let (back, spent) = sync_channel(IN_FLIGHT + 1);
        // the writer goes to the thread once it runs, so that a thread that
        // cannot be had leaves it here
        let (give, take) = sync_channel::<S>(1);
        let Ok(handle) = std::thread::Builder::new()
            .name("kanegen-output".into())
            .spawn(move || take.recv().ok().map(|w| work(w, rx, back)))
        else {
            return;
        };
        let Writer::Here(w) = std::mem::replace(self, Writer::Moving) else {
            unreachable!("start is called on a writer in place")
        };
        give.send(w)
            .expect("the output thread waits for its writer");
        *self = Writer::Thread(Worker { tx, spent, handle });
    }
}

impl<S: Rows> Worker<S> {
    fn send(&self, m: Msg) -> std::io::Result<()> {
        self.tx.send(m).map_err(|_| gone())
    }
}

/// The worker ended early (it panicked): reported as a write error.
fn gone() -> std::io::Error {
    std::io::Error::other("the output thread ended")
}

/// The worker's loop: writes what it is given, in order, until the sender
/// is dropped; after a write error it only answers flushes.
fn work<S: Rows>(mut w: S, rx: Receiver<Msg>, back: SyncSender<Vec<f64>>) -> Ended<S> {
    let mut err: Option<std::io::Error> = None;
    let mut failed = false;
    let mut text = Vec::with_capacity(1 << 17);
    for m in rx {
        match m {
            Msg::Bytes(b) if !failed => {
                if let Err(e) = w.text(&b) {
                    (err, failed) = (Some(e), true);
                }
            }
            Msg::Rows(values, width) => {
                if !failed && let Err(e) = w.rows(&values, width, &mut text) {
                    (err, failed) = (Some(e), true);
                }
                let _ = back.try_send(values);
            }
            Msg::Flush(ack) => {
                if !failed && let Err(e) = w.flush() {
                    (err, failed) = (Some(e), true);
                }
                let _ = ack.send(err.take());
            }
            Msg::Bytes(_) => {}
        }
    }
    (w, err)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::{Arc, Mutex};

    /// A writer into shared memory that fails once it holds `limit` bytes.
    #[derive(Clone)]
    struct Shared(Arc<Mutex<Vec<u8>>>, usize);

    impl Write for Shared {
        fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
            let mut v = self.0.lock().unwrap();
            if v.len() + b.len() > self.1 {
                return Err(std::io::Error::new(std::io::ErrorKind::StorageFull, "full"));
            }
            v.extend_from_slice(b);
            Ok(b.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    fn rows(n: usize, from: f64) -> Vec<f64> {
        (0..n).map(|i| from + i as f64 / 7.0).collect()
    }

    /// Some text, then some rows of 3.
    type Part<'a> = (Option<&'a [u8]>, Option<&'a [f64]>);

    /// The text written in place, for comparison.
    fn in_place(parts: &[Part]) -> Vec<u8> {
        let mut t = Vec::new();
        for (b, v) in parts {
            if let Some(b) = b {
                t.extend_from_slice(b);
            }
            if let Some(v) = v {
                for r in v.chunks(3) {
                    push_record(&mut t, r.iter().copied());
                }
            }
        }
        t
    }

    #[test]
    fn the_thread_writes_the_same_bytes_in_the_same_order() {
        let (small, big1, big2) = (rows(30, 0.5), rows(3 * 4000, 1.0), rows(3 * 2000, -3.0));
        let sink = Shared(Arc::new(Mutex::new(Vec::new())), usize::MAX);
        let mut w = Writer::new(BufWriter::new(sink.clone()));
        let mut scratch = Vec::new();
        w.write_all(b"a,b,c\n").unwrap();
        w.records(&small, 3, &mut scratch).unwrap();
        assert!(matches!(w, Writer::Here(_)), "a short block stays in place");
        w.records(&big1, 3, &mut scratch).unwrap();
        assert!(
            matches!(w, Writer::Thread(_)),
            "a long block starts the thread"
        );
        w.write_all(b"# between\n").unwrap();
        w.records(&big2, 3, &mut scratch).unwrap();
        w.flush().unwrap();
        let flushed = sink.0.lock().unwrap().len();
        w.records(&small, 3, &mut scratch).unwrap();
        w.write_all(b"# end\n").unwrap();
        let (mut b, err) = w.into_inner();
        assert!(err.is_none());
        Write::flush(&mut b).unwrap();
        let want = in_place(&[
            (Some(b"a,b,c\n"), Some(&small)),
            (None, Some(&big1)),
            (Some(b"# between\n"), Some(&big2)),
            (None, Some(&small)),
            (Some(b"# end\n"), None),
        ]);
        let got = sink.0.lock().unwrap().clone();
        assert_eq!(got, want);
        assert!(
            flushed > 0 && flushed < got.len(),
            "a flush writes what came before it"
        );
    }

    #[test]
    fn the_first_error_comes_back_and_later_writes_are_dropped() {
        let sink = Shared(Arc::new(Mutex::new(Vec::new())), 250_000);
        let mut w = Writer::new(BufWriter::new(sink.clone()));
        let mut scratch = Vec::new();
        for k in 0..20 {
            // about 90 KB a block, handed to the thread: the third does not fit
            w.records(&rows(3 * 1500, k as f64), 3, &mut scratch)
                .unwrap();
        }
        let e = w.flush().expect_err("the disk is full");
        assert_eq!(e.kind(), std::io::ErrorKind::StorageFull);
        let before = sink.0.lock().unwrap().len();
        w.write_all(b"# more\n").unwrap();
        w.flush().expect("the error was handed over once");
        let (_, late) = w.into_inner();
        assert!(late.is_none());
        assert_eq!(
            sink.0.lock().unwrap().len(),
            before,
            "nothing after the error"
        );
        assert!(before > 0 && before <= 250_000);
    }
}
