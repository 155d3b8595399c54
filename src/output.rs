//! Streamed output: CSV rows written as they are produced, to a file that
//! appears complete or not at all, and kept (marked) when a run fails or is
//! interrupted.
//!
//! An [`OutStream`] writes through one buffered writer into
//!
//! - standard output (without `--out`);
//! - a device or FIFO given as `--out` (`/dev/null`), written into directly;
//! - otherwise a temporary file beside `--out` ([`Target::Atomic`]), renamed
//!   onto it by [`OutStream::commit`], so a reader never sees a half-written
//!   file; or a named partial file ([`Target::Partial`], for `sweep`), which
//!   survives an interruption and is renamed onto `--out` when the sweep
//!   completes; or `F.partial` for `simulate` ([`Target::Marked`]),
//!   renamed onto `--out` at the end and, when a write fails (a full disk),
//!   cut to its complete lines, ended with `# stopped: <cause>` and renamed
//!   all the same, so what fitted is kept.
//!
//! A partial file is written by one process at a time: [`OutLock`] holds an
//! exclusive lock on `F.lock` from before the partial file is looked at
//! until it has been renamed onto `F`; a second writer is refused.
//!
//! Ctrl-C or SIGTERM (what Slurm sends at a time limit or `scancel`;
//! [`OutStream::on_interrupt`]): the rows already written stay, either
//! finished with a `# stopped: interrupted` line and committed (`simulate`)
//! or left in the partial file for `sweep --resume`. The process then exits
//! with status 130 (128 + SIGINT), as a shell expects of Ctrl-C.
//!
//! `--out F.parquet` ([`crate::columnar`]): through [`Target::Atomic`] or
//! [`Target::Marked`] (`simulate`) the output goes straight into Parquet
//! column builders ([`crate::columnar::Stream`]) on a temporary file beside
//! `F.parquet`, renamed onto it by [`OutStream::commit`]: no CSV is written
//! (a killed run leaves no partial file; Ctrl-C and `# stopped:` work as
//! for CSV, the `#` lines going to the metadata). Through
//! [`Target::Partial`] (`sweep`, for `--resume`) the partial file is CSV,
//! converted to Parquet at the end (the CSV work file is then removed). Set
//! what the Parquet file carries beyond the CSV with
//! [`OutStream::set_columnar`]. Rows of numbers go in with
//! [`OutStream::records`]: formatted for CSV, appended as they are for
//! Parquet.
//!
//! Floats are formatted with [`push_f64`] (shortest round-trip, the `zmij`
//! crate) into a reused buffer: no allocation per value or row. `zmij` over
//! `ryu`: the same shortest digits, twice as fast here (16 ns against 31 ns a
//! value over a million values shaped like the top's states;
//! `docs/output.md`).
//!
//! A CSV (file, device or standard output) of many rows is formatted and
//! written by a second thread ([`worker`]): the first block of rows of
//! 4,096 values or more hands the buffered writer to it, and the run goes
//! on while its rows are written, in order, with the same bytes.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

use crate::cmd::CliError;
use crate::columnar::{self, Columnar};

pub use kanegen_systems::csv::{fmt_f64, push_f64, push_record};

mod worker;
use worker::Writer;

/// Where an [`OutStream`] writes a file path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Target {
    /// A temporary file beside the path, renamed onto it at the end.
    Atomic,
    /// This partial file (created, or appended to when `append`), renamed
    /// onto the path at the end; kept as it is when a write fails.
    Partial {
        /// The partial file.
        path: PathBuf,
        /// Keep its contents and write after them (`sweep --resume`).
        append: bool,
    },
    /// This partial file (`simulate`'s `F.partial`), created afresh and
    /// renamed onto the path at the end. When a write fails (the disk is
    /// full) it is cut to its complete lines, ended with `# stopped: <the
    /// error>` and renamed onto the path too; dropped before any commit (an
    /// error before the run) it is removed.
    Marked {
        /// The partial file.
        path: PathBuf,
    },
}

