//! The command line's arguments as clap parses them, before any check: the raw half of
//! ripgrep's split. [`crate::job`] turns each command into a checked job, deciding every
//! check, extension and format once, and adds the flags' names to the library's errors.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

/// `ratmotion`'s arguments.
#[derive(Debug, Parser)]
#[command(
    name = "ratmotion",
    version,
    about = "Exact rational rigid-body motions"
)]
pub struct Cli {
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Dense per-frame transforms of every motion of a spec, as JSON or CSV.
    Frames(FramesArgs),
    /// The exact trajectory of model points, as rational Bézier pieces of degree 2n (JSON).
    Trajectory(TrajectoryArgs),
    /// Bake the motions of a spec into a glTF animation on a mesh (OBJ, glTF or GLB).
    #[command(after_help = BAKE_HELP)]
    Bake(BakeArgs),
    /// Re-import a baked file and compare it with the exact motion (exit 1 beyond tolerance).
    Verify(VerifyArgs),
    /// Nodes, animations, channels, key counts, interpolation and duration of a glTF file.
    Info(InfoArgs),
    /// Draw a motion the way the paper does: the mesh at instants, the control poses C_i, the
    /// affine control structure and exact trajectories (SVG or PNG).
    Preview(PreviewArgs),
    /// Plot speed against time (linear speed of a point and angular speed) as SVG or PNG.
    Plot(PlotArgs),
    /// Re-key the existing animations of a glTF file within a tolerance of how it plays now,
    /// with the bake's certified bound.
    Reduce(ReduceArgs),
    /// Fit an animated node's translation and rotation as an exact B-spline motion spec.
    Fit(FitArgs),
    /// Reparameterize Bézier motions by lambda (Eq. 27: w_i -> lambda^(n-i) w_i): same path,
    /// other speed. Writes a motion spec.
    Reparam(ReparamArgs),
    /// Run the jobs of a JSON-lines manifest (bake, reduce, verify, fit, info), N at a time,
    /// one JSON report line per job; resumable, and split into shards for array jobs.
    Batch(BatchArgs),
}

