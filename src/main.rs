//! The `ratmotion` command line: parse flags, run the library, map errors to exit codes
//! (0 ok, 1 verification beyond tolerance, 2 bad input or I/O error).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use glam::DVec3;

use ratmotion::frames::{sample_all, write_csv, write_json};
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
        #[arg(long)]
        fps: f64,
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
enum Format {
    Json,
    Csv,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("ratmotion: error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Frames {
            motion,
            fps,
            output,
            format,
        } => {
            let spec = SpecFile::load(&motion)?;
            let format = match format {
                Some(f) => f,
                None => format_from_extension(&output)?,
            };
            let frames = sample_all(&spec, fps)?;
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
