//! The `reduce` job: a glTF file with animations in, the same file with re-keyed animations
//! and a summary out.

use std::io::Write;
use std::path::PathBuf;

use serde::Serialize;

use super::{JobError, UsageError};
use crate::bake::{Interpolation, OptionsError, Player};
use crate::cli::ReduceArgs;
use crate::io::{self, write, Container, Extension};
use crate::reduce::{reduce, ReduceOptions, ReduceReport};

/// A checked reduce job.
#[derive(Clone, Debug)]
pub struct ReduceJob {
    /// The glTF file.
    pub input: PathBuf,
    /// The output file.
    pub output: PathBuf,
    /// Its container.
    pub container: Container,
    /// How to re-key.
    pub options: ReduceOptions,
}

impl TryFrom<ReduceArgs> for ReduceJob {
    type Error = UsageError;

    fn try_from(a: ReduceArgs) -> Result<ReduceJob, UsageError> {
        let container = match Extension::of(&a.output) {
            Some(Extension::Glb) => Container::Glb,
            Some(Extension::Gltf) => Container::Gltf,
            _ => {
                return Err(UsageError::Extension {
                    path: a.output,
                    expected: ".glb or .gltf",
                });
            }
        };
        let interpolation: Interpolation = a.interpolation.into();
        let player: Player = a.player.into();
        if interpolation == Interpolation::Cubic && player == Player::Blender {
            return Err(UsageError::Options {
                flags: "--player blender --interpolation cubic",
                source: OptionsError::BlenderCubic,
            });
        }
        let rotations: crate::bake::Rotations = a.rotations.into();
        Ok(ReduceJob {
            input: a.input,
            output: a.output,
            container,
            options: ReduceOptions {
                tolerance: super::bake::tolerance(a.tolerance)?.map(crate::bake::Tolerance::get),
                interpolation,
                player,
                rotations,
                animations: a.animations,
            },
        })
    }
}

/// What a re-keying wrote.
#[derive(Clone, Debug, Serialize)]
pub struct ReduceOutcome {
    /// The report.
    #[serde(flatten)]
    pub report: ReduceReport,
    /// The files written and their sizes in bytes.
    pub files: Vec<(PathBuf, u64)>,
    /// The input's size in bytes (with the files it refers to).
    pub input_bytes: u64,
}

/// Loads, re-keys and writes.
pub fn run_reduce(job: &ReduceJob) -> Result<ReduceOutcome, JobError> {
    let mut loaded = io::load_gltf(&job.input)?;
    let undecoded = loaded.document.clone();
    // Images the input refers to by URI, which the output carries in its buffer.
    let images = io::gltf_read::external_images(&job.input);
    let decoded = loaded.decode_animations(&job.input)?;
    loaded.check_animations(&job.input)?;
    let graph = loaded.scene_graph(&job.input)?;
    let pointers: usize = loaded
        .view
        .animations
        .iter()
        .map(|a| a.pointers.len())
        .sum();
    let (mut doc, mut report) = reduce(loaded.document, &loaded.view, &graph, &job.options)
        .map_err(|source| JobError::Reduce {
            file: job.input.clone(),
            source: Box::new(source),
        })?;
    if decoded > 0 {
        if report.animations.iter().all(|a| a.nodes.is_empty()) {
            // Nothing re-keyed: the file as it was, its keys still compressed.
            doc = undecoded;
        } else {
            report.notes.push(
                "the input's keys were compressed with EXT_meshopt_compression: sizes are of \
                 the decoded keys, and the output's keys are not compressed (gltfpack -c, \
                 gltf-transform meshopt compress them again)"
                    .to_string(),
            );
        }
    }
    if pointers > 0 {
        report.notes.push(format!(
            "{pointers} KHR_animation_pointer channels (materials, lights, cameras) are kept as \
             they are, their times and values untouched; the node channels beside them are \
             re-keyed"
        ));
    }
    let mut inputs: Vec<PathBuf> = vec![job.input.clone()];
    inputs.extend(loaded.resources);
    let input_bytes = inputs
        .iter()
        .filter_map(|p| std::fs::metadata(p).ok())
        .map(|m| m.len())
        .sum();
    let refs: Vec<&std::path::Path> = inputs.iter().map(PathBuf::as_path).collect();
    let written = write(doc, &job.output, job.container, &refs)?;
    let total: u64 = written.files.iter().map(|f| f.1).sum();
    let rekeyed = report.animations.iter().any(|a| !a.nodes.is_empty());
    let forced = report.animations.iter().any(|a| {
        a.kept
            .iter()
            .any(|k| matches!(k.reason, crate::reduce::KeptReason::BlenderForced { .. }))
    });
    let why = [
        (decoded > 0 && rekeyed, "its keys are no longer compressed"),
        (
            forced,
            "rotations that Blender plays too far off were re-keyed whatever the bytes",
        ),
        (
            images > 0,
            "the images the input refers to are written into the output's buffer",
        ),
    ];
    let anew: usize = report
        .animations
        .iter()
        .map(|a| a.samplers.cubicspline + a.samplers.linear)
        .sum();
    if let Some(note) = larger_note((total, input_bytes), &why, anew > 0) {
        report.notes.push(note);
    }
    Ok(ReduceOutcome {
        report,
        files: written.files,
        input_bytes,
    })
}