enum Sink {
    Stdout(Writer<BufWriter<std::io::Stdout>>),
    File {
        w: Writer<BufWriter<std::fs::File>>,
        /// What is being written (temporary or partial file).
        work: PathBuf,
        /// Where it goes at the end.
        dest: PathBuf,
        /// The permissions of the file it replaces.
        perms: Option<std::fs::Permissions>,
        /// Whether `work` is a temporary file (removed on failure).
        temporary: bool,
        /// Whether a write error is marked and committed
        /// ([`Target::Marked`]).
        marked: bool,
    },
    Device(Writer<BufWriter<std::fs::File>>, PathBuf),
    /// Parquet written directly ([`columnar::Stream`]) into `tmp`, renamed
    /// onto `dest` at the end.
    Parquet {
        stream: Writer<Box<columnar::Stream>>,
        tmp: PathBuf,
        dest: PathBuf,
        perms: Option<std::fs::Permissions>,
    },
    Closed,
}

struct Inner {
    sink: Sink,
    /// The first write error (later writes are skipped).
    error: Option<std::io::Error>,
    arg: String,
    /// The lock on the partial file, released after the rename (or on an
    /// interruption).
    lock: Option<OutLock>,
    /// Files removed once the output is in place (`F.partial.args`).
    companions: Vec<PathBuf>,
    /// For a `.parquet` destination: its header, text columns, metadata.
    columnar: Columnar,
    /// Rows of numbers formatted as CSV ([`OutStream::records`]).
    scratch: Vec<u8>,
}

/// A buffered output shared with the Ctrl-C handler. Cloning shares it.
#[derive(Clone)]
pub struct OutStream(Arc<Mutex<Inner>>);

impl OutStream {
    /// Opens the output: standard output for `None`, otherwise `path`
    /// (checked with [`crate::cmd::simulate::output_path`]: symbolic links
    /// are written through, read-only files refused) through `target`.
    pub fn open(path: Option<&Path>, arg: &str, target: Target) -> Result<OutStream, CliError> {
        let sink = match path {
            None => Sink::Stdout(Writer::new(BufWriter::with_capacity(
                1 << 16,
                std::io::stdout(),
            ))),
            Some(p) => {
                let dest = crate::cmd::simulate::output_path(p, arg)?;
                let cannot = |e: std::io::Error, what: &Path| {
                    CliError::arg(arg, format!("cannot write `{}`: {e}", what.display()))
                };
                match std::fs::metadata(&dest) {
                    Ok(m) if !m.is_file() => {
                        let f = std::fs::OpenOptions::new()
                            .write(true)
                            .open(&dest)
                            .map_err(|e| cannot(e, &dest))?;
                        Sink::Device(Writer::new(BufWriter::with_capacity(1 << 16, f)), dest)
                    }
                    meta if columnar::is_parquet(&dest)
                        && !matches!(target, Target::Partial { .. }) =>
                    {
                        let perms = meta.ok().map(|m| m.permissions());
                        let tmp = sibling(&dest, "tmp", arg)?;
                        let f = std::fs::File::create_new(&tmp).map_err(|e| cannot(e, &tmp))?;
                        Sink::Parquet {
                            stream: Writer::new(Box::new(columnar::Stream::new(f))),
                            tmp,
                            dest,
                            perms,
                        }
                    }
                    meta => {
                        let perms = meta.ok().map(|m| m.permissions());
                        let (work, f, temporary) = match &target {
                            Target::Atomic => {
                                let work = sibling(&dest, "tmp", arg)?;
                                let f = std::fs::File::create_new(&work)
                                    .map_err(|e| cannot(e, &work))?;
                                (work, f, true)
                            }
                            Target::Marked { path } => {
                                // a dead run's partial file is replaced:
                                // `simulate` has no resume
                                let f = std::fs::File::create(path).map_err(|e| cannot(e, path))?;
                                (path.clone(), f, true)
                            }
                            Target::Partial { path, append } => {
                                let f = std::fs::OpenOptions::new()
                                    .create(true)
                                    .write(true)
                                    .append(*append)
                                    .truncate(!append)
                                    .open(path)
                                    .map_err(|e| cannot(e, path))?;
                                (path.clone(), f, false)
                            }
                        };
                        Sink::File {
                            w: Writer::new(BufWriter::with_capacity(1 << 16, f)),
                            work,
                            dest,
                            perms,
                            temporary,
                            marked: matches!(target, Target::Marked { .. }),
                        }
                    }
                }
            }
        };
        Ok(OutStream(Arc::new(Mutex::new(Inner {
            sink,
            error: None,
            arg: arg.to_string(),
            lock: None,
            companions: Vec::new(),
            columnar: Columnar::default(),
            scratch: Vec::new(),
        }))))
    }

