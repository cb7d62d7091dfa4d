//! The `bake` job: a mesh and a spec in, a glTF file and a summary out.

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::{JobError, UsageError};
use crate::bake::{
    bake, BakeOptions, BakeReport, Interpolation, Place, Placement, Player, Tolerance,
};
use crate::cli::{BakeArgs, InterpolationArg, PlayerArg};
use crate::frames::FrameRate;
use crate::io::{self, bin_path, same_file, write, Container, Extension, OutputError, Source};
use crate::spec::SpecFile;

/// A checked bake job.
#[derive(Clone, Debug)]
pub struct BakeJob {
    /// The mesh file.
    pub input: PathBuf,
    /// The motion spec.
    pub spec: PathBuf,
    /// The output file.
    pub output: PathBuf,
    /// The container, from the output's extension and `--embed`.
    pub container: Container,
    /// How to bake.
    pub options: BakeOptions,
}

impl From<InterpolationArg> for Interpolation {
    fn from(i: InterpolationArg) -> Interpolation {
        match i {
            InterpolationArg::Linear => Interpolation::Linear,
            InterpolationArg::Cubic => Interpolation::Cubic,
        }
    }
}

impl From<crate::cli::RotationsArg> for crate::bake::Rotations {
    fn from(r: crate::cli::RotationsArg) -> crate::bake::Rotations {
        match r {
            crate::cli::RotationsArg::Float => crate::bake::Rotations::Float,
            crate::cli::RotationsArg::Short => crate::bake::Rotations::Short,
        }
    }
}

impl From<PlayerArg> for Player {
    fn from(p: PlayerArg) -> Player {
        match p {
            PlayerArg::Gltf => Player::Gltf,
            PlayerArg::Blender => Player::Blender,
        }
    }
}

/// The tolerance of `--tolerance`, checked.
pub(super) fn tolerance(t: Option<f64>) -> Result<Option<Tolerance>, UsageError> {
    Ok(t.map(Tolerance::new).transpose()?)
}

impl TryFrom<BakeArgs> for BakeJob {
    type Error = UsageError;

    fn try_from(a: BakeArgs) -> Result<BakeJob, UsageError> {
        let container = match (Extension::of(&a.output), a.embed) {
            (Some(Extension::Glb), true) => return Err(UsageError::Embed),
            (Some(Extension::Glb), false) => Container::Glb,
            (Some(Extension::Gltf), true) => Container::GltfEmbedded,
            (Some(Extension::Gltf), false) => Container::Gltf,
            _ => {
                return Err(UsageError::Extension {
                    path: a.output,
                    expected: ".glb or .gltf",
                });
            }
        };
        let options = BakeOptions {
            interpolation: a.interpolation.into(),
            player: a.player.into(),
            rotations: a.rotations.into(),
            tolerance: tolerance(a.tolerance)?,
            dense_fps: if a.dense {
                a.fps.map(FrameRate::new).transpose()?
            } else {
                None
            },
        };
        options.check().map_err(|source| UsageError::Options {
            flags: match source {
                crate::bake::OptionsError::BlenderCubic => "--player blender --interpolation cubic",
                crate::bake::OptionsError::DenseCubic => "--dense --interpolation cubic",
                crate::bake::OptionsError::ShortCubic => "--rotations short --interpolation cubic",
            },
            source,
        })?;
        Ok(BakeJob {
            input: a.input,
            spec: a.motion,
            output: a.output,
            container,
            options,
        })
    }
}

/// What a bake wrote.
#[derive(Clone, Debug, Serialize)]
pub struct BakeOutcome {
    /// The report of the key placement.
    #[serde(flatten)]
    pub report: BakeReport,
    /// The files written and their sizes in bytes.
    pub files: Vec<(PathBuf, u64)>,
    /// Warnings met while loading and baking.
    pub warnings: Vec<String>,
}

/// The animation name: the spec file's stem.
pub fn animation_name(spec: &Path) -> String {
    spec.file_stem().map_or_else(
        || "motion".to_string(),
        |s| s.to_string_lossy().into_owned(),
    )
}

