//! The JSON motion spec: reading it into checked motions, and writing Bézier motions back.
//!
//! A file holds one motion object, or `{"motions": [motion, ...]}`. Every error names the
//! file, the line and column (as serde_json reports them), the field (for example
//! `motions[1].poses[3].weight`) and what was expected. Unknown fields are errors. The field
//! reference is docs/spec.md.

mod field;
mod nodes;
mod position;
mod raw;

use std::path::{Path, PathBuf};

use glam::DQuat;
use serde::Deserialize;
use serde_json::{json, Value};

use field::FieldError;
pub use field::FieldPath;
pub use nodes::{NodePoses, NEEDS_SCENE};
pub use raw::Kind;
use raw::RawMotion;

use crate::math::bspline::uniform_knots;
use crate::math::dual::Dual;
use crate::math::pose::Pose;
use crate::motion::{
    continuous_signs, BSplineMotion, BezierMotion, InterpolatingMotion, Key, Motion, MotionError,
    PiecewiseBezier,
};

/// The largest spec file read.
pub const MAX_SPEC_BYTES: u64 = 256 << 20;

/// The default degree of B-spline and interpolating motions.
pub const DEFAULT_DEGREE: usize = 3;

/// A motion spec that could not be read.
///
/// # Examples
///
/// A weight of zero, named by its field, line and column:
///
/// ```
/// use ratmotion::{SpecError, SpecFile};
///
/// let text = br#"{"kind": "bezier", "duration": 1,
///   "poses": [{"translation": [0, 0, 0]}, {"translation": [1, 0, 0], "weight": 0}]}"#;
/// let e = SpecFile::parse(text, "bad.json".as_ref()).unwrap_err();
/// let SpecError::Invalid { line, field, .. } = &e else { panic!("{e}") };
/// assert_eq!((*line, field.to_string().as_str()), (2, "poses[1].weight"));
/// assert!(e.to_string().starts_with("bad.json:2:"), "{e}");
///
/// let e = SpecFile::load("no/such/spec.json".as_ref()).unwrap_err();
/// assert!(matches!(e, SpecError::Io { .. }));
/// ```
#[derive(Debug, thiserror::Error)]
pub enum SpecError {
    /// The file could not be read.
    #[error("{}: cannot read the motion spec: {source}", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// The file is not a valid motion spec.
    #[error("{}:{line}:{column}: {}{message}", file.display(), field_prefix(field))]
    Invalid {
        /// The file.
        file: PathBuf,
        /// Line (1-based) where the problem was seen; 0 when unknown.
        line: usize,
        /// Column (1-based) where the problem was seen.
        column: usize,
        /// The field, a JSON path like `motions[1].poses[3].weight` (empty: the top level).
        field: FieldPath,
        /// What is wrong and what was expected.
        message: String,
    },
}

impl SpecError {
    /// Whether the spec has poses written as nodes and no scene was given to read them from
    /// (see [`SpecFile::load_in`] for an example).
    pub fn needs_scene(&self) -> bool {
        matches!(self, SpecError::Invalid { message, .. } if message.contains(NEEDS_SCENE))
    }
}

fn field_prefix(field: &FieldPath) -> String {
    if field.is_root() {
        String::new()
    } else {
        format!("{field}: ")
    }
}

/// A spec that cannot be written back.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "motions[{motion}]: only bezier and bspline motions can be written back as control poses \
     (this one is {} motion)",
    kind.with_article()
)]
pub struct WriteBackError {
    /// The motion's index.
    pub motion: usize,
    /// Its kind.
    pub kind: Kind,
}

thread_local! {
    /// The structured error of the last motion of a list that failed its cross-field checks:
    /// serde carries only a message out of a `try_from`, so the place travels beside it.
    static LIST_FAILURE: std::cell::RefCell<Option<FieldError>> =
        const { std::cell::RefCell::new(None) };
    /// The motions built so far while a file is parsed, and the warnings of each: (motion,
    /// message).
    static WARNINGS: std::cell::RefCell<(usize, Vec<(usize, String)>)> =
        const { std::cell::RefCell::new((0, Vec::new())) };
}

