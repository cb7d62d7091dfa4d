//! The `batch` job: the jobs of a manifest ([`super::manifest`]), N at a time, one JSON report
//! line per job.
//!
//! Each job runs in-process through the same route as the command line
//! ([`super::invoke::run_to_json`]) and gives one line, `{"line", "command", "input",
//! "output", "status", "exit", "seconds", "summary", "error"}` ([`ReportLine`]), written in
//! line order as soon as the jobs before it are done. A failed job never stops the others.
//! A job whose output and its record ([`super::resume`]) say it is up to date is skipped
//! (`--force` redoes it). `--shard K/N` runs the jobs whose line `i` has `i % N == K`. The
//! output's folder is made when it is missing.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::Instant;

use serde::Serialize;
use serde_json::Value;

use super::invoke::{run_to_json, RunError};
use super::manifest::{Manifest, ManifestJob};
use super::resume::{fingerprint, forget, remember, up_to_date};
use super::{JobError, UsageError};
use crate::cli::BatchArgs;

/// A part of a manifest: the jobs whose line `i` has `i % count == index`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// K.
    pub index: usize,
    /// N.
    pub count: usize,
}

impl Shard {
    /// `K/N` with `0 <= K < N`.
    pub fn parse(text: &str) -> Result<Shard, UsageError> {
        let bad = || UsageError::Shard(text.to_string());
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let index: usize = k.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// Whether the job of line `line` (from 0) is in this shard.
    pub fn takes(&self, line: usize) -> bool {
        line % self.count == self.index
    }
}

/// A checked batch job.
#[derive(Clone, Debug)]
pub struct BatchJob {
    /// The manifest.
    pub manifest: PathBuf,
    /// Jobs run at once.
    pub jobs: usize,
    /// The part of the manifest to run; `None`: all.
    pub shard: Option<Shard>,
    /// Where the report goes; `None`: standard output.
    pub report: Option<PathBuf>,
    /// Redo jobs that are up to date.
    pub force: bool,
}

impl TryFrom<BatchArgs> for BatchJob {
    type Error = UsageError;

    fn try_from(a: BatchArgs) -> Result<BatchJob, UsageError> {
        let jobs = match a.jobs {
            Some(0) => return Err(UsageError::Jobs),
            Some(n) => n,
            None => std::thread::available_parallelism().map_or(1, usize::from),
        };
        Ok(BatchJob {
            manifest: a.manifest,
            jobs,
            shard: a.shard.as_deref().map(Shard::parse).transpose()?,
            report: a.report,
            force: a.force,
        })
    }
}

/// How a job ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// It ran and succeeded.
    Ok,
    /// It ran and failed (exit 1 or 2).
    Failed,
    /// Its output was up to date.
    Skipped,
}

/// A job's report line. The fields, in this order, are a contract.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReportLine {
    /// The job's line in the manifest, counted from 0.
    pub line: usize,
    /// The command.
    pub command: String,
    /// The file it reads first, as the manifest writes it.
    pub input: Value,
    /// The file it writes, as the manifest writes it; `null` for verify and info.
    pub output: Value,
    /// How it ended.
    pub status: Status,
    /// The command line's exit code: 0, 1 (beyond the tolerance or not proven) or 2.
    pub exit: u8,
    /// Wall time, in seconds.
    pub seconds: f64,
    /// The command's `--json` report (for a skipped job, the recorded one); `null` when it
    /// failed with exit 2.
    pub summary: Value,
    /// The message of a failure (the command line's, without `ratmotion: error: `).
    pub error: Option<String>,
}

/// What a batch did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct BatchOutcome {
    /// Jobs run or skipped.
    pub jobs: usize,
    /// Jobs that succeeded.
    pub ok: usize,
    /// Jobs that failed.
    pub failed: usize,
    /// Jobs skipped as up to date.
    pub skipped: usize,
}

/// Runs one job of a manifest as `batch` does: skipped when up to date (unless `force`), else
/// run, its record removed before and written after a success. Never fails: what goes wrong
/// is in the line.
pub fn run_line(job: &ManifestJob, force: bool) -> ReportLine {
    let start = Instant::now();
    let mut line = ReportLine {
        line: job.line,
        command: job.command.clone(),
        input: job.input.clone(),
        output: job.output.clone(),
        status: Status::Ok,
        exit: 0,
        seconds: 0.0,
        summary: Value::Null,
        error: None,
    };
    let outcome =
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run_checked(job, force)));
    match outcome {
        Ok(Ok((status, summary, exit, verdict))) => {
            line.status = status;
            line.summary = summary;
            line.exit = exit;
            line.error = verdict;
        }
        Ok(Err(failure)) => {
            line.status = Status::Failed;
            line.exit = 2;
            line.error = Some(super::invoke::error_message(&failure));
        }
        Err(_) => {
            line.status = Status::Failed;
            line.exit = 2;
            line.error = Some("internal error: the job panicked (please report it)".into());
        }
    }
    line.seconds = (start.elapsed().as_secs_f64() * 1e3).round() / 1e3;
    line
}

