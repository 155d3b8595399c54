//! Many independent runs, computed in parallel and written in index order as
//! they finish, to an output that survives an interruption and resumes.
//!
//! Used by `sweep` for the top and for any system. With `--out F` the rows
//! go to `F.partial` (beside it `F.partial.args`, the options that made it);
//! when the last run is written `F.partial` is renamed onto `F` and the
//! `.args` file removed. If the process is stopped (Ctrl-C, SIGTERM, a kill,
//! a crash of the machine), `F.partial` holds the runs finished in order so
//! far (a last line cut short by a kill is dropped on resume), and the same
//! command with `--resume` reads them back, checks that they are the rows
//! this sweep would write (same options; each row begins with the values of
//! its run), and computes only the rest: the final file has the same bytes
//! as an uninterrupted run. Without `--resume` an existing `F.partial` is
//! an error, so finished work is never replaced by accident. `--resume`
//! when there is no `F.partial` but `F` is this sweep's finished output
//! (its header, its number of rows and each row's swept values are the
//! sweep's) says so and computes nothing; the options that are not in the
//! rows (`--duration`, tolerances) are not recorded in `F`, so such a file
//! counts as finished: run without `--resume` to compute it again.
//!
//! One process at a time writes `F.partial`: an exclusive lock on `F.lock`
//! ([`OutLock`]) is taken before `F.partial` is looked at and held until it
//! has been renamed onto `F`, so a second sweep (or `--resume`, or two fresh
//! sweeps started at once) on the same `--out` is refused with exit status 2
//! instead of writing the same rows twice.
//!
//! `--shard i/N`: shard 0 writes the header (even when it has no runs),
//! the others never do, and a shard without runs writes an empty file, so
//! `cat` of the N shards is the whole sweep for every N, also N larger than
//! the number of runs (where several shards begin at run 0).
//!
//! Rows are written in index order whatever order the threads finish in:
//! each worker takes the next index from a shared counter (so runs finish
//! roughly in order), and results ahead of the next row to write wait in a
//! small reorder buffer (at most about one per thread).

use std::collections::BTreeMap;
use std::io::{BufRead, Seek};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use indicatif::{ProgressBar, ProgressStyle};

use super::CliError;
use crate::output::{Interrupt, OutLock, OutStream, Target};

pub use kanegen_systems::settings::MAX_THREADS;

/// What a set of runs writes and where.
pub struct Spec<'a> {
    /// The first and one past the last run index of this process (its
    /// `--shard`).
    pub lo: usize,
    /// One past the last index.
    pub hi: usize,
    /// The header line (with its newline), written when `writes_header`.
    pub header: String,
    /// Whether this process writes the header: shard 0 (or the whole
    /// sweep), even when it has no runs; no other shard, even one that
    /// begins at run 0.
    pub writes_header: bool,
    /// `--out`; standard output without it.
    pub out: Option<&'a Path>,
    /// `--resume`.
    pub resume: bool,
    /// The options that determine the rows, compared on `--resume`.
    pub fingerprint: String,
    /// `--threads` (None: all cores).
    pub threads: Option<usize>,
    /// Hide the progress bar.
    pub quiet: bool,
    /// What a `--out F.parquet` carries beyond the CSV (text columns,
    /// metadata, and the header for a shard that writes none).
    pub columnar: crate::columnar::Columnar,
}

/// The partial file and its options file for `--out`.
pub fn partial_paths(out: &Path) -> (PathBuf, PathBuf) {
    let mut p = out.as_os_str().to_owned();
    p.push(".partial");
    let partial = PathBuf::from(p);
    let mut a = partial.as_os_str().to_owned();
    a.push(".args");
    (partial, PathBuf::from(a))
}

pub use kanegen_systems::settings::threads;

