//! Checked jobs and their outcomes: the high-level half of the command line.
//!
//! Each command's parsed arguments ([`Cli`], [`Command`]) become a checked job once
//! (`TryFrom<cli::…Args>`), where every check, extension and format is decided and a flag's
//! name is put in front of the library's message about a quantity; [`Job::run`] runs it and
//! returns an [`Outcome`], which prints itself and gives the exit code.

mod bake;
mod batch;
mod frames;
mod info;
mod invoke;
mod manifest;
mod picture;
mod reduce;
mod reparam;
mod resume;
mod verify;

use std::io::{self, Write};
use std::path::{Path, PathBuf};

pub use bake::{animation_name, placements, run_bake, BakeJob, BakeOutcome};
pub use batch::{
    run_batch, run_line, BatchJob, BatchOutcome, LineFailure, ReportLine, Shard, Status,
};
pub use frames::{FramesJob, Times, TrajectoryJob};
pub use info::{info, InfoJob};
pub use invoke::{argv, error_message, run_to_json, ArgsError, JsonRun, RunError};
pub use manifest::{parse_line, LineError, Manifest, ManifestError, ManifestJob, BATCH_COMMANDS};
pub use picture::{PictureFormat, PlotJob, PreviewJob};
pub use reduce::{run_fit, run_reduce, FitJob, ReduceJob, ReduceOutcome};
pub use reparam::ReparamJob;
pub use resume::{record_path, Record};
pub use verify::{run_verify, run_verify_against, VerifyAgainstJob, VerifyJob};

pub use crate::cli::{Cli, Command};

use crate::bake::{BakeError, OptionsError, ToleranceError};
use crate::frames::{FrameRateError, FramesError, TimesError};
use crate::io::{InputError, OutputError};
use crate::motion::MotionError;
use crate::preview::{PreviewError, RenderError};
use crate::spec::{SpecError, WriteBackError};
use crate::verify::{VerifyError, VerifyReport};

/// Loads a spec, reading poses written as nodes off the glTF file `scene` when one is given.
pub(crate) fn load_spec(
    spec: &Path,
    scene: Option<&Path>,
) -> Result<crate::spec::SpecFile, JobError> {
    let Some(scene) = scene else {
        return Ok(crate::spec::SpecFile::load(spec)?);
    };
    let loaded = crate::io::load_gltf(scene)?;
    let graph = loaded.scene_graph(scene)?;
    let nodes = crate::spec::NodePoses::new(&graph, loaded.document.array("nodes"), scene);
    Ok(crate::spec::SpecFile::load_in(spec, Some(&nodes))?)
}

/// A spec as loaded, or, when it has poses written as nodes, loaded again reading them off
/// the glTF input (bake and verify).
pub(crate) fn spec_in_input(
    first: Result<crate::spec::SpecFile, SpecError>,
    spec: &Path,
    input: &crate::io::Loaded,
    input_path: &Path,
) -> Result<crate::spec::SpecFile, JobError> {
    match first {
        Err(e) if e.needs_scene() && input.source == crate::io::Source::Gltf => {
            let graph = input.scene_graph(input_path)?;
            let nodes =
                crate::spec::NodePoses::new(&graph, input.document.array("nodes"), input_path);
            Ok(crate::spec::SpecFile::load_in(spec, Some(&nodes))?)
        }
        r => Ok(r?),
    }
}

