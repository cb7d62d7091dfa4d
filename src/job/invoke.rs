//! Running a command in-process, exactly as the binary would, and keeping its `--json` report.
//!
//! One route serves `batch`, the Python package and its Dask runner: a command given as named
//! arguments (a manifest line, a Python call's keywords) becomes the command line's argument
//! vector ([`argv`]), which clap parses as it parses the real one, so every check and message
//! is the command line's own; [`run_to_json`] then runs the job and keeps what `--json` prints.
//!
//! The names are those of the command line: a positional by its name in `--help` written in
//! lower case (`input`, `file`, and `output` for `verify`), an option by its long flag with `-`
//! written `_` (`"player": "blender"`, `"rotations": "short"`, `"animation": ["a", "b"]`). A
//! value is a string, a number (written as JSON writes it, which reads back to the same
//! `f64`), `true` for a flag that takes no value (`false` and `null` leave it out), or a list,
//! which repeats the flag (`"point": [[0, 0, 1], [1, 0, 0]]` is `--point 0 0 1 --point 1 0
//! 0`). A name the command does not have is passed as `--name`, and clap refuses it as the
//! command line does.

use std::any::TypeId;
use std::ffi::OsString;
use std::path::{Path, PathBuf};

use clap::{CommandFactory, Parser};
use serde_json::{Map, Value};

use super::{Job, JobError, Outcome};
use crate::cli::{Cli, Command};

/// Why named arguments cannot be written as an argument vector (exit code 2).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ArgsError {
    /// A value that is an object, or a list inside a list inside a list.
    #[error("`{key}`: expected a string, a number, true or false, null, or a list of them")]
    Value {
        /// The name.
        key: String,
    },
}

/// Why an in-process run failed; its exit code is 2, as the binary's.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The arguments as clap refuses them (usage errors, with clap's message).
    #[error("{}", clap_message(.0))]
    Parse(#[source] clap::Error),
    /// The named arguments cannot be written as arguments.
    #[error(transparent)]
    Args(#[from] ArgsError),
    /// The job refused its arguments or failed.
    #[error(transparent)]
    Job(#[from] JobError),
}

/// A job run in-process.
#[derive(Clone, Debug, PartialEq)]
pub struct JsonRun {
    /// What `--json` prints (pretty JSON and a newline), or empty for a command that writes
    /// files and reports nothing (`frames`, `trajectory`, ...).
    pub json: String,
    /// The exit code: 0, or 1 for a verification beyond the tolerance or not proven.
    pub exit: u8,
    /// Warnings the binary would print on standard error.
    pub warnings: Vec<String>,
    /// For a verification that did not pass, the last line of its text report (the largest
    /// deviation, the certified bound, and `FAILED` or `NOT PROVEN`).
    pub verdict: Option<String>,
}

impl JsonRun {
    /// The report as a JSON value (`null` for a command without one).
    pub fn summary(&self) -> Value {
        if self.json.trim().is_empty() {
            return Value::Null;
        }
        // What `print` wrote is JSON that serde wrote: it reads back.
        serde_json::from_str(&self.json).unwrap_or(Value::Null)
    }
}

impl RunError {
    /// The message the binary prints (after `ratmotion: error: ` for a job's error): the error
    /// and each of its causes that the message does not already say.
    pub fn message(&self) -> String {
        match self {
            RunError::Parse(e) => clap_message(e),
            RunError::Args(e) => error_message(e),
            RunError::Job(e) => error_message(e),
        }
    }

    /// Whether clap refused the arguments (or the job its values), before any file was read.
    pub fn is_usage(&self) -> bool {
        matches!(
            self,
            RunError::Parse(_) | RunError::Args(_) | RunError::Job(JobError::Usage(_))
        )
    }
}

/// An error and each cause that its message does not already say, joined by `: `, as the
/// binary prints them.
pub fn error_message(e: &(dyn std::error::Error + 'static)) -> String {
    let mut msg = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let text = c.to_string();
        if !msg.contains(&text) {
            msg.push_str(": ");
            msg.push_str(&text);
        }
        cause = c.source();
    }
    msg
}

/// Clap's message as the binary prints it (without colours), trailing space removed.
fn clap_message(e: &clap::Error) -> String {
    e.render().to_string().trim_end().to_string()
}

/// The argument vector (the program's name first) of `command` with named arguments `keys`.
/// A relative path is taken relative to `base` when one is given (`-` stays standard output).
pub fn argv(
    command: &str,
    keys: &Map<String, Value>,
    base: Option<&Path>,
) -> Result<Vec<OsString>, ArgsError> {
    let cli = Cli::command();
    let sub = cli.find_subcommand(command);
    let mut options: Vec<OsString> = Vec::new();
    let mut positionals: Vec<(usize, Vec<OsString>)> = Vec::new();
    for (key, value) in keys {
        let arg = sub.and_then(|s| find_arg(s, key));
        let is_path =
            arg.is_some_and(|a| a.get_value_parser().type_id() == TypeId::of::<PathBuf>());
        let text = |v: &Value| scalar(key, v, if is_path { base } else { None });
        match arg {
            Some(a) if a.is_positional() => {
                let values = match value {
                    Value::Null => continue,
                    Value::Array(list) => list.iter().map(text).collect::<Result<_, _>>()?,
                    v => vec![text(v)?],
                };
                positionals.push((a.get_index().unwrap_or(usize::MAX), values));
            }
            Some(a) if !a.get_action().takes_values() => {
                if value == &Value::Bool(true) {
                    options.push(flag(key));
                } else if !matches!(value, Value::Null | Value::Bool(false)) {
                    // Neither true nor false: the flag with a value, which clap refuses.
                    options.push(flag_with(key, &text(value)?));
                }
            }
            _ => push_option(&mut options, key, value, &text)?,
        }
    }
    positionals.sort_by_key(|(i, _)| *i);
    let mut args: Vec<OsString> = vec!["ratmotion".into(), command.into()];
    args.extend(options);
    if !positionals.is_empty() {
        args.push("--".into());
        args.extend(positionals.into_iter().flat_map(|(_, v)| v));
    }
    Ok(args)
}

/// The argument of `sub` named `key`: a positional by its id, an option by its long flag.
fn find_arg<'a>(sub: &'a clap::Command, key: &str) -> Option<&'a clap::Arg> {
    let long = key.replace('_', "-");
    sub.get_arguments().find(|a| {
        if a.is_positional() {
            a.get_id().as_str() == key
        } else {
            a.get_long() == Some(long.as_str())
        }
    })
}

