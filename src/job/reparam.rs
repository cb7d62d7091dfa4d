//! The `reparam` job: the same paths at another speed, written back as a spec.

use std::path::PathBuf;

use super::{place, JobError, ReparamError, UsageError};
use crate::cli::ReparamArgs;
use crate::io::{write_atomic, Destination};
use crate::motion::check_lambda;
use crate::spec::{AnyMotion, MotionSpec, SpecFile};

/// A checked reparam job.
#[derive(Clone, Debug)]
pub struct ReparamJob {
    /// The motion spec; every motion must be a bezier or a bspline.
    pub spec: PathBuf,
    /// The factor lambda (positive and finite).
    pub lambda: f64,
    /// The output spec.
    pub output: Destination,
}

impl TryFrom<ReparamArgs> for ReparamJob {
    type Error = UsageError;

    fn try_from(a: ReparamArgs) -> Result<ReparamJob, UsageError> {
        check_lambda(a.lambda).map_err(UsageError::Lambda)?;
        Ok(ReparamJob {
            spec: a.motion,
            lambda: a.lambda,
            output: Destination::from_arg(&a.output),
        })
    }
}

impl ReparamJob {
    /// Reparameterizes every motion and writes the spec (no warnings).
    pub fn run(&self) -> Result<Vec<String>, JobError> {
        let spec = SpecFile::load(&self.spec)?;
        let mut motions = Vec::new();
        for (i, m) in spec.motions.iter().enumerate() {
            let fail = |source: ReparamError| JobError::Reparam {
                place: place(&self.spec, spec.single, i),
                source,
            };
            let lambda = |source| {
                fail(ReparamError::Lambda {
                    lambda: self.lambda,
                    source,
                })
            };
            let motion = match &m.motion {
                AnyMotion::Bezier(b) => {
                    AnyMotion::Bezier(b.reparameterize(self.lambda).map_err(lambda)?)
                }
                AnyMotion::BSpline(b) => {
                    AnyMotion::BSpline(b.reparameterize(self.lambda).map_err(lambda)?)
                }
                AnyMotion::Interpolate(_) => {
                    return Err(fail(ReparamError::NotBezier(m.motion.kind())));
                }
            };
            motions.push(MotionSpec {
                name: m.name.clone(),
                target: m.target.clone(),
                motion,
            });
        }
        let out = SpecFile {
            motions,
            single: spec.single,
            warnings: Vec::new(),
        };
        let doc = out.to_json().map_err(|source| JobError::WriteBack {
            spec: self.spec.clone(),
            source,
        })?;
        write_atomic(&self.output, &[&self.spec], |w| {
            serde_json::to_writer_pretty(&mut *w, &doc)?;
            w.write_all(b"\n")
        })?;
        Ok(Vec::new())
    }
}
