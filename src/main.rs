//! The `ratmotion` command line: parse the arguments, run the job, print its outcome and map
//! it to an exit code (0 ok, 1 verification beyond tolerance, 2 bad input or I/O error,
//! standard output that cannot be written included).

use std::io::{IsTerminal, Write};
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::Parser;

use ratmotion::job::{Cli, Job};

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // Help, version and usage errors, printed by clap; a failed print is an I/O error.
        Err(e) => {
            let code = u8::try_from(e.exit_code()).unwrap_or(2);
            return if e.print().is_ok() {
                ExitCode::from(code)
            } else {
                ExitCode::from(2)
            };
        }
    };
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            // Standard error may be closed too: never panic on it.
            let _ = writeln!(std::io::stderr(), "ratmotion: error: {}", message(&e));
            ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> Result<ExitCode> {
    let job = Job::try_from(cli.command)?;
    let bar = progress_bar(job.shows_progress());
    let outcome = job.run(&mut |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    })?;
    bar.finish_and_clear();
    for w in outcome.warnings() {
        let _ = writeln!(std::io::stderr(), "ratmotion: warning: {w}");
    }
    let mut out = std::io::stdout().lock();
    outcome
        .print(&mut out)
        .and_then(|()| out.flush())
        .context("cannot write to standard output")?;
    Ok(ExitCode::from(outcome.exit_code()))
}

/// A bar on standard error while a bake places keys, when that is a terminal.
fn progress_bar(shown: bool) -> indicatif::ProgressBar {
    if !shown || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(
        indicatif::ProgressStyle::with_template("placing keys {bar:30} {pos}/{len} motions")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}

/// The error and its causes, each cause only where the message does not already say it.
fn message(e: &anyhow::Error) -> String {
    let mut msg = e.to_string();
    for cause in e.chain().skip(1) {
        let c = cause.to_string();
        if !msg.contains(&c) {
            msg.push_str(": ");
            msg.push_str(&c);
        }
    }
    msg
}
