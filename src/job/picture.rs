//! The `preview` and `plot` jobs: pictures of a motion, as SVG or PNG.

use std::path::{Path, PathBuf};

use glam::DVec3;

use super::{point, JobError, UsageError};
use crate::cli::{PlotArgs, PreviewArgs};
use crate::io::{self, write_atomic, Destination, Extension};
use crate::preview::plot::{plot, speeds};
use crate::preview::{
    builtin_teapot, named_view, preview, to_png, to_svg, triangles, Picture, PreviewOptions,
};

/// A picture's format, from the output's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PictureFormat {
    /// SVG.
    Svg,
    /// PNG.
    Png,
}

impl PictureFormat {
    fn of(output: &Path) -> Result<PictureFormat, UsageError> {
        match Extension::of(output) {
            Some(Extension::Svg) => Ok(PictureFormat::Svg),
            Some(Extension::Png) => Ok(PictureFormat::Png),
            _ => Err(UsageError::Extension {
                path: output.to_path_buf(),
                expected: ".svg or .png",
            }),
        }
    }
}

/// Writes a picture in its format, never over an input.
fn write_picture(
    pic: &Picture,
    output: &Path,
    format: PictureFormat,
    inputs: &[&Path],
) -> Result<(), JobError> {
    let bytes = match format {
        PictureFormat::Svg => to_svg(pic).into_bytes(),
        PictureFormat::Png => to_png(pic).map_err(|source| JobError::Render {
            file: output.to_path_buf(),
            source,
        })?,
    };
    write_atomic(&Destination::File(output.to_path_buf()), inputs, |w| {
        w.write_all(&bytes)
    })?;
    Ok(())
}

/// A checked preview job.
#[derive(Clone, Debug)]
pub struct PreviewJob {
    /// The scene node poses are read off (`--scene`).
    pub scene: Option<PathBuf>,
    /// The motion spec (its first motion is drawn).
    pub spec: PathBuf,
    /// The mesh; `None`: the built-in teapot.
    pub mesh: Option<PathBuf>,
    /// A second spec to compare.
    pub compare: Option<PathBuf>,
    /// The output.
    pub output: PathBuf,
    /// Its format.
    pub format: PictureFormat,
    /// What to draw.
    pub options: PreviewOptions,
}

/// A view from `--view`: a name of [`named_view`] or a direction `X,Y,Z`.
fn view(text: &str) -> Result<DVec3, UsageError> {
    if let Some(v) = named_view(text) {
        return Ok(v);
    }
    let v: Vec<f64> = text
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| UsageError::View(text.to_string()))?;
    match v.as_slice() {
        &[x, y, z] if DVec3::new(x, y, z).is_finite() && DVec3::new(x, y, z) != DVec3::ZERO => {
            Ok(DVec3::new(x, y, z))
        }
        _ => Err(UsageError::View(text.to_string())),
    }
}

/// A picture size from `--size`: `WIDTHxHEIGHT`, each 16 to 8192 pixels.
fn size(text: &str) -> Result<(u32, u32), UsageError> {
    text.split_once('x')
        .and_then(|(a, b)| Some((a.parse::<u32>().ok()?, b.parse::<u32>().ok()?)))
        .filter(|&(a, b)| (16..=8192).contains(&a) && (16..=8192).contains(&b))
        .ok_or_else(|| UsageError::Size(text.to_string()))
}

impl TryFrom<PreviewArgs> for PreviewJob {
    type Error = UsageError;

    fn try_from(a: PreviewArgs) -> Result<PreviewJob, UsageError> {
        if a.instants == 0 || a.instants > 1000 {
            return Err(UsageError::Instants(a.instants));
        }
        let options = PreviewOptions {
            instants: a.instants,
            points: a.point.chunks(3).map(point).collect::<Result<_, _>>()?,
            view: view(&a.view)?,
            size: size(&a.size)?,
            ..Default::default()
        };
        Ok(PreviewJob {
            scene: a.scene.clone(),
            format: PictureFormat::of(&a.output)?,
            spec: a.motion,
            mesh: a.mesh,
            compare: a.compare,
            output: a.output,
            options,
        })
    }
}

impl PreviewJob {
    /// Draws and writes the picture; returns the specs' warnings.
    pub fn run(&self) -> Result<Vec<String>, JobError> {
        let scene = self.scene.as_deref();
        let spec = super::load_spec(&self.spec, scene)?;
        let other = self
            .compare
            .as_deref()
            .map(|c| super::load_spec(c, scene))
            .transpose()?;
        let (mesh, mesh_file) = match &self.mesh {
            Some(m) => (io::load(m)?, m.clone()),
            None => (builtin_teapot()?, PathBuf::from("teapot.obj")),
        };
        let tris =
            triangles(&mesh.view, &mesh.document.bin).map_err(|source| JobError::Preview {
                file: mesh_file.clone(),
                source,
            })?;
        let mut list = vec![&spec.motions[0]];
        if let Some(o) = &other {
            list.push(&o.motions[0]);
        }
        let pic = preview(&list, &tris, &self.options).map_err(|source| JobError::Preview {
            file: mesh_file,
            source,
        })?;
        let mut inputs = vec![self.spec.as_path()];
        inputs.extend(self.mesh.as_deref());
        inputs.extend(self.compare.as_deref());
        write_picture(&pic.picture, &self.output, self.format, &inputs)?;
        let mut warnings = spec.warnings.clone();
        warnings.extend(other.into_iter().flat_map(|o| o.warnings));
        Ok(warnings)
    }
}

/// A checked plot job.
#[derive(Clone, Debug)]
pub struct PlotJob {
    /// The scene node poses are read off (`--scene`).
    pub scene: Option<PathBuf>,
    /// The motion spec (its first motion is plotted).
    pub spec: PathBuf,
    /// A second spec to compare.
    pub compare: Option<PathBuf>,
    /// The model point.
    pub point: DVec3,
    /// The output.
    pub output: PathBuf,
    /// Its format.
    pub format: PictureFormat,
}

impl TryFrom<PlotArgs> for PlotJob {
    type Error = UsageError;

    fn try_from(a: PlotArgs) -> Result<PlotJob, UsageError> {
        Ok(PlotJob {
            scene: a.scene.clone(),
            point: if a.point.is_empty() {
                DVec3::ZERO
            } else {
                point(&a.point)?
            },
            format: PictureFormat::of(&a.output)?,
            spec: a.motion,
            compare: a.compare,
            output: a.output,
        })
    }
}

impl PlotJob {
    /// Plots and writes the picture; returns the specs' warnings.
    pub fn run(&self) -> Result<Vec<String>, JobError> {
        let mut series = Vec::new();
        let mut warnings = Vec::new();
        for f in std::iter::once(&self.spec).chain(&self.compare) {
            let s = super::load_spec(f, self.scene.as_deref())?;
            warnings.extend(s.warnings.iter().cloned());
            let m = &s.motions[0];
            let label = m.name.clone().unwrap_or_else(|| f.display().to_string());
            series.push((label, speeds(&m.motion, self.point, 400)));
        }
        let mut inputs = vec![self.spec.as_path()];
        inputs.extend(self.compare.as_deref());
        write_picture(&plot(&series), &self.output, self.format, &inputs)?;
        Ok(warnings)
    }
}
