//! Dense per-frame transforms: every motion sampled at `start + k / fps`, plus the end time
//! when it is off that grid, written as JSON or CSV (the `ratmotion frames` contract).

use std::io::{self, Write};

use serde::Serialize;

use crate::math::pose::Pose;
use crate::motion::Motion;

/// The largest number of frames one motion may ask for (a guard against `--fps 1e9`).
pub const MAX_FRAMES: usize = 10_000_000;

/// A frame rate: a positive finite number of frames per second.
///
/// # Examples
///
/// ```
/// use ratmotion::FrameRate;
///
/// assert_eq!(FrameRate::new(24.0)?.get(), 24.0);
/// # Ok::<(), ratmotion::FrameRateError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd)]
pub struct FrameRate(f64);

/// A frame rate that is not a positive finite number.
///
/// # Examples
///
/// ```
/// let e = ratmotion::FrameRate::new(0.0).unwrap_err();
/// assert_eq!(
///     e.to_string(),
///     "the frame rate must be a positive number of frames per second, found 0"
/// );
/// ```
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("the frame rate must be a positive number of frames per second, found {0}")]
pub struct FrameRateError(pub f64);

impl FrameRate {
    /// A frame rate of `fps` frames per second.
    ///
    /// # Errors
    ///
    /// A [`FrameRateError`] for `fps` zero, negative, infinite or NaN.
    ///
    /// # Examples
    ///
    /// ```
    /// use ratmotion::{FrameRate, FrameRateError};
    ///
    /// assert!(FrameRate::new(60.0).is_ok());
    /// assert_eq!(FrameRate::new(f64::INFINITY), Err(FrameRateError(f64::INFINITY)));
    /// ```
    pub fn new(fps: f64) -> Result<FrameRate, FrameRateError> {
        if fps > 0.0 && fps.is_finite() {
            Ok(FrameRate(fps))
        } else {
            Err(FrameRateError(fps))
        }
    }

    /// Frames per second.
    pub fn get(self) -> f64 {
        self.0
    }
}

/// Why frames cannot be produced.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FramesError {
    /// Too many frames.
    #[error(
        "motions[{index}] would need {count:.0} frames at {fps} frames per second; the limit \
         is {MAX_FRAMES}"
    )]
    TooMany {
        /// The motion's index.
        index: usize,
        /// Frames it would need.
        count: f64,
        /// The frame rate.
        fps: f64,
    },
}

/// Sample times that cannot be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TimesError {
    /// An entry that is not a finite number.
    #[error("time {index} (`{text}`) is not a finite number")]
    NotANumber {
        /// 1-based position in the list.
        index: usize,
        /// The entry as written.
        text: String,
    },
    /// No entries.
    #[error("no times given")]
    Empty,
    /// Too many entries.
    #[error("{0} times; the limit is {MAX_FRAMES}")]
    TooMany(usize),
}

/// The sample times on `[start, end]`: `start + k / fps` for `k = 0, 1, ...` up to the end,
/// and `end` itself when it is not on the grid (a grid time within `1e-9` s of the end is
/// taken as the end).
pub fn frame_times(start: f64, end: f64, fps: f64) -> Vec<f64> {
    let span = end - start;
    let snap = 1e-9;
    let mut n = (span * fps).floor();
    if start + (n + 1.0) / fps <= end + snap {
        n += 1.0;
    }
    // n is a whole, non-negative number, bounded by MAX_FRAMES through `check_frame_count`.
    #[allow(clippy::cast_possible_truncation)]
    let count = n.max(0.0) as usize;
    let mut times: Vec<f64> = (0..=count).map(|k| start + k as f64 / fps).collect();
    let last = times[times.len() - 1];
    if (end - last).abs() <= snap {
        let i = times.len() - 1;
        times[i] = end;
    } else if last < end {
        times.push(end);
    } else {
        times.pop();
        times.push(end);
    }
    times
}

/// Refuses a motion that would need more than `limit` frames at `fps`.
pub fn check_frame_count(
    motions: &[&(dyn Motion + Sync)],
    fps: FrameRate,
    limit: usize,
) -> Result<(), FramesError> {
    for (index, m) in motions.iter().enumerate() {
        let (a, b) = m.domain();
        let count = (b - a) * fps.0 + 2.0;
        if count > limit as f64 {
            return Err(FramesError::TooMany {
                index,
                count,
                fps: fps.0,
            });
        }
    }
    Ok(())
}

/// One sampled frame.
///
/// # Examples
///
/// ```
/// use ratmotion::{sample_frames, FrameRate, SpecFile};
///
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/paper/fig5.json");
/// let motion = &SpecFile::load(path.as_ref())?.motions[0].motion;
/// let frames = sample_frames(motion, FrameRate::new(10.0)?);
/// assert!(frames.windows(2).all(|w| w[0].pose.rotation.dot(w[1].pose.rotation) > 0.0));
/// let last = frames.last().unwrap();
/// assert_eq!(last.time, 3.0);
/// assert!((last.pose.translation - glam::DVec3::new(21.0, 0.0, 2.0)).length() < 1e-12);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Time in seconds.
    pub time: f64,
    /// The exact pose; rotations are unit and sign-continuous from frame to frame.
    pub pose: Pose,
}