/// Where the motions of `spec` go in a file of this source: an OBJ's root for its one motion;
/// in a glTF, the new root for a motion without `target`, else the named node.
pub fn placements<'a>(
    spec: &'a SpecFile,
    source: Source,
    spec_path: &Path,
) -> Result<Vec<Placement<'a>>, JobError> {
    let obj = |why: String| JobError::Obj {
        spec: spec_path.to_path_buf(),
        why,
    };
    spec.motions
        .iter()
        .map(|m| {
            let place = match (source, &m.target) {
                (Source::Obj { .. }, _) if spec.motions.len() != 1 => {
                    return Err(obj(format!("this spec has {} motions", spec.motions.len())));
                }
                (Source::Obj { .. }, Some(_)) => {
                    return Err(obj("this motion has a target".to_string()));
                }
                (Source::Obj { root }, None) => Place::Node(root),
                (Source::Gltf, None) => Place::NewRoot,
                (Source::Gltf, Some(name)) => Place::Named(name.clone()),
            };
            Ok(Placement {
                place,
                motion: &m.motion,
                name: m.name.as_deref(),
            })
        })
        .collect()
}

/// Loads, bakes and writes. `progress(done, total)` is called as motions are placed.
pub fn run_bake(
    job: &BakeJob,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<BakeOutcome, JobError> {
    // A spec error comes before the input's, except that node poses need the input.
    let spec = match SpecFile::load(&job.spec) {
        Err(e) if !e.needs_scene() => return Err(e.into()),
        r => r,
    };
    let loaded = io::load(&job.input)?;
    // The input's own animations pass through: one that breaks a glTF rule would make the
    // output invalid too. Compressed keys pass through unread (only their declarations).
    loaded.check_animations(&job.input)?;
    let spec = super::spec_in_input(spec, &job.spec, &loaded, &job.input)?;
    let placements = placements(&spec, loaded.source, &job.spec)?;
    let graph = loaded.scene_graph(&job.input)?;
    let name = animation_name(&job.spec);
    if loaded
        .view
        .animations
        .iter()
        .any(|a| a.name.as_deref() == Some(name.as_str()))
    {
        return Err(JobError::AnimationExists {
            input: job.input.clone(),
            name,
        });
    }
    let total = placements.len();
    let (doc, report) = bake(
        loaded.document,
        &graph,
        &placements,
        &name,
        &job.options,
        &mut |done| progress(done, total),
    )
    .map_err(|source| JobError::Bake {
        spec: job.spec.clone(),
        source,
    })?;
    let mut inputs: Vec<PathBuf> = vec![job.input.clone(), job.spec.clone()];
    inputs.extend(loaded.resources);
    let bin = bin_path(&job.output);
    if job.container == Container::Gltf && inputs.iter().any(|i| same_file(&bin, i)) {
        return Err(JobError::Output(OutputError::SameAsInput { path: bin }));
    }
    let refs: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
    let written = write(doc, &job.output, job.container, &refs)?;
    let mut warnings = loaded.warnings;
    warnings.extend(spec.warnings.iter().cloned());
    warnings.extend(also_driven(&loaded.view, &report));
    if !report.within_tolerance {
        warnings.push(format!(
            "the dense keys may depart from the exact motion by up to {:.3e} (certified; \
             {:.3e} sampled), beyond the tolerance {:.3e}; the file is written, one key per \
             frame as asked",
            report.certified_error, report.max_error, report.tolerance
        ));
    }
    Ok(BakeOutcome {
        report,
        files: written.files,
        warnings,
    })
}

/// A warning for each driven node that another animation of the input also drives on
/// translation or rotation: players apply whichever animation plays.
fn also_driven(view: &crate::io::GltfView, report: &BakeReport) -> Vec<String> {
    use crate::io::ChannelPath;
    let mut out = Vec::new();
    for c in &report.channels {
        for (i, a) in view.animations.iter().enumerate() {
            let paths: Vec<&str> = a
                .channels
                .iter()
                .filter(|ch| ch.node == c.node)
                .filter(|ch| matches!(ch.path, ChannelPath::Translation | ChannelPath::Rotation))
                .map(|ch| ch.path.name())
                .collect();
            if !paths.is_empty() {
                out.push(format!(
                    "motions[{}] drives node `{}`, whose {} the input's animation `{}` also \
                     drives; a player shows whichever animation it plays",
                    c.motion,
                    c.node_name.as_deref().unwrap_or("-"),
                    paths.join(" and "),
                    super::info::animation_label(a.name.as_deref(), i)
                ));
            }
        }
    }
    out
}

/// Motion lines the summary shows before it sums them up in one.
const MOTION_LINES: usize = 3;

/// The summary: the animation, then per motion the node it drives, its keys per channel and
/// its largest error (one line for them all when there are more than a few, unless
/// `verbose`), then the files written.
pub(super) fn print_summary(
    out: &mut dyn Write,
    o: &BakeOutcome,
    verbose: bool,
) -> std::io::Result<()> {
    let r = &o.report;
    writeln!(
        out,
        "animation `{}`: {}{}, player {}, tolerance {:.3e}",
        r.animation,
        r.interpolation,
        if r.dense { " (dense)" } else { "" },
        r.player,
        r.tolerance
    )?;
    if verbose || r.channels.len() <= MOTION_LINES {
        for c in &r.channels {
            writeln!(
                out,
                "  motions[{}]{} -> node `{}`: {} keys per channel, largest error {:.3e} at \
                 t = {:.3} s, certified bound {:.3e}",
                c.motion,
                c.name
                    .as_deref()
                    .map_or(String::new(), |n| format!(" `{n}`")),
                c.node_name.as_deref().unwrap_or("-"),
                c.keys,
                c.max_error,
                c.max_error_time,
                c.certified_error
            )?;
        }
    } else {
        print_motions_in_one(out, r)?;
    }
    match r.tolerance_basis {
        crate::bake::ToleranceBasis::Absolute => writeln!(
            out,
            "  nothing driven draws a vertex: the tolerance is the default absolute 1e-4 scene units"
        )?,
        _ => writeln!(out, "  bound: {}", r.bound.join(", "))?,
    }
    if !r.within_tolerance {
        writeln!(
            out,
            "  beyond the tolerance: certified bound {:.3e} > {:.3e} (largest sampled error \
             {:.3e})",
            r.certified_error, r.tolerance, r.max_error
        )?;
    }
    for (f, size) in &o.files {
        writeln!(out, "  wrote {} ({size} bytes)", f.display())?;
    }
    Ok(())
}

/// Every motion in one line: how many, the nodes, keys per channel and the largest errors.
fn print_motions_in_one(out: &mut dyn Write, r: &BakeReport) -> std::io::Result<()> {
    let keys = r.channels.iter().map(|c| c.keys);
    let (fewest, most) = (keys.clone().min().unwrap_or(0), keys.max().unwrap_or(0));
    let worst = r
        .channels
        .iter()
        .max_by(|a, b| a.max_error.total_cmp(&b.max_error));
    let mut nodes: Vec<String> = r
        .channels
        .iter()
        .take(MOTION_LINES)
        .map(|c| format!("`{}`", c.node_name.as_deref().unwrap_or("-")))
        .collect();
    nodes.push(format!("{} more", r.channels.len() - MOTION_LINES));
    writeln!(
        out,
        "  {} motions (nodes {}; --verbose lists them): {fewest} to {most} keys per channel, \
         largest error {:.3e}{}, certified bound {:.3e}",
        r.channels.len(),
        nodes.join(", "),
        r.max_error,
        worst.map_or(String::new(), |c| format!(
            " at t = {:.3} s (motions[{}])",
            c.max_error_time, c.motion
        )),
        r.certified_error
    )
}