/// Any of the three kinds of motion.
///
/// # Examples
///
/// What a spec file holds, by kind; every kind is a [`Motion`]:
///
/// ```
/// use ratmotion::{AnyMotion, Motion, SpecFile};
///
/// let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/paper");
/// let fig6 = SpecFile::load(format!("{dir}/fig6.json").as_ref())?;
/// let m = &fig6.motions[0].motion;
/// assert!(matches!(m, AnyMotion::Interpolate(_)));
/// assert_eq!(m.domain(), (0.0, 5.0));
/// let fig5 = SpecFile::load(format!("{dir}/fig5.json").as_ref())?.motions.remove(0);
/// let late = fig5.motion.delayed(2.0);
/// assert!(matches!(late, AnyMotion::Bezier(_)));
/// assert_eq!(late.domain(), (2.0, 5.0));
/// # Ok::<(), ratmotion::SpecError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub enum AnyMotion {
    /// A rational Bézier motion.
    Bezier(BezierMotion),
    /// A rational B-spline motion.
    BSpline(BSplineMotion),
    /// A C2 interpolating motion.
    Interpolate(InterpolatingMotion),
}

impl Motion for AnyMotion {
    fn curve(&self) -> &PiecewiseBezier {
        match self {
            AnyMotion::Bezier(m) => m.curve(),
            AnyMotion::BSpline(m) => m.curve(),
            AnyMotion::Interpolate(m) => m.curve(),
        }
    }

    fn breaks(&self, order: usize) -> Vec<f64> {
        match self {
            AnyMotion::Bezier(m) => m.breaks(order),
            AnyMotion::BSpline(m) => m.breaks(order),
            AnyMotion::Interpolate(m) => m.breaks(order),
        }
    }
}

impl AnyMotion {
    /// The spec's name for the kind.
    pub fn kind(&self) -> Kind {
        match self {
            AnyMotion::Bezier(_) => Kind::Bezier,
            AnyMotion::BSpline(_) => Kind::Bspline,
            AnyMotion::Interpolate(_) => Kind::Interpolate,
        }
    }

    /// The same motion starting at `start` seconds (bezier and bspline; an interpolating
    /// motion keeps the times of its keys).
    pub fn delayed(self, start: f64) -> AnyMotion {
        match self {
            AnyMotion::Bezier(m) => AnyMotion::Bezier(m.delayed(start)),
            AnyMotion::BSpline(m) => AnyMotion::BSpline(m.delayed(start)),
            m @ AnyMotion::Interpolate(_) => m,
        }
    }
}

/// One checked motion of a spec, with its name and target.
///
/// # Examples
///
/// ```
/// use ratmotion::SpecFile;
///
/// let text = br#"{"motions": [
///   {"name": "lift", "target": "Lid", "kind": "bezier", "duration": 2,
///    "poses": [{"translation": [0, 0, 0]}, {"translation": [0, 1, 0]}]}]}"#;
/// let spec = SpecFile::parse(text, "lift.json".as_ref())?;
/// let lift = &spec.motions[0];
/// assert_eq!((lift.name.as_deref(), lift.target.as_deref()), (Some("lift"), Some("Lid")));
/// assert!(!spec.single);
/// # Ok::<(), ratmotion::SpecError>(())
/// ```
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(try_from = "RawMotion")]
pub struct MotionSpec {
    /// The motion's name, if given.
    pub name: Option<String>,
    /// The glTF node it drives; `None`: the whole model.
    pub target: Option<String>,
    /// The motion itself.
    pub motion: AnyMotion,
}