/// Arguments that cannot make a job (exit code 2), named by their flags.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UsageError {
    /// `--tolerance`.
    #[error("--tolerance: {0}")]
    Tolerance(#[from] ToleranceError),
    /// `--fps`.
    #[error("--fps: {0}")]
    Fps(#[from] FrameRateError),
    /// `--player`, `--interpolation` and `--dense` that do not go together.
    #[error("{flags}: {source}")]
    Options {
        /// The flags as given.
        flags: &'static str,
        /// Why.
        source: OptionsError,
    },
    /// `--embed` with a `.glb` output.
    #[error("--embed applies to .gltf outputs; a .glb holds its buffer")]
    Embed,
    /// An output whose extension the command does not write.
    #[error("{}: the output must end in {expected}", path.display())]
    Extension {
        /// The output as given.
        path: PathBuf,
        /// What it may end in.
        expected: &'static str,
    },
    /// `frames` cannot tell the format.
    #[error(
        "{}: cannot tell the format from the extension; use .json or .csv, or --format",
        path.display()
    )]
    Format {
        /// The output as given.
        path: PathBuf,
    },
    /// `frames` without `--fps` or `--at`.
    #[error("give --fps or --at")]
    NoTimes,
    /// `--point` with a number that is not finite.
    #[error("--point must be three finite numbers")]
    Point,
    /// `--instants` out of range.
    #[error("--instants must be 1 to 1000, found {0}")]
    Instants(usize),
    /// `--view` that is neither a name nor three numbers.
    #[error("--view: expected iso, front, side, top or a non-zero direction X,Y,Z, found `{0}`")]
    View(String),
    /// `--size` that is not `WIDTHxHEIGHT` in range.
    #[error("--size: expected WIDTHxHEIGHT, 16 to 8192 each, found `{0}`")]
    Size(String),
    /// `--lambda`.
    #[error("--lambda: {0}")]
    Lambda(MotionError),
    /// `--degree` out of range.
    #[error("--degree: must be 1 to 7, found {0}")]
    Degree(usize),
    /// `verify` with neither a spec and its input nor `--against`.
    #[error("verify needs --motion SPEC --input FILE, or --against FILE")]
    VerifyReference,
    /// `--shard` that is not `K/N` with `0 <= K < N`.
    #[error("--shard: expected K/N with 0 <= K < N, found `{0}`")]
    Shard(String),
    /// `--jobs 0`.
    #[error("--jobs must be at least 1")]
    Jobs,
}

/// Why `reparam` cannot take a motion.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReparamError {
    /// Neither a Bézier nor a B-spline motion.
    #[error(
        "reparam applies to bezier and bspline motions only (this one is {} motion)",
        .0.with_article()
    )]
    NotBezier(crate::spec::Kind),
    /// The reparameterized weights do not make a motion.
    #[error("--lambda {lambda}: {source}")]
    Lambda {
        /// The factor.
        lambda: f64,
        /// Why.
        source: MotionError,
    },
}

/// Why a job failed (exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum JobError {
    /// The arguments.
    #[error(transparent)]
    Usage(#[from] UsageError),
    /// The spec.
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// An input mesh file.
    #[error(transparent)]
    Input(#[from] InputError),
    /// Writing an output.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The bake, with the spec file it concerns.
    #[error("{}: {source}", spec.display())]
    Bake {
        /// The spec file.
        spec: PathBuf,
        /// Why.
        source: BakeError,
    },
    /// The input already has an animation of the bake's name.
    #[error(
        "{}: the file already has an animation named `{name}` (a bake's animation is named \
         after its spec file): rename the spec file",
        input.display()
    )]
    AnimationExists {
        /// The input.
        input: PathBuf,
        /// The name.
        name: String,
    },
    /// An OBJ input takes one motion without a target.
    #[error("{}: an OBJ input takes a spec with exactly one motion and no `target` ({why})", spec.display())]
    Obj {
        /// The spec file.
        spec: PathBuf,
        /// What the spec has instead.
        why: String,
    },
    /// The verification could not be made.
    #[error("{}: {source}", file.display())]
    Verify {
        /// The baked file.
        file: PathBuf,
        /// Why.
        source: VerifyError,
    },
    /// Frames beyond the limit.
    #[error("{}: {source}", spec.display())]
    Frames {
        /// The spec file.
        spec: PathBuf,
        /// Why.
        source: FramesError,
    },
    /// The times file cannot be read.
    #[error("{}: cannot read the times: {source}", file.display())]
    ReadTimes {
        /// The file.
        file: PathBuf,
        /// What the system said.
        source: io::Error,
    },
    /// The times file holds something else.
    #[error("{}: {source}", file.display())]
    Times {
        /// The file.
        file: PathBuf,
        /// Why.
        source: TimesError,
    },
    /// A preview that cannot be drawn.
    #[error("{}: {source}", file.display())]
    Preview {
        /// The mesh or spec concerned.
        file: PathBuf,
        /// Why.
        source: PreviewError,
    },
    /// A picture that cannot be rendered.
    #[error("{}: {source}", file.display())]
    Render {
        /// The output.
        file: PathBuf,
        /// Why.
        source: RenderError,
    },
    /// A motion that `reparam` cannot take.
    #[error("{place}: {source}")]
    Reparam {
        /// The spec file and the motion.
        place: String,
        /// Why.
        source: ReparamError,
    },
    /// The re-keying.
    #[error("{}: {source}", file.display())]
    Reduce {
        /// The input.
        file: PathBuf,
        /// Why.
        source: Box<crate::reduce::ReduceError>,
    },
    /// The fit.
    #[error("{}: {source}", file.display())]
    Fit {
        /// The input.
        file: PathBuf,
        /// Why.
        source: Box<crate::fit::FitError>,
    },
    /// A spec that cannot be written back.
    #[error("{}: {source}", spec.display())]
    WriteBack {
        /// The spec file.
        spec: PathBuf,
        /// Why.
        source: WriteBackError,
    },
    /// A `batch` manifest that cannot be run.
    #[error(transparent)]
    Manifest(#[from] ManifestError),
}