    /// Keeps `lock` until the output is in place (or the process is
    /// interrupted), and removes `companions` after the rename.
    pub fn hold(&self, lock: OutLock, companions: Vec<PathBuf>) {
        let mut g = self.lock();
        g.lock = Some(lock);
        g.companions = companions;
    }

    /// What a `.parquet` destination carries beyond the CSV (ignored for
    /// any other destination).
    pub fn set_columnar(&self, c: Columnar) {
        let mut g = self.lock();
        // before any row: the stream is still in place
        if let Sink::Parquet { stream, .. } = &mut g.sink
            && let Some(s) = stream.here()
        {
            s.set_columnar(c.clone());
        }
        g.columnar = c;
    }

    fn lock(&self) -> MutexGuard<'_, Inner> {
        // a panic while holding the lock leaves the writer usable
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Writes bytes (buffered). A failure is kept and reported by
    /// [`OutStream::commit`]; later writes are skipped.
    pub fn write(&self, bytes: &[u8]) {
        self.lock().write(bytes);
    }

    /// Rows of numbers, `width` a row (after the header): CSV records
    /// ([`push_record`], an empty field for a non-finite value), or for
    /// Parquet the values themselves, appended to the columns.
    pub fn records(&self, values: &[f64], width: usize) {
        self.lock().records(values, width);
    }

    /// Writes what is buffered to the file (the rows written so far become
    /// visible in a partial file).
    pub fn flush(&self) {
        let mut g = self.lock();
        let r = match &mut g.sink {
            Sink::Stdout(w) => w.flush(),
            Sink::File { w, .. } | Sink::Device(w, _) => w.flush(),
            Sink::Parquet { .. } | Sink::Closed => Ok(()),
        };
        if let Err(e) = r {
            g.error.get_or_insert(e);
        }
    }

    /// Flushes and puts the file in place (renames the temporary or
    /// partial file onto the destination). On a write error the temporary
    /// file is removed (a partial file is kept) and the error returned.
    pub fn commit(&self) -> Result<(), CliError> {
        self.lock().commit()
    }

    /// Writes `# stopped: <cause>` and commits: the rows before a failure
    /// are kept, marked.
    pub fn commit_stopped(&self, cause: &str) -> Result<(), CliError> {
        let mut g = self.lock();
        g.write(format!("# stopped: {}\n", cause.replace('\n', " ")).as_bytes());
        g.commit()
    }

    /// Drops what was written without putting it anywhere: for a run that
    /// produced nothing (only a header, still in the buffer). A temporary
    /// file is removed; a partial file is kept.
    pub fn discard(&self) {
        let mut g = self.lock();
        clear_interrupt();
        match std::mem::replace(&mut g.sink, Sink::Closed) {
            Sink::Stdout(w) => drop(w.into_inner().0.into_parts()),
            Sink::Device(w, _) => drop(w.into_inner().0.into_parts()),
            Sink::Parquet { stream, tmp, .. } => {
                drop(stream.into_inner());
                let _ = std::fs::remove_file(tmp);
            }
            Sink::File {
                w, work, temporary, ..
            } => {
                drop(w.into_inner().0.into_parts());
                if temporary {
                    let _ = std::fs::remove_file(work);
                }
            }
            Sink::Closed => {}
        }
        drop(g.lock.take());
    }

    /// The path being written (partial or temporary file), if a file.
    pub fn work_path(&self) -> Option<PathBuf> {
        match &self.lock().sink {
            Sink::File { work, .. } => Some(work.clone()),
            Sink::Parquet { tmp, .. } => Some(tmp.clone()),
            _ => None,
        }
    }