/// A whole spec file.
///
/// The format is docs/spec.md's.
///
/// # Examples
///
/// A spec read, written back as JSON and read again gives the same poses:
///
/// ```
/// use ratmotion::{Motion, SpecFile};
///
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/paper/fig5.json");
/// let spec = SpecFile::load(path.as_ref())?;
/// assert!(spec.single && spec.warnings.is_empty());
/// assert_eq!(spec.motions[0].name.as_deref(), Some("fig5"));
/// let json = spec.to_json()?;
/// let again = SpecFile::parse(json.to_string().as_bytes(), "again.json".as_ref())?;
/// let (a, b) = (&again.motions[0].motion, &spec.motions[0].motion);
/// let d = a.pose(1.0).translation - b.pose(1.0).translation;
/// assert!(d.length() < 1e-12);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct SpecFile {
    /// The motions, in file order.
    pub motions: Vec<MotionSpec>,
    /// Whether the file was one motion object (not `{"motions": [...]}`).
    pub single: bool,
    /// What the spec says that is valid but likely not meant (a motion that mixes poses
    /// written as nodes with absolute poses), each naming the file and the poses.
    pub warnings: Vec<String>,
}

/// The error at the member `key` of the motion.
fn at(key: &str, message: impl std::fmt::Display) -> FieldError {
    FieldError::at(FieldPath::key(key), message)
}

/// The error at `poses[index].key`.
fn at_pose(index: usize, key: &str, message: impl std::fmt::Display) -> FieldError {
    FieldError::at(
        FieldPath::key("poses").then_index(index).then_key(key),
        message,
    )
}

impl TryFrom<RawMotion> for MotionSpec {
    type Error = FieldError;

    fn try_from(raw: RawMotion) -> Result<Self, FieldError> {
        let built = if raw.motions.is_some() {
            Err(at(
                "motions",
                "only a file's top level may hold a list of motions",
            ))
        } else {
            build_motion(raw)
        };
        if let Err(e) = &built {
            LIST_FAILURE.with(|f| *f.borrow_mut() = Some(e.clone()));
        }
        built
    }
}

fn build_motion(raw: RawMotion) -> Result<MotionSpec, FieldError> {
    let motion = WARNINGS.with(|w| {
        let mut w = w.borrow_mut();
        w.0 += 1;
        w.0 - 1
    });
    let kind = raw.kind.unwrap_or_default();
    let Some(raw_poses) = raw.poses else {
        return Err(FieldError::at(
            FieldPath::root(),
            "missing field `poses` (a motion needs at least 2 poses)",
        ));
    };
    if raw_poses.len() < 2 {
        return Err(at(
            "poses",
            format!("a motion needs at least 2 poses, found {}", raw_poses.len()),
        ));
    }
    let written = written_poses(&raw_poses, raw.target.as_deref())?;
    if let Some(w) = mixed_poses(&raw_poses) {
        WARNINGS.with(|l| l.borrow_mut().1.push((motion, w)));
    }
    let mut rotations: Vec<DQuat> = written.iter().map(|p| p.rotation).collect();
    if !raw.keep_signs.unwrap_or(false) {
        continuous_signs(&mut rotations);
    }
    let poses: Vec<Pose> = rotations
        .iter()
        .zip(&written)
        .map(|(&r, p)| Pose::new(r, p.translation))
        .collect();
    let weights: Vec<Dual> = raw_poses.iter().map(|p| p.weight.0).collect();
    if kind != Kind::Interpolate
        && let Some(i) = raw_poses.iter().position(|p| p.time.is_some())
    {
        return Err(at_pose(
            i,
            "time",
            "`time` belongs to interpolate motions; bezier and bspline use `duration`",
        ));
    }
    if kind != Kind::Bspline && raw.knots.is_some() {
        return Err(at("knots", "`knots` belongs to bspline motions"));
    }
    let start = start_of(raw.start, kind)?;
    let motion = match kind {
        Kind::Interpolate => {
            let times: Vec<Option<f64>> = raw_poses.iter().map(|p| p.time).collect();
            interpolating(raw.duration, raw.degree, &times, &poses, &weights)?
                .map(AnyMotion::Interpolate)
        }
        _ => {
            let duration = raw.duration.unwrap_or(1.0);
            if duration <= 0.0 || duration.is_nan() {
                return Err(at(
                    "duration",
                    format!("expected a positive number of seconds, found {duration}"),
                ));
            }
            controlled(kind, raw.degree, raw.knots, (poses, weights), duration)?
                .map(|m| m.delayed(start))
        }
    }
    .map_err(|e| motion_error_field(&e, kind))?;
    Ok(MotionSpec {
        name: raw.name,
        target: raw.target,
        motion,
    })
}

