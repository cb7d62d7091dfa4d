//! A `batch` manifest: JSON lines, one job a line, each checked as the command line checks its
//! arguments before anything runs.
//!
//! A line is an object with `"command"` (`bake`, `reduce`, `verify`, `fit` or `info`) and the
//! command's arguments by name, as [`super::invoke`] writes them into an argument vector; a
//! relative path is relative to the manifest's folder. Blank lines are allowed and keep their
//! number. A line that is not such an object, or whose arguments clap or the job refuses, is an
//! error naming the manifest and the line (counted from 1, as editors do; a report's `"line"`
//! counts from 0). So are two jobs that write one output, and a job that reads another's
//! output: jobs run in parallel, in no set order.

use std::ffi::OsString;
use std::path::{Component, Path, PathBuf};

use clap::Parser;
use serde_json::{Map, Value};

use super::invoke::{argv, ArgsError};
use super::{Job, UsageError};
use crate::cli::Cli;

/// The commands a manifest may run: those with a `--json` report.
pub const BATCH_COMMANDS: [&str; 5] = ["bake", "reduce", "verify", "fit", "info"];

/// Why a manifest cannot be run (exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum ManifestError {
    /// The manifest cannot be read.
    #[error("{}: cannot read the manifest: {source}", file.display())]
    Read {
        /// The manifest.
        file: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// A line that is not a job (`MANIFEST:LINE:COLUMN:` for one that is not JSON).
    #[error(
        "{}:{line}{}{why}",
        file.display(),
        if matches!(why, LineError::Json { .. }) { ":" } else { ": " }
    )]
    Line {
        /// The manifest.
        file: PathBuf,
        /// The line, counted from 1.
        line: usize,
        /// Why.
        why: LineError,
    },
}

/// Why a line of a manifest is not a job.
#[derive(Debug, thiserror::Error)]
pub enum LineError {
    /// Not JSON.
    #[error("{column}: not JSON: {message}")]
    Json {
        /// The column, counted from 1.
        column: usize,
        /// What serde_json said.
        message: String,
    },
    /// JSON, but not an object.
    #[error("expected a JSON object with \"command\" and the command's arguments")]
    NotObject,
    /// No `"command"`, or one that is not a string.
    #[error("no \"command\" (one of {})", BATCH_COMMANDS.join(", "))]
    NoCommand,
    /// A command that a manifest does not run.
    #[error("unknown command `{command}`: a manifest runs {}", BATCH_COMMANDS.join(", "))]
    Command {
        /// The command as written.
        command: String,
    },
    /// A value that cannot be an argument.
    #[error(transparent)]
    Args(#[from] ArgsError),
    /// Arguments that clap refuses, with its message.
    #[error("{command}: {message}")]
    Clap {
        /// The command.
        command: String,
        /// Clap's message, on one line.
        message: String,
    },
    /// Arguments that the job refuses.
    #[error("{command}: {source}")]
    Usage {
        /// The command.
        command: String,
        /// Why.
        source: UsageError,
    },
    /// Two jobs that write one file.
    #[error("{}: line {other} writes this output too", path.display())]
    SameOutput {
        /// The output, as written.
        path: PathBuf,
        /// The other line, counted from 1.
        other: usize,
    },
    /// A job that reads what another writes.
    #[error(
        "{}: line {other} writes this file, and jobs run in no set order: run the jobs that \
         read outputs from a second manifest, after the first",
        path.display()
    )]
    ReadsOutput {
        /// The file, as written.
        path: PathBuf,
        /// The line that writes it, counted from 1.
        other: usize,
    },
}

/// One job of a manifest, checked.
#[derive(Clone, Debug, PartialEq)]
pub struct ManifestJob {
    /// The line, counted from 0.
    pub line: usize,
    /// The command.
    pub command: String,
    /// The arguments by name, as written (without `"command"`).
    pub keys: Map<String, Value>,
    /// The argument vector, paths joined to the manifest's folder.
    pub args: Vec<OsString>,
    /// The file the job reads first (`input`; `file` for info; the checked file for verify), as
    /// written.
    pub input: Value,
    /// The file it writes (`output` of bake, reduce and fit), as written; `null` for verify and
    /// info.
    pub output: Value,
    /// The file it writes, joined to the manifest's folder.
    pub output_path: Option<PathBuf>,
    /// Every file it reads, joined to the manifest's folder.
    pub input_paths: Vec<PathBuf>,
}

/// A manifest's jobs.
#[derive(Clone, Debug, PartialEq)]
pub struct Manifest {
    /// The manifest file.
    pub path: PathBuf,
    /// Its jobs, in line order.
    pub jobs: Vec<ManifestJob>,
}

impl Manifest {
    /// Reads and checks a manifest.
    pub fn load(path: &Path) -> Result<Manifest, ManifestError> {
        let text = std::fs::read_to_string(path).map_err(|source| ManifestError::Read {
            file: path.to_path_buf(),
            source,
        })?;
        Manifest::parse(&text, path)
    }

