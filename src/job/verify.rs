//! The `verify` job: a baked file, its spec and its input in, a report out.

use std::io::Write;
use std::path::PathBuf;

use super::bake::{animation_name, placements, tolerance};
use super::{JobError, UsageError};
use crate::bake::{Player, Tolerance};
use crate::cli::VerifyArgs;
use crate::io;
use crate::spec::SpecFile;
use crate::verify::{verify, Baked, Outcome, VerifyReport};

/// A checked verify job.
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

impl TryFrom<VerifyArgs> for VerifyJob {
    type Error = UsageError;

    fn try_from(a: VerifyArgs) -> Result<VerifyJob, UsageError> {
        Ok(VerifyJob {
            output: a.output,
            spec: a.motion,
            input: a.input,
            tolerance: tolerance(a.tolerance)?,
            player: a.player.into(),
        })
    }
}

/// Re-imports the baked file and compares it with the exact motions applied to the input.
pub fn run_verify(job: &VerifyJob) -> Result<VerifyReport, JobError> {
    let spec = SpecFile::load(&job.spec)?;
    let original = io::load(&job.input)?;
    let baked = io::load(&job.output)?;
    let placements = placements(&spec, original.source, &job.spec)?;
    let graph = original.scene_graph(&job.input)?;
    let output = Baked {
        view: &baked.view,
        bin: &baked.document.bin,
    };
    verify(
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
    })
}

/// The report: keys per channel, problems, and the largest deviation against the tolerance.
pub(super) fn print_summary(out: &mut dyn Write, r: &VerifyReport) -> std::io::Result<()> {
    for (node, path, interp, keys) in &r.channels {
        writeln!(out, "channel {node}.{path}: {keys} keys, {interp}")?;
    }
    for p in &r.problems {
        writeln!(out, "problem: {p}")?;
    }
    if !r.bound.is_empty() {
        writeln!(out, "bound: {}", r.bound.join(", "))?;
    }
    writeln!(
        out,
        "largest deviation {:.3e} at node `{}`, t = {:.6} s ({} times compared); certified \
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