/// Why a job of a batch failed with exit code 2.
#[derive(Debug, thiserror::Error)]
pub enum LineFailure {
    /// The job itself, as the command line would have failed.
    #[error("{}", .0.message())]
    Run(#[from] RunError),
    /// The output's record could not be removed or written.
    #[error(transparent)]
    Record(#[from] crate::io::OutputError),
    /// The output's folder could not be made.
    #[error("{}: cannot make the output folder: {source}", folder.display())]
    Folder {
        /// The folder.
        folder: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
}

/// A job's status, report, exit code and verdict.
type Ran = (Status, Value, u8, Option<String>);

fn run_checked(job: &ManifestJob, force: bool) -> Result<Ran, LineFailure> {
    let hash = fingerprint(&job.command, &job.keys, &job.input_paths);
    if let Some(output) = &job.output_path {
        if !force && let Some(record) = up_to_date(output, &hash) {
            return Ok((Status::Skipped, record.summary, 0, None));
        }
        forget(output)?;
        make_folder(output)?;
    }
    let run = run_to_json(&job.args)?;
    let summary = run.summary();
    if run.exit != 0 {
        return Ok((Status::Failed, summary, run.exit, run.verdict));
    }
    if let Some(output) = &job.output_path {
        remember(output, &hash, &summary)?;
    }
    Ok((Status::Ok, summary, 0, None))
}

/// Makes the output's folder when it is missing.
fn make_folder(output: &Path) -> Result<(), LineFailure> {
    match output.parent() {
        Some(dir) if !dir.as_os_str().is_empty() && !dir.is_dir() => std::fs::create_dir_all(dir)
            .map_err(|source| LineFailure::Folder {
                folder: dir.to_path_buf(),
                source,
            }),
        _ => Ok(()),
    }
}

/// Runs the manifest's jobs (those of the shard), `jobs` at a time, writing each report line
/// as the jobs before it are done.
pub fn run_batch(job: &BatchJob) -> Result<BatchOutcome, JobError> {
    let manifest = Manifest::load(&job.manifest)?;
    let selected: Vec<&ManifestJob> = manifest
        .jobs
        .iter()
        .filter(|j| job.shard.is_none_or(|s| s.takes(j.line)))
        .collect();
    let mut sink = ReportSink::open(job.report.as_deref())?;
    let bar = progress_bar(selected.len());
    let next = AtomicUsize::new(0);
    let mut outcome = BatchOutcome {
        jobs: selected.len(),
        ..BatchOutcome::default()
    };
    let written = std::thread::scope(|scope| -> Result<(), JobError> {
        let (tx, rx) = mpsc::channel::<(usize, ReportLine)>();
        for _ in 0..job.jobs.min(selected.len()) {
            let tx = tx.clone();
            let (next, selected) = (&next, &selected);
            scope.spawn(move || loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(j) = selected.get(i) else { break };
                if tx.send((i, run_line(j, job.force))).is_err() {
                    break;
                }
            });
        }
        drop(tx);
        let mut pending = std::collections::BTreeMap::new();
        let mut due = 0;
        for (i, line) in rx {
            bar.inc(1);
            pending.insert(i, line);
            while let Some(line) = pending.remove(&due) {
                outcome.count(&line);
                // Above the bar, when both are on one terminal.
                if let Err(e) = bar.suspend(|| sink.write(&line)) {
                    // Nobody reads the report: stop taking jobs, let the running ones end.
                    next.store(selected.len(), Ordering::Relaxed);
                    return Err(e);
                }
                due += 1;
            }
        }
        Ok(())
    });
    bar.finish_and_clear();
    written?;
    Ok(outcome)
}

impl BatchOutcome {
    fn count(&mut self, line: &ReportLine) {
        match line.status {
            Status::Ok => self.ok += 1,
            Status::Failed => self.failed += 1,
            Status::Skipped => self.skipped += 1,
        }
    }
}

/// Where report lines go: standard output or a file, flushed after each line.
struct ReportSink {
    out: Box<dyn Write>,
    path: Option<PathBuf>,
}

impl ReportSink {
    fn open(path: Option<&Path>) -> Result<ReportSink, JobError> {
        let out: Box<dyn Write> = match path {
            None => Box::new(std::io::stdout()),
            Some(p) => Box::new(std::fs::File::create(p).map_err(|source| {
                JobError::Output(crate::io::OutputError::Io {
                    path: p.to_path_buf(),
                    source,
                })
            })?),
        };
        Ok(ReportSink {
            out,
            path: path.map(Path::to_path_buf),
        })
    }

    fn write(&mut self, line: &ReportLine) -> Result<(), JobError> {
        let mut text = serde_json::to_vec(line).unwrap_or_default();
        text.push(b'\n');
        self.out
            .write_all(&text)
            .and_then(|()| self.out.flush())
            .map_err(|source| {
                JobError::Output(match &self.path {
                    None => crate::io::OutputError::Stdout { source },
                    Some(p) => crate::io::OutputError::Io {
                        path: p.clone(),
                        source,
                    },
                })
            })
    }
}

/// A bar of jobs done on standard error, when that is a terminal.
fn progress_bar(total: usize) -> indicatif::ProgressBar {
    if !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(total as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("batch {bar:30} {pos}/{len} jobs [{elapsed}]")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}