    /// Checks the text of a manifest; `path` places its relative paths and names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Manifest, ManifestError> {
        let base = path.parent().filter(|p| !p.as_os_str().is_empty());
        let err = |line: usize, why: LineError| ManifestError::Line {
            file: path.to_path_buf(),
            line: line + 1,
            why,
        };
        let mut jobs: Vec<ManifestJob> = Vec::new();
        for (line, text) in text.lines().enumerate() {
            if text.trim().is_empty() {
                continue;
            }
            let job = parse_line(line, text, base).map_err(|why| err(line, why))?;
            jobs.push(job);
        }
        check_files(&jobs).map_err(|(line, why)| err(line, why))?;
        Ok(Manifest {
            path: path.to_path_buf(),
            jobs,
        })
    }
}

/// One line as a job: `line` counts from 0.
pub fn parse_line(line: usize, text: &str, base: Option<&Path>) -> Result<ManifestJob, LineError> {
    let value: Value = serde_json::from_str(text).map_err(|e| LineError::Json {
        column: e.column(),
        message: serde_message(&e),
    })?;
    let Value::Object(mut keys) = value else {
        return Err(LineError::NotObject);
    };
    let command = match keys.remove("command") {
        Some(Value::String(c)) => c,
        _ => return Err(LineError::NoCommand),
    };
    if !BATCH_COMMANDS.contains(&command.as_str()) {
        return Err(LineError::Command { command });
    }
    let args = argv(&command, &keys, base)?;
    let cli = Cli::try_parse_from(&args).map_err(|e| LineError::Clap {
        command: command.clone(),
        message: one_line(&e),
    })?;
    Job::try_from(cli.command).map_err(|source| LineError::Usage {
        command: command.clone(),
        source,
    })?;
    let (input_key, output_key) = match command.as_str() {
        "info" => ("file", None),
        "verify" => ("output", None),
        _ => ("input", Some("output")),
    };
    let joined = |key: &str| -> Vec<PathBuf> {
        let values = match keys.get(key) {
            Some(Value::Array(list)) => list.iter().collect(),
            Some(v) => vec![v],
            None => Vec::new(),
        };
        values
            .into_iter()
            .filter_map(Value::as_str)
            .map(|s| base.map_or_else(|| PathBuf::from(s), |b| b.join(s)))
            .collect()
    };
    let output_path = output_key.and_then(|k| joined(k).into_iter().next());
    let input_paths = path_keys(&command)
        .into_iter()
        .filter(|k| Some(k.as_str()) != output_key)
        .flat_map(|k| joined(&k))
        .collect();
    Ok(ManifestJob {
        line,
        input: keys.get(input_key).cloned().unwrap_or(Value::Null),
        output: output_key
            .and_then(|k| keys.get(k).cloned())
            .unwrap_or(Value::Null),
        command,
        keys,
        args,
        output_path,
        input_paths,
    })
}

/// The names of a command's arguments that are paths (positionals by id, options by long flag
/// with `-` written `_`).
fn path_keys(command: &str) -> Vec<String> {
    use clap::CommandFactory;
    let cli = Cli::command();
    let Some(sub) = cli.find_subcommand(command) else {
        return Vec::new();
    };
    sub.get_arguments()
        .filter(|a| a.get_value_parser().type_id() == std::any::TypeId::of::<PathBuf>())
        .filter_map(|a| {
            if a.is_positional() {
                Some(a.get_id().to_string())
            } else {
                a.get_long().map(|l| l.replace('-', "_"))
            }
        })
        .collect()
}

/// Refuses two jobs writing one file, and a job reading what another writes.
fn check_files(jobs: &[ManifestJob]) -> Result<(), (usize, LineError)> {
    let mut written: Vec<(PathBuf, usize)> = Vec::new();
    for job in jobs {
        if let Some(out) = &job.output_path {
            let key = normalize(out);
            if let Some((_, other)) = written.iter().find(|(p, _)| *p == key) {
                let path = out.clone();
                let other = other + 1;
                return Err((job.line, LineError::SameOutput { path, other }));
            }
            written.push((key, job.line));
        }
    }
    for job in jobs {
        for input in &job.input_paths {
            let key = normalize(input);
            if let Some((_, other)) = written.iter().find(|(p, _)| *p == key) {
                let path = input.clone();
                let other = other + 1;
                return Err((job.line, LineError::ReadsOutput { path, other }));
            }
        }
    }
    Ok(())
}

/// A path without `.` and with `..` taken against the component before it (lexically: the
/// files need not exist yet).
fn normalize(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir
                if matches!(out.components().next_back(), Some(Component::Normal(_))) =>
            {
                out.pop();
            }
            c => out.push(c),
        }
    }
    out
}

/// Serde's message without the place it appends (` at line L column C`).
fn serde_message(e: &serde_json::Error) -> String {
    let text = e.to_string();
    let place = format!(" at line {} column {}", e.line(), e.column());
    text.strip_suffix(&place).unwrap_or(&text).to_string()
}

/// Clap's message on one line: the error and its tips, without the usage and help lines
/// (`; ` between lines, a space after one that ends in `:`).
pub(crate) fn one_line(e: &clap::Error) -> String {
    let rendered = e.render().to_string();
    let mut out = String::new();
    let lines = rendered
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with("Usage:") && !l.starts_with("For more"))
        .map(|l| l.strip_prefix("error: ").unwrap_or(l));
    for line in lines {
        if !out.is_empty() {
            out.push_str(if out.ends_with(':') { " " } else { "; " });
        }
        out.push_str(line);
    }
    out
}