/// A motion's `start`: a time `>= 0` for bezier and bspline motions (default 0); interpolate
/// motions take theirs from the poses.
fn start_of(start: Option<f64>, kind: Kind) -> Result<f64, FieldError> {
    match start {
        None => Ok(0.0),
        Some(_) if kind == Kind::Interpolate => Err(at(
            "start",
            "interpolate motions take their times from the poses; remove `start`",
        )),
        Some(s) if s.is_finite() && s >= 0.0 => Ok(s),
        Some(s) => Err(at(
            "start",
            format!("expected a time of at least 0 seconds (glTF key times are >= 0), found {s}"),
        )),
    }
}

/// A bezier or bspline motion from its control poses and weights.
fn controlled(
    kind: Kind,
    degree: Option<usize>,
    knots: Option<Vec<f64>>,
    (poses, weights): (Vec<Pose>, Vec<Dual>),
    duration: f64,
) -> Result<Result<AnyMotion, MotionError>, FieldError> {
    let n = poses.len();
    if kind == Kind::Bezier {
        if let Some(d) = degree.filter(|&d| d != n - 1) {
            return Err(at(
                "degree",
                format!(
                    "a bezier motion's degree is poses - 1 = {}, found {d}",
                    n - 1
                ),
            ));
        }
        return Ok(BezierMotion::try_new(poses, weights, duration).map(AnyMotion::Bezier));
    }
    let degree = match degree {
        Some(0) => return Err(at("degree", "expected at least 1, found 0")),
        Some(d) if d > n - 1 => {
            return Err(at(
                "degree",
                format!("degree {d} needs at least {} poses, found {n}", d + 1),
            ));
        }
        Some(d) => d,
        None => DEFAULT_DEGREE.min(n - 1),
    };
    let knots = knots.unwrap_or_else(|| uniform_knots(degree, n));
    Ok(BSplineMotion::try_new(&poses, &weights, degree, &knots, duration).map(AnyMotion::BSpline))
}

/// Each pose as written: its translation and rotation (defaults: none, identity), or the
/// rest transform of its `node` in the scene (for a motion with `target`, in the frame of the
/// target's parent) followed by its `translate` and `rotate` in the node's own frame:
/// `N . T(translate) . R(rotate)`.
fn written_poses(raw: &[raw::RawPose], target: Option<&str>) -> Result<Vec<Pose>, FieldError> {
    if let Some(t) = target.filter(|_| raw.iter().any(|p| p.node.is_some())) {
        nodes::check_target(t).map_err(|m| at("target", m))?;
    }
    raw.iter()
        .enumerate()
        .map(|(i, p)| match &p.node {
            Some(name) => {
                if p.translation.is_some() || p.rotation.is_some() {
                    return Err(at_pose(
                        i,
                        "node",
                        "a pose has `node` or an absolute `translation`/`rotation`, never both; \
                         `translate` and `rotate` move and turn the node from its rest pose",
                    ));
                }
                let n = nodes::resolve(name, target).map_err(|m| at_pose(i, "node", m))?;
                let r = p.rotate.as_ref().map_or(DQuat::IDENTITY, |r| r.0);
                let t = p.translate.as_ref().map_or(glam::DVec3::ZERO, |t| t.0);
                Ok(Pose::new(n.rotation * r, n.translation + n.rotation * t))
            }
            None => {
                if let Some(key) = [
                    ("rotate", p.rotate.is_some()),
                    ("translate", p.translate.is_some()),
                ]
                .iter()
                .find_map(|&(k, given)| given.then_some(k))
                {
                    return Err(at_pose(
                        i,
                        key,
                        format!(
                            "`{key}` is relative to a node's rest pose: give the pose a `node`, \
                             or write an absolute `{}`",
                            if key == "rotate" {
                                "rotation"
                            } else {
                                "translation"
                            }
                        ),
                    ));
                }
                Ok(Pose::new(
                    p.rotation.as_ref().map_or(DQuat::IDENTITY, |r| r.0),
                    p.translation.as_ref().map_or(glam::DVec3::ZERO, |t| t.0),
                ))
            }
        })
        .collect()
}