    /// What Ctrl-C does from now on: `finish` runs with the stream locked
    /// (no row is half-written), its message is printed, and the process
    /// exits with status 130. A second Ctrl-C while it runs exits at once.
    pub fn on_interrupt(&self, finish: Interrupt) {
        let s = self.clone();
        set_interrupt(Box::new(move || {
            let mut g = s.lock();
            match &finish {
                Interrupt::Stopped { message } => {
                    g.write(b"# stopped: interrupted\n");
                    match g.commit() {
                        Ok(()) => message(),
                        Err(e) => format!("{} ({e})", message()),
                    }
                }
                Interrupt::KeepPartial { message } => {
                    let r = match &mut g.sink {
                        Sink::Stdout(w) => w.flush(),
                        Sink::File { w, .. } | Sink::Device(w, _) => w.flush(),
                        Sink::Parquet { .. } | Sink::Closed => Ok(()),
                    };
                    // the process exits without running destructors: the
                    // lock file goes now (the kernel drops the lock itself)
                    drop(g.lock.take());
                    match r {
                        Ok(()) => message(),
                        Err(e) => format!("{} (flush failed: {e})", message()),
                    }
                }
            }
        }));
    }
}

/// The message printed (after `kanegen: `) when interrupted.
pub type Message = Box<dyn Fn() -> String + Send>;

/// What an interrupted command keeps.
pub enum Interrupt {
    /// Finish the output with `# stopped: interrupted` and commit it; print
    /// the message.
    Stopped {
        /// Printed after `kanegen: `.
        message: Message,
    },
    /// Flush the partial file and leave it; print the message.
    KeepPartial {
        /// Printed after `kanegen: `.
        message: Message,
    },
}

impl Inner {
    fn write(&mut self, bytes: &[u8]) {
        if self.error.is_some() {
            return;
        }
        let r = match &mut self.sink {
            Sink::Stdout(w) => w.write_all(bytes),
            Sink::File { w, .. } | Sink::Device(w, _) => w.write_all(bytes),
            Sink::Parquet { stream, .. } => stream.write_all(bytes),
            Sink::Closed => Ok(()),
        };
        if let Err(e) = r {
            self.error = Some(e);
        }
    }

    fn records(&mut self, values: &[f64], width: usize) {
        if self.error.is_some() {
            return;
        }
        let r = match &mut self.sink {
            Sink::Stdout(w) => w.records(values, width, &mut self.scratch),
            Sink::File { w, .. } | Sink::Device(w, _) => {
                w.records(values, width, &mut self.scratch)
            }
            Sink::Parquet { stream, .. } => stream.records(values, width, &mut self.scratch),
            Sink::Closed => Ok(()),
        };
        if let Err(e) = r {
            self.error = Some(e);
        }
    }

    fn commit(&mut self) -> Result<(), CliError> {
        clear_interrupt();
        // released when this returns: after the rename, whatever happened
        let _held = self.lock.take();
        let sink = std::mem::replace(&mut self.sink, Sink::Closed);
        let arg = self.arg.clone();
        let err = self.error.take();
        let fail = |what: &Path, e: std::io::Error| {
            CliError::arg(&arg, format!("cannot write `{}`: {e}", what.display()))
        };
        match sink {
            Sink::Closed => Ok(()),
            Sink::Stdout(w) => {
                let (mut w, late) = w.into_inner();
                match err.or(late) {
                    Some(e) => Err(CliError(format!("standard output: {e}"))),
                    None => w
                        .flush()
                        .map_err(|e| CliError(format!("standard output: {e}"))),
                }
            }
            Sink::Device(w, p) => {
                let (mut w, late) = w.into_inner();
                match err.or(late) {
                    Some(e) => Err(fail(&p, e)),
                    None => w.flush().map_err(|e| fail(&p, e)),
                }
            }
            Sink::Parquet {
                stream,
                tmp,
                dest,
                perms,
            } => {
                // no fsync, as for a CSV (below)
                let (stream, late) = stream.into_inner();
                let r = match err.or(late) {
                    Some(e) => Err(e),
                    None => stream
                        .finish()
                        .and_then(|()| match perms {
                            Some(p) => std::fs::set_permissions(&tmp, p),
                            None => Ok(()),
                        })
                        .and_then(|()| std::fs::rename(&tmp, &dest)),
                };
                match r {
                    Ok(()) => {
                        for c in std::mem::take(&mut self.companions) {
                            let _ = std::fs::remove_file(c);
                        }
                        Ok(())
                    }
                    Err(e) => {
                        // a Parquet file is readable only whole: nothing kept
                        let _ = std::fs::remove_file(&tmp);
                        Err(fail(&dest, e))
                    }
                }
            }
            Sink::File {
                w,
                work,
                dest,
                perms,
                temporary,
                marked,
            } => {
                // the write error (ours, or the output thread's), or the
                // last flush's (a full disk shows here first when the rows
                // fit in the buffer)
                let (mut w, late) = w.into_inner();
                let err = err.or(late).or_else(|| w.flush().err());
                let res = match err {
                    Some(e) if marked => {
                        return Err(salvage(w, &work, &dest, &arg, &e, &self.columnar));
                    }
                    Some(e) => Err(e),
                    // no fsync: the rename makes the file appear whole to
                    // every reader and whatever moment the process ends, which
                    // is the promise; durability against a power cut is not,
                    // and fsync cost 2-9 ms a file here (strace -T), as much
                    // as the whole of Case 3
                    None => w.into_inner().map_err(|e| e.into_error()).and_then(|f| {
                        drop(f);
                        place(&work, &dest, perms, &self.columnar)
                    }),
                };
                match res {
                    Ok(()) => {
                        for c in std::mem::take(&mut self.companions) {
                            let _ = std::fs::remove_file(c);
                        }
                        Ok(())
                    }
                    Err(e) if temporary && !marked => {
                        let _ = std::fs::remove_file(&work);
                        Err(fail(&dest, e))
                    }
                    // a partial file is kept (for --resume)
                    Err(e) => Err(CliError::arg(
                        &arg,
                        format!(
                            "cannot write `{}`: {e}; the rows written so far are kept in `{}`",
                            dest.display(),
                            work.display()
                        ),
                    )),
                }
            }
        }
    }
}