/// The motion spec in brief, after `bake --help`.
const BAKE_HELP: &str = "\
A motion spec is one motion, or {\"motions\": [...]}, each with a `target` node (or none:
the whole model) and at least two poses:
  {\"translation\": [x, y, z], \"rotation\": {\"axis\": [0, 1, 0], \"angle_deg\": 90}}
                                an absolute pose (in the frame of the target's parent)
  {\"node\": \"Head\"}              the rest pose of the input's node `Head`
  {\"node\": \"Head\", \"rotate\": {\"axis\": [1, 0, 0], \"angle_deg\": 40}, \"translate\": [0, 0.1, 0]}
                                `Head`'s rest pose, moved then turned in its own frame
                                (N . T(translate) . R(rotate)): a bone turned in pose mode
Rotations are {\"quaternion\": [x, y, z, w]}, {\"axis\": ..., \"angle_deg\" | \"angle_rad\": ...}
or {\"euler_deg\": [x, y, z]}; `start` delays a bezier or bspline motion (seconds). The
motion-spec reference, docs/spec.md, has every field.";

/// `frames`.
#[derive(Debug, Args)]
#[command(group = clap::ArgGroup::new("times").required(true).args(["fps", "at"]))]
pub struct FramesArgs {
    /// The motion spec (JSON).
    #[arg(long)]
    pub motion: PathBuf,
    /// Frames per second.
    #[arg(long, allow_hyphen_values = true)]
    pub fps: Option<f64>,
    /// Sample at the times listed in this file (numbers separated by white space or commas,
    /// or a JSON array) instead of on the --fps grid.
    #[arg(long, conflicts_with = "fps")]
    pub at: Option<PathBuf>,
    /// Output file (`.json` or `.csv`), or `-` for standard output.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Output format; default: from the output's extension (JSON for `-`).
    #[arg(long, value_enum)]
    pub format: Option<FormatArg>,
    /// A glTF file whose nodes' rest transforms give the poses written as `{"node": NAME}`.
    #[arg(long)]
    pub scene: Option<PathBuf>,
}

/// `trajectory`.
#[derive(Debug, Args)]
pub struct TrajectoryArgs {
    /// The motion spec (JSON).
    #[arg(long)]
    pub motion: PathBuf,
    /// A model point (repeatable: every point's trajectory is written).
    #[arg(long, required = true, num_args = 3, value_names = ["X", "Y", "Z"],
          allow_hyphen_values = true, action = clap::ArgAction::Append)]
    pub point: Vec<f64>,
    /// Output file, or `-` for standard output.
    #[arg(short, long)]
    pub output: PathBuf,
    /// A glTF file whose nodes' rest transforms give the poses written as `{"node": NAME}`.
    #[arg(long)]
    pub scene: Option<PathBuf>,
}

/// `bake`.
#[derive(Debug, Args)]
pub struct BakeArgs {
    /// The mesh: `.obj`, `.gltf` or `.glb`.
    pub input: PathBuf,
    /// The motion spec (JSON).
    #[arg(long)]
    pub motion: PathBuf,
    /// Output: `.glb`, or `.gltf` with a `.bin` beside it.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Sampler interpolation: adaptive LINEAR keys, or CUBICSPLINE with exact tangents
    /// (any case; `cubicspline` too).
    #[arg(long, value_enum, default_value = "linear", ignore_case = true)]
    pub interpolation: InterpolationArg,
    /// Largest vertex deviation from the exact motion, in scene units
    /// [default: 1e-4 of the driven meshes' bounding-box diagonal].
    #[arg(long, allow_hyphen_values = true)]
    pub tolerance: Option<f64>,
    /// Whose playback the tolerance holds for: the glTF spec (slerp) or Blender (nlerp).
    #[arg(long, value_enum, default_value = "gltf")]
    pub player: PlayerArg,
    /// How rotation keys are stored: floats, or normalized 16-bit integers (LINEAR only; the
    /// rounding is part of the bound).
    #[arg(long, value_enum, default_value = "float")]
    pub rotations: RotationsArg,
    /// One LINEAR key per frame at the `frames` times (needs --fps), no reduction.
    #[arg(long, requires = "fps")]
    pub dense: bool,
    /// Frames per second for --dense.
    #[arg(long, requires = "dense", allow_hyphen_values = true)]
    pub fps: Option<f64>,
    /// Put the buffer into the .gltf as a data URI instead of a .bin file.
    #[arg(long)]
    pub embed: bool,
    /// Print the summary as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
    /// A line per motion in the summary.
    #[arg(long, short)]
    pub verbose: bool,
}

/// `verify`.
#[derive(Debug, Args)]
#[command(group = clap::ArgGroup::new("reference").required(true).args(["motion", "against"]))]
pub struct VerifyArgs {
    /// The baked (or re-keyed) file: `.gltf` or `.glb`.
    pub output: PathBuf,
    /// The motion spec it was baked from.
    #[arg(long, requires = "input", conflicts_with = "against")]
    pub motion: Option<PathBuf>,
    /// The mesh file it was baked from (`.obj`, `.gltf` or `.glb`).
    #[arg(long, requires = "motion", conflicts_with = "against")]
    pub input: Option<PathBuf>,
    /// Compare with the `.gltf` or `.glb` file it was re-keyed from (`reduce`): both files'
    /// animations played, instead of a motion spec.
    #[arg(long)]
    pub against: Option<PathBuf>,
    /// With --against: compare only this animation (by name, `animations[i]` for an unnamed
    /// one); may be given several times.
    #[arg(long = "animation", requires = "against")]
    pub animations: Vec<String>,
    /// Tolerance in scene units [default: as `bake`'s; with `--against`, 1e-4 of the
    /// bounding-box diagonal of the compared file's scene at rest].
    #[arg(long, allow_hyphen_values = true)]
    pub tolerance: Option<f64>,
    /// Whose playback to check.
    #[arg(long, value_enum, default_value = "gltf")]
    pub player: PlayerArg,
    /// Print the report as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// A line per channel in the report.
    #[arg(long, short)]
    pub verbose: bool,
}

/// `reduce`.
#[derive(Debug, Args)]
pub struct ReduceArgs {
    /// A `.gltf` or `.glb` file with animations.
    pub input: PathBuf,
    /// Output: `.glb`, or `.gltf` with a `.bin` beside it.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Largest vertex deviation from the input's own playback, in scene units
    /// [default: 1e-4 of the scene's bounding-box diagonal].
    #[arg(long, allow_hyphen_values = true)]
    pub tolerance: Option<f64>,
    /// The new keys' interpolation: LINEAR, or CUBICSPLINE with fitted tangents (any case;
    /// `cubicspline` too).
    #[arg(long, value_enum, default_value = "linear", ignore_case = true)]
    pub interpolation: InterpolationArg,
    /// Whose playback of the new keys the tolerance holds for.
    #[arg(long, value_enum, default_value = "gltf")]
    pub player: PlayerArg,
    /// How rotation keys are stored: floats, or normalized 16-bit integers (with
    /// `--interpolation cubic` too, where the tangents fit; the rounding is part of the bound).
    #[arg(long, value_enum, default_value = "float")]
    pub rotations: RotationsArg,
    /// Re-key only this animation (by name, `animations[i]` for an unnamed one); may be
    /// given several times [default: all].
    #[arg(long = "animation")]
    pub animations: Vec<String>,
    /// Print the summary as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
    /// A line per node in the summary.
    #[arg(long, short)]
    pub verbose: bool,
}

/// `fit`.
#[derive(Debug, Args)]
pub struct FitArgs {
    /// A `.gltf` or `.glb` file with animations.
    pub input: PathBuf,
    /// The animated node, by name.
    #[arg(long)]
    pub node: String,
    /// The animation, by name (`animations[i]` for an unnamed one) [default: the first that
    /// moves the node].
    #[arg(long)]
    pub animation: Option<String>,
    /// Output: the motion spec (JSON).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Largest vertex deviation from the animation, in scene units [default: as `bake`'s for
    /// a motion on the node: 1e-4 of the diagonal of what it moves, at its first key].
    #[arg(long, allow_hyphen_values = true)]
    pub tolerance: Option<f64>,
    /// The B-spline degree.
    #[arg(long, default_value_t = 3)]
    pub degree: usize,
    /// Print the report as JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

/// `info`.
#[derive(Debug, Args)]
pub struct InfoArgs {
    /// A `.gltf`, `.glb` or `.obj` file.
    pub file: PathBuf,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// A line per node and per channel.
    #[arg(long, short)]
    pub verbose: bool,
}

/// `preview`.
#[derive(Debug, Args)]
pub struct PreviewArgs {
    /// The motion spec (JSON); its first motion is drawn.
    #[arg(long)]
    pub motion: PathBuf,
    /// The mesh (OBJ, glTF or GLB) [default: the built-in Utah teapot].
    #[arg(long)]
    pub mesh: Option<PathBuf>,
    /// Output: `.svg` or `.png`.
    #[arg(short, long)]
    pub output: PathBuf,
    /// How many instants to draw (1 to 1000).
    #[arg(long, default_value_t = 9)]
    pub instants: usize,
    /// A model point whose trajectory is drawn (repeatable) [default: the box centre].
    #[arg(long, num_args = 3, value_names = ["X", "Y", "Z"], allow_hyphen_values = true,
          action = clap::ArgAction::Append)]
    pub point: Vec<f64>,
    /// A second motion, drawn in another colour in the same frame.
    #[arg(long)]
    pub compare: Option<PathBuf>,
    /// `iso`, `front`, `side`, `top`, or a direction `X,Y,Z` (from the scene to the viewer).
    #[arg(long, default_value = "iso")]
    pub view: String,
    /// Picture size in pixels, `WIDTHxHEIGHT`.
    #[arg(long, default_value = "1000x750")]
    pub size: String,
    /// A glTF file whose nodes' rest transforms give the poses written as `{"node": NAME}`.
    #[arg(long)]
    pub scene: Option<PathBuf>,
}

/// `plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    /// The motion spec (JSON).
    #[arg(long)]
    pub motion: PathBuf,
    /// A second motion to compare.
    #[arg(long)]
    pub compare: Option<PathBuf>,
    /// The model point [default: the origin].
    #[arg(long, num_args = 3, value_names = ["X", "Y", "Z"], allow_hyphen_values = true)]
    pub point: Vec<f64>,
    /// Output: `.svg` or `.png`.
    #[arg(short, long)]
    pub output: PathBuf,
    /// A glTF file whose nodes' rest transforms give the poses written as `{"node": NAME}`.
    #[arg(long)]
    pub scene: Option<PathBuf>,
}

/// `reparam`.
#[derive(Debug, Args)]
pub struct ReparamArgs {
    /// The motion spec (JSON); every motion must be a bezier.
    #[arg(long)]
    pub motion: PathBuf,
    /// The factor lambda (positive: lambda < 1 speeds up the start, lambda > 1 slows it).
    #[arg(long, allow_hyphen_values = true)]
    pub lambda: f64,
    /// Output spec file, or `-` for standard output.
    #[arg(short, long)]
    pub output: PathBuf,
}

/// `batch`.
#[derive(Debug, Args)]
pub struct BatchArgs {
    /// The manifest: JSON lines, one job a line, e.g. `{"command": "reduce", "input": "a.glb",
    /// "output": "out/a.glb", "tolerance": 1e-4}`; relative paths are relative to its folder.
    pub manifest: PathBuf,
    /// Jobs run at once [default: the cores].
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Run only the jobs whose 0-based line i has i % N == K (`K/N`, 0 <= K < N).
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Write the report lines to this file instead of standard output.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Redo every job, even one whose output is up to date.
    #[arg(long)]
    pub force: bool,
}

/// `--interpolation`.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum InterpolationArg {
    /// LINEAR samplers.
    Linear,
    /// CUBICSPLINE samplers.
    #[value(alias = "cubicspline")]
    Cubic,
}

/// `--player`.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum PlayerArg {
    /// The glTF specification (slerp).
    Gltf,
    /// Blender (nlerp).
    Blender,
}

/// `--rotations`.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum RotationsArg {
    /// 32-bit floats.
    Float,
    /// Normalized signed 16-bit integers.
    Short,
}

/// `--format`.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum FormatArg {
    /// JSON.
    Json,
    /// CSV.
    Csv,
}
