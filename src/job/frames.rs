//! The `frames` and `trajectory` jobs: sampled and exact outputs of the motions of a spec.

use std::path::PathBuf;

use glam::DVec3;
use serde_json::{json, Value};

use super::{point, JobError, UsageError};
use crate::cli::{FormatArg, FramesArgs, TrajectoryArgs};
use crate::frames::{
    check_frame_count, parse_times, sample, sample_at, write_csv, write_json, FrameRate, Sampled,
    MAX_FRAMES,
};
use crate::io::{write_atomic, Destination, Extension};
use crate::motion::{point_trajectory, Motion};
use crate::spec::SpecFile;

/// Where the frames are taken.
#[derive(Clone, Debug, PartialEq)]
pub enum Times {
    /// On the grid `start + k / fps`, and the end.
    Grid(FrameRate),
    /// At the times listed in this file.
    File(PathBuf),
}

/// The frames' format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FramesFormat {
    /// JSON.
    Json,
    /// CSV.
    Csv,
}

/// A checked frames job.
#[derive(Clone, Debug)]
pub struct FramesJob {
    /// The scene node poses are read off (`--scene`).
    pub scene: Option<PathBuf>,
    /// The motion spec.
    pub spec: PathBuf,
    /// Where the frames are taken.
    pub times: Times,
    /// The output.
    pub output: Destination,
    /// Its format.
    pub format: FramesFormat,
}

impl TryFrom<FramesArgs> for FramesJob {
    type Error = UsageError;

    fn try_from(a: FramesArgs) -> Result<FramesJob, UsageError> {
        let output = Destination::from_arg(&a.output);
        let format = match (a.format, &output) {
            (Some(FormatArg::Json), _) | (None, Destination::Stdout) => FramesFormat::Json,
            (Some(FormatArg::Csv), _) => FramesFormat::Csv,
            (None, Destination::File(path)) => match Extension::of(path) {
                Some(Extension::Json) => FramesFormat::Json,
                Some(Extension::Csv) => FramesFormat::Csv,
                _ => return Err(UsageError::Format { path: path.clone() }),
            },
        };
        let times = match (a.fps, a.at) {
            (Some(fps), _) => Times::Grid(FrameRate::new(fps)?),
            (None, Some(at)) => Times::File(at),
            (None, None) => return Err(UsageError::NoTimes),
        };
        Ok(FramesJob {
            scene: a.scene,
            spec: a.motion,
            times,
            output,
            format,
        })
    }
}

impl FramesJob {
    /// Samples every motion and writes the frames; returns the spec's warnings.
    pub fn run(&self) -> Result<Vec<String>, JobError> {
        let spec = super::load_spec(&self.spec, self.scene.as_deref())?;
        let (fps, frames): (Option<f64>, Vec<_>) = match &self.times {
            Times::Grid(fps) => {
                let motions: Vec<&(dyn Motion + Sync)> =
                    spec.motions.iter().map(|m| &m.motion as _).collect();
                check_frame_count(&motions, *fps, MAX_FRAMES).map_err(|source| {
                    JobError::Frames {
                        spec: self.spec.clone(),
                        source,
                    }
                })?;
                let frames = spec.motions.iter().map(|m| sample(&m.motion, *fps));
                (Some(fps.get()), frames.collect())
            }
            Times::File(at) => {
                let text = std::fs::read_to_string(at).map_err(|source| JobError::ReadTimes {
                    file: at.clone(),
                    source,
                })?;
                let times = parse_times(&text).map_err(|source| JobError::Times {
                    file: at.clone(),
                    source,
                })?;
                let frames = spec.motions.iter().map(|m| sample_at(&m.motion, &times));
                (None, frames.collect())
            }
        };
        let sampled: Vec<Sampled> = spec
            .motions
            .iter()
            .zip(frames)
            .map(|(m, frames)| Sampled {
                name: m.name.as_deref(),
                target: m.target.as_deref(),
                frames,
            })
            .collect();
        let mut inputs = vec![self.spec.as_path()];
        if let Times::File(at) = &self.times {
            inputs.push(at);
        }
        write_atomic(&self.output, &inputs, |w| match self.format {
            FramesFormat::Json => write_json(fps, &sampled, w),
            FramesFormat::Csv => write_csv(&sampled, w),
        })?;
        Ok(spec.warnings.clone())
    }
}

/// A checked trajectory job.
#[derive(Clone, Debug)]
pub struct TrajectoryJob {
    /// The scene node poses are read off (`--scene`).
    pub scene: Option<PathBuf>,
    /// The motion spec.
    pub spec: PathBuf,
    /// The model points.
    pub points: Vec<DVec3>,
    /// The output.
    pub output: Destination,
}

impl TryFrom<TrajectoryArgs> for TrajectoryJob {
    type Error = UsageError;

    fn try_from(a: TrajectoryArgs) -> Result<TrajectoryJob, UsageError> {
        Ok(TrajectoryJob {
            scene: a.scene,
            spec: a.motion,
            points: a.point.chunks(3).map(point).collect::<Result<_, _>>()?,
            output: Destination::from_arg(&a.output),
        })
    }
}

impl TrajectoryJob {
    /// Writes the trajectories as JSON; returns the spec's warnings.
    pub fn run(&self) -> Result<Vec<String>, JobError> {
        let spec = super::load_spec(&self.spec, self.scene.as_deref())?;
        let doc = trajectory_json(&spec, &self.points);
        write_atomic(&self.output, &[&self.spec], |w| {
            serde_json::to_writer_pretty(&mut *w, &doc)?;
            w.write_all(b"\n")
        })?;
        Ok(spec.warnings)
    }
}

/// The trajectories of one point under every motion of a spec: per motion, rational Bézier
/// pieces of degree `2n` with homogeneous control points `H_k P = (w x, w y, w z, w)`.
fn motions_json(spec: &SpecFile, point: DVec3) -> Vec<Value> {
    spec.motions
        .iter()
        .map(|m| {
            let pieces: Vec<Value> = point_trajectory(m.motion.curve(), point)
                .into_iter()
                .map(|p| {
                    json!({
                        "start": p.start,
                        "end": p.end,
                        "degree": p.degree(),
                        "control_points": p.points.iter().map(|h| h.to_array()).collect::<Vec<_>>(),
                    })
                })
                .collect();
            json!({"name": m.name, "target": m.target, "pieces": pieces})
        })
        .collect()
}

/// The `trajectory` document: `point` and `motions` for the first point (the original
/// contract), and `points` with the same for every point given. The point at time `t` of a
/// piece is `sum_k B_k^{2n}(u) (P_k.xyz) / sum_k B_k^{2n}(u) P_k.w`,
/// `u = (t - start) / (end - start)`.
fn trajectory_json(spec: &SpecFile, points: &[DVec3]) -> Value {
    let all: Vec<Value> = points
        .iter()
        .map(|&p| json!({"point": p.to_array(), "motions": motions_json(spec, p)}))
        .collect();
    let first = points.first().copied().unwrap_or(DVec3::ZERO);
    json!({
        "point": first.to_array(),
        "form": "rational Bezier pieces; control_points are homogeneous [w*x, w*y, w*z, w]; \
                 u = (t - start) / (end - start)",
        "motions": motions_json(spec, first),
        "points": all,
    })
}