/// Samples a motion at the frame times, keeping quaternion signs continuous.
///
/// The frame times are `start + k / fps` up to the end, and the end itself when it is not on
/// that grid.
///
/// # Examples
///
/// ```
/// use ratmotion::{sample_frames, FrameRate, Motion, SpecFile};
///
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/paper/fig6.json");
/// let motion = &SpecFile::load(path.as_ref())?.motions[0].motion;
/// let frames = sample_frames(motion, FrameRate::new(24.0)?);
/// assert_eq!(frames.len(), 121); // 5 s at 24 frames per second, both ends
/// assert_eq!(frames[12].time, 0.5);
/// assert_eq!(frames[12].pose.translation, motion.pose(0.5).translation);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn sample(motion: &(impl Motion + ?Sized), fps: FrameRate) -> Vec<Frame> {
    let (a, b) = motion.domain();
    sample_at(motion, &frame_times(a, b, fps.0))
}

/// Samples a motion at given times (held at its end poses outside its domain), keeping
/// quaternion signs continuous.
///
/// # Examples
///
/// ```
/// use ratmotion::{sample_frames_at, Motion, SpecFile};
///
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/paper/fig5.json");
/// let motion = &SpecFile::load(path.as_ref())?.motions[0].motion;
/// let frames = sample_frames_at(motion, &[-1.0, 0.75, 9.0]);
/// assert_eq!(frames[0].pose.translation, motion.pose(0.0).translation);
/// assert_eq!(frames[1].time, 0.75);
/// assert_eq!(frames[2].pose.translation, motion.pose(3.0).translation);
/// # Ok::<(), ratmotion::SpecError>(())
/// ```
pub fn sample_at(motion: &(impl Motion + ?Sized), times: &[f64]) -> Vec<Frame> {
    let mut prev: Option<glam::DQuat> = None;
    times
        .iter()
        .map(|&time| {
            let mut pose = motion.pose(time);
            if let Some(p) = prev
                && p.dot(pose.rotation) < 0.0
            {
                pose.rotation = -pose.rotation;
            }
            prev = Some(pose.rotation);
            Frame { time, pose }
        })
        .collect()
}

/// Reads sample times from text: numbers separated by white space or commas, or a JSON array.
pub fn parse_times(text: &str) -> Result<Vec<f64>, TimesError> {
    let times: Vec<f64> = text
        .split(|c: char| c.is_whitespace() || c == ',' || c == '[' || c == ']')
        .filter(|s| !s.is_empty())
        .enumerate()
        .map(|(i, s)| {
            s.parse::<f64>()
                .ok()
                .filter(|t| t.is_finite())
                .ok_or_else(|| TimesError::NotANumber {
                    index: i + 1,
                    text: s.to_string(),
                })
        })
        .collect::<Result<_, _>>()?;
    if times.is_empty() {
        return Err(TimesError::Empty);
    }
    if times.len() > MAX_FRAMES {
        return Err(TimesError::TooMany(times.len()));
    }
    Ok(times)
}

/// One motion's frames with its name and target, for the writers.
#[derive(Clone, Debug, PartialEq)]
pub struct Sampled<'a> {
    /// The motion's name.
    pub name: Option<&'a str>,
    /// The node it drives.
    pub target: Option<&'a str>,
    /// Its frames.
    pub frames: Vec<Frame>,
}

#[derive(Serialize)]
struct JsonFrames<'a> {
    fps: Option<f64>,
    motions: Vec<JsonMotion<'a>>,
}

#[derive(Serialize)]
struct JsonMotion<'a> {
    name: Option<&'a str>,
    target: Option<&'a str>,
    frames: Vec<JsonFrame>,
}

#[derive(Serialize)]
struct JsonFrame {
    time: f64,
    translation: [f64; 3],
    rotation: [f64; 4],
    matrix: [f64; 16],
}

/// Writes `{"fps": F (null for `--at` times), "motions": [{"name", "target", "frames": [...]}]}`
/// with full-precision numbers (shortest round-trip form).
pub fn write_json(fps: Option<f64>, motions: &[Sampled], out: &mut dyn Write) -> io::Result<()> {
    let doc = JsonFrames {
        fps,
        motions: motions
            .iter()
            .map(|m| JsonMotion {
                name: m.name,
                target: m.target,
                frames: m
                    .frames
                    .iter()
                    .map(|f| JsonFrame {
                        time: f.time,
                        translation: f.pose.translation.to_array(),
                        rotation: f.pose.rotation.to_array(),
                        matrix: f.pose.matrix().to_cols_array(),
                    })
                    .collect(),
            })
            .collect(),
    };
    serde_json::to_writer(&mut *out, &doc)?;
    out.write_all(b"\n")
}

/// Writes CSV with the header `motion,time,tx,ty,tz,qx,qy,qz,qw` (`motion` is the index).
pub fn write_csv(motions: &[Sampled], out: &mut dyn Write) -> io::Result<()> {
    writeln!(out, "motion,time,tx,ty,tz,qx,qy,qz,qw")?;
    for (i, m) in motions.iter().enumerate() {
        for f in &m.frames {
            let (t, q) = (f.pose.translation, f.pose.rotation);
            writeln!(
                out,
                "{i},{},{},{},{},{},{},{},{}",
                f.time, t.x, t.y, t.z, q.x, q.y, q.z, q.w
            )?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_with_and_without_the_end_on_it() {
        assert_eq!(frame_times(0.0, 1.0, 4.0), vec![0.0, 0.25, 0.5, 0.75, 1.0]);
        let t = frame_times(0.0, 1.0, 3.0);
        assert_eq!(t.len(), 4);
        assert_eq!(t[3], 1.0);
        let t = frame_times(0.5, 1.3, 2.0);
        assert_eq!(t, vec![0.5, 1.0, 1.3]);
        // 0.1 * 30 frames does not land exactly on 0.1 in f64 sums, but is on the grid.
        let t = frame_times(0.0, 0.1, 30.0);
        assert_eq!(t.len(), 4);
        assert_eq!(t[3], 0.1);
    }
}