/// The rows of an interrupted run read back: complete lines only (a last
/// line without its newline was cut short and is dropped, and the file
/// truncated to the complete lines).
fn read_finished(
    partial: &Path,
    spec: &Spec,
    prefix: &dyn Fn(usize) -> String,
) -> Result<Vec<String>, CliError> {
    let shown = partial.display();
    let bad = |what: String| {
        CliError::arg(
            "--resume",
            format!("`{shown}` {what}: remove it to start the sweep over"),
        )
    };
    let mut f = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(partial)
        .map_err(|e| CliError::arg("--resume", format!("cannot open `{shown}`: {e}")))?;
    let mut lines = Vec::new();
    let mut complete: u64 = 0;
    {
        let mut r = std::io::BufReader::new(&mut f);
        let mut line = String::new();
        loop {
            line.clear();
            let n = r
                .read_line(&mut line)
                .map_err(|e| bad(format!("cannot be read ({e})")))?;
            if n == 0 || !line.ends_with('\n') {
                break;
            }
            complete += n as u64;
            lines.push(line.trim_end_matches('\n').to_string());
        }
    }
    f.set_len(complete)
        .and_then(|_| f.seek(std::io::SeekFrom::End(0)).map(|_| ()))
        .map_err(|e| bad(format!("cannot be truncated to its complete rows ({e})")))?;
    let mut rows = lines.into_iter();
    if spec.writes_header {
        match rows.next() {
            Some(h) if format!("{h}\n") == spec.header => {}
            Some(_) => return Err(bad("has another header".into())),
            // nothing survived, not even the header: start over
            None => return Ok(Vec::new()),
        }
    }
    let rows: Vec<String> = rows.collect();
    if rows.len() > spec.hi - spec.lo {
        return Err(bad(format!(
            "has {} rows, more than the {} runs of this sweep",
            rows.len(),
            spec.hi - spec.lo
        )));
    }
    for (j, row) in rows.iter().enumerate() {
        let k = spec.lo + j;
        if !row.starts_with(&prefix(k)) {
            return Err(bad(format!(
                "is not from this sweep (its row {} is not run {k}'s)",
                j + 1
            )));
        }
    }
    Ok(rows)
}