/// A checked job, one per command.
#[derive(Debug)]
pub enum Job {
    /// `frames`.
    Frames(FramesJob),
    /// `trajectory`.
    Trajectory(TrajectoryJob),
    /// `bake`, with whether to print JSON and whether to be quiet.
    Bake(BakeJob, Printing),
    /// `verify`, with whether to print JSON.
    Verify(VerifyJob, Printing),
    /// `verify --against`, with whether to print JSON.
    VerifyAgainst(VerifyAgainstJob, Printing),
    /// `info`.
    Info(InfoJob, Printing),
    /// `preview`.
    Preview(PreviewJob),
    /// `plot`.
    Plot(PlotJob),
    /// `reparam`.
    Reparam(ReparamJob),
    /// `reduce`, with whether to print JSON and whether to be quiet.
    Reduce(ReduceJob, Printing),
    /// `fit`, with whether to print JSON.
    Fit(FitJob, Printing),
    /// `batch`.
    Batch(BatchJob),
}

/// How a report is printed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Printing {
    /// As JSON on standard output.
    pub json: bool,
    /// Nothing but errors.
    pub quiet: bool,
    /// The text summary with a line per node, channel and motion (`--verbose`); else at most
    /// about ten lines per file.
    pub verbose: bool,
}

impl TryFrom<Command> for Job {
    type Error = UsageError;

    fn try_from(command: Command) -> Result<Job, UsageError> {
        Ok(match command {
            Command::Frames(a) => Job::Frames(a.try_into()?),
            Command::Trajectory(a) => Job::Trajectory(a.try_into()?),
            Command::Bake(a) => {
                let printing = Printing {
                    json: a.json,
                    quiet: a.quiet,
                    verbose: a.verbose,
                };
                Job::Bake(a.try_into()?, printing)
            }
            Command::Verify(a) => verify::verify_job(a)?,
            Command::Info(a) => {
                let printing = Printing {
                    json: a.json,
                    quiet: false,
                    verbose: a.verbose,
                };
                Job::Info(InfoJob { file: a.file }, printing)
            }
            Command::Preview(a) => Job::Preview(a.try_into()?),
            Command::Plot(a) => Job::Plot(a.try_into()?),
            Command::Reparam(a) => Job::Reparam(a.try_into()?),
            Command::Reduce(a) => {
                let printing = Printing {
                    json: a.json,
                    quiet: a.quiet,
                    verbose: a.verbose,
                };
                Job::Reduce(a.try_into()?, printing)
            }
            Command::Fit(a) => {
                let printing = Printing {
                    json: a.json,
                    quiet: false,
                    verbose: false,
                };
                Job::Fit(a.try_into()?, printing)
            }
            Command::Batch(a) => Job::Batch(a.try_into()?),
        })
    }
}

/// What a job did.
#[derive(Debug)]
pub enum Outcome {
    /// Files were written (or standard output); nothing to report but the spec's warnings.
    Written(Vec<String>),
    /// A bake.
    Bake(BakeOutcome, Printing),
    /// A verification, with the spec's warnings.
    Verify(VerifyReport, Printing, Vec<String>),
    /// The summary of a file.
    Info(serde_json::Value, Printing),
    /// A re-keying.
    Reduce(ReduceOutcome, Printing),
    /// A fit.
    Fit(crate::fit::FitReport, Printing),
    /// A batch, whose report lines are written as its jobs end.
    Batch(BatchOutcome),
}

impl Job {
    /// Whether the job reports progress (a bake that is not quiet).
    pub fn shows_progress(&self) -> bool {
        matches!(self, Job::Bake(_, p) if !p.quiet)
    }

