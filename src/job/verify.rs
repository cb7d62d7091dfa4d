//! The `verify` job: a baked file, its spec and its input in, a report out.

use std::io::Write;
use std::path::PathBuf;

use super::bake::{animation_name, placements, tolerance};
use super::{JobError, UsageError};
use crate::bake::{Player, Tolerance};
use crate::cli::VerifyArgs;
use crate::io;
use crate::spec::SpecFile;
use crate::verify::{verify, verify_against, Baked, Outcome, VerifyReport};

/// A checked verify job: a baked file against the exact motions of its spec.
#[derive(Clone, Debug)]
pub struct VerifyJob {
    /// The baked file.
    pub output: PathBuf,
    /// The motion spec it was baked from.
    pub spec: PathBuf,
    /// The file it was baked from.
    pub input: PathBuf,
    /// The tolerance; `None`: as the bake's default.
    pub tolerance: Option<Tolerance>,
    /// Whose playback to check.
    pub player: Player,
}

/// A checked `verify --against` job: a re-keyed file against the file it was re-keyed from.
#[derive(Clone, Debug)]
pub struct VerifyAgainstJob {
    /// The re-keyed file.
    pub output: PathBuf,
    /// The file it was re-keyed from.
    pub against: PathBuf,
    /// The animations to compare; empty: all.
    pub animations: Vec<String>,
    /// The tolerance; `None`: as `reduce`'s default.
    pub tolerance: Option<Tolerance>,
    /// Whose playback of the output to check.
    pub player: Player,
}

/// Either kind of verification, from `verify`'s arguments.
pub(super) fn verify_job(a: VerifyArgs) -> Result<super::Job, UsageError> {
    let printing = super::Printing {
        json: a.json,
        quiet: false,
        verbose: a.verbose,
    };
    let tolerance = tolerance(a.tolerance)?;
    let player = a.player.into();
    Ok(match (a.against, a.motion, a.input) {
        (Some(against), None, None) => super::Job::VerifyAgainst(
            VerifyAgainstJob {
                output: a.output,
                against,
                animations: a.animations,
                tolerance,
                player,
            },
            printing,
        ),
        (None, Some(spec), Some(input)) => super::Job::Verify(
            VerifyJob {
                output: a.output,
                spec,
                input,
                tolerance,
                player,
            },
            printing,
        ),
        _ => return Err(UsageError::VerifyReference),
    })
}

/// Re-imports the baked file and compares it with the exact motions applied to the input.
pub fn run_verify(job: &VerifyJob) -> Result<VerifyReport, JobError> {
    run_verify_warned(job).map(|(report, _)| report)
}

/// As [`run_verify`], with the spec's warnings.
pub(super) fn run_verify_warned(job: &VerifyJob) -> Result<(VerifyReport, Vec<String>), JobError> {
    // A spec error comes before the input's, except that node poses need the input.
    let spec = match SpecFile::load(&job.spec) {
        Err(e) if !e.needs_scene() => return Err(e.into()),
        r => r,
    };
    let original = io::load(&job.input)?;
    original.check_animations(&job.input)?;
    let spec = super::spec_in_input(spec, &job.spec, &original, &job.input)?;
    let mut baked = io::load_gltf(&job.output)?;
    baked.decode_all(&job.output)?;
    baked.check_animations(&job.output)?;
    let placements = placements(&spec, original.source, &job.spec)?;
    let graph = original.scene_graph(&job.input)?;
    let output = Baked {
        view: &baked.view,
        bin: &baked.document.bin,
    };
    let report = verify(
        output,
        &graph,
        &placements,
        &animation_name(&job.spec),
        job.tolerance,
        job.player,
    )
    .map_err(|source| JobError::Verify {
        file: job.output.clone(),
        source,
    })?;
    Ok((report, spec.warnings))
}

/// Plays both files' animations and compares them.
pub fn run_verify_against(job: &VerifyAgainstJob) -> Result<VerifyReport, JobError> {
    let mut original = io::load_gltf(&job.against)?;
    let mut baked = io::load_gltf(&job.output)?;
    for (file, l) in [(&job.against, &mut original), (&job.output, &mut baked)] {
        // Nothing is written: geometry is decoded as well, for the bounds.
        l.decode_all(file)?;
        l.check_animations(file)?;
    }
    verify_against(
        Baked {
            view: &baked.view,
            bin: &baked.document.bin,
        },
        Baked {
            view: &original.view,
            bin: &original.document.bin,
        },
        &job.animations,
        job.tolerance.map(Tolerance::get),
        job.player,
    )
    .map_err(|source| match source {
        crate::verify::VerifyError::Against(source) => JobError::Verify {
            file: job.against.clone(),
            source: *source,
        },
        source => JobError::Verify {
            file: job.output.clone(),
            source,
        },
    })
}

/// Problem lines the report shows before it counts the rest.
const PROBLEM_LINES: usize = 3;

/// The report: the problems (the first few unless `verbose`), what the bound covers, and the
/// largest deviation against the tolerance; with `verbose`, keys per channel first.
pub(super) fn print_summary(
    out: &mut dyn Write,
    r: &VerifyReport,
    verbose: bool,
) -> std::io::Result<()> {
    if verbose {
        for (node, path, interp, keys) in &r.channels {
            writeln!(out, "channel {node}.{path}: {keys} keys, {interp}")?;
        }
    } else {
        let keys: usize = r.channels.iter().map(|c| c.3).sum();
        writeln!(
            out,
            "{}: {}, {keys} keys (--verbose lists them)",
            if r.animation == "(all)" {
                "every animation".to_string()
            } else {
                format!("animation `{}`", r.animation)
            },
            super::counted(r.channels.len(), "channel")
        )?;
    }
    let shown = if verbose {
        r.problems.len()
    } else {
        PROBLEM_LINES
    };
    for p in r.problems.iter().take(shown) {
        writeln!(out, "problem: {p}")?;
    }
    if r.problems.len() > shown {
        writeln!(
            out,
            "and {} more problems (--verbose lists them)",
            r.problems.len() - shown
        )?;
    }
    if !r.bound.is_empty() {
        writeln!(out, "bound: {}", r.bound.join(", "))?;
    }
    writeln!(
        out,
        "largest deviation {:.3e} at node `{}`, t = {:.3} s ({} times compared); certified \
         bound {:.3e} over all times; tolerance {:.3e}: {}",
        r.max_error,
        r.max_error_node.as_deref().unwrap_or("-"),
        r.max_error_time,
        r.samples,
        r.certified_error,
        r.tolerance,
        match r.outcome {
            Outcome::Within => "ok",
            Outcome::Beyond => "FAILED",
            Outcome::Unproven =>
                "NOT PROVEN (the sampled deviation is within the tolerance, the certified bound \
                 is not: the keys may hold between samples, but nothing shows it)",
        }
    )
}