/// The warning for a motion whose poses mix node poses and absolute ones, naming them.
fn mixed_poses(raw: &[raw::RawPose]) -> Option<String> {
    let (node, absolute): (Vec<usize>, Vec<usize>) =
        (0..raw.len()).partition(|&i| raw[i].node.is_some());
    if node.is_empty() || absolute.is_empty() {
        return None;
    }
    let list = |l: &[usize]| {
        let mut s: Vec<String> = l.iter().take(4).map(|i| format!("poses[{i}]")).collect();
        if l.len() > 4 {
            s.push(format!("{} more", l.len() - 4));
        }
        s.join(", ")
    };
    let first = raw[node[0]].node.as_deref().unwrap_or_default();
    Some(format!(
        "{} absolute beside the node poses {} (`{first}`): an absolute pose is in the frame of \
         the target's parent (or the scene), not relative to the node, and a translation left \
         out is 0 there; {{\"node\": \"{first}\", \"rotate\": ...}} turns the node from its rest \
         pose",
        if absolute.len() == 1 {
            format!("{} is", list(&absolute))
        } else {
            format!("{} are", list(&absolute))
        },
        list(&node),
    ))
}

/// The interpolating motion through `poses` at `times` (each required).
fn interpolating(
    duration: Option<f64>,
    degree: Option<usize>,
    times: &[Option<f64>],
    poses: &[Pose],
    weights: &[Dual],
) -> Result<Result<InterpolatingMotion, MotionError>, FieldError> {
    if duration.is_some() {
        return Err(at(
            "duration",
            "interpolate motions take their times from the poses; remove `duration`",
        ));
    }
    let degree = match degree {
        Some(0) => return Err(at("degree", "expected at least 1, found 0")),
        Some(d) => d,
        None => DEFAULT_DEGREE,
    };
    let mut keys = Vec::with_capacity(poses.len());
    for (i, (p, w)) in poses.iter().zip(weights).enumerate() {
        let Some(time) = times[i] else {
            return Err(at_pose(
                i,
                "time",
                "missing: every pose of an interpolate motion needs a time in seconds",
            ));
        };
        keys.push(Key {
            time,
            pose: *p,
            weight: *w,
        });
    }
    Ok(InterpolatingMotion::try_new(keys, degree))
}

/// Places a motion-construction error on the field it comes from.
fn motion_error_field(e: &MotionError, kind: Kind) -> FieldError {
    match e {
        MotionError::Weight { index } => at_pose(*index, "weight", e),
        MotionError::Times { index, .. } => at_pose(*index, "time", e),
        MotionError::Knots(_) => at("knots", e),
        MotionError::Duration(_) => at("duration", e),
        MotionError::Degree => at("degree", e),
        MotionError::TooFewPoses { .. } | MotionError::Singular(_) => at("poses", e),
        MotionError::Degenerate { .. } | MotionError::NotFinite | MotionError::Lambda(_) => {
            FieldError::at(
                FieldPath::root(),
                format!("this {kind} motion is not valid: {e}"),
            )
        }
    }
}