/// A write to `simulate`'s partial file `work` failed with `e` (the disk
/// is full): the rows that reached the file are kept, cut to complete lines
/// and ended with `# stopped: <e>`, and the file is renamed onto `dest`. If
/// the marker does not fit after the last row, rows are dropped from the
/// end until it does (a little more than its length); if it still cannot be
/// written, the complete rows are kept unmarked in `work`. The error returned
/// says which.
fn salvage(
    w: BufWriter<std::fs::File>,
    work: &Path,
    dest: &Path,
    arg: &str,
    e: &std::io::Error,
    columnar: &Columnar,
) -> CliError {
    use std::io::{Read, Seek, SeekFrom};
    let cause = if e.kind() == std::io::ErrorKind::StorageFull {
        "no space left on device".to_string()
    } else {
        format!("write error: {e}")
    };
    let marker = format!("# stopped: {cause}\n");
    // what was buffered and not written is dropped (no second write)
    let (mut f, _) = w.into_parts();
    let len = f.metadata().map(|m| m.len()).unwrap_or(0);
    // the end of the last complete line at or before `at`
    let line_end = |at: u64| -> std::io::Result<u64> {
        let mut r = std::fs::File::open(work)?;
        let mut end = at;
        let mut buf = vec![0u8; 1 << 16];
        while end > 0 {
            let start = end.saturating_sub(buf.len() as u64);
            let n = (end - start) as usize;
            r.seek(SeekFrom::Start(start))?;
            r.read_exact(&mut buf[..n])?;
            if let Some(i) = buf[..n].iter().rposition(|b| *b == b'\n') {
                return Ok(start + i as u64 + 1);
            }
            end = start;
        }
        Ok(0)
    };
    let mut mark_at = |at: u64| -> std::io::Result<u64> {
        let cut = line_end(at)?;
        f.set_len(cut)?;
        f.seek(SeekFrom::Start(cut))?;
        match f.write_all(marker.as_bytes()) {
            Ok(()) => Ok(cut),
            Err(e) => {
                let _ = f.set_len(cut);
                Err(e)
            }
        }
    };
    let marked = mark_at(len).or_else(|_| {
        // room for the marker: the last rows go
        let kept = line_end(len).unwrap_or(0);
        mark_at(kept.saturating_sub(marker.len() as u64))
    });
    let shown = dest.display();
    match marked {
        Ok(cut) => match place(work, dest, None, columnar) {
            Ok(()) => CliError::arg(
                arg,
                format!(
                    "cannot write `{shown}`: {e}; the {cut} bytes of rows that fitted are kept in `{shown}`, ending in `# stopped: {cause}`"
                ),
            ),
            Err(r) => CliError::arg(
                arg,
                format!(
                    "cannot write `{shown}`: {e}; the rows that fitted are kept in `{}`, ending in `# stopped: {cause}` (renaming it failed: {r})",
                    work.display()
                ),
            ),
        },
        Err(m) => CliError::arg(
            arg,
            format!(
                "cannot write `{shown}`: {e}; the complete rows that fitted are kept in `{}`, without a `# stopped:` line (writing it failed too: {m})",
                work.display()
            ),
        ),
    }
}