/// Where the files written (`total` bytes) are larger than the input (`input` bytes, with the
/// files it refers to), a note that says so and why: the reasons `why` that hold, else the
/// JSON of the accessors written (where samplers were written `anew`), else the JSON's layout.
fn larger_note((total, input): (u64, u64), why: &[(bool, &str)], anew: bool) -> Option<String> {
    if total <= input {
        return None;
    }
    let mut reasons: Vec<&str> = why.iter().filter(|w| w.0).map(|w| w.1).collect();
    if reasons.is_empty() {
        reasons.push(if anew {
            "the JSON of the accessors written outweighs the bytes of keys they free"
        } else {
            "no keys are written anew, and the JSON, laid out again (a .gltf's indented by 2 \
             spaces), takes more bytes than the input's"
        });
    }
    Some(format!(
        "the output is {} bytes larger than the input ({total} against {input}): {}",
        total - input,
        reasons.join("; ")
    ))
}

/// `bound` to 4 significant figures; where it prints as the tolerance does but is not it, to as
/// many more as tell them apart, with the tolerance beside it (a new-user trial read
/// "certified bound 1.122e-3" against "tolerance 1.122e-3" on a file certified 1.12234e-3 of
/// 1.12250e-3).
fn against(bound: f64, tolerance: f64) -> String {
    let at = |p: usize| (format!("{bound:.p$e}"), format!("{tolerance:.p$e}"));
    let (b, t) = at(3);
    if b != t || bound == tolerance || !bound.is_finite() || !tolerance.is_finite() {
        return b;
    }
    let p = (4..=16).find(|&p| at(p).0 != at(p).1).unwrap_or(16);
    let (b, t) = at(p);
    format!("{b} (tolerance {t})")
}

/// The summary: the options, then per animation [`print_animation`]'s lines, then the notes
/// and the files written, with the input's size.
pub(super) fn print_summary(
    out: &mut dyn Write,
    o: &ReduceOutcome,
    verbose: bool,
) -> std::io::Result<()> {
    let r = &o.report;
    writeln!(
        out,
        "reduce: {}, player {}, tolerance {:.3e} ({})",
        r.interpolation, r.player, r.tolerance, r.tolerance_basis
    )?;
    for a in &r.animations {
        print_animation(out, a, r.tolerance, verbose)?;
    }
    for n in &o.report.notes {
        writeln!(out, "  note: {n}")?;
    }
    print_files(out, &o.files, o.input_bytes)
}

/// One animation's lines: keys and bytes before and after, the largest error and the
/// certified bound, the samplers by what became of them and the still channels removed; with
/// `verbose`, a line per node and per kept channel (else how many were kept).
fn print_animation(
    out: &mut dyn Write,
    a: &crate::reduce::AnimationReport,
    tolerance: f64,
    verbose: bool,
) -> std::io::Result<()> {
    let name = super::info::animation_label(a.name.as_deref(), a.index);
    writeln!(
        out,
        "  animation `{name}`: {} -> {} keys, {} -> {} bytes of animation data, largest \
         error {:.3e}, certified bound {}",
        a.keys_before,
        a.keys_after,
        a.bytes_before,
        a.bytes_after,
        a.max_error,
        against(a.certified_error, tolerance)
    )?;
    let s = a.samplers;
    writeln!(
        out,
        "    samplers: {} CUBICSPLINE and {} LINEAR written, {} kept as {}",
        s.cubicspline,
        s.linear,
        s.kept,
        if s.kept == 1 { "it was" } else { "they were" }
    )?;
    match a.channels_removed {
        0 => {}
        1 => writeln!(
            out,
            "    1 still channel removed: its node keeps its own value, within the tolerance"
        )?,
        c => writeln!(
            out,
            "    {c} still channels removed: their nodes keep their own values, within the \
             tolerance"
        )?,
    }
    if !verbose {
        if !a.kept.is_empty() {
            let k = a.kept.len();
            writeln!(
                out,
                "    {} re-keyed, {} kept as {} (--verbose says why)",
                super::counted(a.nodes.len(), "node"),
                super::counted(k, "channel group"),
                if k == 1 { "it is" } else { "they are" },
            )?;
        }
        return Ok(());
    }
    for n in &a.nodes {
        let label = n
            .name
            .clone()
            .unwrap_or_else(|| format!("nodes[{}]", n.node));
        writeln!(
            out,
            "    node `{label}`: {} -> {} keys over its channels, certified bound {:.3e}",
            n.keys_before, n.keys_after, n.certified_error
        )?;
    }
    for k in &a.kept {
        writeln!(out, "    kept: {k}")?;
    }
    Ok(())
}