/// An option's flag and its value(s): a list repeats the flag, a list in a list gives several
/// values to one flag (`--point X Y Z`).
fn push_option(
    options: &mut Vec<OsString>,
    key: &str,
    value: &Value,
    text: &dyn Fn(&Value) -> Result<OsString, ArgsError>,
) -> Result<(), ArgsError> {
    match value {
        Value::Null => {}
        Value::Array(list) => {
            for item in list {
                match item {
                    Value::Array(values) => {
                        options.push(flag(key));
                        for v in values {
                            options.push(text(v)?);
                        }
                    }
                    v => options.push(flag_with(key, &text(v)?)),
                }
            }
        }
        v => options.push(flag_with(key, &text(v)?)),
    }
    Ok(())
}

fn flag(key: &str) -> OsString {
    format!("--{}", key.replace('_', "-")).into()
}

/// `--name=value`, so that a value that starts with `-` is not taken for a flag.
fn flag_with(key: &str, value: &OsString) -> OsString {
    let mut f = flag(key);
    f.push("=");
    f.push(value);
    f
}

/// One value as an argument; a relative path joined to `base`.
fn scalar(key: &str, value: &Value, base: Option<&Path>) -> Result<OsString, ArgsError> {
    let text = match value {
        Value::String(s) => s.clone(),
        Value::Number(n) => n.to_string(),
        Value::Bool(b) => b.to_string(),
        Value::Null | Value::Array(_) | Value::Object(_) => {
            return Err(ArgsError::Value {
                key: key.to_string(),
            });
        }
    };
    match base {
        Some(base) if text != "-" && Path::new(&text).is_relative() => {
            Ok(base.join(&text).into_os_string())
        }
        _ => Ok(text.into()),
    }
}

/// Parses `args` as the binary does, runs the job as if `--json` were given where the command
/// has it, and keeps what `--json` prints, its exit code and its warnings.
pub fn run_to_json(args: &[OsString]) -> Result<JsonRun, RunError> {
    let mut cli = Cli::try_parse_from(args).map_err(RunError::Parse)?;
    force_json(&mut cli.command);
    let job = Job::try_from(cli.command).map_err(JobError::from)?;
    let outcome = job.run(&mut |_, _| {})?;
    let mut json = Vec::new();
    outcome
        .print(&mut json)
        .map_err(|source| crate::io::OutputError::Stdout { source })
        .map_err(JobError::from)?;
    let verdict = match &outcome {
        Outcome::Verify(report, _, _) if !report.passed() => {
            let mut text = Vec::new();
            super::verify::print_summary(&mut text, report, false)
                .ok()
                .and_then(|()| {
                    String::from_utf8_lossy(&text)
                        .lines()
                        .last()
                        .map(str::to_string)
                })
        }
        _ => None,
    };
    Ok(JsonRun {
        json: String::from_utf8_lossy(&json).into_owned(),
        exit: outcome.exit_code(),
        warnings: outcome.warnings().to_vec(),
        verdict,
    })
}

/// `--json` for the commands that have it, set after parsing so that clap's messages are
/// those of the arguments as given.
fn force_json(command: &mut Command) {
    match command {
        Command::Bake(a) => a.json = true,
        Command::Verify(a) => a.json = true,
        Command::Reduce(a) => a.json = true,
        Command::Fit(a) => a.json = true,
        Command::Info(a) => a.json = true,
        Command::Frames(_)
        | Command::Trajectory(_)
        | Command::Preview(_)
        | Command::Plot(_)
        | Command::Reparam(_)
        | Command::Batch(_) => {}
    }
}