/// An exclusive lock on writing `F` through its partial file: `F.lock`,
/// locked with [`std::fs::File::try_lock`] (flock on Linux; std since Rust
/// 1.89, so no file-lock crate), holding the pid of its owner. It is taken
/// before the partial file is looked at (so two fresh runs on one `--out`
/// cannot both find none and create it) and kept until the partial file
/// has been renamed onto `F`. Dropped, the lock file is removed and then
/// unlocked; a process that locked a lock file that was removed meanwhile
/// sees that it is no longer at its path and takes the new one. A killed
/// process leaves `F.lock` behind, unlocked by the kernel: the next run
/// takes it over.
pub struct OutLock {
    file: std::fs::File,
    path: PathBuf,
}

impl OutLock {
    /// Locks writing `dest` (a regular file path, after
    /// [`crate::cmd::simulate::output_path`]) through `partial`, or says
    /// that another process holds it (exit status 2).
    pub fn acquire(dest: &Path, partial: &Path, arg: &str) -> Result<OutLock, CliError> {
        use std::os::unix::fs::MetadataExt;
        let mut p = dest.as_os_str().to_owned();
        p.push(".lock");
        let path = PathBuf::from(p);
        let cannot = |e: std::io::Error| {
            CliError::arg(arg, format!("cannot lock `{}`: {e}", path.display()))
        };
        // a few tries: each miss means another process removed the file
        // between our open and our lock, i.e. it just finished
        for _ in 0..100 {
            let file = std::fs::OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .map_err(cannot)?;
            match file.try_lock() {
                Ok(()) => {}
                Err(std::fs::TryLockError::WouldBlock) => {
                    let pid = std::fs::read_to_string(&path)
                        .ok()
                        .and_then(|s| s.trim().parse::<u32>().ok())
                        .map_or("pid unknown".to_string(), |p| format!("pid {p}"));
                    return Err(CliError::arg(
                        arg,
                        format!(
                            "`{}` is being written by another kanegen process ({pid}, holding `{}`): wait for it to finish or stop it",
                            partial.display(),
                            path.display()
                        ),
                    ));
                }
                Err(std::fs::TryLockError::Error(e)) => return Err(cannot(e)),
            }
            let same = match (file.metadata(), std::fs::metadata(&path)) {
                (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
                _ => false,
            };
            if !same {
                continue;
            }
            let mut w = &file;
            file.set_len(0)
                .and_then(|_| w.write_all(format!("{}\n", std::process::id()).as_bytes()))
                .map_err(cannot)?;
            return Ok(OutLock { file, path });
        }
        Err(cannot(std::io::Error::other(
            "the lock file keeps being replaced",
        )))
    }
}

impl Drop for OutLock {
    fn drop(&mut self) {
        use std::os::unix::fs::MetadataExt;
        // removed only if it is still ours (not replaced by hand)
        if let (Ok(a), Ok(b)) = (self.file.metadata(), std::fs::metadata(&self.path))
            && a.dev() == b.dev()
            && a.ino() == b.ino()
        {
            let _ = std::fs::remove_file(&self.path);
        }
        let _ = self.file.unlock();
    }
}

impl Drop for Inner {
    /// A stream dropped without [`OutStream::commit`] (an early error)
    /// leaves no temporary file behind; an output thread is waited for.
    fn drop(&mut self) {
        match std::mem::replace(&mut self.sink, Sink::Closed) {
            Sink::File {
                w, work, temporary, ..
            } => {
                drop(w.into_inner());
                if temporary {
                    let _ = std::fs::remove_file(work);
                }
            }
            Sink::Stdout(w) => drop(w.into_inner()),
            Sink::Device(w, _) => drop(w.into_inner()),
            Sink::Parquet { stream, tmp, .. } => {
                drop(stream.into_inner());
                let _ = std::fs::remove_file(tmp);
            }
            Sink::Closed => {}
        }
    }
}

/// Puts the finished file `work` at `dest` with the permissions `perms`
/// (of the file it replaces): renamed onto it, or for a `.parquet`
/// destination converted ([`columnar::convert`]) into a temporary file
/// beside `dest` that is renamed onto it, and `work` removed. A failed
/// conversion leaves `work` as it was and no temporary file.
fn place(
    work: &Path,
    dest: &Path,
    perms: Option<std::fs::Permissions>,
    c: &Columnar,
) -> std::io::Result<()> {
    if !columnar::is_parquet(dest) {
        if let Some(p) = perms {
            std::fs::set_permissions(work, p)?;
        }
        return std::fs::rename(work, dest);
    }
    let tmp = sibling(dest, "parquet", "--out").map_err(|e| std::io::Error::other(e.0))?;
    let r = columnar::convert(work, &tmp, c)
        .and_then(|()| match perms {
            Some(p) => std::fs::set_permissions(&tmp, p),
            None => Ok(()),
        })
        .and_then(|()| std::fs::rename(&tmp, dest));
    match r {
        Ok(()) => {
            let _ = std::fs::remove_file(work);
            Ok(())
        }
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// `.<name>.<what><pid>` beside `dest`.
fn sibling(dest: &Path, what: &str, arg: &str) -> Result<PathBuf, CliError> {
    let dir = dest
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = dest
        .file_name()
        .ok_or_else(|| CliError::arg(arg, format!("`{}` is not a file path", dest.display())))?;
    Ok(dir.join(format!(
        ".{}.{what}{}",
        name.to_string_lossy(),
        std::process::id()
    )))
}

type Finisher = Box<dyn Fn() -> String + Send>;

fn interrupt_slot() -> &'static Mutex<Option<Finisher>> {
    static SLOT: OnceLock<Mutex<Option<Finisher>>> = OnceLock::new();
    SLOT.get_or_init(|| Mutex::new(None))
}

/// Ctrl-C from now on ends the process at once (status 130).
fn clear_interrupt() {
    if let Ok(mut g) = interrupt_slot().try_lock() {
        *g = None;
    }
}

/// Installs the process's Ctrl-C handler (once; the `ctrlc` crate) and sets
/// what it runs.
fn set_interrupt(f: Finisher) {
    static INSTALLED: OnceLock<bool> = OnceLock::new();
    *interrupt_slot().lock().unwrap_or_else(|e| e.into_inner()) = Some(f);
    INSTALLED.get_or_init(|| {
        ctrlc::set_handler(|| {
            static BUSY: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
            if BUSY.swap(true, std::sync::atomic::Ordering::SeqCst) {
                std::process::exit(130);
            }
            let f = interrupt_slot()
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .take();
            if let Some(f) = f {
                eprintln!("kanegen: {}", f());
            }
            std::process::exit(130);
        })
        .is_ok()
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_round_trip_and_non_finite_is_empty() {
        for v in [0.1, -0.0, 1e-7, 5e-324, f64::MAX, -2.5e300, 1.0 / 3.0, 1e21] {
            let s = fmt_f64(v);
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), v.to_bits(), "{s}");
        }
        assert_eq!(fmt_f64(f64::NAN), "");
        assert_eq!(fmt_f64(f64::INFINITY), "");
        let mut b = Vec::new();
        push_record(&mut b, [1.0, f64::NAN, 0.5]);
        assert_eq!(b, b"1.0,,0.5\n");
    }

    #[test]
    fn atomic_file_appears_only_at_commit() {
        let dir = std::env::temp_dir().join(format!("kanegen-out-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.csv");
        let s = OutStream::open(Some(&p), "--out", Target::Atomic).unwrap();
        s.write(b"x\n");
        s.flush();
        assert!(!p.exists());
        s.commit().unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"x\n");
        // dropped without commit: no file, no temporary left
        let q = dir.join("b.csv");
        drop(OutStream::open(Some(&q), "--out", Target::Atomic).unwrap());
        assert!(!q.exists());
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert_eq!(left.len(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