impl SpecFile {
    /// Reads and checks a spec file (at most `MAX_SPEC_BYTES`, 256 MiB); poses written as
    /// nodes are refused (they need a scene, which the command line reads them from).
    ///
    /// # Errors
    ///
    /// [`SpecError::Io`] when the file cannot be read; [`SpecError::Invalid`] when it is larger
    /// than `MAX_SPEC_BYTES`, is not JSON, or is not a valid spec (as [`SpecFile::parse`]),
    /// and for poses written as nodes ([`SpecError::needs_scene`] says so).
    ///
    /// # Examples
    ///
    /// ```
    /// use ratmotion::{Motion, SpecFile};
    ///
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/paper/fig6.json");
    /// let spec = SpecFile::load(path.as_ref())?;
    /// let last = spec.motions[0].motion.pose(5.0).translation;
    /// assert!((last - glam::DVec3::new(27.0, 3.0, -2.0)).length() < 1e-9);
    /// # Ok::<(), ratmotion::SpecError>(())
    /// ```
    pub fn load(path: &Path) -> Result<SpecFile, SpecError> {
        Self::load_in(path, None)
    }

    /// Reads and checks a spec file, reading poses written as nodes off `scene`.
    ///
    /// # Errors
    ///
    /// As [`SpecFile::load`]; with a scene, also [`SpecError::Invalid`] for a pose that names
    /// a node the scene does not have, has twice, or holds at a scale other than 1.
    ///
    /// # Examples
    ///
    /// Without a scene, poses written as nodes are refused:
    ///
    /// ```
    /// use ratmotion::SpecFile;
    ///
    /// let dir = tempfile::tempdir()?;
    /// let path = dir.path().join("nodes.json");
    /// let text = r#"{"kind": "bezier", "duration": 1,
    ///   "poses": [{"node": "Lid"}, {"translation": [0, 1, 0]}]}"#;
    /// std::fs::write(&path, text)?;
    /// let e = SpecFile::load_in(&path, None).unwrap_err();
    /// assert!(e.needs_scene(), "{e}");
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn load_in(path: &Path, scene: Option<&NodePoses>) -> Result<SpecFile, SpecError> {
        let io = |source| SpecError::Io {
            file: path.to_path_buf(),
            source,
        };
        let size = std::fs::metadata(path).map_err(io)?.len();
        if size > MAX_SPEC_BYTES {
            return Err(SpecError::Invalid {
                file: path.to_path_buf(),
                line: 0,
                column: 0,
                field: FieldPath::root(),
                message: format!(
                    "the file has {size} bytes; a motion spec may have at most {MAX_SPEC_BYTES}"
                ),
            });
        }
        let bytes = std::fs::read(path).map_err(io)?;
        nodes::with_scene(scene, || Self::parse(&bytes, path))
    }