    /// Runs the job; `progress(done, total)` is called as a bake places its motions.
    pub fn run(&self, progress: &mut dyn FnMut(usize, usize)) -> Result<Outcome, JobError> {
        let written = |r: Result<Vec<String>, JobError>| r.map(Outcome::Written);
        match self {
            Job::Frames(j) => written(j.run()),
            Job::Trajectory(j) => written(j.run()),
            Job::Bake(j, p) => Ok(Outcome::Bake(run_bake(j, progress)?, *p)),
            Job::Verify(j, p) => {
                let (report, warnings) = verify::run_verify_warned(j)?;
                Ok(Outcome::Verify(report, *p, warnings))
            }
            Job::VerifyAgainst(j, p) => Ok(Outcome::Verify(run_verify_against(j)?, *p, Vec::new())),
            Job::Info(j, p) => Ok(Outcome::Info(info(&j.file)?, *p)),
            Job::Preview(j) => written(j.run()),
            Job::Plot(j) => written(j.run()),
            Job::Reparam(j) => written(j.run()),
            Job::Reduce(j, p) => Ok(Outcome::Reduce(run_reduce(j)?, *p)),
            Job::Fit(j, p) => Ok(Outcome::Fit(run_fit(j)?, *p)),
            Job::Batch(j) => Ok(Outcome::Batch(run_batch(j)?)),
        }
    }
}

impl Outcome {
    /// The exit code: 1 for a verification beyond the tolerance, or a batch with a failed
    /// job; else 0.
    pub fn exit_code(&self) -> u8 {
        match self {
            Outcome::Verify(r, _, _) if !r.passed() => 1,
            Outcome::Batch(o) if o.failed > 0 => 1,
            _ => 0,
        }
    }

    /// Warnings to show on standard error (none when quiet).
    pub fn warnings(&self) -> &[String] {
        match self {
            Outcome::Bake(o, p) if !p.quiet => &o.warnings,
            Outcome::Verify(_, _, w) | Outcome::Written(w) => w,
            _ => &[],
        }
    }

    /// Prints the report (text or JSON) to `out`.
    pub fn print(&self, out: &mut dyn Write) -> io::Result<()> {
        match self {
            Outcome::Written(_) | Outcome::Batch(_) => Ok(()),
            Outcome::Bake(o, p) if p.json => print_json(out, o),
            Outcome::Bake(_, p) if p.quiet => Ok(()),
            Outcome::Bake(o, p) => bake::print_summary(out, o, p.verbose),
            Outcome::Verify(r, p, _) if p.json => print_json(out, r),
            Outcome::Verify(r, p, _) => verify::print_summary(out, r, p.verbose),
            Outcome::Info(v, p) if p.json => print_json(out, v),
            Outcome::Info(v, p) => info::print_summary(out, v, p.verbose),
            Outcome::Reduce(o, p) if p.json => print_json(out, o),
            Outcome::Reduce(_, p) if p.quiet => Ok(()),
            Outcome::Reduce(o, p) => reduce::print_summary(out, o, p.verbose),
            Outcome::Fit(r, p) if p.json => print_json(out, r),
            Outcome::Fit(r, _) => reduce::print_fit(out, r),
        }
    }
}

fn print_json(out: &mut dyn Write, value: &impl serde::Serialize) -> io::Result<()> {
    serde_json::to_writer_pretty(&mut *out, value)?;
    out.write_all(b"\n")
}

/// The place of motion `i` of a spec in messages: the file, and `motions[i]` when it holds a
/// list.
fn place(file: &Path, single: bool, i: usize) -> String {
    if single {
        file.display().to_string()
    } else {
        format!("{}: motions[{i}]", file.display())
    }
}

/// A point from three parsed numbers, which must be finite.
fn point(c: &[f64]) -> Result<glam::DVec3, UsageError> {
    let p = glam::DVec3::new(c[0], c[1], c[2]);
    if p.is_finite() {
        Ok(p)
    } else {
        Err(UsageError::Point)
    }
}

/// `n` and `word`, in the plural unless `n` is 1 (`word` takes an `s`): "1 channel",
/// "2 channels".
pub(crate) fn counted(n: usize, word: &str) -> String {
    if n == 1 {
        format!("1 {word}")
    } else {
        format!("{n} {word}s")
    }
}
