//! The `ratmotion` command line: parse flags, run the library, map errors to exit codes
//! (0 ok, 1 verification beyond tolerance, 2 bad input or I/O error).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use glam::DVec3;

use ratmotion::bake::frames::{parse_times, sample_all, sample_at, write_csv, write_json};
use ratmotion::bake::player::{Interpolation, Player};
use ratmotion::bake::BakeOptions;
use ratmotion::job::{container_for, info, run_bake, run_verify, BakeJob};
use ratmotion::output::{write_atomic, Destination};
use ratmotion::spec::{AnyMotion, MotionSpec, SpecFile};
use ratmotion::trajectory::trajectory_json;

#[derive(Parser)]
#[command(
    name = "ratmotion",
    version,
    about = "Exact rational rigid-body motions"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Dense per-frame transforms of every motion of a spec, as JSON or CSV.
    Frames {
        /// The motion spec (JSON).
        #[arg(long)]
        motion: PathBuf,
        /// Frames per second.
        #[arg(long, allow_negative_numbers = true, required_unless_present = "at")]
        fps: Option<f64>,
        /// Sample at the times listed in this file (numbers separated by white space or
        /// commas, or a JSON array) instead of on the --fps grid.
        #[arg(long, conflicts_with = "fps")]
        at: Option<PathBuf>,
        /// Output file (`.json` or `.csv`), or `-` for standard output.
        #[arg(short, long)]
        output: PathBuf,
        /// Output format; default: from the output's extension (JSON for `-`).
        #[arg(long, value_enum)]
        format: Option<Format>,
    },
    /// The exact trajectory of a model point, as rational Bézier pieces of degree 2n (JSON).
    Trajectory {
        /// The motion spec (JSON).
        #[arg(long)]
        motion: PathBuf,
        /// The model point.
        #[arg(long, num_args = 3, value_names = ["X", "Y", "Z"], allow_negative_numbers = true)]
        point: Vec<f64>,
        /// Output file, or `-` for standard output.
        #[arg(short, long)]
        output: PathBuf,
    },
    /// Bake the motions of a spec into a glTF animation on a mesh (OBJ, glTF or GLB).
    Bake {
        /// The mesh: `.obj`, `.gltf` or `.glb`.
        input: PathBuf,
        /// The motion spec (JSON).
        #[arg(long)]
        motion: PathBuf,
        /// Output: `.glb`, or `.gltf` with a `.bin` beside it.
        #[arg(short, long)]
        output: PathBuf,
        /// Sampler interpolation: adaptive LINEAR keys, or CUBICSPLINE with exact tangents.
        #[arg(long, value_enum, default_value = "linear")]
        interpolation: InterpolationArg,
        /// Largest vertex deviation from the exact motion, in scene units
        /// [default: 1e-4 of the driven meshes' bounding-box diagonal].
        #[arg(long, allow_negative_numbers = true)]
        tolerance: Option<f64>,
        /// Whose playback the tolerance holds for: the glTF spec (slerp) or Blender (nlerp).
        #[arg(long, value_enum, default_value = "gltf")]
        player: PlayerArg,
        /// One LINEAR key per frame at the `frames` times (needs --fps), no reduction.
        #[arg(long, requires = "fps")]
        dense: bool,
        /// Frames per second for --dense.
        #[arg(long, requires = "dense", allow_negative_numbers = true)]
        fps: Option<f64>,
        /// Put the buffer into the .gltf as a data URI instead of a .bin file.
        #[arg(long)]
        embed: bool,
        /// Print the summary as JSON on stdout.
        #[arg(long)]
        json: bool,
        /// Print nothing but errors.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Re-import a baked file and compare it with the exact motion (exit 1 beyond tolerance).
    Verify {
        /// The baked file.
        output: PathBuf,
        /// The motion spec it was baked from.
        #[arg(long)]
        motion: PathBuf,
        /// The mesh file it was baked from.
        #[arg(long)]
        input: PathBuf,
        /// Tolerance in scene units [default: as `bake`'s].
        #[arg(long, allow_negative_numbers = true)]
        tolerance: Option<f64>,
        /// Whose playback to check.
        #[arg(long, value_enum, default_value = "gltf")]
        player: PlayerArg,
        /// Print the report as JSON on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Nodes, animations, channels, key counts, interpolation and duration of a glTF file.
    Info {
        /// A `.gltf` or `.glb` file.
        file: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Draw a motion the way the paper does: the mesh at instants, the control poses C_i, the
    /// affine control structure and exact trajectories (SVG or PNG).
    Preview {
        /// The motion spec (JSON); its first motion is drawn.
        #[arg(long)]
        motion: PathBuf,
        /// The mesh (OBJ, glTF or GLB) [default: the built-in Utah teapot].
        #[arg(long)]
        mesh: Option<PathBuf>,
        /// Output: `.svg` or `.png`.
        #[arg(short, long)]
        output: PathBuf,
        /// How many instants to draw.
        #[arg(long, default_value_t = 9)]
        instants: usize,
        /// A model point whose trajectory is drawn (repeatable) [default: the box centre].
        #[arg(long, num_args = 3, value_names = ["X", "Y", "Z"], allow_negative_numbers = true, action = clap::ArgAction::Append)]
        point: Vec<f64>,
        /// A second motion, drawn in another colour in the same frame.
        #[arg(long)]
        compare: Option<PathBuf>,
        /// `iso`, `front`, `side`, `top`, or a direction `X,Y,Z` (from the scene to the viewer).
        #[arg(long, default_value = "iso")]
        view: String,
        /// Picture size in pixels, `WIDTHxHEIGHT`.
        #[arg(long, default_value = "1000x750")]
        size: String,
    },
    /// Plot speed against time (linear speed of a point and angular speed) as SVG.
    Plot {
        /// The motion spec (JSON).
        #[arg(long)]
        motion: PathBuf,
        /// A second motion to compare.
        #[arg(long)]
        compare: Option<PathBuf>,
        /// The model point [default: the origin].
        #[arg(long, num_args = 3, value_names = ["X", "Y", "Z"], allow_negative_numbers = true)]
        point: Vec<f64>,
        /// Output `.svg`.
        #[arg(short, long)]
        output: PathBuf,
    },
    /// Reparameterize Bézier motions by lambda (Eq. 27: w_i -> lambda^(n-i) w_i): same path,
    /// other speed. Writes a motion spec.
    Reparam {
        /// The motion spec (JSON); every motion must be a bezier.
        #[arg(long)]
        motion: PathBuf,
        /// The factor lambda (positive: lambda < 1 speeds up the start, lambda > 1 slows it).
        #[arg(long, allow_negative_numbers = true)]
        lambda: f64,
        /// Output spec file, or `-` for standard output.
        #[arg(short, long)]
        output: PathBuf,
    },
}

#[derive(Clone, Copy, ValueEnum)]
enum InterpolationArg {
    Linear,
    Cubic,
}

#[derive(Clone, Copy, ValueEnum)]
enum PlayerArg {
    Gltf,
    Blender,
}

impl From<PlayerArg> for Player {
    fn from(p: PlayerArg) -> Player {
        match p {
            PlayerArg::Gltf => Player::Gltf,
            PlayerArg::Blender => Player::Blender,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum Format {
    Json,
    Csv,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("ratmotion: error: {}", message(&e));
            ExitCode::from(2)
        }
    }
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

fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Frames {
            motion,
            fps,
            at,
            output,
            format,
        } => {
            let spec = SpecFile::load(&motion)?;
            let format = match format {
                Some(f) => f,
                None => format_from_extension(&output)?,
            };
            let (fps, frames) = match (fps, at) {
                (Some(fps), _) => (Some(fps), sample_all(&spec, fps)?),
                (None, Some(at)) => {
                    let text = std::fs::read_to_string(&at)
                        .with_context(|| format!("{}: cannot read the times", at.display()))?;
                    let times =
                        parse_times(&text).map_err(|e| anyhow::anyhow!("{}: {e}", at.display()))?;
                    let frames = spec
                        .motions
                        .iter()
                        .map(|m| sample_at(&m.motion, &times))
                        .collect();
                    (None, frames)
                }
                (None, None) => bail!("give --fps or --at"),
            };
            write_atomic(
                &Destination::from_arg(&output),
                &[&motion],
                |w| match format {
                    Format::Json => write_json(&spec, fps, &frames, w),
                    Format::Csv => write_csv(&frames, w),
                },
            )?;
        }
        Command::Trajectory {
            motion,
            point,
            output,
        } => {
            let spec = SpecFile::load(&motion)?;
            let point = DVec3::new(point[0], point[1], point[2]);
            if !point.is_finite() {
                bail!("--point must be three finite numbers");
            }
            let doc = trajectory_json(&spec, point);
            write_json_value(&output, &motion, &doc)?;
        }
        Command::Bake {
            input,
            motion,
            output,
            interpolation,
            tolerance,
            player,
            dense,
            fps,
            embed,
            json,
            quiet,
        } => {
            let container = container_for(&output, embed).map_err(anyhow::Error::msg)?;
            let job = BakeJob {
                input,
                spec: motion,
                output,
                container,
                options: BakeOptions {
                    interpolation: match interpolation {
                        InterpolationArg::Linear => Interpolation::Linear,
                        InterpolationArg::Cubic => Interpolation::Cubic,
                    },
                    player: player.into(),
                    tolerance,
                    dense_fps: if dense { fps } else { None },
                },
            };
            let bar = progress_bar(quiet);
            let outcome = run_bake(&job, &mut |done, total| {
                bar.set_length(total as u64);
                bar.set_position(done as u64);
            })?;
            bar.finish_and_clear();
            if !quiet {
                for w in &outcome.warnings {
                    eprintln!("ratmotion: warning: {w}");
                }
            }
            if json {
                println!("{}", serde_json::to_string_pretty(&outcome)?);
            } else if !quiet {
                print_bake_summary(&outcome);
            }
        }
        Command::Verify {
            output,
            motion,
            input,
            tolerance,
            player,
            json,
        } => {
            let report = run_verify(&output, &motion, &input, tolerance, player.into())?;
            if json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                for (node, path, interp, keys) in &report.channels {
                    println!("channel {node}.{path}: {keys} keys, {interp}");
                }
                for p in &report.problems {
                    println!("problem: {p}");
                }
                println!(
                    "largest deviation {:.3e} at node `{}`, t = {:.6} s ({} times compared); tolerance {:.3e}: {}",
                    report.max_error,
                    report.max_error_node.as_deref().unwrap_or("-"),
                    report.max_error_time,
                    report.samples,
                    report.tolerance,
                    if report.passed() { "ok" } else { "FAILED" }
                );
            }
            if !report.passed() {
                return Ok(ExitCode::from(1));
            }
        }
        Command::Info { file, json } => {
            let doc = info(&file)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&doc)?);
            } else {
                print_info(&doc);
            }
        }
        Command::Preview {
            motion,
            mesh,
            output,
            instants,
            point,
            compare,
            view,
            size,
        } => {
            let spec = SpecFile::load(&motion)?;
            let other = compare.as_deref().map(SpecFile::load).transpose()?;
            let mesh_doc = match &mesh {
                Some(m) => ratmotion::io::load(m)?.document,
                None => ratmotion::preview::builtin_teapot()?,
            };
            let tris = ratmotion::preview::triangles(&mesh_doc).map_err(anyhow::Error::msg)?;
            let view = ratmotion::preview::parse_view(&view).map_err(anyhow::Error::msg)?;
            let (w, h) = ratmotion::preview::parse_size(&size).map_err(anyhow::Error::msg)?;
            if instants == 0 || instants > 1000 {
                bail!("--instants must be 1 to 1000, found {instants}");
            }
            let points: Vec<DVec3> = point
                .chunks(3)
                .map(|c| DVec3::new(c[0], c[1], c[2]))
                .collect();
            let opts = ratmotion::preview::PreviewOptions {
                instants,
                points,
                view,
                size: (w, h),
                ..Default::default()
            };
            let mut list = vec![&spec.motions[0]];
            if let Some(o) = &other {
                list.push(&o.motions[0]);
            }
            let pic =
                ratmotion::preview::preview(&list, &tris, &opts).map_err(anyhow::Error::msg)?;
            let bytes = match output
                .extension()
                .and_then(|e| e.to_str())
                .map(str::to_ascii_lowercase)
                .as_deref()
            {
                Some("svg") => ratmotion::preview::to_svg(&pic).into_bytes(),
                Some("png") => ratmotion::preview::to_png(&pic).map_err(anyhow::Error::msg)?,
                _ => bail!("{}: the output must end in .svg or .png", output.display()),
            };
            let mut inputs = vec![motion.as_path()];
            inputs.extend(mesh.as_deref());
            inputs.extend(compare.as_deref());
            write_atomic(&Destination::from_arg(&output), &inputs, |w| {
                w.write_all(&bytes)
            })?;
        }
        Command::Plot {
            motion,
            compare,
            point,
            output,
        } => {
            let spec = SpecFile::load(&motion)?;
            let other = compare.as_deref().map(SpecFile::load).transpose()?;
            let p = if point.is_empty() {
                DVec3::ZERO
            } else {
                DVec3::new(point[0], point[1], point[2])
            };
            let label = |f: &Path, s: &SpecFile| {
                s.motions[0]
                    .name
                    .clone()
                    .unwrap_or_else(|| f.display().to_string())
            };
            let mut series = vec![(
                label(&motion, &spec),
                ratmotion::preview::plot::speeds(&spec.motions[0].motion, p, 400),
            )];
            if let (Some(o), Some(f)) = (&other, &compare) {
                series.push((
                    label(f, o),
                    ratmotion::preview::plot::speeds(&o.motions[0].motion, p, 400),
                ));
            }
            if output.extension().and_then(|e| e.to_str()) != Some("svg") {
                bail!("{}: the output must end in .svg", output.display());
            }
            let svg = ratmotion::preview::plot::plot_svg(&series);
            let mut inputs = vec![motion.as_path()];
            inputs.extend(compare.as_deref());
            write_atomic(&Destination::from_arg(&output), &inputs, |w| {
                w.write_all(svg.as_bytes())
            })?;
        }
        Command::Reparam {
            motion,
            lambda,
            output,
        } => {
            let spec = SpecFile::load(&motion)?;
            let motions = spec
                .motions
                .iter()
                .enumerate()
                .map(|(i, m)| reparam_one(m, lambda).with_context(|| place(&motion, &spec, i)))
                .collect::<Result<Vec<_>>>()?;
            let out = SpecFile {
                motions,
                single: spec.single,
            };
            let doc = out
                .to_json()
                .map_err(|e| anyhow::anyhow!("{}: {e}", motion.display()))?;
            write_json_value(&output, &motion, &doc)?;
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn progress_bar(quiet: bool) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if quiet || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(
        indicatif::ProgressStyle::with_template("placing keys {bar:30} {pos}/{len} motions")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}

fn print_bake_summary(o: &ratmotion::job::BakeOutcome) {
    let r = &o.report;
    println!(
        "animation `{}`: {}{}, player {}, tolerance {:.3e}",
        r.animation,
        r.interpolation,
        if r.dense { " (dense)" } else { "" },
        r.player,
        r.tolerance
    );
    for c in &r.channels {
        println!(
            "  motions[{}]{} -> node `{}`: {} keys per channel, largest error {:.3e} at t = {:.6} s",
            c.motion,
            c.name.as_deref().map_or(String::new(), |n| format!(" `{n}`")),
            c.node_name.as_deref().unwrap_or("-"),
            c.keys,
            c.max_error,
            c.max_error_time
        );
    }
    for (f, size) in &o.files {
        println!("  wrote {} ({size} bytes)", f.display());
    }
}

fn print_info(doc: &serde_json::Value) {
    let nodes = doc["nodes"].as_array().map_or(&[][..], Vec::as_slice);
    println!("{} nodes", nodes.len());
    for n in nodes {
        println!(
            "  [{}] {}{}",
            n["index"],
            n["name"].as_str().unwrap_or("(unnamed)"),
            if n["mesh"].is_null() { "" } else { " (mesh)" }
        );
    }
    for a in doc["animations"].as_array().map_or(&[][..], Vec::as_slice) {
        println!(
            "animation `{}`: {} s",
            a["name"].as_str().unwrap_or(""),
            a["duration"]
        );
        for c in a["channels"].as_array().map_or(&[][..], Vec::as_slice) {
            println!(
                "  node {} `{}` {}: {} keys, {}",
                c["node"],
                c["node_name"].as_str().unwrap_or(""),
                c["path"].as_str().unwrap_or(""),
                c["keys"],
                c["interpolation"].as_str().unwrap_or("")
            );
        }
    }
}

fn place(file: &Path, spec: &SpecFile, i: usize) -> String {
    if spec.single {
        file.display().to_string()
    } else {
        format!("{}: motions[{i}]", file.display())
    }
}

fn reparam_one(m: &MotionSpec, lambda: f64) -> Result<MotionSpec> {
    let AnyMotion::Bezier(b) = &m.motion else {
        bail!(
            "reparam applies to bezier motions only (this one is a {:?})",
            m.motion.kind()
        );
    };
    let motion = b.reparameterize(lambda).context("--lambda")?;
    Ok(MotionSpec {
        name: m.name.clone(),
        target: m.target.clone(),
        motion: AnyMotion::Bezier(motion),
    })
}

fn write_json_value(output: &Path, input: &Path, doc: &serde_json::Value) -> Result<()> {
    write_atomic(&Destination::from_arg(output), &[input], |w| {
        serde_json::to_writer_pretty(&mut *w, doc)?;
        w.write_all(b"\n")
    })?;
    Ok(())
}

fn format_from_extension(output: &Path) -> Result<Format> {
    if output.as_os_str() == "-" {
        return Ok(Format::Json);
    }
    match output.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case("json") => Ok(Format::Json),
        Some(e) if e.eq_ignore_ascii_case("csv") => Ok(Format::Csv),
        _ => bail!(
            "{}: cannot tell the format from the extension; use .json or .csv, or --format",
            output.display()
        ),
    }
}