    /// Parses and checks spec text; `file` names it in errors.
    ///
    /// # Errors
    ///
    /// [`SpecError::Invalid`], with the line, column and field, for text that is not JSON, an
    /// unknown or missing field, a value of the wrong type or range, a file that mixes one
    /// motion's fields with `motions`, an empty `motions` list, or a motion that cannot be
    /// built (a [`MotionError`] such as a vanishing `Q(t)`, named at its field).
    ///
    /// # Examples
    ///
    /// ```
    /// use ratmotion::SpecFile;
    ///
    /// let text = br#"{"kind": "bezier", "duration": 1, "speed": 2,
    ///   "poses": [{"translation": [0, 0, 0]}, {"translation": [1, 0, 0]}]}"#;
    /// let e = SpecFile::parse(text, "typo.json".as_ref()).unwrap_err();
    /// assert!(e.to_string().contains("speed"), "{e}");
    /// # Ok::<(), ratmotion::SpecError>(())
    /// ```
    pub fn parse(bytes: &[u8], file: &Path) -> Result<SpecFile, SpecError> {
        let invalid = |line, column, field, message| SpecError::Invalid {
            file: file.to_path_buf(),
            line,
            column,
            field,
            message,
        };
        LIST_FAILURE.with(|f| f.borrow_mut().take());
        WARNINGS.with(|w| *w.borrow_mut() = (0, Vec::new()));
        let mut de = serde_json::Deserializer::from_slice(bytes);
        let raw: RawMotion = match serde_path_to_error::deserialize(&mut de) {
            Ok(raw) => raw,
            Err(e) => {
                let path = FieldPath::from_serde(e.path());
                let e = e.into_inner();
                let (line, column) = (e.line(), e.column());
                // A motion of a list that failed its cross-field checks: the place of the
                // field in the text.
                return Err(match LIST_FAILURE.with(|f| f.borrow_mut().take()) {
                    Some(f) => {
                        let path = path.join(f.path);
                        let (line, column) =
                            position::locate(bytes, &path).unwrap_or((line, column));
                        invalid(line, column, path, f.message)
                    }
                    None => invalid(line, column, path, serde_message(&e)),
                });
            }
        };
        if let Err(e) = de.end() {
            return Err(invalid(
                e.line(),
                e.column(),
                FieldPath::root(),
                serde_message(&e),
            ));
        }
        match raw.motions {
            Some(motions) => {
                let has_motion_fields = raw.name.is_some()
                    || raw.target.is_some()
                    || raw.kind.is_some()
                    || raw.start.is_some()
                    || raw.duration.is_some()
                    || raw.degree.is_some()
                    || raw.knots.is_some()
                    || raw.keep_signs.is_some()
                    || raw.poses.is_some();
                if has_motion_fields {
                    return Err(invalid(
                        1,
                        1,
                        FieldPath::root(),
                        "a file holds one motion object or {\"motions\": [...]}, not both: \
                         move the motion fields into the list"
                            .to_string(),
                    ));
                }
                if motions.is_empty() {
                    return Err(invalid(
                        1,
                        1,
                        FieldPath::key("motions"),
                        "the list of motions is empty".to_string(),
                    ));
                }
                Ok(SpecFile {
                    motions,
                    single: false,
                    warnings: warnings(file, false),
                })
            }
            None => {
                let motion = build_motion(raw).map_err(|f| {
                    // Cross-field errors are placed at the field in the text (else the end).
                    let lines = bytes.iter().filter(|&&b| b == b'\n').count() + 1;
                    let (line, column) = position::locate(bytes, &f.path).unwrap_or((lines, 1));
                    invalid(line, column, f.path, f.message)
                })?;
                Ok(SpecFile {
                    motions: vec![motion],
                    single: true,
                    warnings: warnings(file, true),
                })
            }
        }
    }