/// The files written, with their sizes (and their total, for a `.gltf` and its `.bin`) beside
/// the input's.
fn print_files(out: &mut dyn Write, files: &[(PathBuf, u64)], input: u64) -> std::io::Result<()> {
    match files {
        [] => Ok(()),
        [(f, size)] => writeln!(
            out,
            "  wrote {} ({size} bytes; the input {input} bytes)",
            f.display()
        ),
        files => {
            let each: Vec<String> = files
                .iter()
                .map(|(f, size)| format!("{} ({size} bytes)", f.display()))
                .collect();
            let total: u64 = files.iter().map(|f| f.1).sum();
            writeln!(
                out,
                "  wrote {}: {total} bytes; the input {input} bytes",
                each.join(" and ")
            )
        }
    }
}

/// A checked fit job.
#[derive(Clone, Debug)]
pub struct FitJob {
    /// The glTF file.
    pub input: PathBuf,
    /// The spec to write.
    pub output: PathBuf,
    /// What to fit.
    pub options: crate::fit::FitOptions,
}

impl TryFrom<crate::cli::FitArgs> for FitJob {
    type Error = UsageError;

    fn try_from(a: crate::cli::FitArgs) -> Result<FitJob, UsageError> {
        if !(1..=7).contains(&a.degree) {
            return Err(UsageError::Degree(a.degree));
        }
        // A motion spec is JSON (`-`: standard output).
        let json = a
            .output
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("json"));
        if !json && a.output.as_os_str() != "-" {
            return Err(UsageError::Extension {
                path: a.output,
                expected: ".json (a motion spec), or - for standard output",
            });
        }
        Ok(FitJob {
            input: a.input,
            output: a.output,
            options: crate::fit::FitOptions {
                node: a.node,
                animation: a.animation,
                tolerance: super::bake::tolerance(a.tolerance)?.map(crate::bake::Tolerance::get),
                degree: a.degree,
            },
        })
    }
}

/// Loads, fits and writes the spec; returns the report.
pub fn run_fit(job: &FitJob) -> Result<crate::fit::FitReport, JobError> {
    let mut loaded = io::load_gltf(&job.input)?;
    loaded.decode_animations(&job.input)?;
    loaded.check_animations(&job.input)?;
    let graph = loaded.scene_graph(&job.input)?;
    let (spec, report) = crate::fit::fit(&loaded.view, &loaded.document.bin, &graph, &job.options)
        .map_err(|source| JobError::Fit {
            file: job.input.clone(),
            source: Box::new(source),
        })?;
    io::write_atomic(
        &io::Destination::from_arg(&job.output),
        &[job.input.as_path()],
        |w| {
            serde_json::to_writer_pretty(&mut *w, &spec)?;
            w.write_all(b"\n")
        },
    )?;
    Ok(report)
}

/// The fit's summary: a line, and a note on where the knots are.
pub(super) fn print_fit(out: &mut dyn Write, r: &crate::fit::FitReport) -> std::io::Result<()> {
    writeln!(
        out,
        "fit node `{}` of animation `{}`: a degree-{} B-spline of {} control poses from \
         t = {:.3} s over {:.3} s (the spec's `start` is the animation's first key), largest \
         error {:.3e}, certified bound {:.3e}, tolerance {:.3e} ({})",
        r.node,
        r.animation,
        r.degree,
        r.controls,
        r.start,
        r.duration,
        r.max_error,
        r.certified_error,
        r.tolerance,
        r.tolerance_basis
    )?;
    if r.knots == "keys" {
        writeln!(
            out,
            "  note: knots at the node's {} key times, {} times each (keys played linearly are \
             only C0 there, and uniform knots would need more control poses); `ratmotion \
             reduce` re-keys the animation itself",
            r.keys, r.degree
        )?;
    } else if r.controls > r.keys {
        writeln!(
            out,
            "  note: more control poses than the node's {} key times: a smooth B-spline needs \
             many to follow the corners of keys played linearly within this tolerance; a \
             larger --tolerance takes fewer, and `ratmotion reduce` re-keys the animation itself",
            r.keys
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::against;

    #[test]
    fn a_bound_that_prints_as_the_tolerance_is_printed_to_more_figures() {
        assert_eq!(against(7.941e-4, 8.204e-4), "7.941e-4");
        assert_eq!(against(8.204e-4, 8.204e-4), "8.204e-4");
        assert_eq!(
            against(1.12234e-3, 1.12249e-3),
            "1.1223e-3 (tolerance 1.1225e-3)"
        );
        assert_eq!(
            against(1.1224001e-3, 1.1224e-3),
            "1.1224001e-3 (tolerance 1.1224000e-3)"
        );
    }
}