/// Computes `run(k)` for the runs of `spec` on the worker threads and
/// writes each row (`run`'s bytes, one line) in index order. `prefix(k)`
/// is how run k's row begins (checked on `--resume`). `seen` gets every
/// row of the final output in order, the resumed ones (as text) and the new
/// ones (with their value), for summaries and plots.
///
/// Returns the number of runs resumed from the partial file.
pub fn run_all<C: Send>(
    spec: &Spec,
    prefix: &dyn Fn(usize) -> String,
    run: &(dyn Fn(usize) -> (String, C) + Sync),
    seen: &mut dyn FnMut(Seen<C>),
) -> Result<usize, CliError> {
    let nthreads = threads(spec.threads)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(nthreads)
        .build()
        .map_err(|e| CliError::arg("--threads", e))?;
    let total = spec.hi - spec.lo;
    let written = Arc::new(AtomicUsize::new(0));
    let (out, resumed) = match open(spec, prefix, &written, seen)? {
        Opened::Stream(out, resumed) => (out, resumed),
        Opened::Complete(n) => return Ok(n),
    };
    let start = spec.lo + resumed;

    let bar = if spec.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(total as u64)
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} runs, {per_sec}, {eta} left")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_position(resumed as u64);
    bar.reset_eta();

    let next = AtomicUsize::new(start);
    let (tx, rx) = std::sync::mpsc::channel::<(usize, String, C)>();
    pool.in_place_scope(|s| {
        for _ in 0..nthreads.min(spec.hi - start) {
            let tx = tx.clone();
            let next = &next;
            s.spawn(move |_| {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    if k >= spec.hi {
                        break;
                    }
                    let (row, c) = run(k);
                    if tx.send((k, row, c)).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        // rows ahead of the next one to write wait here
        let mut pending: BTreeMap<usize, (String, C)> = BTreeMap::new();
        let mut want = start;
        for (k, row, c) in rx {
            pending.insert(k, (row, c));
            while let Some((row, c)) = pending.remove(&want) {
                out.write(row.as_bytes());
                written.fetch_add(1, Ordering::Relaxed);
                seen(Seen::New(c));
                want += 1;
                bar.inc(1);
            }
            // to the file at once: a run costs milliseconds, a write
            // microseconds, and a kill (SIGKILL, a lost machine) then loses
            // at most the runs in progress
            out.flush();
        }
    });
    bar.finish_and_clear();
    // renames F.partial onto F, removes F.partial.args, then unlocks
    let partial = out.work_path().is_some();
    out.commit().map_err(|e| match partial {
        true => CliError(format!(
            "{}; the same command with --resume continues it",
            e.0
        )),
        false => e,
    })?;
    Ok(resumed)
}

/// A row of the output, as [`run_all`] hands it to its `seen` callback.
pub enum Seen<C> {
    /// A row read back from the partial file.
    Resumed(String),
    /// A row computed now, with the run's value.
    New(C),
}

/// What [`open`] found.
enum Opened {
    /// The stream to write, and the number of runs already done.
    Stream(OutStream, usize),
    /// `--resume` on a finished output: its rows (this many) were handed to
    /// `seen`; nothing is to be done.
    Complete(usize),
}

/// The rows of a finished output `dest` of this sweep, or why it is not
/// one: complete lines only, the header if this process writes it, exactly
/// the sweep's number of rows, each beginning with its run's values. Read
/// line by line and left at the first difference (a large foreign file is
/// not read whole).
fn read_complete(
    dest: &Path,
    spec: &Spec,
    prefix: &dyn Fn(usize) -> String,
) -> Result<Vec<String>, String> {
    if crate::columnar::is_parquet(dest) {
        return parquet_complete(dest, spec, prefix);
    }
    let f = std::fs::File::open(dest).map_err(|e| format!("cannot be read: {e}"))?;
    let mut r = std::io::BufReader::new(f);
    let mut line = String::new();
    let mut next = |line: &mut String| -> Result<bool, String> {
        line.clear();
        let n = r
            .read_line(line)
            .map_err(|e| format!("cannot be read: {e}"))?;
        if n > 0 && !line.ends_with('\n') {
            return Err("its last line is cut short".into());
        }
        Ok(n > 0)
    };
    if spec.writes_header && (!next(&mut line)? || line != spec.header) {
        return Err("it has another header".into());
    }
    let want = spec.hi - spec.lo;
    let mut rows = Vec::new();
    while next(&mut line)? {
        let k = spec.lo + rows.len();
        if rows.len() == want {
            return Err(format!("it has more than the {want} rows of this sweep"));
        }
        if !line.starts_with(&prefix(k)) {
            return Err(format!("its row {} is not run {k}'s", rows.len() + 1));
        }
        rows.push(line.trim_end_matches('\n').to_string());
    }
    if rows.len() < want {
        return Err(format!(
            "it has {} of the {want} rows of this sweep",
            rows.len()
        ));
    }
    Ok(rows)
}

/// [`read_complete`] for a finished `F.parquet`: its rows read back as CSV
/// lines ([`crate::columnar::read::csv_lines`]) and checked the same way
/// (the header, when this process writes one; the number of rows; each
/// row's swept values).
fn parquet_complete(
    dest: &Path,
    spec: &Spec,
    prefix: &dyn Fn(usize) -> String,
) -> Result<Vec<String>, String> {
    let (header, rows) = crate::columnar::read::csv_lines(dest)
        .map_err(|e| format!("it cannot be read as Parquet: {e}"))?;
    if spec.writes_header && format!("{header}\n") != spec.header {
        return Err("it has another header".into());
    }
    let want = spec.hi - spec.lo;
    if rows.len() != want {
        return Err(format!("it has {} rows, this sweep {want}", rows.len()));
    }
    for (i, r) in rows.iter().enumerate() {
        if !r.starts_with(&prefix(spec.lo + i)) {
            return Err(format!("its row {} is not run {}'s", i + 1, spec.lo + i));
        }
    }
    Ok(rows)
}

/// Opens the output for `spec`, reading back an interrupted run's rows on
/// `--resume`, and sets what Ctrl-C does. For a file, takes the lock on
/// its partial file first (held by the stream until it is renamed into
/// place).
fn open<C>(
    spec: &Spec,
    prefix: &dyn Fn(usize) -> String,
    written: &Arc<AtomicUsize>,
    seen: &mut dyn FnMut(Seen<C>),
) -> Result<Opened, CliError> {
    let total = spec.hi - spec.lo;
    let Some(out) = spec.out else {
        if spec.resume {
            return Err(CliError::arg(
                "--resume",
                "needs --out (an interrupted sweep's runs are kept beside it, in <out>.partial)",
            ));
        }
        let s = OutStream::open(None, "--out", Target::Atomic)?;
        if spec.writes_header {
            s.write(spec.header.as_bytes());
        }
        let w = written.clone();
        s.on_interrupt(Interrupt::KeepPartial {
            message: Box::new(move || {
                format!(
                    "sweep interrupted: {} of {total} runs written to standard output",
                    w.load(Ordering::Relaxed)
                )
            }),
        });
        return Ok(Opened::Stream(s, 0));
    };
    let dest = super::simulate::output_path(out, "--out")?;
    if std::fs::metadata(&dest).is_ok_and(|m| !m.is_file()) {
        // a device or FIFO (`/dev/null`) is written into as it goes; there
        // is no file to keep or resume
        if spec.resume {
            return Err(CliError::arg(
                "--resume",
                format!("`{}` is not a regular file", dest.display()),
            ));
        }
        let s = OutStream::open(Some(&dest), "--out", Target::Atomic)?;
        if spec.writes_header {
            s.write(spec.header.as_bytes());
        }
        return Ok(Opened::Stream(s, 0));
    }
    let (partial, args) = partial_paths(&dest);
    // before looking at the partial file: two processes must not both find
    // none (or the same one) and write it
    let lock = OutLock::acquire(&dest, &partial, "--out")?;
    let exists = std::fs::symlink_metadata(&partial).is_ok();
    if !exists && spec.resume && std::fs::metadata(&dest).is_ok_and(|m| m.is_file()) {
        match read_complete(&dest, spec, prefix) {
            Ok(rows) => {
                let n = rows.len();
                for r in rows {
                    seen(Seen::Resumed(r));
                }
                eprintln!(
                    "kanegen sweep: `{}` is complete (its header and {n} rows are this sweep's runs): nothing to run; without --resume the sweep runs again",
                    dest.display()
                );
                return Ok(Opened::Complete(n));
            }
            Err(why) => eprintln!(
                "kanegen sweep: no `{}` to resume, and `{}` is not this sweep's finished output ({why}): running the whole sweep",
                partial.display(),
                dest.display()
            ),
        }
    }
    let mut resumed = 0;
    let append = if exists {
        if !spec.resume {
            return Err(CliError::arg(
                "--out",
                format!(
                    "`{}` holds the finished runs of an interrupted sweep: add --resume to continue it, or remove it to start over",
                    partial.display()
                ),
            ));
        }
        let recorded = std::fs::read_to_string(&args).unwrap_or_default();
        if recorded != spec.fingerprint {
            return Err(CliError::arg(
                "--resume",
                format!(
                    "`{}` was written by a sweep with other options (see `{}`): run that command, or remove both files to start over",
                    partial.display(),
                    args.display()
                ),
            ));
        }
        let rows = read_finished(&partial, spec, prefix)?;
        resumed = rows.len();
        for r in rows {
            seen(Seen::Resumed(r));
        }
        // a partial file that lost even its header starts over
        resumed > 0 || !spec.writes_header
    } else {
        false
    };
    if !append {
        std::fs::write(&args, &spec.fingerprint).map_err(|e| {
            // a cut-short options file would refuse a later --resume
            let _ = std::fs::remove_file(&args);
            CliError::arg("--out", format!("cannot write `{}`: {e}", args.display()))
        })?;
    }
    let s = OutStream::open(
        Some(&dest),
        "--out",
        Target::Partial {
            path: partial.clone(),
            append,
        },
    )?;
    s.hold(lock, vec![args]);
    s.set_columnar(spec.columnar.clone());
    if !append && spec.writes_header {
        s.write(spec.header.as_bytes());
    }
    written.store(resumed, Ordering::Relaxed);
    let w = written.clone();
    let shown = partial.display().to_string();
    s.on_interrupt(Interrupt::KeepPartial {
        message: Box::new(move || {
            format!(
                "sweep interrupted: {} of {total} runs kept in `{shown}`; the same command with --resume continues it",
                w.load(Ordering::Relaxed)
            )
        }),
    });
    Ok(Opened::Stream(s, resumed))
}