    /// The spec as JSON: Bézier and B-spline motions are written in full (control poses as
    /// unit quaternions, weights as `[w, w0]`, B-spline knots in seconds, a `start` other
    /// than 0, `keep_signs: true` so that the signs are kept as written). Interpolating
    /// motions are refused, naming the motion.
    ///
    /// # Errors
    ///
    /// A `WriteBackError` naming the first interpolating motion.
    ///
    /// # Examples
    ///
    /// ```
    /// use ratmotion::SpecFile;
    ///
    /// let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/paper");
    /// let fig4 = SpecFile::load(format!("{dir}/fig4.json").as_ref())?;
    /// let json = fig4.to_json()?;
    /// assert_eq!(json["kind"], "bezier");
    /// assert_eq!(json["keep_signs"], true);
    /// let fig6 = SpecFile::load(format!("{dir}/fig6.json").as_ref())?;
    /// assert!(fig6.to_json().unwrap_err().to_string().starts_with("motions[0]:"));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn to_json(&self) -> Result<Value, WriteBackError> {
        let motions = self
            .motions
            .iter()
            .enumerate()
            .map(|(i, m)| {
                motion_to_json(m).ok_or(WriteBackError {
                    motion: i,
                    kind: m.motion.kind(),
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        if self.single {
            Ok(motions.into_iter().next().unwrap_or(Value::Null))
        } else {
            Ok(json!({ "motions": motions }))
        }
    }
}

/// The warnings of the motions built while `file` was parsed, each naming the file (and the
/// motion, in a list).
fn warnings(file: &Path, single: bool) -> Vec<String> {
    WARNINGS
        .with(|w| std::mem::take(&mut w.borrow_mut().1))
        .into_iter()
        .map(|(i, w)| {
            if single {
                format!("{}: {w}", file.display())
            } else {
                format!("{}: motions[{i}]: {w}", file.display())
            }
        })
        .collect()
}

/// A B-spline motion as a `bspline` spec object (without `name` and `target`): each control
/// dual quaternion `(r, d)` as the pose `(r / |r|, translation)` with the dual weight
/// `|r| + eps (d . r / |r|)`, the knots in seconds (and `start`, the first, when it is not 0),
/// `keep_signs: true`.
pub fn bspline_json(m: &BSplineMotion) -> serde_json::Map<String, Value> {
    let poses: Vec<Value> = m
        .controls()
        .iter()
        .map(|c| {
            let w = c.real.length();
            let q = c.real / w;
            let w0 = c.dual.dot(q);
            let d = (c.dual - q * w0) * (2.0 / w);
            let t = glam::DQuat::from_vec4(d) * glam::DQuat::from_vec4(q).conjugate();
            json!({
                "translation": [t.x, t.y, t.z],
                "rotation": {"quaternion": [q.x, q.y, q.z, q.w]},
                "weight": [w, w0],
            })
        })
        .collect();
    let knots = m.knots();
    let mut obj = serde_json::Map::new();
    obj.insert("kind".into(), json!("bspline"));
    if knots[0] != 0.0 {
        obj.insert("start".into(), json!(knots[0]));
    }
    obj.insert("degree".into(), json!(m.degree()));
    obj.insert("duration".into(), json!(knots[knots.len() - 1] - knots[0]));
    obj.insert("knots".into(), json!(knots));
    obj.insert("keep_signs".into(), json!(true));
    obj.insert("poses".into(), Value::Array(poses));
    obj
}

/// A Bézier or B-spline motion as JSON; `None` for the other kinds.
fn motion_to_json(m: &MotionSpec) -> Option<Value> {
    if let AnyMotion::BSpline(b) = &m.motion {
        let mut obj = serde_json::Map::new();
        if let Some(name) = &m.name {
            obj.insert("name".into(), json!(name));
        }
        if let Some(target) = &m.target {
            obj.insert("target".into(), json!(target));
        }
        obj.extend(bspline_json(b));
        return Some(Value::Object(obj));
    }
    let AnyMotion::Bezier(b) = &m.motion else {
        return None;
    };
    let poses: Vec<Value> = b
        .poses()
        .iter()
        .zip(b.weights())
        .map(|(p, w)| {
            let q = p.rotation;
            json!({
                "translation": p.translation.to_array(),
                "rotation": {"quaternion": [q.x, q.y, q.z, q.w]},
                "weight": [w.re, w.du],
            })
        })
        .collect();
    let mut obj = serde_json::Map::new();
    if let Some(name) = &m.name {
        obj.insert("name".into(), json!(name));
    }
    if let Some(target) = &m.target {
        obj.insert("target".into(), json!(target));
    }
    obj.insert("kind".into(), json!("bezier"));
    if b.start() != 0.0 {
        obj.insert("start".into(), json!(b.start()));
    }
    obj.insert("duration".into(), json!(b.duration()));
    obj.insert("keep_signs".into(), json!(true));
    obj.insert("poses".into(), Value::Array(poses));
    Some(Value::Object(obj))
}

/// serde_json's message without the ` at line L column C` it appends (the error carries
/// the line and column themselves).
fn serde_message(e: &serde_json::Error) -> String {
    let text = e.to_string();
    let suffix = format!(" at line {} column {}", e.line(), e.column());
    text.strip_suffix(&suffix).unwrap_or(&text).to_string()
}
