//! `ratmotion`: exact rational rigid-body motions.
//!
//! A motion is a curve in the space of dual quaternions, a rational Bézier or B-spline curve
//! whose control dual quaternions carry dual weights `w + eps w0`, or a C2 spline through key
//! poses (Purwar and Ge, J. Mech. Des. 127, 2005). This crate evaluates such motions exactly
//! (poses, derivatives, the affine control structure and exact point trajectories), reads them
//! from a JSON motion spec, and writes them as dense per-frame transforms.
//!
//! The math core ([`math`], [`motion`]) knows nothing of files; [`spec`] reads and writes the
//! JSON motion spec; [`bake`] and [`trajectory`] produce the command-line tool's outputs.
//!
//! ```
//! use ratmotion::{spec::SpecFile, Motion, Side};
//!
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/paper/fig5.json");
//! let spec = SpecFile::load(path.as_ref())?;
//! let motion = &spec.motions[0].motion;
//! assert_eq!(motion.domain(), (0.0, 3.0));
//! let pose = motion.pose(1.5); // rotation (glam DQuat) and translation (DVec3)
//! let (_, rate) = motion.pose_deriv(1.5, Side::After); // both per second
//! assert!((pose.rotation.length() - 1.0).abs() < 1e-15);
//! assert!(rate.translation.length() > 0.0);
//! # Ok::<(), ratmotion::SpecError>(())
//! ```

pub mod bake;
pub mod io;
pub mod job;
pub mod math;
pub mod motion;
pub mod output;
pub mod preview;
pub mod scene;
pub mod spec;
pub mod trajectory;
pub mod verify;

pub use math::dual::Dual;
pub use math::dual_quat::DualQuat;
pub use math::pose::{Pose, PoseDeriv};
pub use motion::{
    BSplineMotion, BezierMotion, InterpolatingMotion, Key, Motion, MotionError, PiecewiseBezier,
    Side,
};
pub use spec::{MotionSpec, SpecError, SpecFile};
